// One edac process per run directory. Two runs writing the same directory (a resume started
// while the run still goes, a cluster job requeued beside its first attempt) would interleave
// their metrics and checkpoints and delete each other's temporary files; the second one is
// refused instead, naming the first one's pid.
#pragma once
#include <string>

namespace edac::io {

// An exclusive flock on DIR/.lock, held until destruction. The kernel drops it when the process
// ends, however it ends, so a killed run never leaves its directory locked. Throws edac::Error
// when another process holds it. DIR must exist.
class RunDirectoryLock {
 public:
  explicit RunDirectoryLock(const std::string& dir);
  ~RunDirectoryLock();
  RunDirectoryLock(const RunDirectoryLock&) = delete;
  RunDirectoryLock& operator=(const RunDirectoryLock&) = delete;

  // Whether DIR/.lock is still the file this lock holds. A directory removed, moved or made
  // anew under a running run no longer is: the flock guards a file, not a path.
  bool guards_its_path() const;
  // Throws edac::Error naming DIR unless guards_its_path(): called before each batch of a run's
  // writes, so none goes to a directory that another run may now own.
  void require_guards_its_path() const;

 private:
  std::string dir_, path_;
  int fd_ = -1;
};

// The pid holding `dir`'s run lock, or 0: read from /proc/locks, so that asking cannot collide
// with a run that is taking the lock at that moment.
int run_lock_holder(const std::string& dir);

}  // namespace edac::io
