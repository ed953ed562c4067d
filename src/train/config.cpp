#include "train/config.h"

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <iomanip>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <variant>

#include "algo/registry.h"
#include "core/error.h"
#include "core/number_text.h"
#include "core/text.h"
#include "train/corl_keys.h"
#include "train/value_parse.h"

namespace edac::train {

namespace {

using Field = std::variant<int TrainConfig::*, long long TrainConfig::*, double TrainConfig::*, bool TrainConfig::*,
                           std::string TrainConfig::*, std::optional<double> TrainConfig::*>;

struct Option {
  const char* name;
  Field field;
  std::string help;
};

// The table: every key a config file or an override may set. The learner's keys sit between
// the run's, in the order config.yaml has always listed them (the fingerprint hashes that order).
Field as_config_field(const algo::SettingField& f) {
  return std::visit([](auto member) -> Field { return member; }, f);
}

const std::vector<Option>& options() {
  static const std::vector<Option> table = [] {
    std::vector<Option> t = {
        {"algorithm", &TrainConfig::algorithm, "Learner: " + join(algo::learner_names())},
        {"env_name", &TrainConfig::env_name, "D4RL task, e.g. hopper-medium-v2 (names the dataset and the eval env)"},
        {"dataset", &TrainConfig::dataset, "Dataset file (D4RL HDF5 or Minari); empty: resolve env_name in data_dir"},
        {"data_dir", &TrainConfig::data_dir, "Where task names are looked up; empty: ~/.d4rl/datasets then ~/.edac/datasets"},
        {"run_dir", &TrainConfig::run_dir, "Run directory; empty: runs/<algorithm>-<task>-seed<train_seed>"},
    };
    for (const auto& k : algo::learner_keys()) t.push_back({k.name, as_config_field(k.field), k.help});
    const std::vector<Option> run_keys = {
      {"normalize", &TrainConfig::normalize, "Normalise observations by the dataset's mean and std"},
      {"normalize_reward", &TrainConfig::normalize_reward, "Scale rewards by 1000 / (max - min return of CORL's 1000-row segments)"},
      {"reward_scale", &TrainConfig::reward_scale, "Reward multiplier, with normalize_reward (as CORL)"},
      {"reward_bias", &TrainConfig::reward_bias, "Reward offset after reward_scale, with normalize_reward (as CORL)"},
      {"buffer_size", &TrainConfig::buffer_size, "Replay capacity; 0: the dataset's size; a larger dataset is an error"},
      {"num_epochs", &TrainConfig::num_epochs, "Epochs"},
      {"num_updates_on_epoch", &TrainConfig::num_updates_on_epoch, "Gradient updates per epoch"},
      {"eval_every", &TrainConfig::eval_every, "Evaluate every k epochs (and after the last)"},
      {"eval_episodes", &TrainConfig::eval_episodes, "Episodes per evaluation (deterministic actions)"},
      {"train_seed", &TrainConfig::train_seed, "Seed of initialisation, sampling and policy noise"},
      {"eval_seed", &TrainConfig::eval_seed, "Seed of the evaluation episodes (the same each evaluation)"},
      {"threads", &TrainConfig::threads, "Threads; 0: all cores (results do not depend on it)"},
      {"eval_envs", &TrainConfig::eval_envs, "Parallel env copies for evaluation; 0: the thread count"},
      {"checkpoint_every", &TrainConfig::checkpoint_every, "Checkpoint every k epochs (and on SIGINT/SIGTERM)"},
      {"keep_checkpoints", &TrainConfig::keep_checkpoints, "Checkpoints kept, newest first, besides the best"},
      {"progress", &TrainConfig::progress, "Progress display: auto, bar, lines or none"},
    };
    t.insert(t.end(), run_keys.begin(), run_keys.end());
    return t;
  }();
  return table;
}

OptionType type_of(const Field& f) {
  switch (f.index()) {
    case 0:
    case 1: return OptionType::integer;
    case 2: return OptionType::real;
    case 3: return OptionType::boolean;
    case 4: return OptionType::text;
    default: return OptionType::optional_real;
  }
}

std::string value_text(const TrainConfig& c, const Field& f) {
  return std::visit(
      [&](auto member) -> std::string {
        const auto& v = c.*member;
        using V = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<V, int> || std::is_same_v<V, long long>) return std::to_string(v);
        else if constexpr (std::is_same_v<V, double>) return format_real(v);
        else if constexpr (std::is_same_v<V, bool>) return v ? "true" : "false";
        else if constexpr (std::is_same_v<V, std::string>) return v;
        else return v ? format_real(*v) : std::string();
      },
      f);
}

// Sets one field from text; `where` names the source for errors.
void set_field(TrainConfig& c, const Option& o, const std::string& text, bool is_null, const std::string& where) {
  const std::string name = o.name;
  auto fail = [&](const std::string& expected) {
    throw Error(where + ": " + name + ": expected " + expected + ", got '" + printable(text) + "'");
  };
  std::visit(
      [&](auto member) {
        auto& v = c.*member;
        using V = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<V, std::string>) {
          v = is_null ? std::string() : text;
        } else if constexpr (std::is_same_v<V, std::optional<double>>) {
          if (is_null || text.empty()) {
            v.reset();
            return;
          }
          double d = 0;
          if (!parse_real(text, d)) fail("a number or empty");
          v = d;
        } else {
          if (is_null) throw Error(where + ": " + name + ": a value is required (got null)");
          if constexpr (std::is_same_v<V, bool>) {
            if (!parse_bool(text, v)) fail("true or false");
          } else if constexpr (std::is_same_v<V, double>) {
            if (!parse_real(text, v)) fail("a number");
          } else {
            long long i = 0;
            if (!parse_integer(text, i)) fail("an integer");
            if constexpr (std::is_same_v<V, int>) {
              if (i < -2147483647LL || i > 2147483647LL) fail("an integer that fits in 32 bits");
              v = static_cast<int>(i);
            } else {
              v = i;
            }
          }
        }
      },
      o.field);
}

