// The hyper-parameters of the offline learners under CORL's key names, declared once: each
// key's field, default, help and range check. `edac train`'s config table is built from this
// table (YAML, overrides, --help, config.yaml and the fingerprint), and every learner reads
// its own config from these settings (registry.h). One struct for all learners, because the
// learners share most keys (batch_size, gamma, the learning rates, ...) under one name each.
#pragma once
#include <limits>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace edac::algo {

struct LearnerSettings {
  int num_critics = 10;
  std::optional<double> eta;  // empty: the learner's default (1 for edac, 0 for sac-n)
  int batch_size = 256;
  double actor_learning_rate = 3e-4;
  double critic_learning_rate = 3e-4;
  double alpha_learning_rate = 3e-4;
  double gamma = 0.99;
  double tau = 5e-3;
  double max_action = 1.0;
  int hidden_dim = 256;
  int num_hidden_layers = 3;  // actor and SAC-N/EDAC critics
  std::string reduction = "min";
  std::string temperature = "learned";  // learned, fixed, learned-with-floor
  double alpha = 1.0;                   // initial (learned) or fixed temperature
  double alpha_min = 0.0;               // floor for learned-with-floor
  std::optional<double> target_entropy;  // default −|A|
  std::string update_order = "official";  // official, corl
  std::string precision = "fp32";         // GEMM inputs: fp32 or bf16 (nn/gemm.h)

  // CQL (CORL's names and MuJoCo defaults).
  int cql_n_actions = 10;
  double cql_temp = 1.0;
  double cql_alpha = 10.0;
  bool cql_importance_sample = true;
  double cql_clip_diff_min = -std::numeric_limits<double>::infinity();
  double cql_clip_diff_max = std::numeric_limits<double>::infinity();
  bool backup_entropy = false;
  bool orthogonal_init = true;
  int q_n_hidden_layers = 3;
};

using SettingField = std::variant<int LearnerSettings::*, long long LearnerSettings::*, double LearnerSettings::*,
                                  bool LearnerSettings::*, std::string LearnerSettings::*,
                                  std::optional<double> LearnerSettings::*>;

// What is wrong with a key's value, e.g. "must be > 0" (shown after "key = value"), or a
// whole message of its own (`shows_value` false: "reduction: unknown reduction ...").
struct SettingProblem {
  std::string key;
  std::string what;
  bool shows_value = true;
};

struct SettingKey {
  const char* name;
  SettingField field;
  const char* help;
  // Empty when the value is valid. Sees all settings, for checks that pair two keys.
  std::optional<SettingProblem> (*check)(const LearnerSettings& settings);
};

// Every learner key, in the order `edac train --help` and config.yaml list them.
const std::vector<SettingKey>& learner_keys();

// Every key's check, for a learner built directly from its config struct (the library API):
// throws edac::Error "<prefix><key> <what is wrong>" for the first bad key. `edac train` runs the
// same checks itself, naming the file, line and flag that set the value.
void check_learner_settings(const LearnerSettings& settings, const std::string& prefix = "");

}  // namespace edac::algo
