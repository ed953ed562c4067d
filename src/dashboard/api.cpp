#include "dashboard/api.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "core/number_text.h"
#include "core/text.h"
#include "dashboard/curves.h"
#include "dashboard/critics_panel.h"
#include "dashboard/pose.h"
#include "dashboard/reports.h"
#include "dashboard/rollout_view.h"
#include "io/state_file.h"
#include "dashboard/run_files.h"
#include "dashboard/run_index.h"

namespace edac::dashboard {

namespace {

// Text from run files may hold bytes that are not UTF-8: replaced rather than refused.
std::string dump(const nlohmann::json& j) { return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace); }

Response error_response(int status, const std::string& message, const std::vector<std::string>& valid = {}) {
  nlohmann::json j{{"error", message}};
  if (!valid.empty()) j["valid"] = valid;
  return {status, "application/json", dump(j)};
}

std::string content_type_of(const std::string& path) {
  static const std::map<std::string, std::string> types = {
      {".json", "application/json"}, {".jsonl", "application/x-ndjson"}, {".csv", "text/csv"},
      {".yaml", "text/plain; charset=utf-8"}, {".txt", "text/plain; charset=utf-8"}, {".log", "text/plain; charset=utf-8"},
      {".svg", "image/svg+xml"}, {".png", "image/png"}, {".gif", "image/gif"}, {".mp4", "video/mp4"}};
  const auto it = types.find(std::filesystem::path(path).extension().string());
  return it == types.end() ? "application/octet-stream" : it->second;
}

}  // namespace

Response runs_response(const std::string& root) {
  const std::vector<IndexedRun> runs = find_runs(root);
  nlohmann::json j;
  j["root"] = root;
  j["runs"] = nlohmann::json::array();
  std::set<std::string> metrics, keys;
  for (const IndexedRun& run : runs) {
    j["runs"].push_back(run_row(run));
    for (const std::string& m : metric_names(run)) metrics.insert(m);
    for (const std::string& k : group_keys(run)) keys.insert(k);
  }
  j["metrics"] = metrics;
  j["group_keys"] = keys;
  return {200, "application/json", dump(j)};
}

Response curves_response(const std::string& root, const std::string& metric, const std::string& group_by,
                         const std::vector<std::string>& run_ids) {
  std::vector<IndexedRun> runs = find_runs(root);
  if (!run_ids.empty()) {
    std::vector<IndexedRun> chosen;
    for (const std::string& id : run_ids) {
      const auto it = std::find_if(runs.begin(), runs.end(), [&](const IndexedRun& r) { return r.id == id; });
      if (it == runs.end()) {
        std::vector<std::string> ids;
        for (const IndexedRun& r : runs) ids.push_back(r.id);
        return error_response(400, "unknown run '" + printable(id) + "'", ids);
      }
      chosen.push_back(*it);
    }
    runs = std::move(chosen);
  }
  if (metric.empty()) return error_response(400, "no metric: add ?metric=NAME");
  try {
    return {200, "application/json", dump(curve_data(runs, metric, group_by))};
  } catch (const BadCurveRequest& e) {
    return error_response(400, e.what(), e.valid());
  }
}

Response pose_response(const std::string& env_name, const std::map<std::string, std::string>& angles) {
  if (env_name.empty()) return error_response(400, "no env: add ?env=halfcheetah, hopper or walker2d");
  std::map<std::string, double> values;
  for (const auto& [name, text] : angles) {
    double v = NAN;
    if (!read_finite_number(text, v))
      return error_response(400, "joint '" + printable(name) + "': '" + printable(text) + "' is not a finite number of radians");
    values[name] = v;
  }
  try {
    return {200, "application/json", dump(pose(env_name, values))};
  } catch (const Error& e) {  // an unknown env or joint
    return error_response(400, e.what());
  }
}

