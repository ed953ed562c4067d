#include "sweep/report_cells.h"

#include <algorithm>
#include <cstdlib>
#include <map>
#include <set>

#include "core/error.h"
#include "core/text.h"
#include "data/published_scores.h"

namespace edac::sweep {
namespace {

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts(1);
  for (char ch : text) {
    if (ch == separator) parts.emplace_back();
    else parts.back() += ch;
  }
  return parts;
}

std::string value_at(const train::RunStatus& run, const std::string& key) {
  const auto it = run.config_values.find(key);
  return it == run.config_values.end() ? std::string() : it->second;
}

// The describing keys whose values differ between runs of one (task, groups-by-`keys`) group.
std::set<std::string> keys_differing_within_groups(const std::vector<train::RunStatus>& runs,
                                                   const std::vector<std::string>& keys) {
  std::map<std::string, const train::RunStatus*> first_of_group;
  std::set<std::string> differing;
  for (const train::RunStatus& r : runs) {
    std::string group = data::published_task(r.config.env_name);
    for (const std::string& k : keys) group += '\n' + value_at(r, k);
    const auto [it, added] = first_of_group.emplace(group, &r);
    if (added) continue;
    for (const auto& [name, value] : r.config_values)
      if (describes_method(name) && value_at(*it->second, name) != value) differing.insert(name);
    for (const auto& [name, value] : it->second->config_values)
      if (describes_method(name) && !r.config_values.count(name)) differing.insert(name);
  }
  return differing;
}

// Seeds' statistic for a table cell: one seed has no spread to show.
Stat cell_stat(const std::vector<double>& values) {
  Stat s = stat_of(values);
  if (s.n < 2) s.std = NAN;
  return s;
}

}  // namespace

bool value_less(const std::string& a, const std::string& b) {
  char* ea = nullptr;
  char* eb = nullptr;
  const double da = std::strtod(a.c_str(), &ea), db = std::strtod(b.c_str(), &eb);
  if (!a.empty() && !b.empty() && *ea == 0 && *eb == 0 && da != db) return da < db;
  return a < b;
}

bool describes_method(const std::string& key) {
  static const std::set<std::string> skip{"run_dir", "dataset", "data_dir", "threads", "eval_envs", "progress",
                                          "train_seed", "env_name", "keep_checkpoints", "checkpoint_every",
                                          "eval_seed", "num_epochs"};
  return !skip.count(key);
}

std::string GroupBy::text() const { return join(keys, ","); }

std::string GroupBy::value_of(const train::RunStatus& run) const {
  if (keys.size() == 1) return value_at(run, keys[0]);
  std::string out;
  for (const std::string& k : keys) out += (out.empty() ? "" : " ") + k + "=" + value_at(run, k);
  return out;
}

std::string GroupBy::column(const std::string& value) const {
  if (keys.size() > 1 || is_algorithm()) return value;
  return keys[0] + " " + value;
}

std::string GroupBy::figure_name(const std::string& value) const {
  return keys.size() > 1 ? value : keys[0] + "=" + value;
}

GroupBy group_by_of(const std::string& text, const std::vector<train::RunStatus>& runs) {
  GroupBy g;
  if (!text.empty()) {
    for (const std::string& key : split(text, ',')) {
      if (key.empty()) throw Error("--group-by: '" + printable(text) + "' has an empty key (keys are separated by commas)");
      for (const train::RunStatus& r : runs)
        if (!r.config_values.count(key)) {
          std::vector<std::string> names;
          for (const auto& [k, v] : r.config_values) names.push_back(k);
          std::string message = "--group-by: '" + printable(key) + "' is not a config key of " + r.dir;
          if (const std::string near = nearest(key, names); !near.empty()) message += "; did you mean '" + near + "'?";
          throw Error(message);
        }
      if (std::find(g.keys.begin(), g.keys.end(), key) != g.keys.end())
        throw Error("--group-by: '" + printable(key) + "' is given twice");
      g.keys.push_back(key);
    }
    return g;
  }
  // The fewest keys that leave only seeds apart: the algorithm first when it varies, then,
  // while a group's runs still differ in a key that describes the method, the first such key.
  std::set<std::string> algorithms;
  for (const train::RunStatus& r : runs) algorithms.insert(value_at(r, "algorithm"));
  if (algorithms.size() > 1) g.keys.push_back("algorithm");
  for (std::set<std::string> d; !(d = keys_differing_within_groups(runs, g.keys)).empty();) g.keys.push_back(*d.begin());
  if (g.keys.empty()) g.keys.push_back("algorithm");
  return g;
}