std::vector<std::string> all_key_names() {
  std::vector<std::string> names;
  for (const auto& o : options()) names.push_back(o.name);
  for (const auto& [k, v] : aliases()) names.push_back(k);
  for (const auto& [k, v] : ignored()) names.push_back(k);
  for (const auto& f : fixed_keys()) names.push_back(f.name);
  names.push_back("max_timesteps");
  names.push_back("eval_freq");
  names.push_back("use_automatic_entropy_tuning");
  names.push_back("max_traj_len");
  names.push_back("cql_target_action_gap");
  return names;
}

void apply_key(TrainConfig& c, std::string key, const std::string& text, bool is_null, const std::string& where,
               std::vector<std::string>& notes, StepCounts& steps, ConfigOrigins* origins) {
  std::replace(key.begin(), key.end(), '-', '_');
  if (auto a = aliases().find(key); a != aliases().end()) key = a->second;
  for (const auto& o : options()) {
    if (key != o.name) continue;
    set_field(c, o, text, is_null, where);
    if (origins) (*origins)[key] = where;
    // A later num_epochs / eval_every replaces an earlier max_timesteps / eval_freq.
    if (key == "num_epochs") steps.max_timesteps.reset();
    if (key == "eval_every") steps.eval_freq.reset();
    return;
  }
  if (auto i = ignored().find(key); i != ignored().end()) {
    notes.push_back(where + ": '" + key + "' accepted and not used (" + i->second + ")");
    return;
  }
  for (const auto& f : fixed_keys()) {
    if (key != f.name) continue;
    const std::string required = f.required;
    bool ok = false;
    if (required.empty()) {
      ok = is_null || text.empty() || lower(text) == "none";
    } else if (required == "true" || required == "false") {
      bool b = false;
      ok = parse_bool(text, b) && b == (required == "true");
    } else {
      double d = 0, r = 0;
      ok = parse_real(text, d) && parse_real(required, r) && d == r;
    }
    if (!ok)
      throw Error(where + ": " + key + ": only " + (required.empty() ? "an empty value" : required) +
                  " is supported (" + f.why + "); got '" + printable(text) + "'");
    return;
  }
  if (key == "use_automatic_entropy_tuning") {
    bool b = true;
    if (!parse_bool(text, b)) throw Error(where + ": " + key + ": expected true or false, got '" + printable(text) + "'");
    c.temperature = b ? "learned" : "fixed";
    if (origins) (*origins)["temperature"] = where;
    return;
  }
  if (key == "max_timesteps" || key == "eval_freq" || key == "max_traj_len") {
    long long v = 0;
    if (is_null || !parse_integer(text, v) || v < 1)
      throw Error(where + ": " + key + ": expected a positive integer, got '" + printable(text) + "'");
    if (key == "max_timesteps") steps.max_timesteps = {v, where};
    else if (key == "eval_freq") steps.eval_freq = {v, where};
    else if (v != 1000) throw Error(where + ": max_traj_len: only 1000 (the envs' episode length) is supported");
    return;
  }
  if (key == "cql_target_action_gap") {
    notes.push_back(where + ": 'cql_target_action_gap' accepted and not used (only the Lagrangian variant reads it)");
    return;
  }
  const std::string near = nearest(key, all_key_names());
  throw Error(where + ": unknown key '" + printable(key) + "'" + (near.empty() ? "" : "; did you mean '" + near + "'?") +
              " (edac train --help lists every key)");
}

