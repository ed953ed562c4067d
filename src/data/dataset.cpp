#include "data/dataset.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "core/error.h"
#include "data/hdf5_support.h"
#include "data/minari.h"

namespace edac::data {

namespace {

D4rlDataset read_in_process(const std::string& path) {
  return hdf5::with_file_errors(path, [&] {
    // A directory can only be a Minari dataset: read_minari says what is wrong with one that is not.
    if (std::filesystem::is_directory(path) || is_minari(path)) return read_minari(path);
    return read_d4rl(path);
  });
}

// Whether `path` is an HDF5 file whose object headers carry checksums (superblock version 2
// or later: what edac writes). The superblock's signature is at 0, 512, 1024, 2048, ...
bool has_checksummed_headers(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return false;
  static const unsigned char signature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  bool checksummed = false;
  for (long offset = 0; offset <= (1L << 20); offset = offset == 0 ? 512 : offset * 2) {
    unsigned char head[9];
    if (std::fseek(f, offset, SEEK_SET) != 0 || std::fread(head, 1, 9, f) != 9) break;
    if (std::memcmp(head, signature, 8) == 0) {
      checksummed = head[8] >= 2;
      break;
    }
  }
  std::fclose(f);
  return checksummed;
}

// libhdf5 (1.10) can crash on some damaged files in HDF5's original format, without checksums
// of its object headers: D4RL's own files, and h5py's default. Such a file is read first in a
// child process, so that a damaged one is an error naming it instead of the end of edac.
void read_in_child_first(const std::string& path) {
  int pipe_fds[2];
  if (::pipe(pipe_fds) != 0) return;  // cannot probe: read directly
  std::fflush(nullptr);
  const pid_t child = ::fork();
  if (child < 0) {
    ::close(pipe_fds[0]);
    ::close(pipe_fds[1]);
    return;
  }
  if (child == 0) {
    ::close(pipe_fds[0]);
    // The child keeps only the descriptors it uses: a run's lock (io/run_lock.h) held through an
    // inherited one would outlive a parent that dies meanwhile, refusing the next resume.
    const auto keep = static_cast<unsigned>(pipe_fds[1]);
    if (keep > 3) ::close_range(3, keep - 1, 0);
    ::close_range(std::max(3u, keep + 1), ~0U, 0);
    // Its crash is reported by the parent; a sanitizer's report of it would read as edac's own.
    const int null_fd = ::open("/dev/null", O_WRONLY);
    if (null_fd >= 0) ::dup2(null_fd, 2);
    int code = 0;
    std::string message;
    try {
      read_in_process(path);
    } catch (const std::exception& e) {
      message = e.what();
      code = 1;
    }
    for (std::size_t at = 0; at < message.size();) {
      const ssize_t n = ::write(pipe_fds[1], message.data() + at, message.size() - at);
      if (n <= 0) break;
      at += static_cast<std::size_t>(n);
    }
    ::_exit(code);  // no destructors, exit handlers or leak report: the parent goes on
  }
  ::close(pipe_fds[1]);
  // A child that neither answers nor ends in time is stopped and the file read in this process,
  // as it would be without the probe: a fork() copies only the forking thread, so a lock that
  // another thread held at that moment (a library's, the heap's) stays locked in the child.
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(path, ec);
  const int timeout_ms = 30000 + (ec ? 0 : static_cast<int>(std::min<std::uintmax_t>(bytes / 20000, 600000)));
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  std::string message;
  bool answered = false;
  for (char buffer[4096];;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    pollfd ready{pipe_fds[0], POLLIN, 0};
    const int polled = ::poll(&ready, 1, static_cast<int>(std::max<std::int64_t>(0, left.count())));
    if (polled < 0 && errno == EINTR) continue;
    if (polled <= 0) break;  // timed out (or cannot poll): stop the probe
    const ssize_t n = ::read(pipe_fds[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      answered = true;  // the child closed its end: it has ended
      break;
    }
    message.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(pipe_fds[0]);
  if (!answered) ::kill(child, SIGKILL);
  int status = 0;
  while (::waitpid(child, &status, 0) < 0 && errno == EINTR) {
  }
  if (!answered) return;
  if (WIFSIGNALED(status))
    throw Error(path + ": the HDF5 library crashed reading this file (" + ::strsignal(WTERMSIG(status)) +
                "): it is damaged; a file from D4RL can be downloaded again, one of edac's made again");
  if (WIFEXITED(status) && WEXITSTATUS(status) == 1) throw Error(message);
}

}  // namespace

D4rlDataset read_dataset(const std::string& path) {
  std::error_code ec;  // (a path too long to stat is read_in_process's to report)
  const std::string file = std::filesystem::is_directory(path, ec) ? path + "/data/main_data.hdf5" : path;
  // Opening a FIFO waits for a writer: a pipe or device is refused before anything opens it.
  const auto kind = std::filesystem::status(file, ec).type();
  if (!ec && kind != std::filesystem::file_type::regular)
    throw Error(file + ": not a regular file (a dataset is an HDF5 file or a Minari directory)");
  if (!has_checksummed_headers(file)) read_in_child_first(path);
  return read_in_process(path);
}

bool from_minari(const D4rlDataset& dataset) {
  const auto format = dataset.metadata.find("format");
  return format != dataset.metadata.end() && format->second == "minari";
}

TransitionSet training_transitions(const D4rlDataset& dataset, int max_episode_steps) {
  return from_minari(dataset) ? minari_transitions(dataset) : qlearning_dataset(dataset, false, max_episode_steps);
}

}  // namespace edac::data
