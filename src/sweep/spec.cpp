#include "sweep/spec.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/number_text.h"
#include "core/text.h"
#include "data/d4rl.h"
#include "train/resolve.h"
#include "train/value_parse.h"

namespace edac::sweep {
namespace fs = std::filesystem;
namespace {

constexpr int kMaxCells = 100000;

// A value with the place it was written, for errors that point at the line to fix.
struct Placed {
  std::string text;
  std::string where;  // "sweep.yaml:7:18"
};
using Entry = std::vector<std::pair<std::string, Placed>>;  // a run entry or one grid combination

std::string where(const std::string& file, const YAML::Node& node) {
  const YAML::Mark m = node.Mark();
  if (m.line < 0) return file;
  return file + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
}

// A mapping's key as text; a key that is itself a list or mapping is refused.
std::string key_text(const YAML::Node& key, const std::string& file) {
  if (!key.IsScalar()) throw Error(where(file, key) + ": a key must be a single word, not a list or mapping");
  return key.Scalar();
}

// YAML keeps the last of two equal keys in a mapping: a sweep file that says `preset:` or `eta:`
// twice would run the second silently. Refused, naming both lines.
void refuse_repeated_keys(const YAML::Node& map, const std::string& file, const std::string& context) {
  std::map<std::string, std::string> first_at;
  for (const auto& kv : map) {
    if (!kv.first.IsScalar()) continue;  // key_text names it
    const std::string key = kv.first.Scalar();
    const auto [it, added] = first_at.emplace(key, where(file, kv.first));
    if (!added)
      throw Error(where(file, kv.first) + ": " + context + "key '" + printable(key) + "' is given twice (first at " +
                  it->second + ")");
  }
}

std::string scalar_text(const YAML::Node& value, const std::string& at, const std::string& key) {
  if (value.IsNull()) return "";
  if (!value.IsScalar())
    throw Error(at + ": " + key + ": expected a single value (a number, word or true/false), not a " +
                (value.IsSequence() ? "list" : "mapping"));
  return value.Scalar();
}

// The keys a cell may set: every config key and CORL alias train accepts (checked by applying
// it to a scratch config, so the list is train's own), plus preset and config.
void check_key(const std::string& key, const Placed& value, const std::string& context) {
  if (key == "preset" || key == "config") return;
  if (key == "run_dir")
    throw Error(value.where + ": " + context + ": run_dir is chosen by the sweep (SWEEP_DIR/runs/<id>); remove it");
  train::TrainConfig scratch;
  std::vector<std::string> notes;
  train::StepCounts steps;  // resolved with the whole cell's keys, not against a blank config
  try {
    train::apply_override(scratch, key, value.text, notes, nullptr, &steps);
  } catch (const Error& e) {
    throw Error(value.where + ": " + context + " key '" + printable(key) + "': " + e.what());
  }
}

Entry read_entry(const YAML::Node& map, const std::string& file, const std::string& context) {
  if (!map.IsMap()) throw Error(where(file, map) + ": " + context + ": expected a mapping of config keys to values");
  refuse_repeated_keys(map, file, context + " ");
  Entry entry;
  for (const auto& kv : map) {
    const std::string key = key_text(kv.first, file);
    const std::string at = where(file, kv.second);
    Placed value{scalar_text(kv.second, at, key), at};
    check_key(key, value, context);
    entry.emplace_back(key, value);
  }
  return entry;
}

struct GridAxis {
  std::string key;
  std::vector<Placed> values;
};

std::vector<GridAxis> read_grid(const YAML::Node& grid, const std::string& file) {
  if (!grid.IsMap()) throw Error(where(file, grid) + ": grid: expected a mapping of config keys to lists of values");
  if (grid.size() == 0) throw Error(where(file, grid) + ": grid is empty: give at least one key with a list of values");
  refuse_repeated_keys(grid, file, "grid ");
  std::vector<GridAxis> axes;
  for (const auto& kv : grid) {
    GridAxis axis{key_text(kv.first, file), {}};
    const std::string at = where(file, kv.second);
    if (kv.second.IsSequence()) {
      if (kv.second.size() == 0) throw Error(at + ": grid key '" + printable(axis.key) + "' has an empty list of values");
      for (const auto& v : kv.second) axis.values.push_back({scalar_text(v, where(file, v), axis.key), where(file, v)});
    } else {
      axis.values.push_back({scalar_text(kv.second, at, axis.key), at});  // one value: a fixed key
    }
    for (const Placed& v : axis.values) check_key(axis.key, v, "grid");
    std::set<std::string> seen;
    for (const Placed& v : axis.values)
      if (!seen.insert(v.text).second)
        throw Error(v.where + ": grid key '" + printable(axis.key) + "' lists the value '" + printable(v.text) + "' twice");
    axes.push_back(std::move(axis));
  }
  return axes;
}

Resources read_resources(const YAML::Node& node, const std::string& file) {
  Resources r;
  if (!node) return r;
  if (!node.IsMap()) throw Error(where(file, node) + ": resources: expected a mapping");
  refuse_repeated_keys(node, file, "resources ");
  for (const auto& kv : node) {
    const std::string key = key_text(kv.first, file);
    const std::string at = where(file, kv.second);
    if (key == "sbatch") {
      const YAML::Node& lines = kv.second;
      if (lines.IsScalar()) {
        r.sbatch.push_back(lines.Scalar());
      } else if (lines.IsSequence()) {
        for (const auto& l : lines) r.sbatch.push_back(scalar_text(l, where(file, l), "sbatch"));
      } else {
        throw Error(at + ": resources.sbatch: expected a list of sbatch options");
      }
      for (const std::string& line : r.sbatch)
        if (line.rfind("--", 0) != 0 || line.find('\n') != std::string::npos)
          throw Error(at + ": resources.sbatch: '" + printable(line) + "' is not one sbatch option (--name=value)");
      continue;
    }
    const std::string value = scalar_text(kv.second, at, key);
    if (key == "cpus_per_run") {
      long long n = 0;
      if (!train::parse_integer(value, n) || n < 1 || n > 1024)
        throw Error(at + ": resources.cpus_per_run = '" + printable(value) + "' must be a whole number in [1, 1024]");
      r.cpus_per_run = static_cast<int>(n);
    } else if (key == "mem") {
      r.mem_mb = parse_memory_mb(value, at + ": resources.mem");
      r.mem_text = value;
    } else if (key == "time") {
      r.time_minutes = parse_time_minutes(value, at + ": resources.time");
      r.time_text = value;
    } else if (key == "partition" || key == "account" || key == "qos") {
      if (value.empty() || std::any_of(value.begin(), value.end(), [](unsigned char c) { return std::isspace(c); }))
        throw Error(at + ": resources." + key + " = '" + printable(value) + "' must be one word");
      (key == "partition" ? r.partition : key == "account" ? r.account : r.qos) = value;
    } else {
      throw Error(at + ": unknown resource '" + printable(key) +
                  "' (known: cpus_per_run, mem, time, partition, account, qos, sbatch)");
    }
  }
  return r;
}

std::string file_stem(const std::string& path) { return fs::path(path).stem().string(); }

// Paths in cell keys are made absolute, so the runs find them from any working directory
// (a Slurm task's, a later re-run's): config files from the sweep file's folder, datasets
// and data_dir from where edac sweep runs.
std::string absolute_from(const std::string& path, const fs::path& base) {
  if (path.empty()) return path;
  fs::path p(path);
  if (p.is_relative()) p = base / p;
  return p.lexically_normal().string();
}

Cell resolve_cell(int index, const Entry& keys, const std::string& base_preset, const std::string& base_config,
                  const Entry& base, const Resources& resources, const fs::path& sweep_folder) {
  Cell cell;
  cell.index = index;
  train::ConfigSources sources;
  sources.preset = base_preset;
  sources.config_file = base_config;
  const std::string cwd = fs::current_path().string();
  std::map<std::string, std::string> where_set;
  auto add = [&](const std::string& key, const Placed& v) {
    std::string value = v.text;
    if (key == "preset") {
      sources.preset = value;
    } else if (key == "config") {
      sources.config_file = absolute_from(value, sweep_folder);
    } else {
      if (key == "dataset" || key == "data_dir") value = absolute_from(value, cwd);
      sources.overrides.emplace_back(key, value);
    }
    where_set[key] = v.where;
  };
  for (const auto& [k, v] : base) add(k, v);
  for (const auto& [k, v] : keys) {
    add(k, v);
    cell.keys.emplace_back(k, v.text);
    if (!cell.label.empty()) cell.label += ' ';
    cell.label += k + "=" + v.text;
  }
  bool threads_set = false;
  for (const auto& [k, v] : sources.overrides) threads_set = threads_set || k == "threads";
  if (!threads_set) sources.overrides.emplace_back("threads", std::to_string(resources.cpus_per_run));

  std::string name = "cell " + std::to_string(index);
  if (!cell.label.empty()) name += " (" + cell.label + ")";
  cell.preset = sources.preset;
  cell.config_file = sources.config_file;
  try {
    train::ResolvedConfig resolved = train::resolve_new_run(sources);
    cell.config = resolved.config;
    // A dataset or data_dir a config file gives is made absolute as the cell's own are.
    cell.config.dataset = absolute_from(cell.config.dataset, cwd);
    cell.config.data_dir = absolute_from(cell.config.data_dir, cwd);
  } catch (const Error& e) {
    std::string message = name + ": " + e.what();
    // Which of the sweep file's lines set the key the message is about.
    for (const auto& [key, at] : where_set)
      if (std::string(e.what()).find(key) != std::string::npos) message += "\n  (" + key + " set at " + at + ")";
    throw Error(message);
  }
  train::TrainConfig resolved = cell.config;
  train::resolve_defaults(resolved);
  cell.fingerprint = train::config_fingerprint(resolved);
  cell.id = run_id(resolved);
  return cell;
}

}  // namespace

long long parse_memory_mb(const std::string& text, const std::string& at) {
  double value = 0;
  const std::size_t used = read_number_prefix(text, value);
  const std::string unit = used > 0 ? text.substr(used) : "";
  double factor = 0;
  if (unit.empty() || unit == "M" || unit == "MB") factor = 1;
  else if (unit == "K" || unit == "KB") factor = 1.0 / 1024;
  else if (unit == "G" || unit == "GB") factor = 1024;
  else if (unit == "T" || unit == "TB") factor = 1024.0 * 1024;
  if (used == 0 || factor == 0 || !(value > 0) || value * factor > 1e12)
    throw Error(at + " = '" + printable(text) + "' is not a memory size (e.g. 4G, 4096M; a plain number is MiB)");
  return std::max(1LL, static_cast<long long>(value * factor + 0.5));
}

long long parse_time_minutes(const std::string& text, const std::string& at) {
  // Slurm's forms: minutes, minutes:seconds, hours:minutes:seconds, days-hours[:minutes[:seconds]].
  auto fail = [&]() -> long long {
    throw Error(at + " = '" + printable(text) +
                "' is not a Slurm time (minutes, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS)");
  };
  if (text.empty() || text.size() > 20) fail();
  long long days = 0;
  std::string rest = text;
  const std::size_t dash = text.find('-');
  const bool has_days = dash != std::string::npos;
  auto number = [&](const std::string& s) -> long long {
    if (s.empty() || s.size() > 9 || !std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); }))
      fail();
    return std::stoll(s);
  };
  if (has_days) {
    days = number(text.substr(0, dash));
    rest = text.substr(dash + 1);
  }
  std::vector<long long> parts;
  std::stringstream in(rest);
  for (std::string part; std::getline(in, part, ':');) parts.push_back(number(part));
  if (parts.empty() || parts.size() > 3 || rest.back() == ':') fail();
  long long seconds = 0;
  if (has_days) {
    const long long h = parts[0], m = parts.size() > 1 ? parts[1] : 0, s = parts.size() > 2 ? parts[2] : 0;
    seconds = ((days * 24 + h) * 60 + m) * 60 + s;
  } else if (parts.size() == 1) {
    seconds = parts[0] * 60;
  } else if (parts.size() == 2) {
    seconds = parts[0] * 60 + parts[1];
  } else {
    seconds = (parts[0] * 60 + parts[1]) * 60 + parts[2];
  }
  if (seconds <= 0) fail();
  return (seconds + 59) / 60;
}

