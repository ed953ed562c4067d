// edac dataset info / validate: D4RL-format (and Minari) datasets.
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "cli/command.h"
#include "data/d4rl.h"
#include "data/dataset.h"
#include "data/transitions.h"
#include "env/environment.h"

namespace edac::cli {
namespace {

struct DatasetArgs {
  std::string file;
  std::string env;
  bool json = false;
};

// Loads and validates a dataset, against the named env or the one the file says it is for.
data::D4rlDataset load_checked(const DatasetArgs& o, std::optional<env::EnvSpec>& spec) {
  data::D4rlDataset ds = data::read_dataset(o.file);
  const std::string env_name = !o.env.empty() ? o.env : ds.env;
  std::optional<data::ExpectedDims> expected;
  if (!env_name.empty()) {
    spec = env::env_spec(env_name);
    expected = data::ExpectedDims{spec->obs_dim, spec->act_dim, spec->nq, spec->nv};
  }
  data::validate(ds, expected);
  return ds;
}

int run_dataset_validate(const DatasetArgs& o) {
  std::optional<env::EnvSpec> spec;
  const auto ds = load_checked(o, spec);
  std::printf("%s: valid D4RL dataset, %lld rows, obs %d, act %d%s\n", o.file.c_str(),
              static_cast<long long>(ds.rows), ds.obs_dim, ds.act_dim,
              spec ? (", checked against " + spec->name).c_str() : " (no env known: dimensions not checked)");
  return 0;
}

int run_dataset_info(const DatasetArgs& o) {
  std::optional<env::EnvSpec> spec;
  const auto ds = load_checked(o, spec);
  const bool minari = data::from_minari(ds);
  const auto transitions = data::training_transitions(ds);
  const auto episodes = data::split_episodes(ds);
  const auto stats = data::return_stats(episodes);
  long long terminals = 0, timeouts = 0;
  for (auto t : ds.terminals) terminals += t;
  for (auto t : ds.timeouts) timeouts += t;
  const bool partial = !episodes.empty() && episodes.back().partial;
  const double normalized = spec ? env::normalized_score(*spec, stats.mean) : 0.0;
  nlohmann::json arrays = nlohmann::json::object();
  for (const auto& a : ds.arrays) arrays[a.key] = {{"shape", a.shape}, {"dtype", a.dtype}};
  if (o.json) {
    nlohmann::json j{{"file", o.file},
                     {"env", spec ? spec->name : ds.env},
                     {"kind", ds.kind},
                     {"version", ds.version},
                     {"format", minari ? "minari" : "d4rl"},
                     {"rows", ds.rows},
                     {"transitions", transitions.size},
                     {"episodes", stats.episodes},
                     {"partial_episode", partial},
                     {"terminals", terminals},
                     {"timeouts", timeouts},
                     {"has_timeouts", ds.has_timeouts},
                     {"has_next_observations", ds.has_next_observations},
                     {"obs_dim", ds.obs_dim},
                     {"act_dim", ds.act_dim},
                     {"mean_return", stats.mean},
                     {"std_return", stats.std},
                     {"min_return", stats.min},
                     {"max_return", stats.max},
                     {"arrays", arrays},
                     {"metadata", ds.metadata}};
    if (spec) {
      j["normalized_score"] = normalized;
      j["min_normalized_score"] = env::normalized_score(*spec, stats.min);
      j["max_normalized_score"] = env::normalized_score(*spec, stats.max);
    } else {
      j["normalized_score"] = nullptr;
    }
    std::cout << j.dump() << "\n";
    return 0;
  }
  std::printf("%s\n", o.file.c_str());
  std::printf("  env %s, kind %s, version %s\n", spec ? spec->name.c_str() : "(unknown)",
              ds.kind.empty() ? "(unknown)" : ds.kind.c_str(), ds.version.empty() ? "?" : ds.version.c_str());
  std::printf("  rows %lld, transitions %lld (qlearning_dataset), obs %d, act %d\n", static_cast<long long>(ds.rows),
              static_cast<long long>(transitions.size), ds.obs_dim, ds.act_dim);
  std::printf("  episodes %lld complete%s, terminals %lld, timeouts %s\n", static_cast<long long>(stats.episodes),
              partial ? " + 1 partial at the end" : "", terminals,
              ds.has_timeouts ? std::to_string(timeouts).c_str() : "(no timeouts key)");
  std::printf("  return mean %.2f, std %.2f, min %.2f, max %.2f", stats.mean, stats.std, stats.min, stats.max);
  if (spec)
    std::printf("  (normalised %.2f, min %.2f, max %.2f)", normalized, env::normalized_score(*spec, stats.min),
                env::normalized_score(*spec, stats.max));
  std::printf("\n  arrays:\n");
  for (const auto& a : ds.arrays) {
    std::string shape;
    for (auto d : a.shape) shape += (shape.empty() ? "" : ", ") + std::to_string(d);
    std::printf("    %-28s %-8s (%s)\n", a.key.c_str(), a.dtype.c_str(), shape.c_str());
  }
  return 0;
}

// info and validate take the same file and --env.
std::shared_ptr<DatasetArgs> add_file_and_env(CLI::App& cmd) {
  auto a = std::make_shared<DatasetArgs>();
  cmd.add_option("file", a->file, "A D4RL HDF5 file")->required();
  cmd.add_option("--env", a->env, "Check against this env (default: from the file)");
  return a;
}

}  // namespace

void add_dataset_commands(CLI::App& root, Commands& out) {
  CLI::App* dataset_cmd = root.add_subcommand("dataset", "D4RL-format datasets");
  dataset_cmd->require_subcommand(1);

  CLI::App* info = dataset_cmd->add_subcommand("info", "Rows, transitions, episodes, returns, keys and dtypes");
  auto info_args = add_file_and_env(*info);
  info->add_flag("--json", info_args->json, "Print one JSON object");
  out.push_back({info, [info_args] { return run_dataset_info(*info_args); }});

  CLI::App* validate = dataset_cmd->add_subcommand("validate", "Check keys, lengths, dims and values");
  auto validate_args = add_file_and_env(*validate);
  out.push_back({validate, [validate_args] { return run_dataset_validate(*validate_args); }});
}

}  // namespace edac::cli
