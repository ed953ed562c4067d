#include "sweep/select.h"

#include <yaml-cpp/yaml.h>

#include <map>
#include <set>

#include "core/error.h"
#include "core/number_text.h"
#include "core/text.h"

namespace edac::sweep {
namespace {

// KEY -> its text in the cell: the cell's own keys first (preset, config, as written), then
// the resolved config as config.yaml writes it.
std::map<std::string, std::string> cell_values(const Cell& cell) {
  std::map<std::string, std::string> values;
  for (const auto& [key, value] : cell.keys) values[key] = value;
  const YAML::Node resolved = YAML::Load(train::to_yaml(cell.config));
  for (const auto& kv : resolved) {
    const std::string key = kv.first.as<std::string>();
    if (!values.count(key) && kv.second.IsScalar()) values[key] = kv.second.as<std::string>();
  }
  return values;
}

bool same_value(const std::string& a, const std::string& b) {
  double x = 0, y = 0;
  if (read_finite_number(a, x) && read_finite_number(b, y)) return x == y;
  return a == b;
}

}  // namespace

std::vector<Cell> select_cells(const SweepSpec& spec, const std::vector<std::string>& filters) {
  if (filters.empty()) return spec.cells;
  std::map<std::string, std::vector<std::string>> wanted;  // key -> alternatives, in order given
  for (const std::string& f : filters) {
    const std::size_t eq = f.find('=');
    if (eq == std::string::npos || eq == 0)
      throw Error("--only '" + printable(f) + "': expected KEY=VALUE (as --only algorithm=sac-n or --only train_seed=0)");
    wanted[f.substr(0, eq)].push_back(f.substr(eq + 1));
  }
  std::vector<std::map<std::string, std::string>> values;
  std::set<std::string> known;
  for (const Cell& cell : spec.cells) {
    values.push_back(cell_values(cell));
    for (const auto& [key, v] : values.back()) known.insert(key);
  }
  for (const auto& [key, alternatives] : wanted) {
    if (!known.count(key)) {
      std::string message = "--only " + printable(key) + "=...: '" + printable(key) + "' is not a config key";
      if (const std::string near = nearest(key, {known.begin(), known.end()}); !near.empty())
        message += "; did you mean '" + near + "'?";
      throw Error(message);
    }
    std::set<std::string> seen;  // the values the cells have, for the message
    bool any = false;
    for (const auto& v : values) {
      const auto it = v.find(key);
      if (it == v.end()) continue;
      seen.insert(it->second);
      for (const std::string& a : alternatives) any = any || same_value(it->second, a);
    }
    if (!any) {
      std::vector<std::string> asked;
      for (const std::string& a : alternatives) asked.push_back(key + "=" + printable(a));
      std::vector<std::string> have;
      for (const std::string& v : seen) have.push_back(printable(v));
      throw Error("--only " + join(asked, ", ") + " matches no cell of " + spec.path + "; its cells have " + key +
                  " = " + join(have));
    }
  }
  std::vector<Cell> selected;
  for (std::size_t i = 0; i < spec.cells.size(); ++i) {
    bool all = true;
    for (const auto& [key, alternatives] : wanted) {
      const auto it = values[i].find(key);
      bool one = false;
      for (const std::string& a : alternatives) one = one || (it != values[i].end() && same_value(it->second, a));
      all = all && one;
    }
    if (all) selected.push_back(spec.cells[i]);
  }
  if (selected.empty()) {
    std::vector<std::string> shown;
    for (const std::string& f : filters) shown.push_back(printable(f));
    throw Error("--only " + join(shown, " --only ") + ": no cell of " + spec.path + " has all of these");
  }
  return selected;
}

}  // namespace edac::sweep
