// The local backend: a bounded pool of `edac train` processes (the edac binary running itself),
// one per unfinished run, each in its own process group with its output in logs/<id>.log.
// A stop request (Ctrl-C) is passed to every run once, as SIGINT, so each checkpoints and
// stops; the same command later resumes them. The caller holds the sweep directory's lock
// (io::RunDirectoryLock): one pool or submission per sweep at a time, and `edac sweep cancel`
// finds the pool's pid through it.
#pragma once
#include <functional>
#include <string>

#include "sweep/sweep_dir.h"

namespace edac::sweep {

struct LocalOptions {
  std::string edac_binary;  // absolute path of the edac executable
  int jobs = 1;             // at most this many runs at once
  std::function<bool()> stop_requested;
  std::function<void(const std::string&)> message;
};

struct LocalResult {
  int finished = 0;     // finished now or before
  int interrupted = 0;  // stopped by a stop request (resume with the same command)
  int not_started = 0;  // still queued when the stop came (never started, or interrupted before)
  int failed = 0;       // exited with an error, or failed / unreadable before
  int elsewhere = 0;    // running in another process
};

LocalResult run_local(const Manifest& manifest, const LocalOptions& options);

}  // namespace edac::sweep