const ReportCell* ReportCells::find(const std::string& task, const std::string& group) const {
  for (const ReportCell& c : cells)
    if (c.task == task && c.group == group) return &c;
  return nullptr;
}

std::string ReportCells::algorithm_of(const std::string& group) const {
  std::set<std::string> algorithms;
  for (const ReportCell& c : cells)
    if (c.group == group) algorithms.insert(c.algorithm);
  return algorithms.size() == 1 ? *algorithms.begin() : "";
}

ReportCells make_cells(const std::vector<RunRow>& rows, const GroupBy& group_by, int last_k,
                     std::vector<std::string>& notes) {
  std::map<std::pair<std::string, std::string>, ReportCell> by_key;
  std::map<std::string, std::vector<std::string>> group_values;  // group -> its keys' values, for sorting
  for (const RunRow& r : rows) {
    ReportCell& c = by_key[{r.task, r.group}];
    c.task = r.task;
    c.group = r.group;
    c.runs.push_back(&r);
    auto& values = group_values[r.group];
    if (values.empty())
      for (const std::string& k : group_by.keys) values.push_back(value_at(r.status, k));
  }
  ReportCells table;
  std::vector<ReportCell>& cells = table.cells;
  for (auto& [key, c] : by_key) {
    c.at_updates = -1;
    std::set<std::string> algorithms;
    for (const RunRow* r : c.runs) {
      const long long end = r->status.curve.back().updates;  // every row has an evaluation
      c.at_updates = c.at_updates < 0 ? end : std::min(c.at_updates, end);
      c.max_updates = std::max(c.max_updates, end);
      algorithms.insert(r->status.config.algorithm);
    }
    std::vector<double> last, best, tail_means, wall;
    for (const RunRow* r : c.runs) {
      std::vector<double> scores;
      for (const train::Evaluation& e : r->status.curve)
        if (e.updates <= c.at_updates) scores.push_back(e.score);
      if (scores.empty()) continue;  // evaluated on another schedule, none by the shortest's end
      last.push_back(scores.back());
      best.push_back(*std::max_element(scores.begin(), scores.end()));
      tail_means.push_back(mean_of_last(scores, last_k));
      wall.push_back(r->status.wall_s);
    }
    c.last = cell_stat(last);
    c.best = cell_stat(best);
    c.last_k = cell_stat(tail_means);
    c.wall_s = stat_of(wall).mean;
    c.algorithm = algorithms.size() == 1 ? *algorithms.begin() : "";

    const std::string name = c.task + " / " + group_by.column(c.group);
    if (c.max_updates != c.at_updates)
      notes.push_back(name + ": its seeds were evaluated up to " + short_count(c.at_updates) + "–" +
                      short_count(c.max_updates) + " updates; each seed's numbers are taken up to " +
                      short_count(c.at_updates) + ", the shortest (as CORL cuts its runs)");
    // A cell is seeds of one method: say so when its runs differ in more than the seed, or
    // repeat a seed (the same run reported twice, from two sweeps).
    std::set<std::string> differing;
    std::map<long long, int> seeds;
    const train::RunStatus& first = c.runs.front()->status;
    for (const RunRow* r : c.runs) {
      ++seeds[r->status.config.train_seed];
      for (const auto& [k, value] : r->status.config_values)
        if (describes_method(k) && std::find(group_by.keys.begin(), group_by.keys.end(), k) == group_by.keys.end() &&
            value_at(first, k) != value)
          differing.insert(k);
    }
    if (!differing.empty())
      notes.push_back(name + ": its runs differ in " + join({differing.begin(), differing.end()}) +
                      ", not only in the seed (--group-by more keys to separate them: --group-by " + group_by.text() +
                      "," + *differing.begin() + ")");
    for (const auto& [seed, count] : seeds)
      if (count > 1) notes.push_back(name + ": train_seed " + std::to_string(seed) + " appears " + std::to_string(count) + " times");
    cells.push_back(c);
  }
  auto group_less = [&](const std::string& a, const std::string& b) {
    const auto &va = group_values[a], &vb = group_values[b];
    return std::lexicographical_compare(va.begin(), va.end(), vb.begin(), vb.end(), value_less);
  };
  std::sort(cells.begin(), cells.end(), [&](const ReportCell& a, const ReportCell& b) {
    return a.task != b.task ? a.task < b.task : group_less(a.group, b.group);
  });
  std::set<std::string> tasks;
  for (const ReportCell& c : cells) tasks.insert(c.task);
  table.tasks.assign(tasks.begin(), tasks.end());
  for (const auto& [group, values] : group_values) table.groups.push_back(group);
  std::sort(table.groups.begin(), table.groups.end(), group_less);
  return table;
}

}  // namespace edac::sweep
