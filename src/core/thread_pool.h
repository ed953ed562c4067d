// A persistent pool of worker threads that runs `count` independent tasks and waits.
// By default tasks are claimed dynamically, so results must not depend on which thread runs a
// task: callers give each task its own output and reduce in a fixed order afterwards.
#pragma once
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <type_traits>
#include <vector>

namespace edac {

// A non-owning reference to a task callable `void(std::size_t task, int thread_index)`: unlike
// std::function it never allocates, so a learner's update can run tasks allocation-free. Valid
// while the callable lives (for ThreadPool::run, the call's own full expression).
class TaskRef {
 public:
  template <class F, class = std::enable_if_t<!std::is_same_v<std::decay_t<F>, TaskRef>>>
  TaskRef(F&& f)  // NOLINT: implicit, so run() takes a lambda as it is
      : object_(const_cast<void*>(static_cast<const void*>(&f))),
        call_([](void* o, std::size_t task, int thread) { (*static_cast<std::remove_reference_t<F>*>(o))(task, thread); }) {}
  void operator()(std::size_t task, int thread) const { call_(object_, task, thread); }

 private:
  void* object_;
  void (*call_)(void*, std::size_t, int);
};

// Which thread runs which task. `dynamic`: the next free thread claims the next task, which
// balances uneven tasks. `by_thread`: task i runs on thread i mod num_threads(), every time, so
// what a task works on stays in that core's cache from one run to the next (the copies of a
// vector env, stepped in lockstep).
enum class Schedule { dynamic, by_thread };

class ThreadPool {
 public:
  // `num_threads` counts the calling thread, which also runs tasks. `on_thread_start` runs
  // once on every thread of the pool (the caller included), e.g. to pin a library's own
  // threading to one thread per worker.
  explicit ThreadPool(int num_threads, const std::function<void()>& on_thread_start = {});
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int num_threads() const { return static_cast<int>(workers_.size()) + 1; }

  // Runs task(i, thread_index) for i in [0, count); thread_index in [0, num_threads()).
  // Rethrows the first exception a task threw, after all tasks have finished.
  void run(std::size_t count, TaskRef task, Schedule schedule = Schedule::dynamic);

 private:
  void worker_loop(int thread_index);
  void work_on_current_job(int thread_index);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  const TaskRef* job_ = nullptr;
  std::size_t job_count_ = 0;
  Schedule schedule_ = Schedule::dynamic;
  std::atomic<std::size_t> next_task_{0};
  std::atomic<std::size_t> generation_{0};  // the job's number: written under the lock, spun on without it
  std::atomic<int> busy_workers_{0};
  bool stopping_ = false;
  std::exception_ptr first_error_;
};

// Hardware threads available to this process.
int available_cores();

}  // namespace edac
