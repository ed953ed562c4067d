// What edac report's tables and figure data share: per-run rows and mean ± std over seeds.
#pragma once
#include <cmath>
#include <cstddef>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dashboard/curves.h"
#include "train/run_status.h"

namespace edac::sweep {

// Mean ± std over seeds, and how many seeds: the dashboard's one statistic of curves across
// runs (dashboard::mean_std), so that a report's cells and its curves agree with the dashboard's.
using Stat = dashboard::MeanStd;
inline Stat stat_of(const std::vector<double>& values) { return dashboard::mean_std(values); }
// The mean of the last k of a seed's scores (all of them when it has fewer): CORL's
// "mean of the last K evaluations" before mean ± std over seeds.
inline double mean_of_last(const std::vector<double>& scores, int k) {
  const std::size_t from = scores.size() > static_cast<std::size_t>(k) ? scores.size() - static_cast<std::size_t>(k) : 0;
  return stat_of({scores.begin() + static_cast<std::ptrdiff_t>(from), scores.end()}).mean;
}

std::string csv_field(const std::string& s);
std::string csv_number(double v);  // empty for NaN
std::string short_count(long long n);  // 500000 -> "500k", 3000000 -> "3M"

// The config keys that name a report's columns: one ("algorithm": columns "edac", "sac-n"), or
// several ("alpha,temperature": columns "alpha=1.0 temperature=learned", ...).
struct GroupBy {
  std::vector<std::string> keys;
  std::string text() const;                                  // "algorithm", "alpha,temperature"
  std::string value_of(const train::RunStatus& run) const;   // "edac", "alpha=1.0 temperature=learned"
  std::string column(const std::string& value) const;        // "edac", "eta 1.0", "alpha=1.0 temperature=learned"
  std::string figure_name(const std::string& value) const;   // "algorithm=edac", "alpha=1.0 temperature=learned"
  bool is_algorithm() const { return keys.size() == 1 && keys[0] == "algorithm"; }
};

// Keys that say nothing about the method: where, how fast, how long, which seed.
bool describes_method(const std::string& key);

// a < b with numbers compared as numbers ("2" before "10") and text as text.
bool value_less(const std::string& a, const std::string& b);

// One run in a report: its status (curve included), its task and its group's value.
struct RunRow {
  train::RunStatus status;
  std::string task, group;
  double mean_last_k = NAN;
};

// Writes curves.json / .csv (learning curves per task and group, mean ± std across seeds) and
// final_vs.json / .csv (final score against num_critics, eta and batch_size, one series per
// algorithm and value of the other keys that vary) through `write`
// (file name, contents), and hands `draw` each task's learning-curve figure as the plotting
// path's curve data (docs/dashboard.md#the-curve-data), with the paper's and CORL's published
// scores of the task as reference lines, under the name curves-<task>.svg.
void write_figure_data(const std::vector<RunRow>& rows, const GroupBy& group_by,
                       const std::function<void(const std::string&, const std::string&)>& write,
                       const std::function<void(const std::string&, const nlohmann::json&)>& draw);

}  // namespace edac::sweep
