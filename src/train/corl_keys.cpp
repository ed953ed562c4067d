#include "train/corl_keys.h"

namespace edac::train {

const std::map<std::string, std::string>& aliases() {
  static const std::map<std::string, std::string> table = {
      {"env", "env_name"},           {"seed", "train_seed"},     {"discount", "gamma"},
      {"soft_target_update_rate", "tau"}, {"policy_lr", "actor_learning_rate"},
      {"qf_lr", "critic_learning_rate"}, {"n_episodes", "eval_episodes"}, {"qf_n_hidden_layers", "q_n_hidden_layers"},
  };
  return table;
}

const std::map<std::string, std::string>& ignored() {
  static const std::map<std::string, std::string> table = {
      {"project", "wandb"}, {"group", "wandb"}, {"name", "wandb"}, {"entity", "wandb"}, {"wandb", "wandb"},
      {"checkpoints_path", "edac writes checkpoints into run_dir"}, {"device", "edac runs on the CPU"},
      {"deterministic_torch", "edac is always deterministic"}, {"log_every", "edac logs every epoch"},
  };
  return table;
}

const std::vector<FixedKey>& fixed_keys() {
  static const std::vector<FixedKey> table = {
      {"alpha_multiplier", "1", "the temperature is exp(log alpha)"},
      {"target_update_period", "1", "targets are updated after every step"},
      {"policy_log_std_multiplier", "1", "the actor's log-std has no learnable scale"},
      {"cql_lagrange", "false", "the Lagrangian CQL variant is not implemented"},
      {"cql_max_target_backup", "false", "the max-backup target is not implemented"},
      {"bc_steps", "0", "CQL's behaviour-cloning warm-up is not implemented"},
      {"frac", "1", "filtered (top-fraction) BC is not implemented"},
      {"load_model", "", "use --resume RUN_DIR"},
  };
  return table;
}

void apply_corl_script_defaults(TrainConfig& config, const std::string& algorithm, const std::set<std::string>& keys_in_file,
                                const std::string& where, std::vector<std::string>& notes, ConfigOrigins* origins) {
  auto set = [&](const char* key, auto field, auto value, const std::string& why) {
    if (keys_in_file.count(key)) return;
    config.*field = value;
    if (origins) (*origins)[key] = where;
    notes.push_back(where + ": " + key + " set as CORL's " + algorithm + " script runs (" + why + ")");
  };
  if (algorithm == "cql") {
    if (config.normalize_reward) {  // the only place cql.py uses them
      set("reward_scale", &TrainConfig::reward_scale, 5.0, "its default, applied with normalize_reward");
      set("reward_bias", &TrainConfig::reward_bias, -1.0, "its default, applied with normalize_reward");
    }
    if (keys_in_file.count("actor_learning_rate"))
      set("alpha_learning_rate", &TrainConfig::alpha_learning_rate, config.actor_learning_rate, "policy_lr also sets it");
  }
  if ((algorithm == "cql" || algorithm == "bc") && keys_in_file.count("train_seed"))
    set("eval_seed", &TrainConfig::eval_seed, config.train_seed, "seed also seeds its evaluation");
}

}  // namespace edac::train
