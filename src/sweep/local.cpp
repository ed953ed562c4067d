#include "sweep/local.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <chrono>
#include <cstring>
#include <deque>
#include <filesystem>
#include <map>
#include <thread>

#include "core/error.h"

extern char** environ;

namespace edac::sweep {
namespace fs = std::filesystem;
namespace {

struct Child {
  const ManifestRun* run;
  std::string log;
};

// Starts `edac ARGS` in a process group of its own (a terminal's Ctrl-C reaches only the
// sweep, which passes it on exactly once: a second SIGINT would end a run without its
// checkpoint), with default signal handling and its output appended to `log`.
pid_t spawn_train(const std::string& binary, const std::vector<std::string>& args, const std::string& log) {
  posix_spawn_file_actions_t files;
  posix_spawnattr_t attr;
  posix_spawn_file_actions_init(&files);
  posix_spawnattr_init(&attr);
  posix_spawn_file_actions_addopen(&files, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&files, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&files, 1, 2);
  sigset_t none, defaults;
  sigemptyset(&none);
  sigemptyset(&defaults);
  sigaddset(&defaults, SIGINT);
  sigaddset(&defaults, SIGTERM);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &defaults);
  posix_spawnattr_setpgroup(&attr, 0);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETPGROUP);
  std::vector<std::string> argv_text{binary};
  argv_text.insert(argv_text.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& a : argv_text) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int err = posix_spawn(&pid, binary.c_str(), &files, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&files);
  posix_spawnattr_destroy(&attr);
  if (err != 0) throw Error("cannot start " + binary + ": " + std::strerror(err));
  return pid;
}

}  // namespace

LocalResult run_local(const Manifest& m, const LocalOptions& o) {
  auto say = [&](const std::string& line) {
    if (o.message) o.message(line);
  };
  LocalResult result;
  std::deque<const ManifestRun*> queue;
  for (const ManifestRun& run : m.runs) {
    const RunPlan plan = plan_run(run);
    if (needs_training(plan.action)) {
      queue.push_back(&run);
      continue;
    }
    std::string line = run.id + ": " + action_name(plan.action);
    if (plan.action == Action::running) line += " in another process (pid " + std::to_string(plan.status.pid) + ")";
    if (!plan.status.reason.empty()) line += " (" + plan.status.reason + ")";
    say(line);
    if (plan.action == Action::finished) ++result.finished;
    else if (plan.action == Action::running) ++result.elsewhere;
    else ++result.failed;
  }
  const std::size_t total = queue.size();
  say("edac sweep: " + std::to_string(total) + " of " + std::to_string(m.runs.size()) + " runs to train, " +
      std::to_string(o.jobs) + " at a time; logs in " + (fs::path(m.dir) / "logs").string());

  std::map<pid_t, Child> children;
  bool stopping = false;
  std::size_t started = 0;
  while ((!queue.empty() && !stopping) || !children.empty()) {
    if (!stopping && o.stop_requested && o.stop_requested()) {
      stopping = true;
      say("edac sweep: stopping: each run checkpoints (" + std::to_string(children.size()) +
          " running); run the same command again to resume");
      for (const auto& [pid, child] : children) ::kill(pid, SIGINT);
    }
    while (!stopping && !queue.empty() && static_cast<int>(children.size()) < o.jobs) {
      const ManifestRun* run = queue.front();
      queue.pop_front();
      const RunPlan plan = plan_run(*run);  // again: another process may have taken it meanwhile
      if (!needs_training(plan.action)) {
        say(run->id + ": " + action_name(plan.action) + " (changed since the sweep started)");
        if (plan.action == Action::finished) ++result.finished;
        else if (plan.action == Action::running) ++result.elsewhere;
        else ++result.failed;
        continue;
      }
      const std::string log = (fs::path(m.dir) / "logs" / (run->id + ".log")).string();
      const pid_t pid = spawn_train(o.edac_binary, train_arguments(*run, plan), log);
      children[pid] = {run, log};
      std::string line = "[";
      line += std::to_string(++started);
      line += '/';
      line += std::to_string(total);
      line += "] ";
      line += action_name(plan.action);
      line += " " + run->id + " (" + run->label + "), pid " + std::to_string(pid);
      say(line);
    }
    int status = 0;
    const pid_t done = ::waitpid(-1, &status, WNOHANG);
    if (done > 0 && children.count(done)) {
      const Child child = children[done];
      children.erase(done);
      const train::RunStatus s = train::read_run_status(child.run->run_dir);
      std::string line = child.run->id + ": ";
      if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && s.state == train::RunState::finished) {
        ++result.finished;
        line += "finished";
        if (std::isfinite(s.last_score)) line += ", last score " + std::to_string(s.last_score).substr(0, 6);
      } else if (stopping && (WIFSIGNALED(status) || (WIFEXITED(status) && WEXITSTATUS(status) >= 128))) {
        ++result.interrupted;
        line += "stopped at update " + std::to_string(s.updates_done);
      } else {
        ++result.failed;
        if (WIFEXITED(status)) {
          line += "exited with ";
          line += std::to_string(WEXITSTATUS(status));
        } else {
          line += "killed by signal ";
          line += std::to_string(WTERMSIG(status));
        }
        line += "; see " + child.log;
      }
      say(line);
      continue;
    }
    if (done < 0 && errno != EINTR && errno != ECHILD) throw Error(std::string("waitpid: ") + std::strerror(errno));
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  result.not_started = static_cast<int>(queue.size());
  return result;
}

}  // namespace edac::sweep