std::string run_id(const train::TrainConfig& c) {
  const data::DatasetName n = data::parse_dataset_name(c.env_name);
  std::string task = n.env.empty() ? c.env_name : n.env;
  if (!n.env.empty() && !n.kind.empty()) task += "-" + n.kind;
  std::string id = c.algorithm;
  id += "-";
  id += task;
  id += "-seed" + std::to_string(c.train_seed) + "-" + train::config_fingerprint(c).substr(0, 8);
  // A directory name: anything but letters, digits, '-', '_' and '.' becomes '_'.
  for (char& ch : id)
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '-' && ch != '_' && ch != '.') ch = '_';
  return id;
}

namespace {
SweepSpec load_sweep_file(const std::string& path);
}

SweepSpec load_sweep(const std::string& path) {
  try {
    return load_sweep_file(path);
  } catch (const YAML::Exception& e) {
    // yaml-cpp's own checks (a conversion it cannot make): still this file's fault.
    throw Error(path + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
}

namespace {
SweepSpec load_sweep_file(const std::string& path) {
  SweepSpec spec;
  spec.path = path;
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot read the sweep file");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  spec.text = buffer.str();
  if (const std::size_t bad = first_invalid_utf8(spec.text); bad != std::string::npos)
    throw Error(path + ": not UTF-8 text (an invalid byte at offset " + std::to_string(bad) + ")");
  YAML::Node root;
  try {
    root = YAML::Load(spec.text);
  } catch (const YAML::Exception& e) {
    throw Error(path + ":" + std::to_string(e.mark.line + 1) + ":" + std::to_string(e.mark.column + 1) +
                ": not valid YAML: " + e.msg);
  }
  if (!root.IsMap()) throw Error(path + ": a sweep file is a mapping (name, preset, config, base, grid, runs, resources)");
  const fs::path folder = fs::absolute(fs::path(path)).parent_path();
  refuse_repeated_keys(root, path, "");

  std::string preset, config;
  Entry base;
  std::vector<GridAxis> grid;
  std::vector<Entry> runs;
  bool has_grid = false, has_runs = false;
  spec.name = file_stem(path);
  for (const auto& kv : root) {
    const std::string key = key_text(kv.first, path);
    const std::string at = where(path, kv.second);
    if (key == "name") {
      spec.name = scalar_text(kv.second, at, key);
      if (spec.name.empty() || spec.name.find('/') != std::string::npos || spec.name == "." || spec.name == ".." ||
          std::any_of(spec.name.begin(), spec.name.end(), [](unsigned char c) { return c < 0x20 || c == 0x7f; }))
        throw Error(at + ": name '" + printable(spec.name) +
                    "' must be a non-empty folder name without '/' or control characters");
    } else if (key == "preset") {
      preset = scalar_text(kv.second, at, key);
    } else if (key == "config") {
      config = absolute_from(scalar_text(kv.second, at, key), folder);
    } else if (key == "base") {
      base = read_entry(kv.second, path, "base");
      for (const auto& [k, v] : base)
        if (k == "preset" || k == "config")
          throw Error(v.where + ": base: give " + k + " at the top level of the sweep file");
    } else if (key == "grid") {
      has_grid = true;
      grid = read_grid(kv.second, path);
    } else if (key == "runs") {
      has_runs = true;
      if (!kv.second.IsSequence() || kv.second.size() == 0)
        throw Error(at + ": runs: expected a non-empty list of mappings of config keys");
      int i = 0;
      for (const auto& r : kv.second) runs.push_back(read_entry(r, path, "runs entry " + std::to_string(++i)));
    } else if (key == "resources") {
      spec.resources = read_resources(kv.second, path);
    } else {
      const std::vector<std::string> known{"name", "preset", "config", "base", "grid", "runs", "resources"};
      std::string message = at + ": unknown sweep key '" + printable(key) + "'";
      if (const std::string near = nearest(key, known); !near.empty()) message += "; did you mean '" + near + "'?";
      throw Error(message + " (known: " + join(known) + "; config keys go under base:, grid: or runs:)");
    }
  }
  if (!has_grid && !has_runs) throw Error(path + ": no runs: give grid: (a cartesian product) and/or runs: (a list)");
  if (runs.empty()) runs.emplace_back();
  // A grid is a product: a few long lists are millions of runs. Refused before expanding it.
  double cells = static_cast<double>(runs.size());
  for (const GridAxis& axis : grid) cells *= static_cast<double>(axis.values.size());
  if (cells > kMaxCells)
    throw Error(path + ": " + std::to_string(static_cast<long long>(std::min(cells, 1e18))) + " runs (" +
                std::to_string(runs.size()) + " runs entries × the grid's product); a sweep has at most " +
                std::to_string(kMaxCells) + ": split it into several sweep files");

  // Every run entry crossed with every grid combination, the last grid key varying fastest.
  std::vector<Entry> combos{{}};
  for (const GridAxis& axis : grid) {
    std::vector<Entry> next;
    for (const Entry& c : combos)
      for (const Placed& v : axis.values) {
        Entry e = c;
        e.emplace_back(axis.key, v);
        next.push_back(std::move(e));
      }
    combos = std::move(next);
  }
  std::map<std::string, int> index_of_id;
  for (const Entry& r : runs)
    for (const Entry& combo : combos) {
      Entry keys = r;
      for (const auto& kv : combo) {
        for (const auto& [k, v] : r)
          if (k == kv.first)
            throw Error(kv.second.where + ": grid key '" + k + "' is also set by a runs entry at " + v.where);
        keys.push_back(kv);
      }
      Cell cell = resolve_cell(static_cast<int>(spec.cells.size()) + 1, keys, preset, config, base, spec.resources, folder);
      if (const auto it = index_of_id.find(cell.id); it != index_of_id.end()) {
        const Cell& first = spec.cells[static_cast<std::size_t>(it->second)];
        throw Error(path + ": cells " + std::to_string(first.index) + " (" + first.label + ") and " +
                    std::to_string(cell.index) + " (" + cell.label + ") are the same run (id " + cell.id +
                    "): they differ at most in keys that do not change results (num_epochs, dataset, data_dir, "
                    "threads, eval_envs, progress, keep_checkpoints)");
      }
      index_of_id[cell.id] = static_cast<int>(spec.cells.size());
      spec.cells.push_back(std::move(cell));
    }
  return spec;
}

}  // namespace

}  // namespace edac::sweep
