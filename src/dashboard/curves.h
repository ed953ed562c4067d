// Learning curves from runs' metrics.jsonl, grouped by a config key into mean ± std across the
// runs of each group (seeds, usually). The one input of the learning-curve figure, for the
// dashboard's API and `edac plot` alike (docs/dashboard.md, "The curve data").
#pragma once
#include <nlohmann/json.hpp>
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

// The curve data of `metric` over `runs`:
//   {"metric": M, "group_by": KEY or null,
//    "groups": [{"name": "KEY=VALUE" or the run's id, "runs": [ids],
//                "points": [{"update": U, "mean": m, "std": s, "n": n}, ...]}, ...]}
// Without `group_by` each run is its own group (std 0, n 1). With it, the runs sharing the key's
// value form one group; at each update the mean, the sample standard deviation and the number
// of runs that logged the metric there. Throws BadCurveRequest naming the valid metrics or keys
// (those of at least one of the runs) when `metric` or `group_by` is neither.
nlohmann::json curve_data(const std::vector<IndexedRun>& runs, const std::string& metric, const std::string& group_by);

}  // namespace edac::dashboard
