#include "sweep/slurm.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/text.h"
#include "io/safetensors.h"
#include "train/resolve.h"

extern char** environ;

namespace edac::sweep {
namespace fs = std::filesystem;
namespace {

struct CommandResult {
  int exit_code = -1;  // -1: could not start, or killed
  std::string output;  // stdout and stderr together
};

// Runs a program found on PATH with `stdin_path` (or /dev/null) as its input; no shell.
CommandResult run_command(const std::vector<std::string>& args, const std::string& stdin_path = "/dev/null") {
  CommandResult r;
  int pipe_fds[2];
  if (::pipe2(pipe_fds, O_CLOEXEC) != 0) throw Error(std::string("pipe: ") + std::strerror(errno));
  posix_spawn_file_actions_t files;
  posix_spawn_file_actions_init(&files);
  posix_spawn_file_actions_addopen(&files, 0, stdin_path.c_str(), O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&files, pipe_fds[1], 1);
  posix_spawn_file_actions_adddup2(&files, pipe_fds[1], 2);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
  std::vector<std::string> copy = args;
  std::vector<char*> argv;
  for (std::string& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int err = posix_spawnp(&pid, args[0].c_str(), &files, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&files);
  posix_spawnattr_destroy(&attr);
  ::close(pipe_fds[1]);
  if (err != 0) {
    ::close(pipe_fds[0]);
    r.output = std::strerror(err);
    return r;
  }
  char buffer[4096];
  for (ssize_t n; (n = ::read(pipe_fds[0], buffer, sizeof buffer)) != 0;) {
    if (n < 0) {
      if (errno == EINTR) continue;
      break;
    }
    r.output.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(pipe_fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

bool on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  std::stringstream in(path ? path : "");
  for (std::string dir; std::getline(in, dir, ':');)
    if (!dir.empty() && ::access((fs::path(dir) / program).c_str(), X_OK) == 0) return true;
  return false;
}

std::string trimmed(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  return s;
}

// Slurm's own time text ("1-00:00:00", "30:00", "UNLIMITED", "infinite") in minutes; 0: unlimited.
long long slurm_minutes(const std::string& text) {
  if (text.empty() || text == "UNLIMITED" || text == "infinite" || text == "NOT_SET" || text == "n/a") return 0;
  try {
    return parse_time_minutes(text, "sinfo");
  } catch (const Error&) {
    return 0;
  }
}

// Left as a bash script: Slurm runs it with its #SBATCH lines, exec hands the task's process
// to edac so that signals reach it directly.
std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  return out + "'";
}

fs::path jobs_file(const Manifest& m) { return fs::path(m.dir) / "slurm" / "jobs.jsonl"; }

struct SubmittedJob {
  std::string job_id;
  std::vector<std::string> runs;
};

std::vector<SubmittedJob> submitted_jobs(const Manifest& m) {
  std::vector<SubmittedJob> jobs;
  std::ifstream in(jobs_file(m));
  for (std::string line; std::getline(in, line);) {
    const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    if (!j.is_object() || !j.contains("job_id") || !j.contains("runs")) continue;
    try {
      jobs.push_back({j["job_id"].get<std::string>(), j["runs"].get<std::vector<std::string>>()});
    } catch (const std::exception&) {
    }
  }
  return jobs;
}

// The runs a task name names, as (task "12_3", run id), over every submission of the sweep.
std::vector<std::pair<std::string, std::string>> named_runs(const std::vector<SubmittedJob>& jobs,
                                                            const std::string& name) {
  const ArrayTasks t = parse_array_tasks(name);
  std::vector<std::pair<std::string, std::string>> out;
  for (const SubmittedJob& job : jobs)
    if (job.job_id == t.job_id)
      for (const std::size_t i : t.tasks)
        if (i < job.runs.size()) out.emplace_back(job.job_id + "_" + std::to_string(i), job.runs[i]);
  return out;
}

// squeue's view of the sweep's tasks, ended ones included while slurmctld remembers them
// (MinJobAge): "12_3" -> "PENDING". All of this user's tasks are asked for (--me) and ours kept:
// asking for job ids, one that slurmctld has forgotten fails the whole query. An array's
// pending tasks are listed one per line with -r. `required`: a failing squeue is an error
// (a submission must know what is queued), else it counts as nothing known.
std::map<std::string, std::string> queued_tasks(const std::vector<SubmittedJob>& jobs, bool required) {
  std::map<std::string, std::string> out;
  if (jobs.empty()) return out;
  if (!on_path("squeue")) {
    if (required) throw Error("squeue is not on PATH: cannot tell which of the sweep's runs are queued");
    return out;
  }
  std::set<std::string> ours;
  for (const SubmittedJob& j : jobs) ours.insert(j.job_id);
  const CommandResult r = run_command({"squeue", "-h", "-r", "-t", "all", "--me", "-o", "%i|%T"});
  if (r.exit_code != 0) {
    if (required) throw Error("squeue failed, so the sweep's queued runs are unknown: " + trimmed(r.output));
    return out;
  }
  std::stringstream in(r.output);
  for (std::string line; std::getline(in, line);) {
    const std::size_t bar = line.find('|');
    if (bar == std::string::npos) continue;
    const std::string task = line.substr(0, bar);
    if (ours.count(task.substr(0, task.find('_')))) out[task] = trimmed(line.substr(bar + 1));
  }
  return out;
}

// States in which a task will still run (or runs now): its run must not be submitted again.
bool active_state(const std::string& state) {
  static const std::set<std::string> active{"PENDING",   "RUNNING",      "CONFIGURING", "COMPLETING", "REQUEUED",
                                            "REQUEUE_HOLD", "REQUEUE_FED", "SUSPENDED",  "RESIZING",   "SIGNALING",
                                            "STAGE_OUT", "RESV_DEL_HOLD", "STOPPED"};
  return active.count(state) > 0;
}

}  // namespace

void check_slurm_resources(const Resources& r) {
  for (const char* program : {"sbatch", "sinfo", "squeue"})
    if (!on_path(program))
      throw Error(std::string(program) +
                  " is not on PATH: --backend slurm needs a machine with the Slurm client commands (a login "
                  "node; scripts/slurm_cluster.sh brings up a one-node cluster here)");
  std::vector<std::string> args{"sinfo", "-h", "-o", "%c|%m|%l|%P"};
  if (!r.partition.empty()) args.insert(args.end(), {"-p", r.partition});
  const CommandResult info = run_command(args);
  if (info.exit_code != 0) throw Error("sinfo failed: " + trimmed(info.output));
  long long cpus = 0, mem = 0, time_limit = -1;
  std::stringstream in(info.output);
  for (std::string line; std::getline(in, line);) {
    std::stringstream fields(line);
    std::string c, m, l;
    std::getline(fields, c, '|');
    std::getline(fields, m, '|');
    std::getline(fields, l, '|');
    try {
      cpus = std::max(cpus, std::stoll(c));
      mem = std::max(mem, std::stoll(m));
    } catch (const std::exception&) {
      continue;
    }
    const long long t = slurm_minutes(l);
    time_limit = (t == 0 || time_limit == 0) ? 0 : std::max(time_limit, t);
  }
  const std::string where = r.partition.empty() ? "the cluster" : "partition " + r.partition;
  if (cpus == 0) throw Error("sinfo lists no nodes for " + where);
  if (r.cpus_per_run > cpus)
    throw Error("resources.cpus_per_run = " + std::to_string(r.cpus_per_run) + " is more than any node of " + where +
                " has (" + std::to_string(cpus) + " CPUs)");
  if (r.mem_mb > mem)
    throw Error("resources.mem = " + r.mem_text + " is more than any node of " + where + " has (" +
                std::to_string(mem) + " MiB)");
  if (time_limit > 0 && r.time_minutes > time_limit)
    throw Error("resources.time = " + r.time_text + " is above the time limit of " + where + " (" +
                std::to_string(time_limit) + " minutes)");
}

std::string batch_script(const Manifest& m, const std::string& edac_binary, const std::string& tasks_file, int tasks,
                         int max_parallel) {
  const Resources& r = m.resources;
  std::string s = "#!/bin/bash\n# edac sweep " + m.name + ": one array task per run of " + tasks_file + "\n";
  s += "#SBATCH --job-name=edac-" + m.name + "\n";
  std::string array = "0-" + std::to_string(tasks - 1);
  if (max_parallel > 0) array += "%" + std::to_string(max_parallel);
  s += "#SBATCH --array=" + array + "\n";
  s += "#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=" + std::to_string(r.cpus_per_run) + "\n";
  if (r.mem_mb > 0) s += "#SBATCH --mem=" + std::to_string(r.mem_mb) + "M\n";
  if (r.time_minutes > 0) s += "#SBATCH --time=" + std::to_string(r.time_minutes) + "\n";
  if (!r.partition.empty()) s += "#SBATCH --partition=" + r.partition + "\n";
  if (!r.account.empty()) s += "#SBATCH --account=" + r.account + "\n";
  if (!r.qos.empty()) s += "#SBATCH --qos=" + r.qos + "\n";
  s += "#SBATCH --requeue\n#SBATCH --signal=B:TERM@120\n#SBATCH --open-mode=append\n";
  s += "#SBATCH --chdir=" + m.dir + "\n";
  s += "#SBATCH --output=" + (fs::path(m.dir) / "logs" / "slurm-%A_%a.log").string() + "\n";
  for (const std::string& line : r.sbatch) s += "#SBATCH " + line + "\n";
  s += "exec " + shell_quote(edac_binary) + " sweep task " + shell_quote(m.dir) + " --tasks " +
       shell_quote(tasks_file) + " --index \"$SLURM_ARRAY_TASK_ID\"\n";
  return s;
}

SlurmPlan plan_slurm(const Manifest& m, const std::string& edac_binary, int max_parallel) {
  // sbatch splits an #SBATCH line at whitespace, and a line break would end the block: the
  // directory and the name go into those lines as they are, so they may hold neither.
  auto unfit = [](const std::string& text) {
    return std::any_of(text.begin(), text.end(), [](unsigned char c) { return std::isspace(c) || c < 0x20 || c == '"'; });
  };
  if (unfit(m.dir))
    throw Error("the sweep directory '" + printable(m.dir) + "' holds a space, quote or control character, which "
                "sbatch's #SBATCH lines cannot carry; choose another --dir for the Slurm backend");
  if (unfit(m.name))
    throw Error("the sweep name '" + printable(m.name) + "' holds a space, quote or control character, which "
                "sbatch's #SBATCH lines cannot carry; set name: to one word");
  SlurmPlan plan;
  const auto jobs = submitted_jobs(m);
  std::map<std::string, std::string> queued;  // run id -> task
  // Some squeue versions list an array's tasks that have not started as "12_[1-3]" even with -r.
  for (const auto& [name, state] : queued_tasks(jobs, /*required=*/true))
    if (active_state(state))
      for (const auto& [task, run] : named_runs(jobs, name)) queued[run] = task + " " + state;
  for (const ManifestRun& run : m.runs) {
    const RunPlan p = plan_run(run);
    if (!needs_training(p.action)) {
      plan.skipped.push_back(run.id + ": " + action_name(p.action));
    } else if (const auto it = queued.find(run.id); it != queued.end()) {
      plan.skipped.push_back(run.id + ": queued as job " + it->second);
    } else {
      plan.runs.push_back(run.id);
    }
  }
  if (plan.runs.empty()) return plan;
  const fs::path slurm_dir = fs::path(m.dir) / "slurm";
  // The next number whose files do not exist: a submission that jobs.jsonl did not record (its
  // line lost) keeps its task list, which its array's pending tasks still read.
  for (std::size_t k = jobs.size() + 1;; ++k) {
    const std::string n = std::to_string(k);
    const std::string stem = "submit-" + std::string(3 - std::min<std::size_t>(3, n.size()), '0') + n;
    plan.tasks_file = (slurm_dir / (stem + ".tasks")).string();
    plan.script_file = (slurm_dir / (stem + ".sh")).string();
    std::error_code ec;
    if (!fs::exists(plan.tasks_file, ec) && !fs::exists(plan.script_file, ec)) break;
  }
  plan.script = batch_script(m, edac_binary, plan.tasks_file, static_cast<int>(plan.runs.size()), max_parallel);
  return plan;
}

void test_with_sbatch(const SlurmPlan& plan) {
  if (plan.runs.empty()) return;
  const char* tmp = std::getenv("TMPDIR");
  std::string path = std::string(tmp && *tmp ? tmp : "/tmp") + "/edac-sweep-XXXXXX.sh";
  const int fd = ::mkstemps(path.data(), 3);
  if (fd < 0) throw Error("cannot make a temporary file for sbatch --test-only: " + std::string(std::strerror(errno)));
  const bool written = ::write(fd, plan.script.data(), plan.script.size()) == static_cast<ssize_t>(plan.script.size());
  ::close(fd);
  const CommandResult check = written ? run_command({"sbatch", "--test-only", path}) : CommandResult{};
  ::unlink(path.c_str());
  if (!written) throw Error("cannot write the temporary file " + path + " for sbatch --test-only");
  if (check.exit_code != 0) throw Error("sbatch --test-only refused the job array: " + trimmed(check.output));
}

std::string submit_slurm(const Manifest& m, const SlurmPlan& plan) {
  if (plan.runs.empty()) return "";
  fs::create_directories(fs::path(plan.script_file).parent_path());
  std::string tasks_text;
  for (const std::string& id : plan.runs) tasks_text += id + "\n";
  io::write_file_atomically(plan.tasks_file, tasks_text);
  io::write_file_atomically(plan.script_file, plan.script);
  const CommandResult r = run_command({"sbatch", "--parsable", plan.script_file});
  if (r.exit_code != 0) throw Error("sbatch failed (exit " + std::to_string(r.exit_code) + "): " + trimmed(r.output));
  std::string id = trimmed(r.output);
  if (const std::size_t nl = id.rfind('\n'); nl != std::string::npos) id = id.substr(nl + 1);
  if (const std::size_t semi = id.find(';'); semi != std::string::npos) id = id.substr(0, semi);
  if (id.empty() || !std::all_of(id.begin(), id.end(), [](unsigned char c) { return std::isdigit(c); }))
    throw Error("sbatch printed no job id: '" + printable(trimmed(r.output)) + "'");
  std::ofstream out(jobs_file(m), std::ios::app);
  out << nlohmann::json{{"job_id", id}, {"script", plan.script_file}, {"runs", plan.runs}}.dump() << "\n";
  if (!out) throw Error("cannot append to " + jobs_file(m).string() + " (job " + id + " was submitted)");
  return id;
}

std::map<std::string, std::string> slurm_states(const Manifest& m) {
  std::map<std::string, std::string> out;
  const auto jobs = submitted_jobs(m);
  if (jobs.empty()) return out;
  // sacct first (accounting, when the cluster keeps it; it fails where there is none), then
  // squeue, which is current. sacct shows a requeued task's newest run, and an array's tasks
  // that never started as one line ("12_[2-3]").
  if (on_path("sacct")) {
    std::string ids;
    for (const SubmittedJob& j : jobs) ids += (ids.empty() ? "" : ",") + j.job_id;
    const CommandResult r = run_command({"sacct", "-n", "-X", "-P", "-j", ids, "-o", "JobID,State"});
    if (r.exit_code == 0) {
      std::stringstream in(r.output);
      for (std::string line; std::getline(in, line);) {
        const std::size_t bar = line.find('|');
        if (bar == std::string::npos) continue;
        std::string state = trimmed(line.substr(bar + 1));
        state = state.substr(0, state.find(' '));  // "CANCELLED by 1000": the state alone
        for (const auto& [task, run] : named_runs(jobs, line.substr(0, bar))) out[run] = state + " " + task;
      }
    }
  }
  for (const auto& [name, state] : queued_tasks(jobs, /*required=*/false))
    for (const auto& [task, run] : named_runs(jobs, name)) out[run] = state + " " + task;
  return out;
}

ArrayTasks parse_array_tasks(const std::string& name) {
  ArrayTasks out;
  const std::size_t underscore = name.find('_');
  if (underscore == 0 || underscore == std::string::npos) return out;
  const std::string job = name.substr(0, underscore), rest = name.substr(underscore + 1);
  auto digits = [](const std::string& s) {
    return !s.empty() && s.size() <= 9 && std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
  };
  if (!digits(job)) return out;
  std::vector<std::size_t> tasks;
  if (digits(rest)) {
    tasks.push_back(std::stoul(rest));
  } else {
    if (rest.size() < 3 || rest.front() != '[' || rest.back() != ']') return out;
    std::string list = rest.substr(1, rest.size() - 2);
    if (const std::size_t limit = list.find('%'); limit != std::string::npos) {
      if (!digits(list.substr(limit + 1))) return out;
      list.resize(limit);
    }
    std::stringstream in(list);
    for (std::string item; std::getline(in, item, ',');) {
      const std::size_t dash = item.find('-');
      const std::string first = item.substr(0, dash), last = dash == std::string::npos ? first : item.substr(dash + 1);
      if (!digits(first) || !digits(last)) return out;
      const std::size_t a = std::stoul(first), b = std::stoul(last);
      // An array has at most MaxArraySize tasks (Slurm's ceiling: 4 000 001).
      if (b < a || b - a + tasks.size() > 4000001) return out;
      for (std::size_t i = a; i <= b; ++i) tasks.push_back(i);
    }
    if (tasks.empty()) return out;
  }
  out.job_id = job;
  out.tasks = std::move(tasks);
  return out;
}

std::vector<std::string> cancel_slurm(const Manifest& m) {
  std::vector<std::string> cancelled;
  const auto jobs = submitted_jobs(m);
  std::set<std::string> live;
  for (const auto& [task, state] : queued_tasks(jobs, /*required=*/true))
    if (active_state(state)) live.insert(task.substr(0, task.find('_')));
  for (const std::string& id : live) {
    const CommandResult r = run_command({"scancel", id});
    if (r.exit_code != 0) throw Error("scancel " + id + " failed: " + trimmed(r.output));
    cancelled.push_back(id);
  }
  return cancelled;
}

train::TrainResult run_task(const std::string& sweep_dir, const std::string& tasks_file, int index,
                            const train::TrainHooks& hooks) {
  const Manifest m = read_manifest(sweep_dir);
  std::ifstream in(tasks_file);
  if (!in) throw Error(tasks_file + ": cannot read the task list");
  std::vector<std::string> ids;
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) ids.push_back(line);
  if (index < 0 || index >= static_cast<int>(ids.size()))
    throw Error(tasks_file + ": no task " + std::to_string(index) + " (it lists " + std::to_string(ids.size()) + ")");
  const auto run = std::find_if(m.runs.begin(), m.runs.end(), [&](const ManifestRun& r) { return r.id == ids[index]; });
  if (run == m.runs.end()) throw Error(tasks_file + ": run " + ids[index] + " is not in " + sweep_dir + "/manifest.json");
  const RunPlan plan = plan_run(*run);
  auto say = [&](const std::string& line) {
    if (hooks.message) hooks.message(line);
  };
  say("edac sweep task " + std::to_string(index) + ": " + run->id + " (" + run->label + "): " + action_name(plan.action));
  train::TrainResult result;
  result.run_dir = run->run_dir;
  switch (plan.action) {
    case Action::start:
    case Action::restart: {
      train::ResolvedConfig resolved = train::resolve_new_run({"", run->config_file, {{"progress", "lines"}}});
      return train::train(resolved.config, plan.action == Action::restart, hooks);
    }
    case Action::resume: return train::resume(run->run_dir, {{"progress", "lines"}}, hooks);
    case Action::extend:
      return train::resume(run->run_dir, {{"progress", "lines"}, {"num_epochs", std::to_string(run->num_epochs)}}, hooks);
    case Action::finished: return result;  // status finished
    case Action::running:
      result.status = train::RunState::running;
      say("running in another process (pid " + std::to_string(plan.status.pid) + "): nothing to do");
      return result;
    case Action::failed:
    case Action::unreadable:
      throw Error(run->run_dir + ": " + action_name(plan.action) +
                  (plan.status.reason.empty() ? "" : " (" + plan.status.reason + ")") + "; not trained again");
  }
  return result;
}

void requeue_if_out_of_time(const std::function<void(const std::string&)>& message) {
  const char* job = std::getenv("SLURM_JOB_ID");
  if (!job || !*job) return;
  const CommandResult left = run_command({"squeue", "-h", "-j", job, "-o", "%L"});
  const std::string text = trimmed(left.output);
  if (left.exit_code != 0 || text.empty() || text == "INVALID" || text == "UNLIMITED") return;
  long long seconds = 0;
  try {
    // %L is [days-]hours:minutes:seconds, or minutes:seconds.
    std::string rest = text;
    long long days = 0;
    if (const std::size_t dash = rest.find('-'); dash != std::string::npos) {
      days = std::stoll(rest.substr(0, dash));
      rest = rest.substr(dash + 1);
    }
    std::vector<long long> parts;
    std::stringstream in(rest);
    for (std::string p; std::getline(in, p, ':');) parts.push_back(std::stoll(p));
    for (long long p : parts) seconds = seconds * 60 + p;
    seconds += days * 86400;
  } catch (const std::exception&) {
    return;
  }
  if (seconds > 180) return;  // stopped by scontrol requeue, preemption or scancel: Slurm decides
  const CommandResult r = run_command({"scontrol", "requeue", job});
  if (message)
    message(r.exit_code == 0 ? std::string("time limit near: job ") + job + " requeued; it resumes from its checkpoint"
                             : std::string("time limit near, but scontrol requeue failed: ") + trimmed(r.output));
}

}  // namespace edac::sweep