std::string at(const std::string& source, const YAML::Mark& mark) {
  return source + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
}

}  // namespace

void resolve_step_counts(TrainConfig& c, const StepCounts& steps, ConfigOrigins* origins) {
  const long long per_epoch = c.num_updates_on_epoch;
  if (per_epoch < 1) return;  // validate() reports it
  auto epochs = [&](const char* key, const StepCounts::Count& count) {
    const auto [updates, where] = count;
    if (updates % per_epoch != 0)
      throw Error(where + ": " + key + " (" + std::to_string(updates) + ") must be a multiple of num_updates_on_epoch (" +
                  std::to_string(per_epoch) + ")");
    if (updates / per_epoch > 1000000000)
      throw Error(where + ": " + key + " (" + std::to_string(updates) + ") is more than 1e9 epochs of " +
                  std::to_string(per_epoch) + " updates");
    return static_cast<int>(updates / per_epoch);
  };
  if (steps.max_timesteps) {
    c.num_epochs = epochs("max_timesteps", *steps.max_timesteps);
    if (origins) (*origins)["num_epochs"] = steps.max_timesteps->second;
  }
  if (steps.eval_freq) {
    c.eval_every = epochs("eval_freq", *steps.eval_freq);
    if (origins) (*origins)["eval_every"] = steps.eval_freq->second;
  }
}

std::string type_name(OptionType type) {
  switch (type) {
    case OptionType::integer: return "int";
    case OptionType::real: return "float";
    case OptionType::boolean: return "bool";
    case OptionType::text: return "string";
    case OptionType::optional_real: return "float?";
  }
  return "?";
}

std::vector<OptionInfo> train_options() {
  const TrainConfig defaults;
  std::vector<OptionInfo> out;
  for (const auto& o : options()) out.push_back({o.name, type_of(o.field), value_text(defaults, o.field), o.help});
  return out;
}

