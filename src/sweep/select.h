// Which cells of a sweep to train now: `edac sweep FILE --only KEY=VALUE ...`. The sweep
// directory still lists every cell (status and reports show the rest as pending); only the
// runs trained or submitted are these. For a first seed before the others, one algorithm of a
// grid, or the runs lost with a machine, without a second sweep file.
#pragma once
#include <string>
#include <vector>

#include "sweep/spec.h"

namespace edac::sweep {

// The cells `filters` select, in the sweep's order. Each filter is KEY=VALUE, KEY a config key
// (its value in the cell's resolved config) or a key the cells set themselves (preset, config):
// filters of one key are alternatives, filters of different keys must all hold. Numbers
// compare as numbers (eta=1 matches 1.0). No filters select every cell. Throws edac::Error for
// a filter without '=', a key that is neither (with the nearest), or a key whose values match
// no cell (with the values the cells have).
std::vector<Cell> select_cells(const SweepSpec& spec, const std::vector<std::string>& filters);

}  // namespace edac::sweep
