#include "core/temporary_files.h"

#include <unistd.h>

#include <atomic>
#include <climits>
#include <csignal>
#include <cstring>

namespace edac {
namespace {

// A fixed table, so that the signal handler reads it without allocating or locking. A slot is
// claimed (state 1) while its path is copied and readable (state 2) once the copy is done.
constexpr int kSlots = 64;
struct Slot {
  std::atomic<int> state{0};
  char path[PATH_MAX];
};
Slot slots[kSlots];

void remove_and_reraise(int signal) {
  remove_temporary_files_now();
  std::raise(signal);  // blocked until the handler returns, then the default action: the process ends of it
}

}  // namespace

void remove_temporary_files_on_stop_signals() {
  for (int signal : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction current {};
    if (sigaction(signal, nullptr, &current) != 0 || current.sa_handler != SIG_DFL) continue;
    struct sigaction handler {};
    handler.sa_handler = remove_and_reraise;
    sigemptyset(&handler.sa_mask);
    handler.sa_flags = SA_RESETHAND;  // the re-raised signal takes the default action
    sigaction(signal, &handler, nullptr);
  }
}

std::string temporary_name_of(const std::string& final_path) {
  return final_path + ".tmp-" + std::to_string(::getpid());
}

TemporaryFileName::TemporaryFileName(const std::string& path) : path_(path) {
  if (path.size() >= PATH_MAX) return;
  for (int i = 0; i < kSlots; ++i) {
    int free_state = 0;
    if (!slots[i].state.compare_exchange_strong(free_state, 1)) continue;
    std::memcpy(slots[i].path, path.c_str(), path.size() + 1);
    slots[i].state.store(2);
    slot_ = i;
    return;
  }
}

TemporaryFileName::~TemporaryFileName() {
  if (slot_ >= 0) slots[slot_].state.store(0);
}

void remove_temporary_files_now() {
  for (Slot& s : slots)
    if (s.state.load() == 2) ::unlink(s.path);
}

}  // namespace edac