void apply_yaml(TrainConfig& config, const std::string& text, const std::string& source,
                std::vector<std::string>& notes, ConfigOrigins* origins, StepCounts* pending) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::DeepRecursion& e) {
    // yaml-cpp's own guard against a stack overflow says only "bad file".
    throw Error(at(source, e.mark) + ": malformed YAML: nested " + std::to_string(e.depth()) +
                " levels deep (a config is a flat mapping of key: value)");
  } catch (const YAML::Exception& e) {
    throw Error(at(source, e.mark) + ": malformed YAML: " + e.msg);
  }
  if (root.IsNull()) return;  // an empty file changes nothing
  if (!root.IsMap()) throw Error(at(source, root.Mark()) + ": a config file must be a mapping of key: value");
  StepCounts own;
  StepCounts& steps = pending ? *pending : own;
  // By the key each name sets: `seed` and `train_seed`, or `env` and `env-name`, in one file are
  // one key given twice, whichever spelling each uses.
  std::map<std::string, std::pair<std::string, YAML::Mark>> seen;
  bool sets_algorithm = false;
  std::optional<std::pair<std::string, std::string>> corl_name;  // CORL's `name:` (its value, where)
  for (const auto& item : root) {
    const YAML::Node& key = item.first;
    const YAML::Node& value = item.second;
    if (!key.IsScalar()) throw Error(at(source, key.Mark()) + ": keys must be plain names");
    const std::string name = key.Scalar();
    std::string canonical = name;
    std::replace(canonical.begin(), canonical.end(), '-', '_');
    if (auto a = aliases().find(canonical); a != aliases().end()) canonical = a->second;
    if (const auto [it, fresh] = seen.emplace(canonical, std::pair{name, key.Mark()}); !fresh) {
      const std::string first = it->second.first;
      const std::string first_at = at(source, it->second.second);
      throw Error(at(source, key.Mark()) + ": key '" + printable(name) + "' appears twice" +
                  (first == name ? " (first at " + first_at + ")"
                                 : ": '" + printable(first) + "' at " + first_at + " sets " + canonical + " too"));
    }
    if (!value.IsScalar() && !value.IsNull())
      throw Error(at(source, value.Mark()) + ": " + printable(name) + ": expected a single value, not a list or mapping");
    if (canonical == "algorithm") sets_algorithm = true;
    // CORL's files name their algorithm only in `name` (a wandb run name): "SAC-N", "EDAC", "CQL", "BC".
    if (canonical == "name" && value.IsScalar()) {
      const auto names = algo::learner_names();
      if (std::find(names.begin(), names.end(), lower(value.Scalar())) != names.end()) {
        corl_name = {lower(value.Scalar()), at(source, value.Mark())};
        continue;
      }
    }
    apply_key(config, name, value.IsNull() ? std::string() : value.Scalar(), value.IsNull(), at(source, value.Mark()),
              notes, steps, origins);
  }
  if (corl_name) {
    const auto& [algorithm, where] = *corl_name;
    if (sets_algorithm) {
      notes.push_back(where + ": 'name' accepted and not used (wandb; the file's algorithm key chooses the learner)");
    } else {
      // Without this, a CORL SAC-N file (no algorithm, no eta) would train edac's default, EDAC with eta 1.
      config.algorithm = algorithm;
      if (origins) (*origins)["algorithm"] = where;
      notes.push_back(where + ": training " + algorithm + ", as CORL's 'name' says (the file has no algorithm key)" +
                      (algorithm == "sac-n" || algorithm == "edac"
                           ? "; CORL's update order is update_order: corl, edac's default is the official code's"
                           : ""));
      std::set<std::string> keys;
      for (const auto& [key, first] : seen) keys.insert(key);
      apply_corl_script_defaults(config, algorithm, keys, where, notes, origins);
    }
  }
  if (!pending) resolve_step_counts(config, steps, origins);
}

void apply_yaml_file(TrainConfig& config, const std::string& path, std::vector<std::string>& notes,
                     ConfigOrigins* origins, StepCounts* pending) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read config file '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  apply_yaml(config, text.str(), path, notes, origins, pending);
}

void apply_override(TrainConfig& config, const std::string& key, const std::string& value,
                    std::vector<std::string>& notes, ConfigOrigins* origins, StepCounts* pending) {
  StepCounts own;
  StepCounts& steps = pending ? *pending : own;
  apply_key(config, key, value, false, "--" + key, notes, steps, origins);
  if (!pending) resolve_step_counts(config, steps, origins);
}

