// core/thread_pool.h: every task runs once, errors come back, and Schedule::by_thread keeps each
// task on its own thread from one run to the next.
#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <vector>

#include "core/thread_pool.h"

namespace edac {
namespace {

TEST(ThreadPool, EveryTaskRunsOnceUnderEitherSchedule) {
  ThreadPool pool(3);
  for (const Schedule schedule : {Schedule::dynamic, Schedule::by_thread})
    for (const std::size_t count : {std::size_t{1}, std::size_t{2}, std::size_t{3}, std::size_t{7}, std::size_t{100}}) {
      std::vector<std::atomic<int>> runs(count);
      pool.run(count, [&](std::size_t i, int thread) {
        ASSERT_GE(thread, 0);
        ASSERT_LT(thread, 3);
        runs[i].fetch_add(1);
      }, schedule);
      for (std::size_t i = 0; i < count; ++i) EXPECT_EQ(runs[i].load(), 1) << "task " << i << " of " << count;
    }
}

TEST(ThreadPool, ByThreadRunsTaskIOnThreadIModTheThreadCountEveryTime) {
  ThreadPool pool(2);
  for (int round = 0; round < 200; ++round) {
    std::vector<int> thread_of(5, -1);
    pool.run(5, [&](std::size_t i, int thread) { thread_of[i] = thread; }, Schedule::by_thread);
    for (int i = 0; i < 5; ++i) ASSERT_EQ(thread_of[static_cast<std::size_t>(i)], i % 2) << "round " << round;
  }
}

TEST(ThreadPool, ATasksExceptionComesBackAfterTheOthersFinish) {
  ThreadPool pool(2);
  for (const Schedule schedule : {Schedule::dynamic, Schedule::by_thread}) {
    std::atomic<int> finished{0};
    EXPECT_THROW(pool.run(6, [&](std::size_t i, int) {
      if (i == 3) throw std::runtime_error("task 3");
      finished.fetch_add(1);
    }, schedule), std::runtime_error);
    EXPECT_EQ(finished.load(), 5);
    // The pool is usable afterwards.
    std::atomic<int> again{0};
    pool.run(4, [&](std::size_t, int) { again.fetch_add(1); }, schedule);
    EXPECT_EQ(again.load(), 4);
  }
}

}  // namespace
}  // namespace edac
