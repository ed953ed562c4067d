// The runs under a folder, found recursively (a sweep nests its runs), each with its state from
// train::read_run_status: what the dashboard's runs table and `edac plot` list.
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "train/run_status.h"

namespace edac::dashboard {

struct IndexedRun {
  std::string id;   // the run folder relative to the root ("." for the root itself), '/'-separated
  std::string dir;  // the path to read it from
  train::RunStatus status;
};

// Every run folder under `root` (one holding config.yaml, metrics.jsonl or summary.json), in
// path order. Symlinks are not followed, and a run's own subfolders (checkpoints) are not
// searched. A folder with metrics or a summary but no config.yaml is `unreadable`.
// Throws edac::Error when `root` is not a folder.
std::vector<IndexedRun> find_runs(const std::string& root);

// One row of the runs table: the columns by name (env, dataset, algorithm, num_critics, eta,
// batch_size, reduction, seed, state, reason, updates, rate, ETA, scores), every config key, and
// the names of its checkpoints.
nlohmann::json run_row(const IndexedRun& run);

}  // namespace edac::dashboard
