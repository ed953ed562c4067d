// A sweep file and the runs it stands for. A sweep file is YAML:
//
//   name: ablation-n            # optional; default: the file's name without .yaml
//   preset: edac/halfcheetah-medium   # the base: a preset, a config file, inline keys (all optional)
//   config: base.yaml           # relative to the sweep file
//   base: {num_epochs: 300}     # config keys applied after preset and config
//   grid: {num_critics: [2, 5, 10], train_seed: [0, 1]}   # cartesian product
//   runs: [{algorithm: edac}, {algorithm: sac-n, preset: sac-n/halfcheetah-medium}]
//   resources: {cpus_per_run: 1, mem: 4G, time: "2-00:00:00", partition: p, account: a, qos: q,
//               sbatch: ["--constraint=avx512"]}
//
// The cells are every entry of `runs` (or one empty entry) crossed with every combination of
// `grid`; a cell's `preset:` or `config:` replaces the base's. Each cell's config goes through
// train::resolve_new_run (the one config resolver) and is validated before anything is written.
#pragma once
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "train/config.h"

namespace edac::sweep {

struct Resources {
  int cpus_per_run = 1;           // threads of each run, and Slurm's --cpus-per-task
  long long mem_mb = 0;           // Slurm's --mem in MiB; 0: not requested
  std::string mem_text;           // as written ("4G")
  long long time_minutes = 0;     // Slurm's --time; 0: not requested
  std::string time_text;          // as written ("2-00:00:00")
  std::string partition, account, qos;
  std::vector<std::string> sbatch;  // extra sbatch options, each one line
};

// One run of the sweep.
struct Cell {
  int index = 0;                   // 1-based, in expansion order
  std::vector<std::pair<std::string, std::string>> keys;  // the cell's own keys (run entry, then grid)
  std::string label;               // "algorithm=edac num_critics=5 train_seed=0"
  std::string id;                  // "edac-halfcheetah-medium-seed0-1a2b3c4d": from the config only
  std::string fingerprint;         // train::config_fingerprint of the resolved config
  std::string preset, config_file;  // the preset and config file it was resolved from (its own or the base's)
  train::TrainConfig config;       // resolved and validated; run_dir not yet set
};

struct SweepSpec {
  std::string path;                // the sweep file as given
  std::string text;                // its bytes, copied into the sweep directory
  std::string name;
  Resources resources;
  std::vector<Cell> cells;
};

// Reads, expands and validates a sweep file. Throws edac::Error naming the file, line, cell
// and key: an unknown key, an empty grid or value list, a value that is not a scalar, a cell
// whose config does not validate, two cells with the same id.
SweepSpec load_sweep(const std::string& path);

// "4G", "4096M", "500" (MiB, as sbatch) -> MiB; "2-00:00:00", "90", "1:30:00" -> minutes.
// Throw edac::Error naming `where` on bad text.
long long parse_memory_mb(const std::string& text, const std::string& where);
long long parse_time_minutes(const std::string& text, const std::string& where);

// The run id of a resolved config (train::resolve_defaults applied): readable prefix plus the
// first 8 hex digits of its fingerprint, so the same config gets the same directory anywhere.
std::string run_id(const train::TrainConfig& resolved);

}  // namespace edac::sweep
