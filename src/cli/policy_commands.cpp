// edac act, export, eval: using a trained policy (an actor file, a checkpoint, or a run
// directory's newest or best checkpoint).
#include <edac/policy.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "cli/common.h"
#include "core/error.h"
#include "core/thread_pool.h"
#include "env/environment.h"
#include "eval/actor_policy.h"
#include "nn/gemm.h"
#include "policy/act_server.h"
#include "policy/actor_file.h"

namespace edac::cli {
namespace {

struct ActArgs {
  std::string policy;
  bool best = false;
};

// One JSON array of observation_dim numbers (or {"observation": [...]}) per line in; exactly one
// line out per line in, flushed: the action array, or {"error": "line N: ..."} for a bad line
// (policy/act_server.h). Ends at the end of input.
int run_act(const ActArgs& a) {
  // One OpenMP thread, as evaluation runs the actor: the product's summation order, and so the
  // action's last bits, would otherwise depend on the machine's core count.
  nn::init_kernel_thread();
  const Policy policy = Policy::load(resolve_policy_file(a.policy, a.best));
  policy::serve_actions(policy, std::cin, std::cout);
  return 0;
}

struct ExportArgs {
  std::string policy, out;
  bool best = false, overwrite = false;
};

int run_export(const ExportArgs& a) {
  namespace fs = std::filesystem;
  const std::string path = resolve_policy_file(a.policy, a.best);
  std::error_code ec;
  if (fs::exists(a.out, ec) && !a.overwrite) throw Error(a.out + " already exists (use --overwrite to replace it)");
  std::map<std::string, std::string> meta;
  const nn::TanhGaussianActor<float> actor = policy::load_actor(path, &meta);
  // The actor file keeps what describes the policy (an actor file's own steps, returns and
  // selection among them), not a checkpoint's training internals, nor what the writer sets
  // itself (the layout, the checksum).
  std::map<std::string, std::string> kept;
  static const std::set<std::string> internal{"config", "config_fingerprint", "dataset_fingerprint", "checksum",
                                              "format", "obs_dim", "act_dim", "hidden", "max_action", "kind"};
  for (const auto& [key, value] : meta)
    if (!internal.count(key) && key.rfind("run.", 0) != 0 && key.rfind("learner.", 0) != 0) kept[key] = value;
  if (meta.count("run.updates")) kept["updates"] = meta["run.updates"];
  kept["exported_from"] = path;
  policy::save_actor(a.out, actor, kept);
  std::printf("wrote %s (actor %d -> %d, from %s)\n", a.out.c_str(), actor.obs_dim, actor.act_dim, path.c_str());
  return 0;
}

struct EvalArgs {
  std::string policy, env;
  int episodes = 10;
  std::uint64_t seed = 42;
  int envs = 0;
  bool stochastic = false;
  bool json = false;
  bool best = false;
};

int run_eval(const EvalArgs& a) {
  std::map<std::string, std::string> meta;
  const std::string path = resolve_policy_file(a.policy, a.best);
  const auto actor = policy::load_actor(path, &meta);
  const std::string env = !a.env.empty() ? a.env : meta.count("env") ? meta["env"] : "";
  if (env.empty()) throw Error(path + ": the file names no env; pass --env NAME");
  const auto spec = env::env_spec(env);
  // Walker2d and HalfCheetah have the same sizes: the file's own env decides which robot it drives.
  if (!a.env.empty() && meta.count("env") && env::resolve_env_name(meta["env"]) != spec.name)
    throw Error(path + ": the policy was trained on " + env::resolve_env_name(meta["env"]) +
                " (its metadata), not " + spec.name + "; leave out --env to evaluate it there");
  if (spec.obs_dim != actor.obs_dim || spec.act_dim != actor.act_dim)
    throw Error(path + ": the policy is for obs " + std::to_string(actor.obs_dim) + " / act " +
                std::to_string(actor.act_dim) + ", but " + spec.name + " has " + std::to_string(spec.obs_dim) +
                " / " + std::to_string(spec.act_dim));
  const auto r = eval::evaluate_actor(actor, env, a.episodes, a.seed, a.envs > 0 ? a.envs : available_cores(),
                                      a.stochastic);
  if (a.json) {
    nlohmann::json j{{"policy", path}, {"env", r.env}, {"episodes", a.episodes}, {"seed", a.seed},
                     {"stochastic", a.stochastic}, {"mean_return", r.mean_return}, {"std_return", r.std_return},
                     {"normalized_score", r.mean_normalized_score}, {"std_normalized_score", r.std_normalized_score},
                     {"mean_length", r.mean_length}};
    j["returns"] = nlohmann::json::array();
    for (const auto& e : r.episodes) j["returns"].push_back(e.episode_return);
    std::cout << j.dump() << "\n";
    return 0;
  }
  std::printf("%s on %s, %d episodes (%s actions, seed %llu): return %.2f +- %.2f, normalised %.2f +- %.2f, length %.0f\n",
              path.c_str(), r.env.c_str(), a.episodes, a.stochastic ? "sampled" : "deterministic",
              static_cast<unsigned long long>(a.seed), r.mean_return, r.std_return, r.mean_normalized_score,
              r.std_normalized_score, r.mean_length);
  return 0;
}

}  // namespace

void add_policy_commands(CLI::App& root, Commands& out) {
  auto act = std::make_shared<ActArgs>();
  CLI::App* act_cmd = root.add_subcommand("act", "Actions for observations: JSON lines on stdin, JSON lines on stdout");
  act_cmd->add_option("policy", act->policy, "Actor file, checkpoint or run directory")->required();
  act_cmd->add_flag("--best", act->best, "With a run directory: its best checkpoint");
  out.push_back({act_cmd, [act] { return run_act(*act); }});

  auto exp = std::make_shared<ExportArgs>();
  CLI::App* export_cmd = root.add_subcommand("export", "Write a checkpoint's actor alone as a policy file");
  export_cmd->add_option("policy", exp->policy, "Actor file, checkpoint or run directory")->required();
  export_cmd->add_option("--out", exp->out, "Output .safetensors file")->required();
  export_cmd->add_flag("--best", exp->best, "With a run directory: its best checkpoint");
  export_cmd->add_flag("--overwrite", exp->overwrite, "Replace an existing file");
  out.push_back({export_cmd, [exp] { return run_export(*exp); }});

  auto ev = std::make_shared<EvalArgs>();
  CLI::App* eval_cmd =
      root.add_subcommand("eval", "Evaluate a policy (actor file, checkpoint or run directory) in its environment");
  eval_cmd->add_option("policy", ev->policy, "Actor file, checkpoint (.safetensors) or run directory (its newest checkpoint)")->required();
  eval_cmd->add_flag("--best", ev->best, "With a run directory: its best checkpoint");
  eval_cmd->add_option("--env", ev->env, "Environment (default: the file's metadata)");
  eval_cmd->add_option("--episodes", ev->episodes, "Episodes")->capture_default_str()->check(positive());
  eval_cmd->add_option("--seed", ev->seed, "Seed (CORL's eval_seed is 42)")->capture_default_str()->check(non_negative());
  eval_cmd->add_option("--envs", ev->envs, "Parallel env copies (0 = all cores)")->capture_default_str();
  eval_cmd->add_flag("--stochastic", ev->stochastic, "Sample actions instead of tanh(mean)");
  eval_cmd->add_flag("--json", ev->json, "Print one JSON object");
  out.push_back({eval_cmd, [ev] { return run_eval(*ev); }});
}

}  // namespace edac::cli
