#include "dashboard/run_index.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "core/error.h"
#include "core/text.h"
#include "io/json_number.h"

namespace edac::dashboard {
namespace fs = std::filesystem;

namespace {

// The files only a run folder holds.
bool is_run_folder(const fs::path& dir) {
  std::error_code ec;
  for (const char* name : {"config.yaml", "metrics.jsonl", "summary.json"})
    if (fs::is_regular_file(dir / name, ec)) return true;
  return false;
}

IndexedRun index_run(const fs::path& root, const fs::path& dir) {
  IndexedRun run;
  run.id = folder_id(root, dir);
  run.dir = dir.string();
  std::error_code ec;
  if (!fs::is_regular_file(dir / "config.yaml", ec)) {
    // read_run_status calls this "not started" (a sweep's planned run); here metrics exist.
    run.status.dir = run.dir;
    run.status.state = train::RunState::unreadable;
    run.status.reason = "no config.yaml beside its metrics";
  } else {
    run.status = train::read_run_status(run.dir);
  }
  return run;
}

std::string config_value(const train::RunStatus& s, const std::string& key) {
  const auto it = s.config_values.find(key);
  return it == s.config_values.end() ? std::string() : it->second;
}

}  // namespace

std::string folder_id(const fs::path& root, const fs::path& dir) {
  const fs::path relative = dir.lexically_relative(root);
  return relative.empty() || relative == "." ? "." : escape_invalid_utf8(relative.generic_string());
}

std::vector<IndexedRun> find_runs(const std::string& root) {
  std::error_code ec;
  const fs::path base(root);
  require(fs::is_directory(base, ec), "runs folder '" + root + "' is not a folder");
  std::vector<IndexedRun> runs;
  if (is_run_folder(base)) {
    runs.push_back(index_run(base, base));
    return runs;
  }
  // skip_permission_denied: an unreadable subfolder is left out rather than ending the search.
  fs::recursive_directory_iterator it(base, fs::directory_options::skip_permission_denied, ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    if (it->is_symlink(ec) || !it->is_directory(ec)) continue;
    if (it.depth() > 16) {  // deeper than any sweep nests: a loop or a mistake
      it.disable_recursion_pending();
      continue;
    }
    if (is_run_folder(it->path())) {
      runs.push_back(index_run(base, it->path()));
      it.disable_recursion_pending();
    }
  }
  std::sort(runs.begin(), runs.end(), [](const IndexedRun& a, const IndexedRun& b) { return a.id < b.id; });
  return runs;
}

nlohmann::json run_row(const IndexedRun& run) {
  const train::RunStatus& s = run.status;
  nlohmann::json row;
  row["id"] = run.id;
  row["state"] = train::run_state_name(s.state);
  row["reason"] = s.reason;
  const bool started = s.state != train::RunState::not_started && !s.config_values.empty();
  for (const char* key : {"env_name", "dataset", "algorithm", "num_critics", "eta", "batch_size", "reduction", "train_seed"})
    row[key] = started ? config_value(s, key) : "";
  row["updates_done"] = s.updates_done;
  row["updates_planned"] = s.updates_planned;
  row["epochs_done"] = s.epochs_done;
  row["evaluations"] = s.evaluations;
  row["last_score"] = io::json_number(s.last_score);
  row["best_score"] = io::json_number(s.best_score);
  row["best_epoch"] = s.best_epoch;
  row["updates_per_s"] = io::json_number(s.updates_per_s);
  row["eta_s"] = io::json_number(s.eta_s());
  row["wall_s"] = io::json_number(s.wall_s);
  row["config"] = s.config_values;
  // The policy files a rollout can start from (the rollout viewer's choice).
  std::vector<std::string> checkpoints;
  std::error_code ec;
  for (fs::directory_iterator it(fs::path(run.dir) / "checkpoints", ec), end; !ec && it != end; it.increment(ec))
    if (it->path().extension() == ".safetensors" && it->is_regular_file(ec)) checkpoints.push_back(it->path().filename().string());
  std::sort(checkpoints.begin(), checkpoints.end());
  row["checkpoints"] = checkpoints;
  row["default_checkpoint"] = default_checkpoint(checkpoints);
  return row;
}

std::string default_checkpoint(const std::vector<std::string>& names) {
  if (std::find(names.begin(), names.end(), "best.safetensors") != names.end()) return "best.safetensors";
  return names.empty() ? std::string() : names.back();  // step_%09d names sort by step
}

}  // namespace edac::dashboard