std::vector<std::pair<std::string, std::string>> parse_override_args(const std::vector<std::string>& args) {
  std::vector<std::pair<std::string, std::string>> out;
  auto canonical = [](std::string key) {
    std::replace(key.begin(), key.end(), '-', '_');
    if (auto a = aliases().find(key); a != aliases().end()) key = a->second;
    return key;
  };
  auto is_boolean = [&](const std::string& key) {
    const std::string k = canonical(key);
    for (const auto& o : options())
      if (k == o.name) return type_of(o.field) == OptionType::boolean;
    return k == "use_automatic_entropy_tuning";
  };
  auto is_known = [&](const std::string& key) {
    const auto names = all_key_names();
    return std::find(names.begin(), names.end(), canonical(key)) != names.end();
  };
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a.rfind("--", 0) != 0 || a.size() == 2)
      throw Error("unexpected argument '" + a + "'; options are --key value or --key=value");
    const std::string body = a.substr(2);
    const bool has_value = i + 1 < args.size() && args[i + 1].rfind("--", 0) != 0;
    if (const auto eq = body.find('='); eq != std::string::npos) {
      out.emplace_back(body.substr(0, eq), body.substr(eq + 1));
    } else if (is_boolean(body)) {
      // A bare boolean flag means true; a following value (true/false/...) is taken.
      out.emplace_back(body, has_value ? args[++i] : "true");
    } else if (has_value) {
      out.emplace_back(body, args[++i]);  // the value may be a negative number
    } else if (!is_known(body)) {
      out.emplace_back(body, "");  // apply_override reports the unknown key with a suggestion
    } else {
      throw Error("--" + body + ": missing value");
    }
  }
  return out;
}

void resolve_defaults(TrainConfig& c) {
  const algo::LearnerEntry& learner = algo::find_learner(c.algorithm);
  if (learner.resolve_defaults) learner.resolve_defaults(c);
  // A learner that does not read eta gets 0, as config.yaml has always written it (an empty
  // value would change the fingerprint of every existing cql and bc run).
  if (!c.eta) c.eta = 0.0;
}

