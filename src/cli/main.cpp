// edac: the command line. Parses flags, calls one function of a lower layer, prints.
// Errors: "edac: error: ..." and exit 1; usage errors exit 2.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/thread_pool.h"

#include "bench/env_bench.h"
#include "bench/update_bench.h"
#include "core/error.h"
#include "env/environment.h"
#include "env/evaluate.h"

namespace {

std::string mj_version_string();

std::vector<int> parse_int_list(const std::string& text, const std::string& flag) {
  std::vector<int> values;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    int v = 0;
    try {
      v = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || v < 1)
      throw edac::Error(flag + ": '" + text + "' is not a comma-separated list of positive integers");
    values.push_back(v);
  }
  if (values.empty()) throw edac::Error(flag + ": empty list");
  return values;
}

void add_bench_update(CLI::App& bench, edac::bench::UpdateBenchOptions& o, std::string& hidden, bool& json) {
  CLI::App* cmd = bench.add_subcommand("update", "Time full SAC-N / EDAC updates on random data");
  cmd->add_option("--num-critics", o.num_critics, "Ensemble size N")->capture_default_str()->check(CLI::Range(1, 10000));
  cmd->add_option("--eta", o.eta, "EDAC diversity weight (0 = SAC-N)")->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--batch", o.batch_size, "Batch size")->capture_default_str()->check(CLI::Range(1, 1 << 20));
  cmd->add_option("--hidden", hidden, "Hidden layer sizes of critics and actor, comma-separated")->capture_default_str();
  cmd->add_option("--obs-dim", o.obs_dim, "Observation dimension")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--act-dim", o.act_dim, "Action dimension")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--threads", o.threads, "Threads (0 = all cores)")->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--seconds", o.seconds, "Timed seconds after warm-up")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--reduction", o.reduction, "Ensemble reduction: min, mean, mean-K, median, softmin-T")->capture_default_str();
  cmd->add_option("--order", o.order, "Update order: official or corl")->capture_default_str();
  cmd->add_option("--seed", o.seed, "Seed")->capture_default_str();
  cmd->add_flag("--json", json, "Print one JSON object");
  cmd->footer(
      "GFLOP/s uses the model FLOP count of one update: 2 x the multiply-adds of every dense-layer pass\n"
      "(3 critic-ensemble forwards, the TD backward with dQ/da, the EDAC tangent forward when eta > 0,\n"
      "the actor-loss backward through the members the reduction weights, actor forwards at s and s'\n"
      "and its backward). See src/bench/update_bench.h.");
}

int run_bench_update(edac::bench::UpdateBenchOptions o, const std::string& hidden, bool json) {
  o.hidden = parse_int_list(hidden, "--hidden");
  const auto r = edac::bench::run_update_bench(o);
  if (json) {
    nlohmann::json j{{"updates_per_s", r.updates_per_s}, {"ms_per_update", r.ms_per_update},
                     {"gflop_per_update", r.gflop_per_update}, {"gflops_per_s", r.gflops_per_s},
                     {"peak_rss_mb", r.peak_rss_mb}, {"updates", r.updates}, {"seconds", r.seconds},
                     {"threads", r.threads}, {"num_critics", o.num_critics}, {"eta", o.eta},
                     {"batch_size", o.batch_size}, {"hidden", o.hidden}, {"obs_dim", o.obs_dim},
                     {"act_dim", o.act_dim}, {"reduction", o.reduction}, {"order", o.order}};
    std::cout << j.dump() << "\n";
  } else {
    std::printf("%s N=%d eta=%g batch=%d hidden=%s obs=%d act=%d threads=%d\n", o.eta > 0 ? "EDAC" : "SAC-N",
                o.num_critics, o.eta, o.batch_size, hidden.c_str(), o.obs_dim, o.act_dim, r.threads);
    std::printf("  %.2f updates/s  (%.2f ms/update, %lld updates in %.1f s)\n", r.updates_per_s, r.ms_per_update,
                r.updates, r.seconds);
    std::printf("  %.1f GFLOP/s achieved  (%.3f GFLOP/update, model count)\n", r.gflops_per_s, r.gflop_per_update);
    std::printf("  peak RSS %.1f MiB\n", r.peak_rss_mb);
  }
  return 0;
}


// ---- edac env ------------------------------------------------------------------------

struct EnvOptions {
  std::string name;
  std::string policy = "random";
  int episodes = 10;
  std::uint64_t seed = 0;
  int envs = 0;
  bool json = false;
};

int run_env_list() {
  std::printf("%-12s %4s %4s %14s %14s  %s\n", "env", "obs", "act", "ref min", "ref max", "D4RL ids");
  for (const auto& name : edac::env::env_names()) {
    const auto s = edac::env::env_spec(name);
    std::printf("%-12s %4d %4d %14.6f %14.1f  %s-{random,medium,expert,medium-replay,full-replay,medium-expert}-v2\n",
                s.name.c_str(), s.obs_dim, s.act_dim, s.ref_min_score, s.ref_max_score, s.name.c_str());
  }
  return 0;
}

