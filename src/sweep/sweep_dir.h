// A sweep directory and what to do with each of its runs:
//
//   SWEEP_DIR/sweep.yaml        the sweep file as submitted
//   SWEEP_DIR/manifest.json     the sweep's name, resources and runs (id, cell, fingerprint, dirs)
//   SWEEP_DIR/configs/<id>.yaml each run's resolved config (what `edac train --config` starts)
//   SWEEP_DIR/runs/<id>/        each run's directory (edac train's layout)
//   SWEEP_DIR/logs/<id>.log     each run's output (local), slurm-<job>_<task>.log (Slurm)
//   SWEEP_DIR/slurm/            submitted batch scripts, their task lists, jobs.jsonl
//
// A run's state is always read through train::read_run_status, so a re-submission starts what
// was never started, resumes what was interrupted and leaves finished and running runs alone.
#pragma once
#include <string>
#include <utility>
#include <vector>

#include "sweep/spec.h"
#include "train/run_status.h"

namespace edac::sweep {

struct ManifestRun {
  std::string id, label, fingerprint;
  std::string run_dir;      // absolute
  std::string config_file;  // absolute
  int num_epochs = 0;       // what the sweep asks for (a longer sweep extends a finished run)
};

struct Manifest {
  std::string dir;  // absolute sweep directory
  std::string name;
  Resources resources;
  std::vector<ManifestRun> runs;
};

// runs/<name> under the working directory.
std::string default_sweep_dir(const SweepSpec& spec);

// Checks, before anything is written, that no existing run directory of the sweep holds
// another config (an edited config.yaml, a directory reused by hand). Throws naming the run.
void check_existing_runs(const SweepSpec& spec, const std::string& sweep_dir);

// The manifest `spec` gives in `sweep_dir`, without writing anything.
Manifest manifest_of(const SweepSpec& spec, const std::string& sweep_dir);

// Writes sweep.yaml, configs/ and manifest.json (each atomically); never touches runs/.
Manifest write_sweep_dir(const SweepSpec& spec, const std::string& sweep_dir);

// Reads SWEEP_DIR/manifest.json. Throws edac::Error naming what is wrong.
Manifest read_manifest(const std::string& sweep_dir);

enum class Action {
  finished,    // nothing to do
  running,     // another process has it (its lock); left alone
  failed,      // a non-finite update: running it again gives the same; left for the user
  unreadable,  // its files are damaged; left for the user
  start,       // never started
  restart,     // started but killed before its first checkpoint: started again (--overwrite)
  resume,      // interrupted: edac train --resume
  extend,      // finished with fewer epochs than the sweep asks: --resume --num_epochs
};
const char* action_name(Action action);
bool needs_training(Action action);

struct RunPlan {
  Action action = Action::start;
  train::RunStatus status;
};
RunPlan plan_run(const ManifestRun& run);

// The edac arguments (after the program name) that carry out `plan`: `edac train ...`.
std::vector<std::string> train_arguments(const ManifestRun& run, const RunPlan& plan);

}  // namespace edac::sweep