std::variant<RolloutTarget, Response> rollout_target(const std::string& root, const std::string& run_id,
                                                     const std::string& checkpoint, const std::string& seed) {
  const std::vector<IndexedRun> runs = find_runs(root);
  const auto run = std::find_if(runs.begin(), runs.end(), [&](const IndexedRun& r) { return r.id == run_id; });
  if (run == runs.end()) {
    std::vector<std::string> ids;
    for (const IndexedRun& r : runs) ids.push_back(r.id);
    return error_response(400, "unknown run '" + printable(run_id) + "'", ids);
  }
  if (run->status.state == train::RunState::unreadable)
    return error_response(400, run_id + " is unreadable: " + run->status.reason);
  std::string name = checkpoint;
  if (name.empty()) {
    name = run_row(*run)["default_checkpoint"];
    if (name.empty()) return error_response(404, run_id + " has no checkpoint yet");
  }
  RolloutTarget target;
  if (!seed.empty()) {
    long long value = -1;
    try {
      value = io::parse_integer(seed, "seed");
    } catch (const Error&) {
    }
    if (value < 0) return error_response(400, "seed '" + printable(seed) + "' is not a whole number >= 0");
    target.seed = static_cast<std::uint64_t>(value);
  }
  // The same rule as /files/: a plain name of a regular file inside the run folder.
  const auto path = name.find('/') == std::string::npos
                        ? run_file_path(runs, (run_id == "." ? std::string() : run_id + "/") + "checkpoints/" + name)
                        : std::nullopt;
  if (!path) return error_response(404, "no checkpoint '" + printable(name) + "' in " + run_id);
  target.run = run->status;
  target.checkpoint_path = *path;
  return target;
}

Response rollout_response(const std::string& root, const std::string& run_id, const std::string& checkpoint,
                          const std::string& seed) {
  auto target = rollout_target(root, run_id, checkpoint, seed);
  if (auto* error = std::get_if<Response>(&target)) return *error;
  const RolloutTarget& t = std::get<RolloutTarget>(target);
  try {
    return {200, "application/json", dump(rollout_view(t.run, t.checkpoint_path, t.seed))};
  } catch (const Error& e) {  // a checkpoint being written, or not a policy
    return error_response(400, e.what());
  }
}

Response critics_response(const std::string& root, const std::string& run_id, const std::string& checkpoint,
                          const std::string& row, const std::string& dim) {
  auto target = rollout_target(root, run_id, checkpoint, "");
  if (auto* error = std::get_if<Response>(&target)) return *error;
  const RolloutTarget& t = std::get<RolloutTarget>(target);
  long long row_value = 0, dim_value = 0;
  try {
    if (!row.empty()) row_value = io::parse_integer(row, "row");
    if (!dim.empty()) dim_value = io::parse_integer(dim, "dim");
  } catch (const Error& e) {
    return error_response(400, e.what());
  }
  try {
    return {200, "application/json",
            dump(critics_panel(t.run, t.checkpoint_path, row_value, static_cast<int>(std::clamp(dim_value, -1LL, 1LL << 20)), 41))};
  } catch (const Error& e) {  // a bad row or dimension, no critics, the dataset not found
    return error_response(400, e.what());
  }
}

Response sweeps_response(const std::string& root) {
  return {200, "application/json", dump(sweep_list(root, find_runs(root)))};
}

Response report_response(const std::string& root, const std::string& id) {
  if (id.empty()) return error_response(400, "no report: add ?id=FOLDER (one of /api/sweeps' reports)");
  try {
    return {200, "application/json", dump(report_view(root, find_runs(root), id))};
  } catch (const BadReportRequest& e) {
    return error_response(400, e.what(), e.valid());
  }
}

Response error_json(int status, const std::string& message) { return error_response(status, message); }

Response file_response(const std::string& root, const std::string& relative) {
  const auto path = run_file_path(find_runs(root), relative);
  if (!path) return error_response(404, "not found");
  return {200, content_type_of(*path), "", *path};
}

}  // namespace edac::dashboard
