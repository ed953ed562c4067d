// Which runs make up each cell of edac report's tables, and what a cell says: runs grouped by
// task and by the values of the group-by keys, so that a cell holds seeds of one method, and
// each cell's numbers over its seeds, with every seed cut at the shortest seed's last
// evaluation, as CORL cuts its runs to a common length before it takes "last" and "best".
#pragma once
#include <string>
#include <vector>

#include "sweep/report_data.h"

namespace edac::sweep {

// `text` ("eta", "alpha,temperature"), each key checked against every run's config (an unknown
// one is an error naming the nearest key); empty: the fewest keys that leave only seeds apart
// within each group, starting from the algorithm when it varies.
GroupBy group_by_of(const std::string& text, const std::vector<train::RunStatus>& runs);

struct ReportCell {
  std::string task, group;
  std::vector<const RunRow*> runs;
  // Over the seeds (population std, as CORL's np.std; NAN for one seed), each seed's
  // evaluations taken up to `at_updates`.
  Stat last, best, last_k;
  double wall_s = NAN;                       // mean over the seeds
  long long at_updates = 0, max_updates = 0;  // the shortest and the longest seed's last evaluation
  std::string algorithm;                     // the seeds' algorithm; empty when they differ
};

// A report's rows (tasks) and columns (groups), in order: tasks by name, groups by their keys'
// values with numbers as numbers (N 2 before N 10).
struct ReportCells {
  std::vector<std::string> tasks, groups;
  std::vector<ReportCell> cells;  // one per (task, group) that has runs, in task then group order
  const ReportCell* find(const std::string& task, const std::string& group) const;
  std::string algorithm_of(const std::string& group) const;  // its cells' one algorithm, or ""
};

// `notes` gets a line for each cell whose seeds were cut to the shortest, differ in more than
// the seed, or repeat a seed.
ReportCells make_cells(const std::vector<RunRow>& rows, const GroupBy& group_by, int last_k,
                     std::vector<std::string>& notes);

}  // namespace edac::sweep
