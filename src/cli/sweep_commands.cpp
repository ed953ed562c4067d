// edac sweep: a grid of runs from a sweep file, trained by a local process pool or a Slurm job
// array; edac sweep status / cancel; edac report: paper-style tables and figure data.
#include <signal.h>
#include <unistd.h>

#include <climits>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <set>

#include "cli/command.h"
#include "cli/stop_signals.h"
#include "core/error.h"
#include "core/memory_limit.h"
#include "core/thread_pool.h"
#include "io/run_lock.h"
#include "sweep/cell_filter.h"
#include "sweep/local.h"
#include "sweep/report.h"
#include "sweep/slurm.h"
#include "sweep/status.h"
#include "train/dataset.h"
#include "train/run_status.h"
#include "train/train.h"

namespace edac::cli {
namespace {
namespace fs = std::filesystem;

std::string own_executable() {
  char buffer[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", buffer, sizeof buffer - 1);
  if (n <= 0) throw Error("cannot find the edac executable (/proc/self/exe)");
  return std::string(buffer, static_cast<std::size_t>(n));
}

void say(const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); }

struct SweepArgs {
  std::string file, dir, backend = "local";
  int jobs = 0;
  bool dry_run = false;
  std::vector<std::string> only;  // KEY=VALUE: the cells to train now (sweep/cell_filter.h)
};

// The manifest's runs that are `cells`: what this command trains or submits.
sweep::Manifest runs_of(const sweep::Manifest& all, const std::vector<sweep::Cell>& cells) {
  std::set<std::string> ids;
  for (const sweep::Cell& cell : cells) ids.insert(cell.id);
  sweep::Manifest m = all;
  m.runs.clear();
  for (const sweep::ManifestRun& run : all.runs)
    if (ids.count(run.id)) m.runs.push_back(run);
  return m;
}

// Machine limits of the local backend: a run's threads and memory must fit this machine.
void check_local_resources(const sweep::Resources& r) {
  const int cores = available_cores();
  if (r.cpus_per_run > cores)
    throw Error("resources.cpus_per_run = " + std::to_string(r.cpus_per_run) + " is more than this machine's " +
                std::to_string(cores) + " cores");
  const double machine_mb = usable_memory_bytes() / (1024.0 * 1024.0);
  if (static_cast<double>(r.mem_mb) > machine_mb)
    throw Error("resources.mem = " + r.mem_text + " is more than this machine's " +
                std::to_string(static_cast<long long>(machine_mb)) + " MiB");
}

// Each run's estimated memory against what it may use: resources.mem when given, and this
// machine's memory for the local backend (edac train checks the same when a run starts).
void check_run_memory(const std::vector<sweep::Cell>& cells, const sweep::Resources& resources, bool local) {
  const double machine = usable_memory_bytes();
  const double requested = static_cast<double>(resources.mem_mb) * 1024.0 * 1024.0;
  auto gib = [](double bytes) {
    char text[64];
    std::snprintf(text, sizeof text, "%.1f GiB", bytes / (1024.0 * 1024.0 * 1024.0));
    return std::string(text);
  };
  for (const sweep::Cell& cell : cells) {
    const double needed = train::estimated_memory_bytes(cell.config);
    std::string where = "cell " + std::to_string(cell.index) + " (" + cell.label + ")";
    if (resources.mem_mb > 0 && needed > requested)
      throw Error(where + " needs about " + gib(needed) + " of memory, more than resources.mem = " +
                  resources.mem_text + " (raise mem, or lower num_critics, hidden_dim or batch_size)");
    if (local && needed > machine)
      throw Error(where + " needs about " + gib(needed) + " of memory; this machine has " + gib(machine));
  }
}

int run_sweep(const SweepArgs& a) {
  if (a.file.empty()) {
    std::fprintf(stderr, "edac: error: edac sweep needs a sweep file (edac sweep SWEEP.yaml) or a subcommand "
                         "(status, cancel)\n(run with --help for usage)\n");
    return 2;
  }
  const sweep::SweepSpec spec = sweep::load_sweep(a.file);
  const std::string dir = a.dir.empty() ? sweep::default_sweep_dir(spec) : a.dir;
  const std::vector<sweep::Cell> selected = sweep::select_cells(spec, a.only);
  // Every dataset is found before anything is written or submitted; a dry run lists the missing.
  std::vector<std::string> missing;  // one line per missing dataset, with its first cell
  std::map<std::string, int> cells_missing;
  for (const sweep::Cell& cell : selected) {
    try {
      train::resolve_dataset_path(cell.config);
    } catch (const Error& e) {
      if (cells_missing[e.what()]++ == 0)
        missing.push_back("cell " + std::to_string(cell.index) + " (" + cell.label + "): " + e.what());
    }
  }
  if (a.dry_run) {
    if (selected.size() == spec.cells.size())
      std::printf("%s: %zu runs into %s\n", spec.path.c_str(), spec.cells.size(), dir.c_str());
    else
      std::printf("%s: %zu of its %zu runs (--only) into %s\n", spec.path.c_str(), selected.size(), spec.cells.size(),
                  dir.c_str());
    for (const sweep::Cell& cell : selected)
      std::printf("  %3d  %s  %s\n", cell.index, cell.id.c_str(), cell.label.c_str());
    for (const std::string& m : missing) std::printf("dataset missing (a submission refuses it): %s\n", m.c_str());
    return 0;
  }
  if (!missing.empty()) {
    std::string message = missing.front();
    if (missing.size() > 1) message += "\n(and " + std::to_string(missing.size() - 1) + " more datasets; --dry-run lists them)";
    throw Error(message);
  }
  if (a.backend == "local") check_local_resources(spec.resources);
  else sweep::check_slurm_resources(spec.resources);
  check_run_memory(selected, spec.resources, a.backend == "local");
  sweep::check_existing_runs(spec, dir);
  // Slurm: what to submit, and whether sbatch accepts it, before anything is written.
  sweep::SlurmPlan plan;
  if (a.backend == "slurm") {
    plan = sweep::plan_slurm(runs_of(sweep::manifest_of(spec, dir), selected), own_executable(), a.jobs);
    sweep::test_with_sbatch(plan);
  }
  // One edac sweep per sweep directory at a time, from before its files are rewritten.
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error("cannot create sweep directory '" + dir + "': " + ec.message());
  const io::RunDirectoryLock lock(dir);
  // The directory lists every cell, so that status and reports show the ones not selected.
  const sweep::Manifest manifest = runs_of(sweep::write_sweep_dir(spec, dir), selected);
  if (selected.size() < spec.cells.size())
    say("edac sweep: --only selects " + std::to_string(selected.size()) + " of the sweep's " +
        std::to_string(spec.cells.size()) + " runs; the others stay as they are (edac sweep status " + manifest.dir + ")");

  if (a.backend == "slurm") {
    for (const std::string& line : plan.skipped) say(line);
    if (plan.runs.empty()) {
      std::printf("nothing to submit: all %zu runs are finished, running or queued (edac sweep status %s)\n",
                  manifest.runs.size(), manifest.dir.c_str());
      return 0;
    }
    const std::string job = sweep::submit_slurm(manifest, plan);
    std::printf("submitted job array %s: %zu of %zu runs (edac sweep status %s)\n", job.c_str(), plan.runs.size(),
                manifest.runs.size(), manifest.dir.c_str());
    return 0;
  }
  take_stop_signals_on_own_thread();
  sweep::LocalOptions options;
  options.edac_binary = own_executable();
  options.jobs = a.jobs > 0 ? a.jobs : std::max(1, available_cores() / spec.resources.cpus_per_run);
  options.stop_requested = [] { return stop_signal() != 0; };
  options.message = say;
  const sweep::LocalResult r = sweep::run_local(manifest, options);
  std::printf("%s: %d finished, %d interrupted, %d not started, %d failed, %d running elsewhere (edac sweep status %s)\n",
              manifest.dir.c_str(), r.finished, r.interrupted, r.not_started, r.failed, r.elsewhere,
              manifest.dir.c_str());
  if (r.interrupted + r.not_started > 0 && stop_signal() != 0) return 128 + stop_signal();
  return r.failed > 0 ? 1 : 0;
}

int run_status(const std::string& dir, bool json) {
  const sweep::Manifest m = sweep::read_manifest(dir);
  const auto rows = sweep::sweep_status(m);
  if (json) {
    std::cout << sweep::status_json(rows).dump(2) << "\n";
    return 0;
  }
  std::cout << sweep::status_table(rows);
  if (const int pool = io::run_lock_holder(m.dir); pool != 0)
    std::cout << "an edac sweep holds this sweep directory (pid " << pool << "; edac sweep cancel stops it)\n";
  return 0;
}

int run_cancel(const std::string& dir) {
  const sweep::Manifest m = sweep::read_manifest(dir);
  const auto cancelled = sweep::cancel_slurm(m);
  for (const std::string& job : cancelled) std::printf("scancel %s\n", job.c_str());
  // A local pool passes SIGINT on to its runs once; runs of no pool get it directly.
  if (const int pool = io::run_lock_holder(m.dir); pool != 0) {
    if (::kill(pool, SIGINT) != 0) throw Error("cannot signal the sweep's pool (pid " + std::to_string(pool) + ")");
    std::printf("stopping the local pool (pid %d): its runs checkpoint and stop\n", pool);
    return 0;
  }
  int signalled = 0;
  if (cancelled.empty())
    for (const auto& run : m.runs)
      if (const int pid = io::run_lock_holder(run.run_dir); pid != 0 && ::kill(pid, SIGINT) == 0) {
        std::printf("%s: SIGINT to pid %d (it checkpoints and stops)\n", run.id.c_str(), pid);
        ++signalled;
      }
  if (cancelled.empty() && signalled == 0) std::printf("%s: nothing is running or queued\n", m.dir.c_str());
  return 0;
}

struct TaskArgs {
  std::string dir, tasks;
  int index = -1;
};

int run_task(const TaskArgs& a) {
  train::TrainHooks hooks;
  hooks.stop_requested = [] { return stop_signal() != 0; };
  hooks.message = say;
  take_stop_signals_on_own_thread();
  const train::TrainResult r = sweep::run_task(a.dir, a.tasks, a.index, hooks);
  say(r.run_dir + ": " + train::run_state_name(r.status));
  if (r.status == train::RunState::interrupted) {
    sweep::requeue_if_out_of_time(say);
    return 128 + stop_signal();
  }
  return 0;
}

struct ReportArgs {
  std::vector<std::string> inputs;
  std::string out = "report", group_by, formats = "md,csv,html";
  int last_k = 5;
};

int run_report(const ReportArgs& a) {
  sweep::ReportOptions o;
  o.out_dir = a.out;
  o.group_by = a.group_by;
  o.last_k = a.last_k;
  o.formats = a.formats;
  const sweep::ReportResult r = sweep::write_report(a.inputs, o);
  std::cout << r.markdown;
  for (const std::string& f : r.files) say("wrote " + f);
  for (const std::string& w : r.warnings) say("note: " + w);
  return 0;
}

}  // namespace

void add_sweep_commands(CLI::App& root, Commands& out) {
  auto a = std::make_shared<SweepArgs>();
  CLI::App* cmd = root.add_subcommand("sweep", "A grid of training runs from a sweep file, locally or on Slurm");
  cmd->require_subcommand(0, 1);
  cmd->add_option("file", a->file, "Sweep file (YAML: preset/config/base, grid, runs, resources)");
  cmd->add_option("--backend", a->backend, "local (a process pool) or slurm (one sbatch job array)")
      ->check(CLI::IsMember({"local", "slurm"}));
  cmd->add_option("--jobs", a->jobs, "Runs at once (local: default cores / cpus_per_run; slurm: the array's %limit)")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--dir", a->dir, "Sweep directory (default runs/<name>)");
  cmd->add_flag("--dry-run", a->dry_run, "Expand and validate every cell, list the runs, write nothing");
  cmd->add_option("--only", a->only,
                  "KEY=VALUE (repeatable): train or submit only the cells whose config has it; values of one key are "
                  "alternatives, different keys must all match. The sweep directory still lists every cell")
      ->allow_extra_args(false);  // one value each, so that `--only K=V FILE` leaves FILE alone
  cmd->footer("Re-running the same command resumes interrupted runs and skips finished ones.\n"
              "Ctrl-C (local) checkpoints every run and stops. See docs/sweeps.md.");

  auto status_dir = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  CLI::App* status = cmd->add_subcommand("status", "State, progress, scores and ETA of each run of a sweep");
  status->add_option("dir", *status_dir, "Sweep directory")->required();
  status->add_flag("--json", *json, "One JSON array");
  out.push_back({status, [status_dir, json] { return run_status(*status_dir, *json); }});

  auto cancel_dir = std::make_shared<std::string>();
  CLI::App* cancel = cmd->add_subcommand("cancel", "Stop a sweep: scancel its Slurm jobs, SIGINT its local runs");
  cancel->add_option("dir", *cancel_dir, "Sweep directory")->required();
  out.push_back({cancel, [cancel_dir] { return run_cancel(*cancel_dir); }});

  auto t = std::make_shared<TaskArgs>();
  CLI::App* task = cmd->add_subcommand("task", "One Slurm array task (written into the batch script)");
  task->group("");  // internal: not listed in --help
  task->add_option("dir", t->dir, "Sweep directory")->required();
  task->add_option("--tasks", t->tasks, "The submission's task list")->required();
  task->add_option("--index", t->index, "The array task id")->required();
  out.push_back({task, [t] { return run_task(*t); }});

  // After its subcommands: `edac sweep status DIR` parses `sweep` too, and the first parsed runs.
  out.push_back({cmd, [a] { return run_sweep(*a); }});

  auto r = std::make_shared<ReportArgs>();
  CLI::App* report = root.add_subcommand("report", "Tables of normalised scores (and figure data) from sweeps or runs");
  report->add_option("inputs", r->inputs, "Sweep directories and/or run directories")->required();
  report->add_option("--out", r->out, "Output directory (default report)");
  report->add_option("--group-by", r->group_by, "Config keys of the columns, comma-separated (default: the fewest keys that leave only seeds apart in a cell)");
  report->add_option("--format", r->formats, "Comma-separated: md, csv, html (default all)");
  report->add_option("--last-k", r->last_k, "The mean of the last K evaluations (default 5)")->check(CLI::Range(1, 100000));
  out.push_back({report, [r] { return run_report(*r); }});
}

}  // namespace edac::cli