int run_env_info(const EnvOptions& o) {
  const auto s = edac::env::env_spec(o.name);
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

int run_env_run(const EnvOptions& o) {
  edac::env::PolicyFactory policy;
  if (o.policy == "random")
    policy = edac::env::random_policy();
  else if (o.policy == "zero")
    policy = edac::env::zero_policy();
  else
    throw edac::Error("--policy: unknown policy '" + o.policy + "'; valid: random, zero");
  const int envs = o.envs > 0 ? o.envs : edac::available_cores();
  const auto r = edac::env::evaluate(o.name, policy, o.episodes, o.seed, envs);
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

int run_bench_env(const edac::bench::EnvBenchOptions& o, bool json) {
  const auto r = edac::bench::run_env_bench(o);
  if (json) {
    nlohmann::json j{{"env", r.env},
                     {"env_steps_per_s", r.env_steps_per_s},
                     {"raw_steps_per_s", r.raw_steps_per_s},
                     {"parallel_steps_per_s", r.parallel_steps_per_s},
                     {"overhead_percent", r.overhead_percent},
                     {"num_envs", r.num_envs},
                     {"steps", r.steps}};
    std::cout << j.dump() << "\n";
    return 0;
  }
  std::printf("%s, %d steps per measurement\n", r.env.c_str(), r.steps);
  std::printf("  edac env step         %10.0f steps/s (one env)\n", r.env_steps_per_s);
  std::printf("  raw mj_step loop      %10.0f steps/s (frame_skip mj_steps per step)\n", r.raw_steps_per_s);
  std::printf("  overhead              %9.1f %%\n", r.overhead_percent);
  std::printf("  %d parallel envs      %10.0f steps/s in total\n", r.num_envs, r.parallel_steps_per_s);
  return 0;
}

std::string mj_version_string() {
  const int v = edac::env::mujoco_version();
  return std::to_string(v / 100) + "." + std::to_string(v / 10 % 10) + "." + std::to_string(v % 10);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"edac: offline reinforcement learning with uncertainty-aware Q-ensembles (SAC-N, EDAC)"};
  app.set_version_flag("--version", std::string("edac ") + EDAC_VERSION);
  app.require_subcommand(1);
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks that print numbers");
  bench->require_subcommand(1);
  edac::bench::UpdateBenchOptions update_options;
  std::string hidden = "256,256,256";
  bool json = false;
  add_bench_update(*bench, update_options, hidden, json);

  edac::bench::EnvBenchOptions env_bench_options;
  CLI::App* bench_env = bench->add_subcommand("env", "Env steps/s: one env, K parallel envs, and a raw mj_step loop");
  bench_env->add_option("name", env_bench_options.env, "Environment (or a D4RL id)")->required();
  bench_env->add_option("--steps", env_bench_options.steps, "Env steps per measurement")->capture_default_str()->check(CLI::PositiveNumber);
  bench_env->add_option("--envs", env_bench_options.num_envs, "Parallel envs (0 = all cores)")->capture_default_str()->check(CLI::NonNegativeNumber);
  bench_env->add_flag("--json", json, "Print one JSON object");

  CLI::App* env_cmd = app.add_subcommand("env", "MuJoCo environments with D4RL's gym v2 rules");
  env_cmd->require_subcommand(1);
  EnvOptions env_options;
  CLI::App* env_list = env_cmd->add_subcommand("list", "List the environments");
  CLI::App* env_info = env_cmd->add_subcommand("info", "Dimensions, rules and reference scores of one environment");
  env_info->add_option("name", env_options.name, "halfcheetah, hopper, walker2d or a D4RL id")->required();
  env_info->add_flag("--json", env_options.json, "Print JSON");
  CLI::App* env_run = env_cmd->add_subcommand("run", "Run episodes of a fixed policy and print returns and scores");
  env_run->add_option("name", env_options.name, "halfcheetah, hopper, walker2d or a D4RL id")->required();
  env_run->add_option("--policy", env_options.policy, "random or zero")->capture_default_str();
  env_run->add_option("--episodes", env_options.episodes, "Episodes")->capture_default_str()->check(CLI::PositiveNumber);
  env_run->add_option("--seed", env_options.seed, "Seed (episode j is reset from it)")->capture_default_str();
  env_run->add_option("--envs", env_options.envs, "Parallel env copies (0 = all cores); results do not depend on it")->capture_default_str()->check(CLI::NonNegativeNumber);
  env_run->add_flag("--json", env_options.json, "Print one JSON object");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "edac: error: " << e.what() << "\n(run with --help for usage)\n";
    return 2;
  }
  try {
    if (bench->got_subcommand("update")) return run_bench_update(update_options, hidden, json);
    if (bench->got_subcommand("env")) return run_bench_env(env_bench_options, json);
    if (env_cmd->got_subcommand(env_list)) return run_env_list();
    if (env_cmd->got_subcommand(env_info)) return run_env_info(env_options);
    if (env_cmd->got_subcommand(env_run)) return run_env_run(env_options);
  } catch (const edac::Error& e) {
    std::cerr << "edac: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "edac: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
