// The runs under a folder, found recursively (a sweep nests its runs), each with its state from
// train::read_run_status: what the dashboard's runs table and `edac plot` list.
#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "train/run_status.h"

namespace edac::dashboard {

// The id of folder `dir` under `root`: its path relative to the root, '/'-separated ("." for the
// root itself), with any byte that is not UTF-8 written as \xNN, so that the id comes back
// unchanged through JSON and a URL (the page sends it back to name the run).
std::string folder_id(const std::filesystem::path& root, const std::filesystem::path& dir);

struct IndexedRun {
  std::string id;   // folder_id of the run folder
  std::string dir;  // the path to read it from
  train::RunStatus status;
};

// Every run folder under `root` (one holding config.yaml, metrics.jsonl or summary.json), in
// path order. Symlinks are not followed, and a run's own subfolders (checkpoints) are not
// searched. A folder with metrics or a summary but no config.yaml is `unreadable`.
// Throws edac::Error when `root` is not a folder.
std::vector<IndexedRun> find_runs(const std::string& root);

// One row of the runs table: the columns by name (env, dataset, algorithm, num_critics, eta,
// batch_size, reduction, seed, state, reason, updates, rate, ETA, scores), every config key, the
// names of its checkpoints and the one a rollout starts from (default_checkpoint).
nlohmann::json run_row(const IndexedRun& run);

// The checkpoint a rollout starts from when none is named: best.safetensors, else the newest
// (`names` sorted, as run_row lists them); empty for none.
std::string default_checkpoint(const std::vector<std::string>& names);

}  // namespace edac::dashboard
