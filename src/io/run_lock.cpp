#include "io/run_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "core/error.h"

namespace edac::io {

RunDirectoryLock::RunDirectoryLock(const std::string& dir)
    : dir_(dir), path_((std::filesystem::path(dir) / ".lock").string()) {
  const std::string& path = path_;
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw Error("cannot open '" + path + "': " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    // The holder writes its pid right after taking the lock: give it a moment to appear.
    std::string pid;
    for (int attempt = 0; attempt < 50 && pid.empty(); ++attempt) {
      if (attempt > 0) ::usleep(10000);
      char holder[32] = {0};
      const ssize_t n = ::pread(fd_, holder, sizeof holder - 1, 0);
      pid = n > 0 ? std::string(holder, static_cast<std::size_t>(n)) : std::string();
      while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
    }
    ::close(fd_);
    fd_ = -1;
    if (err != EWOULDBLOCK) throw Error("cannot lock '" + path + "': " + std::strerror(err));
    throw Error(dir + " is in use by another edac process" + (pid.empty() ? "" : " (pid " + pid + ")") +
                "; wait for it to end or stop it (SIGINT checkpoints it) before starting another on this directory");
  }
  // The holder's pid, for the message above; the lock itself is the flock, not this text.
  // One write of a fixed width, with no truncation first, so a reader never sees it empty
  // after the first holder (a shorter pid is padded with spaces).
  std::string pid = std::to_string(::getpid());
  pid.resize(20, ' ');
  pid += '\n';
  if (::pwrite(fd_, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
    // Without the pid the lock still works; only the message is poorer.
  }
}

RunDirectoryLock::~RunDirectoryLock() {
  if (fd_ >= 0) ::close(fd_);  // closing releases the flock
}

bool RunDirectoryLock::guards_its_path() const {
  struct stat held {}, now {};
  if (::fstat(fd_, &held) != 0 || ::stat(path_.c_str(), &now) != 0) return false;
  return held.st_dev == now.st_dev && held.st_ino == now.st_ino;
}

void RunDirectoryLock::require_guards_its_path() const {
  if (!guards_its_path())
    throw Error(dir_ + " was removed, moved or replaced while this run worked in it, or the working directory "
                       "changed under a relative path (its .lock is not the file this process locked); the run "
                       "stopped without writing there");
}

int run_lock_holder(const std::string& dir) {
  struct stat st {};
  if (::stat((std::filesystem::path(dir) / ".lock").c_str(), &st) != 0) return 0;
  std::ifstream locks("/proc/locks");
  std::string line;
  // "1: FLOCK  ADVISORY  WRITE 5873 fd:01:1234567 0 EOF"; waiters are "1: -> FLOCK ...".
  while (std::getline(locks, line)) {
    std::istringstream in(line);
    std::string number, kind, mode, access, pid, id;
    if (!(in >> number >> kind) || kind != "FLOCK") continue;
    if (!(in >> mode >> access >> pid >> id)) continue;
    unsigned major_no = 0, minor_no = 0;
    unsigned long long inode = 0;
    if (std::sscanf(id.c_str(), "%x:%x:%llu", &major_no, &minor_no, &inode) != 3) continue;
    if (major_no == major(st.st_dev) && minor_no == minor(st.st_dev) && inode == st.st_ino) {
      try {
        return std::stoi(pid);
      } catch (const std::exception&) {
        return 0;
      }
    }
  }
  return 0;
}

}  // namespace edac::io
