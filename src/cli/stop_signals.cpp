#include "cli/stop_signals.h"

#include <pthread.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <thread>

#include "core/error.h"
#include "core/temporary_files.h"

namespace edac::cli {
namespace {
std::atomic<int> first_signal{0};
// Set by the first stop_signal() call: the command has reached the loop that polls. Before
// that (loading, checking, a hang on bad input) nobody would see the request, so a signal
// ends the process at once, which is safe there as a SIGKILL is anywhere.
std::atomic<bool> polled{false};
}  // namespace

// (Delivered asynchronously, SIGINT corrupted oneDNN's GEMM state: heap errors inside
// dnnl_sgemm right after the signal, at full network size. Taken synchronously, it cannot.)
void take_stop_signals_on_own_thread() {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGINT);
  sigaddset(&set, SIGTERM);
  if (pthread_sigmask(SIG_BLOCK, &set, nullptr) != 0) throw Error("cannot block SIGINT/SIGTERM");
  // Returns once the thread runs its own code: a fork() while a new thread is still starting
  // (allocating under the allocator's lock) can leave the child a locked heap, and reading a
  // dataset forks (data/dataset.cpp). Under AddressSanitizer that child hung, 1 run in ~300.
  std::atomic<bool> running{false};
  std::thread([set, &running] {
    running.store(true);
    for (;;) {
      int signal = 0;
      if (sigwait(&set, &signal) != 0) continue;
      if (!polled.load()) {
        // As if the signal had never been taken: the process dies of it, leaving no
        // half-written file.
        remove_temporary_files_now();
        std::signal(signal, SIG_DFL);
        sigset_t one;
        sigemptyset(&one);
        sigaddset(&one, signal);
        pthread_sigmask(SIG_UNBLOCK, &one, nullptr);
        std::raise(signal);
      }
      if (first_signal.exchange(signal) != 0) {
        remove_temporary_files_now();
        std::_Exit(128 + signal);
      }
    }
  }).detach();
  while (!running.load()) std::this_thread::yield();
}

int stop_signal() {
  polled.store(true);
  return first_signal.load();
}

}  // namespace edac::cli
