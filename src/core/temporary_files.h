// Files written under a temporary name and moved into place when complete (path.tmp-PID): a
// stop signal that ends the process mid-write removes them, so a Ctrl-C during a video, a
// dataset or a checkpoint leaves neither a half-written file nor litter beside the results.
// (A SIGKILL cannot be caught: the folders' owners remove stale ones, io/safetensors.h.)
#pragma once
#include <string>

namespace edac {

// Registers `path` for removal while it lives; it removes nothing itself (the writer renames
// or removes the file).
class TemporaryFileName {
 public:
  explicit TemporaryFileName(const std::string& path);
  ~TemporaryFileName();
  TemporaryFileName(const TemporaryFileName&) = delete;
  TemporaryFileName& operator=(const TemporaryFileName&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int slot_ = -1;  // -1: not registered (the table was full or the path too long)
};

// The conventional temporary name of `final_path` for this process: final_path + ".tmp-" + pid.
std::string temporary_name_of(const std::string& final_path);

// Unlinks every registered file. Async-signal-safe: only atomics and unlink(). Where a command
// takes the stop signals on a thread of its own (cli/stop_signals.h), that thread calls it
// before it ends the process.
void remove_temporary_files_now();

// Makes SIGINT, SIGTERM and SIGHUP, where they still have their default action, remove the
// registered files before they end the process as before. For a program's main (the edac
// command's is the one caller): a library leaves the signals to the program that embeds it.
void remove_temporary_files_on_stop_signals();

}  // namespace edac