void validate(const TrainConfig& c, const ConfigOrigins& origins) {
  // "<where it was set>: <key> = <value> <what is wrong>"; a key nobody set is at its default.
  auto where = [&](const std::string& key) {
    const auto o = origins.find(key);
    return o != origins.end() ? o->second : std::string("config");
  };
  auto check = [&](bool ok, const std::string& key, const std::string& what) {
    if (ok) return;
    std::string shown;
    for (const auto& o : options()) {
      if (key != o.name) continue;
      shown = printable(value_text(c, o.field));
      if (type_of(o.field) == OptionType::text) shown = "'" + shown + "'";
      if (type_of(o.field) == OptionType::optional_real && shown.empty()) shown = "empty";
    }
    if (!origins.count(key)) shown += " (the default)";
    throw Error(where(key) + ": " + key + " = " + shown + " " + what);
  };
  // Text goes into config.yaml, the checkpoints' JSON header and summary.json: a value those
  // cannot hold as it is would stop the run at its first checkpoint, or change on --resume.
  for (const auto& o : options())
    if (type_of(o.field) == OptionType::text) {
      const std::string problem = unrepresentable_text(value_text(c, o.field));
      check(problem.empty(), o.name, "has " + problem + ", which the run's files cannot record (rename it)");
    }
  const std::vector<std::string> learners = algo::learner_names();
  check(std::find(learners.begin(), learners.end(), c.algorithm) != learners.end(), "algorithm",
        "must be " + join(std::vector<std::string>(learners.begin(), learners.end() - 1)) + " or " + learners.back());
  check(!c.env_name.empty(), "env_name", "must name a task, e.g. halfcheetah-medium-v2");
  // The learner keys' own checks, then the learner's.
  auto report = [&](const std::optional<algo::SettingProblem>& problem) {
    if (!problem) return;
    if (!problem->shows_value) throw Error(where(problem->key) + ": " + problem->what);
    check(false, problem->key, problem->what);
  };
  for (const auto& key : algo::learner_keys()) report(key.check(c));
  const algo::LearnerEntry& learner = algo::find_learner(c.algorithm);
  if (learner.validate) {
    // The learner checks its settings as it will run them, with its defaults filled in.
    algo::LearnerSettings resolved = c;
    if (learner.resolve_defaults) learner.resolve_defaults(resolved);
    report(learner.validate(resolved));
  }
  check(std::isfinite(c.reward_scale), "reward_scale", "must be finite");
  check(std::isfinite(c.reward_bias), "reward_bias", "must be finite");
  check(c.buffer_size >= 0, "buffer_size", "must be ≥ 0");
  check(c.num_epochs >= 1, "num_epochs", "must be at least 1");
  check(c.num_updates_on_epoch >= 1, "num_updates_on_epoch", "must be at least 1");
  check(c.eval_every >= 1, "eval_every", "must be at least 1");
  check(c.eval_episodes >= 0 && c.eval_episodes <= 100000, "eval_episodes", "must be in [0, 100000]");
  check(c.train_seed >= 0, "train_seed", "must be ≥ 0");
  check(c.eval_seed >= 0, "eval_seed", "must be ≥ 0");
  check(c.threads >= 0 && c.threads <= 1024, "threads", "must be in [0, 1024]");
  check(c.eval_envs >= 0 && c.eval_envs <= 1024, "eval_envs", "must be in [0, 1024]");
  check(c.checkpoint_every >= 1, "checkpoint_every", "must be at least 1");
  check(c.keep_checkpoints >= 1, "keep_checkpoints", "must be at least 1");
  check(c.progress == "auto" || c.progress == "bar" || c.progress == "lines" || c.progress == "none", "progress",
        "must be auto, bar, lines or none");
}

std::map<std::string, std::string> config_value_texts(const std::string& yaml_text) {
  std::map<std::string, std::string> values;
  for (const auto& entry : YAML::Load(yaml_text))
    if (entry.second.IsScalar()) values[entry.first.as<std::string>()] = entry.second.Scalar();
    else if (entry.second.IsNull()) values[entry.first.as<std::string>()] = "null";
  return values;
}

std::string to_yaml(const TrainConfig& c, bool only_keys_read) {
  std::ostringstream os;
  os << "# edac train: the resolved config of this run (edac train --config this_file runs it again)\n";
  std::set<std::string> unread;
  if (only_keys_read) {
    const std::vector<std::string>& read = algo::find_learner(c.algorithm).keys;
    for (const auto& key : algo::learner_keys())
      if (std::find(read.begin(), read.end(), key.name) == read.end()) unread.insert(key.name);
    if (!unread.empty()) os << "# (learner keys " << c.algorithm << " does not read are left out)\n";
  }
  for (const auto& o : options()) {
    if (unread.count(o.name)) continue;
    const std::string v = value_text(c, o.field);
    const OptionType t = type_of(o.field);
    if (t == OptionType::text) {
      // Quoted, with YAML's double-quote escapes, so any path survives.
      std::string q = "\"";
      for (char ch : v) {
        if (ch == '"' || ch == '\\') q += '\\';
        q += ch;
      }
      os << o.name << ": " << q << "\"\n";
    } else if (t == OptionType::optional_real && v.empty()) {
      os << o.name << ": null\n";
    } else {
      os << o.name << ": " << v << "\n";
    }
  }
  return os.str();
}

namespace {
// Keys that do not change results: how fast, where, how long (num_epochs extends a run) and
// which copy of the dataset (the dataset's own fingerprint covers its contents).
bool changes_results(const std::string& name) {
  return name != "threads" && name != "eval_envs" && name != "progress" && name != "run_dir" && name != "num_epochs" &&
         name != "dataset" && name != "data_dir" && name != "keep_checkpoints";
}
}  // namespace

