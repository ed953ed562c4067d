// The configuration of one training run: one plain struct with defaults (CORL's key names),
// filled from an embedded preset, a YAML file and command-line overrides, in that order, then
// validated before anything runs. The same table of options drives YAML parsing, overrides,
// `edac train --help` and the resolved config.yaml written into every run directory.
#pragma once
#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "algo/learner_settings.h"

namespace edac::train {

// The learner's keys come from algo::LearnerSettings (declared with their checks in
// algo/learner_settings.cpp); the run's own keys are here.
struct TrainConfig : algo::LearnerSettings {
  // What to train on.
  std::string algorithm = "edac";  // a registered learner (algo/registry.h)
  std::string env_name = "halfcheetah-medium-v2";  // the D4RL task; its env is evaluated
  std::string dataset;   // a D4RL/Minari file; empty: env_name resolved in data_dir
  std::string data_dir;  // empty: ~/.d4rl/datasets, then ~/.edac/datasets
  std::string run_dir;   // empty: runs/<algorithm>-<task>-seed<train_seed>

  // Data.
  bool normalize = false;         // observations to zero mean, unit std (CQL and BC in CORL)
  bool normalize_reward = false;  // rewards × 1000 / (max − min segment return), as CORL
  double reward_scale = 1.0;      // with normalize_reward, then r · scale + bias (CORL)
  double reward_bias = 0.0;
  long long buffer_size = 0;      // 0: the dataset's size; else an error if the dataset is larger (CORL)

  // Schedule and evaluation.
  int num_epochs = 3000;
  int num_updates_on_epoch = 1000;
  int eval_every = 5;  // epochs; the last epoch is always evaluated
  int eval_episodes = 10;
  long long train_seed = 10;
  long long eval_seed = 42;

  // Run.
  int threads = 0;    // 0: all cores
  int eval_envs = 0;  // parallel env copies for evaluation; 0: the thread count
  int checkpoint_every = 5;  // epochs
  int keep_checkpoints = 2;  // the newest k, plus the best
  std::string progress = "auto";  // auto, bar, lines, none
};

enum class OptionType { integer, real, boolean, text, optional_real };

struct OptionInfo {
  std::string name;
  OptionType type;
  std::string default_text;
  std::string help;
};

// Every option, in the order --help and config.yaml list them.
std::vector<OptionInfo> train_options();
std::string type_name(OptionType type);

// Where each key got its value ("my.yaml:3:14", "--eta", "preset edac/hopper-medium:4:14"),
// so that validate() points at the line or flag to fix. Keys left at their defaults are absent.
using ConfigOrigins = std::map<std::string, std::string>;

// CORL's step-count keys, max_timesteps and eval_freq (in updates), with where each was set.
// They mean num_epochs and eval_every in epochs of the final num_updates_on_epoch, whichever
// source sets that, so a config built from several sources (preset, file, overrides, a sweep's
// cells) collects them here and resolves them once, after the last source. A later num_epochs
// or eval_every replaces an earlier max_timesteps or eval_freq, as a later key replaces any other.
struct StepCounts {
  using Count = std::pair<long long, std::string>;  // updates, where set
  std::optional<Count> max_timesteps, eval_freq;
};
void resolve_step_counts(TrainConfig& config, const StepCounts& steps, ConfigOrigins* origins = nullptr);

// Applies `text` (YAML) to `config`; `source` names it in errors ("configs/x.yaml",
// "preset edac/hopper-medium"). Errors carry the line and column. `notes` collects messages
// about accepted-but-unused keys; `origins`, if given, records where each key was set.
// Step counts go to `pending` when given (resolved by the caller), else resolve at once.
void apply_yaml(TrainConfig& config, const std::string& text, const std::string& source,
                std::vector<std::string>& notes, ConfigOrigins* origins = nullptr, StepCounts* pending = nullptr);
void apply_yaml_file(TrainConfig& config, const std::string& path, std::vector<std::string>& notes,
                     ConfigOrigins* origins = nullptr, StepCounts* pending = nullptr);

// One override: key (config name; dashes read as underscores) and its value text.
void apply_override(TrainConfig& config, const std::string& key, const std::string& value,
                    std::vector<std::string>& notes, ConfigOrigins* origins = nullptr,
                    StepCounts* pending = nullptr);

// Splits `--key value` / `--key=value` arguments into (key, value) pairs; a boolean key with no
// value means true. Throws edac::Error naming a malformed argument.
std::vector<std::pair<std::string, std::string>> parse_override_args(const std::vector<std::string>& args);

// Fills what depends on other keys (the learner's defaults, e.g. eta from the algorithm). Called before a run starts, so
// config.yaml holds the values used.
void resolve_defaults(TrainConfig& config);

// Ranges and combinations; throws edac::Error naming the key, its value and, from `origins`,
// where it was set ("my.yaml:2:14: num_critics = 0 must be in [1, 10000]").
void validate(const TrainConfig& config, const ConfigOrigins& origins = {});

// The resolved config as YAML that `edac train --config` accepts unchanged. With
// `only_keys_read`, the learner keys its algorithm does not read are left out (what
// --print-config shows; a run's config.yaml keeps every key, as its fingerprint does).
std::string to_yaml(const TrainConfig& config, bool only_keys_read = false);

// Each key of a config.yaml text and its value as that text spells it (null as "null"): the
// values reports group runs by and `edac sweep --only` matches. Throws YAML::Exception on bad text.
std::map<std::string, std::string> config_value_texts(const std::string& yaml_text);

// Whether `--resume` may change key `name` (a canonical key name): exactly the keys the
// fingerprint leaves out (threads, eval_envs, progress, keep_checkpoints, num_epochs to extend a
// run, dataset and data_dir for the same data moved), but run_dir, which is the run's own.
bool may_change_on_resume(const std::string& name);

// A fingerprint of everything that changes results (not threads, progress or run_dir).
std::string config_fingerprint(const TrainConfig& config);
// The keys that change results and differ, as "eta 1.0 vs 2.0" (a's value first).
std::vector<std::string> config_differences(const TrainConfig& a, const TrainConfig& b);

// `edac train --help`'s list of options.
std::string options_help();

// Presets compiled into the binary from configs/<algorithm>/<task>.yaml.
std::vector<std::string> preset_names();
// Throws edac::Error (listing close names) for an unknown preset.
std::string preset_text(const std::string& name);

}  // namespace edac::train
