// edac env list / info / run: the MuJoCo environments with D4RL's gym v2 rules.
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "cli/common.h"
#include "core/error.h"
#include "core/text.h"
#include "core/thread_pool.h"
#include "env/environment.h"
#include "env/rollout.h"

namespace edac::cli {
namespace {

struct EnvArgs {
  std::string name;
  std::string policy = "random";
  int episodes = 10;
  std::uint64_t seed = 0;
  int envs = 0;
  bool json = false;
};

std::string mj_version_string() {
  const int v = env::mujoco_version();
  return std::to_string(v / 100) + "." + std::to_string(v / 10 % 10) + "." + std::to_string(v % 10);
}

int run_env_list() {
  std::printf("%-12s %4s %4s %14s %14s  %s\n", "env", "obs", "act", "ref min", "ref max", "D4RL ids");
  for (const auto& name : env::env_names()) {
    const auto s = env::env_spec(name);
    std::printf("%-12s %4d %4d %14.6f %14.1f  %s-{random,medium,expert,medium-replay,full-replay,medium-expert}-v2\n",
                s.name.c_str(), s.obs_dim, s.act_dim, s.ref_min_score, s.ref_max_score, s.name.c_str());
  }
  return 0;
}

int run_env_info(const EnvArgs& o) {
  const auto s = env::env_spec(o.name);
  if (o.json) {
    nlohmann::json j{{"name", s.name},
                     {"obs_dim", s.obs_dim},
                     {"act_dim", s.act_dim},
                     {"nq", s.nq},
                     {"nv", s.nv},
                     {"action_low", s.action_low},
                     {"action_high", s.action_high},
                     {"frame_skip", s.frame_skip},
                     {"timestep", s.timestep},
                     {"dt", s.dt},
                     {"max_episode_steps", s.max_episode_steps},
                     {"ref_min_score", s.ref_min_score},
                     {"ref_max_score", s.ref_max_score},
                     {"ctrl_cost_weight", s.ctrl_cost_weight},
                     {"healthy_reward", s.healthy_reward},
                     {"observation", s.observation_names},
                     {"action", s.action_names}};
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::printf("%s (gym v2 rules, MuJoCo %s)\n", s.name.c_str(), mj_version_string().c_str());
  std::printf("  observation %d, action %d in [%g, %g], nq %d, nv %d\n", s.obs_dim, s.act_dim, s.action_low,
              s.action_high, s.nq, s.nv);
  std::printf("  dt %g s (timestep %g x frame_skip %d), %d steps per episode\n", s.dt, s.timestep, s.frame_skip,
              s.max_episode_steps);
  std::printf("  reward: (x' - x)/dt%s - %g * sum(clip(a)^2)\n", s.healthy_reward > 0 ? " + 1 (alive)" : "",
              s.ctrl_cost_weight);
  std::printf("  D4RL reference returns: min %.6f, max %.1f\n", s.ref_min_score, s.ref_max_score);
  std::printf("  observation:");
  for (std::size_t i = 0; i < s.observation_names.size(); ++i) std::printf(" %zu:%s", i, s.observation_names[i].c_str());
  std::printf("\n  action:");
  for (std::size_t i = 0; i < s.action_names.size(); ++i) std::printf(" %zu:%s", i, s.action_names[i].c_str());
  std::printf("\n");
  return 0;
}

int run_env_run(const EnvArgs& o) {
  env::PolicyFactory policy;
  if (o.policy == "random")
    policy = env::random_policy();
  else if (o.policy == "zero")
    policy = env::zero_policy();
  else
    throw Error("--policy: unknown policy '" + printable(o.policy) + "'; valid: random, zero (a trained policy, an " +
                "actor file or a run directory, runs with: edac eval " + printable(o.policy) + ")");
  const int envs = o.envs > 0 ? o.envs : available_cores();
  const auto r = env::evaluate(o.name, policy, o.episodes, o.seed, envs);
  if (o.json) {
    nlohmann::json j;
    j["env"] = r.env;
    j["policy"] = o.policy;
    j["seed"] = o.seed;
    j["returns"] = nlohmann::json::array();
    j["lengths"] = nlohmann::json::array();
    j["normalized_scores"] = nlohmann::json::array();
    for (const auto& e : r.episodes) {
      j["returns"].push_back(e.episode_return);
      j["lengths"].push_back(e.length);
      j["normalized_scores"].push_back(e.normalized_score);
    }
    j["mean_return"] = r.mean_return;
    j["std_return"] = r.std_return;
    j["mean_length"] = r.mean_length;
    j["normalized_score"] = r.mean_normalized_score;
    j["std_normalized_score"] = r.std_normalized_score;
    std::cout << j.dump() << "\n";
    return 0;
  }
  for (std::size_t i = 0; i < r.episodes.size(); ++i) {
    const auto& e = r.episodes[i];
    std::printf("episode %3zu  return %10.3f  length %4d  %s\n", i, e.episode_return, e.length,
                e.unstable ? "unstable" : e.terminated ? "terminated" : "truncated");
  }
  std::printf("%s, %s policy, %zu episodes, seed %llu: return %.3f +- %.3f, length %.1f, normalized score %.2f +- %.2f\n",
              r.env.c_str(), o.policy.c_str(), r.episodes.size(), static_cast<unsigned long long>(o.seed),
              r.mean_return, r.std_return, r.mean_length, r.mean_normalized_score, r.std_normalized_score);
  return 0;
}

}  // namespace

void add_env_commands(CLI::App& root, Commands& out) {
  CLI::App* env_cmd = root.add_subcommand("env", "MuJoCo environments with D4RL's gym v2 rules");
  env_cmd->require_subcommand(1);

  CLI::App* list = env_cmd->add_subcommand("list", "List the environments");
  out.push_back({list, [] { return run_env_list(); }});

  auto info_args = std::make_shared<EnvArgs>();
  CLI::App* info = env_cmd->add_subcommand("info", "Dimensions, rules and reference scores of one environment");
  info->add_option("name", info_args->name, "halfcheetah, hopper, walker2d or a D4RL id")->required();
  info->add_flag("--json", info_args->json, "Print JSON");
  out.push_back({info, [info_args] { return run_env_info(*info_args); }});

  auto run_args = std::make_shared<EnvArgs>();
  CLI::App* run = env_cmd->add_subcommand("run", "Run episodes of a fixed policy and print returns and scores");
  run->add_option("name", run_args->name, "halfcheetah, hopper, walker2d or a D4RL id")->required();
  run->add_option("--policy", run_args->policy, "random or zero")->capture_default_str();
  run->add_option("--episodes", run_args->episodes, "Episodes")->capture_default_str()->check(positive());
  run->add_option("--seed", run_args->seed, "Seed (episode j is reset from it)")->capture_default_str()->check(non_negative());
  run->add_option("--envs", run_args->envs, "Parallel env copies (0 = all cores); results do not depend on it")
      ->capture_default_str()
      ->check(non_negative());
  run->add_flag("--json", run_args->json, "Print one JSON object");
  out.push_back({run, [run_args] { return run_env_run(*run_args); }});
}

}  // namespace edac::cli