bool may_change_on_resume(const std::string& name) { return !changes_results(name) && name != "run_dir"; }

// The keys the fingerprint hashed when this rule was made (2026-12-21), always. A key added since enters the
// fingerprint only when its value is not its default, so that adding a key (which every run
// made before leaves at its default) changes no existing run's fingerprint, sweep run id or
// directory: a sweep file re-run after an upgrade finds its runs. Never add to this list.
const std::set<std::string>& keys_always_fingerprinted() {
  static const std::set<std::string> keys = {
      "algorithm", "env_name", "num_critics", "eta", "batch_size", "actor_learning_rate", "critic_learning_rate",
      "alpha_learning_rate", "gamma", "tau", "max_action", "hidden_dim", "num_hidden_layers", "reduction",
      "temperature", "alpha", "alpha_min", "target_entropy", "update_order", "precision", "cql_n_actions", "cql_temp",
      "cql_alpha", "cql_importance_sample", "cql_clip_diff_min", "cql_clip_diff_max", "backup_entropy",
      "orthogonal_init", "q_n_hidden_layers", "normalize", "normalize_reward", "reward_scale", "reward_bias",
      "buffer_size", "num_updates_on_epoch", "eval_every", "eval_episodes", "train_seed", "eval_seed",
      "checkpoint_every"};
  return keys;
}

std::string config_fingerprint(const TrainConfig& c) {
  // FNV-1a over the keys that change results, in the table's order.
  std::optional<TrainConfig> defaults;  // the learner's defaults, made when a newer key needs them
  auto default_text = [&](const Field& field) {
    if (!defaults) {
      defaults.emplace();
      defaults->algorithm = c.algorithm;
      defaults->env_name = c.env_name;
      try {
        resolve_defaults(*defaults);
      } catch (const Error&) {  // an unknown algorithm: validate() reports it; the plain defaults do here
      }
    }
    return value_text(*defaults, field);
  };
  std::uint64_t h = 1469598103934665603ULL;
  for (const auto& o : options()) {
    const std::string name = o.name;
    if (!changes_results(name)) continue;
    const std::string value = value_text(c, o.field);
    if (!keys_always_fingerprinted().count(name) && value == default_text(o.field)) continue;
    for (char ch : name + "=" + value + ";") h = (h ^ static_cast<unsigned char>(ch)) * 1099511628211ULL;
  }
  std::ostringstream os;
  os << std::hex << std::setw(16) << std::setfill('0') << h;
  return os.str();
}

std::vector<std::string> config_differences(const TrainConfig& a, const TrainConfig& b) {
  std::vector<std::string> out;
  for (const auto& o : options()) {
    if (!changes_results(o.name)) continue;
    const std::string va = value_text(a, o.field), vb = value_text(b, o.field);
    if (va != vb) out.push_back(std::string(o.name) + " " + (va.empty() ? "empty" : va) + " vs " + (vb.empty() ? "empty" : vb));
  }
  return out;
}

std::string options_help() {
  std::ostringstream os;
  os << "Config keys (YAML, or --key value / --key=value; dashes may replace underscores):\n";
  for (const auto& o : train_options()) {
    const std::string shown = "[" + (o.default_text.empty() ? std::string("none") : o.default_text) + "] ";
    os << "  " << std::left << std::setw(24) << o.name << std::setw(8) << type_name(o.type) << std::setw(24) << shown
       << o.help << "\n";
  }
  os << "CORL names accepted as aliases: ";
  bool first = true;
  for (const auto& [k, v] : aliases()) {
    os << (first ? "" : ", ") << k << " = " << v;
    first = false;
  }
  os << "; max_timesteps and eval_freq (in updates) set num_epochs and eval_every.\n"
        "Accepted and not used: project, group, name, entity, checkpoints_path, device, deterministic_torch, log_every.\n";
  return os.str();
}

}  // namespace edac::train
