// Learning curves from runs' metrics.jsonl, grouped by a config key into mean ± std across the
// runs of each group (seeds, usually). The one input of the learning-curve figure, for the
// dashboard's API and `edac plot` alike (docs/dashboard.md, "The curve data").
#pragma once
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"
#include "dashboard/run_index.h"

namespace edac::dashboard {

// A request the data cannot answer (an unknown metric or group key): the dashboard's 400.
class BadCurveRequest : public Error {
 public:
  BadCurveRequest(const std::string& message, std::vector<std::string> valid)
      : Error(message), valid_(std::move(valid)) {}
  const std::vector<std::string>& valid() const { return valid_; }  // the names it could have been

 private:
  std::vector<std::string> valid_;
};

// The metrics a run logged: every numeric key of its complete metrics.jsonl rows but epoch and
// updates, sorted.
std::vector<std::string> metric_names(const IndexedRun& run);

// The config keys a run can be grouped by: every key of its config.yaml.
std::vector<std::string> group_keys(const IndexedRun& run);

// Mean and standard deviation of the finite values, and how many there were (mean and std NAN
// for none). The std is the population one (divisor n; 0 for one value), as CORL's np.std,
// so that ours read on the same scale as the published ± beside them.
struct MeanStd {
  double mean = NAN, std = NAN;
  int n = 0;
};
MeanStd mean_std(const std::vector<double>& values);

// The one aggregation of learning curves across runs (seeds): `values` holds, for each update
// any run logged, one value per run that logged it there; the answer is the curve data's
// "points" of one group, [{"update": U, "mean": m, "std": s, "n": n}, ...] in update order
// (mean and std null where no value is finite). The dashboard, edac plot and edac report's
// figure data all build their curves with it.
nlohmann::json band_points(const std::map<long long, std::vector<double>>& values);

// The published normalised scores of `task` (as data::published_task names it) for each of
// `algorithms`, as the curve data's "references": [{"label": "paper edac 28.4", "value": 28.4,
// "source": "paper", "algorithm": "edac"}, ...], the paper's Table 1 then CORL's last score,
// each only where published. The dashboard, edac plot and edac report draw the same lines.
nlohmann::json published_references(const std::string& task, const std::set<std::string>& algorithms);

// The curve data of `metric` over `runs`:
//   {"metric": M, "group_by": KEY or null,
//    "groups": [{"name": "KEY=VALUE" or the run's id, "runs": [ids],
//                "points": [{"update": U, "mean": m, "std": s, "n": n}, ...]}, ...],
//    "references": [...]}
// Without `group_by` each run is its own group (std 0, n 1). With it, the runs sharing the key's
// value form one group; at each update the mean, the population standard deviation (divisor n, as CORL's np.std) and the number
// of runs that logged the metric there. Throws BadCurveRequest naming the valid metrics or keys
// (those of at least one of the runs) when `metric` or `group_by` is neither. "references" are
// the published scores (published_references) when the metric is normalized_score and every
// readable run is of one task; else empty.
nlohmann::json curve_data(const std::vector<IndexedRun>& runs, const std::string& metric, const std::string& group_by);

}  // namespace edac::dashboard
