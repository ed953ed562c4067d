// What edac report's tables and figure data share: per-run rows and mean ± std over seeds.
#pragma once
#include <cmath>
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

// JSON has no NaN: those are null.
nlohmann::json number(double v);
std::string csv_field(const std::string& s);
std::string csv_number(double v);  // empty for NaN

// One run in a report: its status (curve included), its task and its group's value.
struct RunRow {
  train::RunStatus status;
  std::string task, group;
  double mean_last_k = NAN;
};

// Writes curves.json / .csv (learning curves per task and group, mean ± std across seeds) and
// final_vs.json / .csv (final score against num_critics, eta and batch_size) through `write`
// (file name, contents), and hands `draw` each task's learning-curve figure as the plotting
// path's curve data (docs/dashboard.md#the-curve-data), with the paper's and CORL's published
// scores of the task as reference lines, under the name curves-<task>.svg.
void write_figure_data(const std::vector<RunRow>& rows, const std::string& group_key,
                       const std::function<void(const std::string&, const std::string&)>& write,
                       const std::function<void(const std::string&, const nlohmann::json&)>& draw);

}  // namespace edac::sweep
