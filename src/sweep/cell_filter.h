// Which cells of a sweep to train now: `edac sweep FILE --only KEY=VALUE ...`. The sweep
// directory still lists every cell (status and reports show the rest as pending); only the
// runs trained or submitted are these. For a first seed before the others, one algorithm of a
// grid, or the runs lost with a machine, without a second sweep file.
#pragma once
#include <string>
#include <vector>

#include "sweep/spec.h"

namespace edac::sweep {

// The cells `filters` select, in the sweep's order. Each filter is KEY=VALUE; a cell has it
// when its config as the run's config.yaml will hold it (every key, defaults resolved; what
// reports group by) or its own sweep-file text (a cell's key as written, its preset, its
// config file) equals VALUE. Filters of one key are alternatives, filters of different keys
// must all hold; numbers compare as numbers (eta=1 matches 1.0), booleans by value (yes = true).
// No filters select every cell. Throws edac::Error for a filter without '=', a key that is no
// config key (with the nearest), or a value no cell has (with the values the cells have).
std::vector<Cell> select_cells(const SweepSpec& spec, const std::vector<std::string>& filters);

}  // namespace edac::sweep
