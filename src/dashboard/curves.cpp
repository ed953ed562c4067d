#include "dashboard/curves.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "core/text.h"

namespace edac::dashboard {

namespace {

std::vector<nlohmann::json> metric_rows(const IndexedRun& run) {
  return train::read_complete_jsonl_rows((std::filesystem::path(run.dir) / "metrics.jsonl").string());
}

// (update, value) of each row that logged `metric` as a finite number.
std::vector<std::pair<double, double>> series(const IndexedRun& run, const std::string& metric) {
  std::vector<std::pair<double, double>> points;
  for (const nlohmann::json& row : metric_rows(run)) {
    const auto u = row.find("updates");
    const auto v = row.find(metric);
    if (u == row.end() || v == row.end() || !u->is_number() || !v->is_number()) continue;
    const double value = v->get<double>();
    if (std::isfinite(value)) points.emplace_back(u->get<double>(), value);
  }
  return points;
}

BadCurveRequest unknown(const std::string& what, const std::string& name, const std::set<std::string>& valid) {
  const std::vector<std::string> names(valid.begin(), valid.end());
  std::string message = "unknown " + what + " '" + printable(name) + "'";
  if (const std::string near = nearest(name, names); !near.empty()) message += "; did you mean '" + near + "'?";
  message += " (valid: " + (names.empty() ? std::string("none: the runs have no metrics yet") : join(names)) + ")";
  return BadCurveRequest(message, names);
}

}  // namespace

std::vector<std::string> metric_names(const IndexedRun& run) {
  std::set<std::string> names;
  for (const nlohmann::json& row : metric_rows(run))
    for (const auto& [key, value] : row.items())
      if (value.is_number() && key != "epoch" && key != "updates") names.insert(key);
  return {names.begin(), names.end()};
}

std::vector<std::string> group_keys(const IndexedRun& run) {
  std::vector<std::string> keys;
  for (const auto& [key, value] : run.status.config_values) keys.push_back(key);
  return keys;
}

nlohmann::json curve_data(const std::vector<IndexedRun>& runs, const std::string& metric, const std::string& group_by) {
  std::set<std::string> metrics, keys;
  for (const IndexedRun& run : runs) {
    for (const std::string& m : metric_names(run)) metrics.insert(m);
    for (const std::string& k : group_keys(run)) keys.insert(k);
  }
  if (!metrics.count(metric)) throw unknown("metric", metric, metrics);
  if (!group_by.empty() && !keys.count(group_by)) throw unknown("group key", group_by, keys);

  // Groups in the order their first run comes; a run without the key groups under "(none)".
  struct Group {
    std::string name;
    std::vector<std::string> run_ids;
    std::map<double, std::vector<double>> values;  // update -> one value per run
  };
  std::vector<Group> groups;
  for (const IndexedRun& run : runs) {
    std::string name = run.id;
    if (!group_by.empty()) {
      const auto it = run.status.config_values.find(group_by);
      name = group_by + "=" + (it == run.status.config_values.end() ? std::string("(none)") : it->second);
    }
    auto g = std::find_if(groups.begin(), groups.end(), [&](const Group& x) { return x.name == name; });
    if (g == groups.end()) g = groups.insert(groups.end(), Group{name, {}, {}});
    g->run_ids.push_back(run.id);
    for (const auto& [update, value] : series(run, metric)) g->values[update].push_back(value);
  }

  nlohmann::json out;
  out["metric"] = metric;
  out["group_by"] = group_by.empty() ? nlohmann::json() : nlohmann::json(group_by);
  out["groups"] = nlohmann::json::array();
  for (const Group& g : groups) {
    nlohmann::json points = nlohmann::json::array();
    for (const auto& [update, values] : g.values) {
      const double n = static_cast<double>(values.size());
      double mean = 0;
      for (double v : values) mean += v / n;
      double sq = 0;
      for (double v : values) sq += (v - mean) * (v - mean);
      const double std_dev = values.size() > 1 ? std::sqrt(sq / (n - 1)) : 0.0;
      points.push_back({{"update", update}, {"mean", mean}, {"std", std_dev}, {"n", values.size()}});
    }
    out["groups"].push_back({{"name", g.name}, {"runs", g.run_ids}, {"points", points}});
  }
  return out;
}

}  // namespace edac::dashboard
