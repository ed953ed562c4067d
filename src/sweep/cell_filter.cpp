#include "sweep/cell_filter.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <set>

#include "core/error.h"
#include "core/number_text.h"
#include "core/text.h"

namespace edac::sweep {
namespace {

using Values = std::map<std::string, std::set<std::string>>;  // key -> the texts a cell has for it

// The keys a cell can be selected by: its config as the run's config.yaml will hold it, less
// the learner keys its algorithm does not read (config.yaml keeps their defaults, which would
// let `--only cql_alpha=10` select EDAC cells), and its own text. `resolved`: its config with
// the defaults resolved.
Values cell_values(const Cell& cell, const train::TrainConfig& resolved) {
  Values values;
  for (const auto& [key, text] : train::config_value_texts(train::to_yaml(resolved, /*only_keys_read=*/true)))
    values[key].insert(text);
  for (const auto& [key, text] : cell.keys) values[key].insert(text);
  if (!cell.preset.empty()) values["preset"].insert(cell.preset);
  if (!cell.config_file.empty()) values["config"].insert(cell.config_file);
  return values;
}

// A value's text as compared: numbers by value, YAML's boolean words by truth, else as written.
std::string canonical(const std::string& text) {
  double v = 0;
  if (read_finite_number(text, v)) return "number:" + format_number(v);
  std::string lower = text;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  for (const char* t : {"true", "yes", "on", "y"})
    if (lower == t) return "bool:true";
  for (const char* f : {"false", "no", "off", "n"})
    if (lower == f) return "bool:false";
  return "text:" + text;
}

bool has(const Values& values, const std::string& key, const std::string& wanted) {
  const auto it = values.find(key);
  if (it == values.end()) return false;
  const std::string w = canonical(wanted);
  return std::any_of(it->second.begin(), it->second.end(), [&](const std::string& t) { return canonical(t) == w; });
}

}  // namespace

std::vector<Cell> select_cells(const SweepSpec& spec, const std::vector<std::string>& filters) {
  if (filters.empty()) return spec.cells;
  std::map<std::string, std::vector<std::string>> wanted;  // key -> alternatives, in the order given
  for (const std::string& f : filters) {
    const std::size_t eq = f.find('=');
    if (eq == std::string::npos || eq == 0)
      throw Error("--only '" + printable(f) + "': expected KEY=VALUE (as --only algorithm=sac-n or --only train_seed=0)");
    wanted[f.substr(0, eq)].push_back(f.substr(eq + 1));
  }
  std::vector<Values> values;
  std::set<std::string> known, algorithms;  // every config key, read by the cells' learners or not
  for (const Cell& cell : spec.cells) {
    train::TrainConfig resolved = cell.config;
    train::resolve_defaults(resolved);  // as the run's config.yaml will have it
    values.push_back(cell_values(cell, resolved));
    for (const auto& [key, texts] : values.back()) known.insert(key);
    for (const auto& [key, text] : train::config_value_texts(train::to_yaml(resolved))) known.insert(key);
    algorithms.insert(resolved.algorithm);
  }
  for (const auto& [key, alternatives] : wanted) {
    if (!known.count(key)) {
      std::string message = "--only " + printable(key) + "=...: '" + printable(key) + "' is not a config key";
      if (const std::string near = nearest(key, {known.begin(), known.end()}); !near.empty())
        message += "; did you mean '" + near + "'?";
      throw Error(message);
    }
    // Each alternative on its own: a mistyped one among right ones is refused too.
    for (const std::string& a : alternatives) {
      if (std::any_of(values.begin(), values.end(), [&](const Values& v) { return has(v, key, a); })) continue;
      std::set<std::string> seen;
      for (const Values& v : values)
        if (const auto it = v.find(key); it != v.end())
          for (const std::string& t : it->second) seen.insert(printable(t));
      if (seen.empty())
        throw Error("--only " + printable(key) + "=" + printable(a) + " matches no cell of " + spec.path + ": '" +
                    printable(key) + "' is a key no learner of its cells reads (" +
                    join({algorithms.begin(), algorithms.end()}) + ")");
      throw Error("--only " + printable(key) + "=" + printable(a) + " matches no cell of " + spec.path +
                  "; its cells have " + printable(key) + " = " + join({seen.begin(), seen.end()}));
    }
  }
  std::vector<Cell> selected;
  for (std::size_t i = 0; i < spec.cells.size(); ++i) {
    const bool all = std::all_of(wanted.begin(), wanted.end(), [&](const auto& w) {
      return std::any_of(w.second.begin(), w.second.end(), [&](const std::string& a) { return has(values[i], w.first, a); });
    });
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
