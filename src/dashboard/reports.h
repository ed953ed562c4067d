// The sweeps and reports under the runs root, for the dashboard's report page: folders holding
// a sweep's manifest.json (edac sweep) or a report.json (edac report), found as runs are (no
// symlink followed, never inside a run folder), and a report read from its files
// (report.json, curves.json) without writing anything.
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "dashboard/run_index.h"

namespace edac::dashboard {

// A report the dashboard cannot show (an unknown id, files that are not edac report's): its 400.
class BadReportRequest : public Error {
 public:
  BadReportRequest(const std::string& message, std::vector<std::string> valid = {})
      : Error(message), valid_(std::move(valid)) {}
  const std::vector<std::string>& valid() const { return valid_; }

 private:
  std::vector<std::string> valid_;
};

// {"sweeps": [{"id", "manifest": bool, "report": bool, "runs": N, "states": {state: count},
//   "reports": [ids]}, ...]} in path order: every folder under `root` holding manifest.json or
// report.json. `runs` (find_runs of the same root) gives a sweep's runs (those under its
// folder) and their states; `reports` are the report folders at or under it.
nlohmann::json sweep_list(const std::string& root, const std::vector<IndexedRun>& runs);

// The report in folder `id` (an id of sweep_list with "report": true):
//   {"id", "report": report.json as edac report wrote it,
//    "figures": [{"task", "data": curve data (curves.h) of the task's learning curves, with the
//                 published scores as references, as edac report draws curves-<task>.svg}],
//    "notes": [what could not be read, e.g. a missing curves.json]}
// Throws BadReportRequest for an id that is no report folder under `root` (naming the valid
// ones) or a report.json that is not edac report's.
nlohmann::json report_view(const std::string& root, const std::vector<IndexedRun>& runs, const std::string& id);

}  // namespace edac::dashboard
