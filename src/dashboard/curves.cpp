#include "dashboard/curves.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

#include "core/text.h"
#include "data/published_scores.h"
#include "io/json_number.h"

namespace edac::dashboard {

namespace {

std::shared_ptr<const std::vector<nlohmann::json>> metric_rows(const IndexedRun& run) {
  return train::read_complete_jsonl_rows((std::filesystem::path(run.dir) / "metrics.jsonl").string());
}

// (update, value) of each row that logged `metric` as a finite number at a whole number of
// updates (what edac train writes; anything else is not a point of a learning curve).
std::vector<std::pair<long long, double>> series(const IndexedRun& run, const std::string& metric) {
  std::vector<std::pair<long long, double>> points;
  for (const nlohmann::json& row : *metric_rows(run)) {
    const auto u = row.find("updates");
    const auto v = row.find(metric);
    if (u == row.end() || v == row.end() || !u->is_number() || !v->is_number()) continue;
    const double update = u->get<double>(), value = v->get<double>();
    if (!std::isfinite(value) || !(std::abs(update) < 9e15) || update != std::floor(update)) continue;
    points.emplace_back(u->is_number_integer() ? u->get<long long>() : static_cast<long long>(update), value);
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

MeanStd mean_std(const std::vector<double>& values) {
  MeanStd s;
  double sum = 0;
  for (double v : values)
    if (std::isfinite(v)) {
      sum += v;
      ++s.n;
    }
  if (s.n == 0) return s;
  s.mean = sum / s.n;
  double sq = 0;
  for (double v : values)
    if (std::isfinite(v)) sq += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(sq / s.n);
  return s;
}

nlohmann::json band_points(const std::map<long long, std::vector<double>>& values) {
  nlohmann::json points = nlohmann::json::array();
  for (const auto& [update, at_update] : values) {
    const MeanStd s = mean_std(at_update);
    points.push_back({{"update", update}, {"mean", io::json_number(s.mean)}, {"std", io::json_number(s.std)}, {"n", s.n}});
  }
  return points;
}

nlohmann::json published_references(const std::string& task, const std::set<std::string>& algorithms) {
  // The sources a learning curve is held against: where the paper's runs ended, and where
  // CORL's reproduction's seed-averaged curve ended.
  static const std::pair<const char*, const char*> sources[] = {{"paper", "paper"}, {"corl_last", "CORL"}};
  nlohmann::json references = nlohmann::json::array();
  for (const std::string& algorithm : algorithms)
    for (const auto& [source, label] : sources) {
      const data::PublishedScore p = data::published_score(source, algorithm, task);
      if (!std::isfinite(p.mean)) continue;
      char value[48];
      std::snprintf(value, sizeof value, "%.6g", p.mean);
      std::string text = label;
      text += " " + algorithm + " " + value;
      references.push_back({{"label", text}, {"value", p.mean}, {"source", source}, {"algorithm", algorithm}});
    }
  return references;
}

std::vector<std::string> metric_names(const IndexedRun& run) {
  std::set<std::string> names;
  for (const nlohmann::json& row : *metric_rows(run))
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
    std::map<long long, std::vector<double>> values;  // update -> one value per run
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
  for (const Group& g : groups) out["groups"].push_back({{"name", g.name}, {"runs", g.run_ids}, {"points", band_points(g.values)}});

  // The published scores, where the runs are of one task: a figure of several tasks has no one
  // line to hold them against.
  std::set<std::string> tasks, algorithms;
  for (const IndexedRun& run : runs) {
    if (run.status.state == train::RunState::unreadable || run.status.config_values.empty()) continue;
    tasks.insert(data::published_task(run.status.config.env_name));
    algorithms.insert(run.status.config.algorithm);
  }
  out["references"] = metric == "normalized_score" && tasks.size() == 1 ? published_references(*tasks.begin(), algorithms)
                                                                         : nlohmann::json::array();
  return out;
}

}  // namespace edac::dashboard
