#include "core/thread_pool.h"

#include <sched.h>

#include <chrono>

#include "core/error.h"

namespace edac {

int available_cores() {
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof(set), &set) == 0) return CPU_COUNT(&set);
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

ThreadPool::ThreadPool(int num_threads, const std::function<void()>& on_thread_start) {
  require(num_threads >= 1, "threads must be at least 1 (got " + std::to_string(num_threads) + ")");
  if (on_thread_start) on_thread_start();
  std::atomic<int> started{0};
  for (int t = 1; t < num_threads; ++t) {
    workers_.emplace_back([this, t, on_thread_start, &started] {
      if (on_thread_start) on_thread_start();
      started.fetch_add(1);
      worker_loop(t);
    });
  }
  // Wait so `on_thread_start` never outlives the constructor's copy of it.
  while (started.load() < num_threads - 1) std::this_thread::yield();
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (auto& w : workers_) w.join();
}

void ThreadPool::work_on_current_job(int thread_index) {
  auto attempt = [&](std::size_t i) {
    try {
      (*job_)(i, thread_index);
    } catch (...) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!first_error_) first_error_ = std::current_exception();
    }
  };
  if (schedule_ == Schedule::by_thread) {
    const std::size_t stride = workers_.size() + 1;
    for (std::size_t i = static_cast<std::size_t>(thread_index); i < job_count_; i += stride) attempt(i);
    return;
  }
  for (;;) {
    const std::size_t i = next_task_.fetch_add(1);
    if (i >= job_count_) break;
    attempt(i);
  }
}

namespace {

// Waits up to ~100 µs for `done()` by spinning before the caller sleeps: jobs come back to back
// (an update's phases, a vector env's steps), and waking a sleeping thread costs tens of
// microseconds, more than many tasks take, on a virtual machine most of all.
template <class Done>
void spin_briefly(const Done& done) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(100);
  for (int k = 0; !done(); ++k) {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
    if (k % 64 == 63 && std::chrono::steady_clock::now() > until) return;
  }
}

}  // namespace

void ThreadPool::worker_loop(int thread_index) {
  std::size_t seen_generation = 0;
  for (;;) {
    spin_briefly([&] { return generation_.load(std::memory_order_acquire) != seen_generation; });
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || generation_.load(std::memory_order_relaxed) != seen_generation; });
      if (stopping_) return;
      seen_generation = generation_.load(std::memory_order_relaxed);
    }
    work_on_current_job(thread_index);
    if (busy_workers_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
      const std::lock_guard<std::mutex> lock(mutex_);  // the caller checks under the lock, then sleeps
      done_.notify_one();
    }
  }
}

void ThreadPool::run(std::size_t count, TaskRef task, Schedule schedule) {
  if (count == 0) return;
  if (workers_.empty() || count == 1) {
    for (std::size_t i = 0; i < count; ++i) task(i, 0);
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    job_ = &task;
    job_count_ = count;
    schedule_ = schedule;
    next_task_.store(0);
    first_error_ = nullptr;
    busy_workers_.store(static_cast<int>(workers_.size()), std::memory_order_relaxed);
    generation_.fetch_add(1, std::memory_order_release);
  }
  wake_.notify_all();
  work_on_current_job(0);
  spin_briefly([&] { return busy_workers_.load(std::memory_order_acquire) == 0; });
  std::exception_ptr error;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [&] { return busy_workers_.load(std::memory_order_acquire) == 0; });
    job_ = nullptr;
    error = first_error_;
    first_error_ = nullptr;
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace edac
