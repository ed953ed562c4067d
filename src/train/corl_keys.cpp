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

}  // namespace edac::train
