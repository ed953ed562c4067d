// edac: the command line. Parses flags, calls one function of a lower layer, prints.
// Errors: "edac: error: ..." and exit 1; usage errors exit 2.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <filesystem>
#include <map>
#include <optional>
#include <sstream>

#include "core/thread_pool.h"

#include "bench/data_bench.h"
#include "cli/stop_signals.h"
#include "cli/train_commands.h"
#include "bench/env_bench.h"
#include "bench/update_bench.h"
#include "core/error.h"
#include "env/environment.h"
#include "env/rollout.h"
#include "data/d4rl.h"
#include "data/dataset.h"
#include "collect/collect.h"
#include "eval/actor_policy.h"
#include "policy/actor_file.h"
#include "data/transitions.h"

namespace {

std::string mj_version_string();

// CLI11 2.1's PositiveNumber and NonNegativeNumber print their bounds as 300-digit doubles;
// these say what is wanted. A value that is not a number is left to the option's conversion.
CLI::Validator sign_check(bool zero_allowed) {
  return CLI::Validator(
      [zero_allowed](std::string& text) -> std::string {
        std::size_t used = 0;
        double value = 0;
        try {
          value = std::stod(text, &used);
        } catch (const std::exception&) {
          return std::string();
        }
        if (used != text.size() || (zero_allowed ? value >= 0 : value > 0)) return std::string();
        return std::string(zero_allowed ? "must be ≥ 0" : "must be > 0") + ", got " + text;
      },
      zero_allowed ? "NONNEGATIVE" : "POSITIVE");
}
const CLI::Validator positive = sign_check(false);
const CLI::Validator non_negative = sign_check(true);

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
  cmd->add_option("--eta", o.eta, "EDAC diversity weight (0 = SAC-N)")->capture_default_str()->check(non_negative);
  cmd->add_option("--batch", o.batch_size, "Batch size")->capture_default_str()->check(CLI::Range(1, 1 << 20));
  cmd->add_option("--hidden", hidden, "Hidden layer sizes of critics and actor, comma-separated")->capture_default_str();
  cmd->add_option("--obs-dim", o.obs_dim, "Observation dimension")->capture_default_str()->check(positive);
  cmd->add_option("--act-dim", o.act_dim, "Action dimension")->capture_default_str()->check(positive);
  cmd->add_option("--threads", o.threads, "Threads (0 = all cores)")->capture_default_str()->check(non_negative);
  cmd->add_option("--seconds", o.seconds, "Timed seconds after warm-up")->capture_default_str()->check(positive);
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

// ---- edac dataset --------------------------------------------------------------------

struct DatasetOptions {
  std::string file;
  std::string env;
  bool json = false;
};

// Loads and validates a dataset, against the named env or the one the file says it is for.
edac::data::D4rlDataset load_checked(const DatasetOptions& o, std::optional<edac::env::EnvSpec>& spec) {
  edac::data::D4rlDataset ds = edac::data::read_dataset(o.file);
  const std::string env_name = !o.env.empty() ? o.env : ds.env;
  std::optional<edac::data::ExpectedDims> expected;
  if (!env_name.empty()) {
    spec = edac::env::env_spec(env_name);
    expected = edac::data::ExpectedDims{spec->obs_dim, spec->act_dim, spec->nq, spec->nv};
  }
  edac::data::validate(ds, expected);
  return ds;
}

int run_dataset_validate(const DatasetOptions& o) {
  std::optional<edac::env::EnvSpec> spec;
  const auto ds = load_checked(o, spec);
  std::printf("%s: valid D4RL dataset, %lld rows, obs %d, act %d%s\n", o.file.c_str(),
              static_cast<long long>(ds.rows), ds.obs_dim, ds.act_dim,
              spec ? (", checked against " + spec->name).c_str() : " (no env known: dimensions not checked)");
  return 0;
}

int run_dataset_info(const DatasetOptions& o) {
  std::optional<edac::env::EnvSpec> spec;
  const auto ds = load_checked(o, spec);
  const bool minari = edac::data::from_minari(ds);
  const auto transitions = edac::data::training_transitions(ds);
  const auto episodes = edac::data::split_episodes(ds);
  const auto stats = edac::data::return_stats(episodes);
  long long terminals = 0, timeouts = 0;
  for (auto t : ds.terminals) terminals += t;
  for (auto t : ds.timeouts) timeouts += t;
  const bool partial = !episodes.empty() && episodes.back().partial;
  const double normalized = spec ? edac::env::normalized_score(*spec, stats.mean) : 0.0;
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
      j["min_normalized_score"] = edac::env::normalized_score(*spec, stats.min);
      j["max_normalized_score"] = edac::env::normalized_score(*spec, stats.max);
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
    std::printf("  (normalised %.2f, min %.2f, max %.2f)", normalized, edac::env::normalized_score(*spec, stats.min),
                edac::env::normalized_score(*spec, stats.max));
  std::printf("\n  arrays:\n");
  for (const auto& a : ds.arrays) {
    std::string shape;
    for (auto d : a.shape) shape += (shape.empty() ? "" : ", ") + std::to_string(d);
    std::printf("    %-28s %-8s (%s)\n", a.key.c_str(), a.dtype.c_str(), shape.c_str());
  }
  return 0;
}

int run_bench_data(const edac::bench::DataBenchOptions& o, bool json) {
  const auto r = edac::bench::run_data_bench(o);
  if (json) {
    nlohmann::json j{{"rows", r.rows},         {"transitions", r.transitions}, {"file_mb", r.file_mb},
                     {"write_s", r.write_s},   {"load_s", r.load_s},           {"buffer_s", r.buffer_s},
                     {"load_and_buffer_s", r.load_s + r.buffer_s}, {"sample_us", r.sample_us},
                     {"batch_size", o.batch_size}};
    std::cout << j.dump() << "\n";
    return 0;
  }
  std::printf("%lld rows (%.1f MiB gzip): written in %.2f s\n", static_cast<long long>(r.rows), r.file_mb, r.write_s);
  std::printf("  read + validate        %.3f s\n", r.load_s);
  std::printf("  qlearning + buffer     %.3f s  (%lld transitions)\n", r.buffer_s, static_cast<long long>(r.transitions));
  std::printf("  load and buffer total  %.3f s\n", r.load_s + r.buffer_s);
  std::printf("  sample a batch of %d   %.1f us\n", o.batch_size, r.sample_us);
  return 0;
}

void print_checkpoint(const edac::collect::CheckpointRecord& c) {
  std::printf("step %9lld  eval return %10.2f  normalised %7.2f\n", static_cast<long long>(c.step), c.eval_return,
              c.normalized_score);
  std::fflush(stdout);
}

int report_collect_train(const edac::collect::CollectTrainResult& r, const std::string& dir) {
  if (r.interrupted) {
    std::printf("stopped at step %lld (state saved); edac collect train --resume %s continues exactly\n",
                static_cast<long long>(r.steps_done), dir.c_str());
    return 128 + edac::cli::stop_signal();
  }
  std::printf("done in %.0f s: expert (best) checkpoint at step %lld, return %.2f (normalised %.2f); ", r.seconds,
              static_cast<long long>(r.expert.step), r.expert.eval_return, r.expert.normalized_score);
  if (r.medium_step > 0)
    std::printf("medium at step %lld, return %.2f (normalised %.2f)\n", static_cast<long long>(r.medium_step),
                r.medium.eval_return, r.medium.normalized_score);
  else
    std::printf("the medium return was never reached\n");
  std::printf("run directory: %s (policies/, medium.safetensors, expert.safetensors, buffer.hdf5, training_log.jsonl)\n",
              dir.c_str());
  return 0;
}

bool collect_stop_requested() { return edac::cli::stop_signal() != 0; }

int run_collect_train(const edac::collect::CollectTrainOptions& o, const std::string& hidden) {
  auto options = o;
  options.hidden = parse_int_list(hidden, "--hidden");
  edac::cli::take_stop_signals_on_own_thread();
  return report_collect_train(edac::collect::collect_train(options, print_checkpoint, collect_stop_requested), o.out_dir);
}

int run_collect_train_resume(const std::string& dir, std::int64_t steps, int threads) {
  edac::cli::take_stop_signals_on_own_thread();
  return report_collect_train(
      edac::collect::resume_collect_train(dir, steps, threads, print_checkpoint, collect_stop_requested), dir);
}

// The shipped behaviour policy for env and kind: policies/<env>/<kind>.safetensors in the
// current directory, else beside the executable's build folder (the repository root).
std::string shipped_policy(const std::string& env, const std::string& kind) {
  namespace fs = std::filesystem;
  const fs::path rel = fs::path("policies") / edac::env::resolve_env_name(env) / (kind + ".safetensors");
  if (fs::exists(rel)) return rel.string();
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    for (fs::path dir = exe.parent_path(); !dir.empty() && dir != dir.root_path(); dir = dir.parent_path())
      if (fs::exists(dir / rel)) return (dir / rel).string();
  }
  return "";
}

int run_collect_dataset(edac::collect::CollectDatasetOptions o) {
  const bool needs_medium = o.kind == "medium" || o.kind == "medium-expert";
  const bool needs_expert = o.kind == "expert" || o.kind == "medium-expert";
  if (needs_medium && o.medium_policy.empty()) o.medium_policy = shipped_policy(o.env, "medium");
  if (needs_expert && o.expert_policy.empty()) o.expert_policy = shipped_policy(o.env, "expert");
  const auto r = edac::collect::collect_dataset(o);
  std::printf("%s: %s-%s, %lld rows, %lld complete episodes, mean return %.2f\n", o.out.c_str(), o.env.c_str(),
              o.kind.c_str(), static_cast<long long>(r.rows), static_cast<long long>(r.episodes), r.mean_return);
  return 0;
}

struct EvalOptions {
  std::string policy, env;
  int episodes = 10;
  std::uint64_t seed = 42;
  int envs = 0;
  bool stochastic = false;
  bool json = false;
  bool best = false;
};

int run_eval(EvalOptions o) {
  std::map<std::string, std::string> meta;
  o.policy = edac::cli::resolve_policy_file(o.policy, o.best);
  const auto actor = edac::policy::load_actor(o.policy, &meta);
  const std::string env = !o.env.empty() ? o.env : meta.count("env") ? meta["env"] : "";
  if (env.empty()) throw edac::Error(o.policy + ": the file names no env; pass --env NAME");
  const auto spec = edac::env::env_spec(env);
  if (spec.obs_dim != actor.obs_dim || spec.act_dim != actor.act_dim)
    throw edac::Error(o.policy + ": the policy is for obs " + std::to_string(actor.obs_dim) + " / act " +
                      std::to_string(actor.act_dim) + ", but " + spec.name + " has " + std::to_string(spec.obs_dim) +
                      " / " + std::to_string(spec.act_dim));
  const auto r = edac::eval::evaluate_actor(actor, env, o.episodes, o.seed, o.envs > 0 ? o.envs : edac::available_cores(),
                                           o.stochastic);
  if (o.json) {
    nlohmann::json j{{"policy", o.policy}, {"env", r.env}, {"episodes", o.episodes}, {"seed", o.seed},
                     {"stochastic", o.stochastic}, {"mean_return", r.mean_return}, {"std_return", r.std_return},
                     {"normalized_score", r.mean_normalized_score}, {"std_normalized_score", r.std_normalized_score},
                     {"mean_length", r.mean_length}};
    j["returns"] = nlohmann::json::array();
    for (const auto& e : r.episodes) j["returns"].push_back(e.episode_return);
    std::cout << j.dump() << "\n";
    return 0;
  }
  std::printf("%s on %s, %d episodes (%s actions, seed %llu): return %.2f +- %.2f, normalised %.2f +- %.2f, length %.0f\n",
              o.policy.c_str(), r.env.c_str(), o.episodes, o.stochastic ? "sampled" : "deterministic",
              static_cast<unsigned long long>(o.seed), r.mean_return, r.std_return, r.mean_normalized_score,
              r.std_normalized_score, r.mean_length);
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
  bench_env->add_option("--steps", env_bench_options.steps, "Env steps per measurement")->capture_default_str()->check(positive);
  bench_env->add_option("--envs", env_bench_options.num_envs, "Parallel envs (0 = all cores)")->capture_default_str()->check(non_negative);
  bench_env->add_flag("--json", json, "Print one JSON object");

  edac::bench::DataBenchOptions data_bench_options;
  CLI::App* bench_data = bench->add_subcommand("data", "Load a D4RL file, build the replay buffer, time sampling");
  bench_data->add_option("--rows", data_bench_options.rows, "Rows of the file written first")->capture_default_str()->check(positive);
  bench_data->add_option("--batch", data_bench_options.batch_size, "Batch size for sampling")->capture_default_str()->check(positive);
  bench_data->add_option("--dir", data_bench_options.dir, "Directory for the temporary file");
  bench_data->add_flag("--json", json, "Print one JSON object");

  CLI::App* collect_cmd = app.add_subcommand("collect", "Make D4RL-style datasets on our environments");
  collect_cmd->require_subcommand(1);
  edac::collect::CollectTrainOptions collect_train_options;
  std::string collect_hidden = "256,256";
  CLI::App* collect_train = collect_cmd->add_subcommand("train", "Online SAC (N = 2, rlkit settings), checkpointing policies");
  std::string collect_resume;
  CLI::Option* collect_env_option = collect_train->add_option("env", collect_train_options.env, "halfcheetah, hopper or walker2d");
  CLI::Option* collect_steps_option = collect_train->add_option("--steps", collect_train_options.steps, "Env steps (one update each)")->capture_default_str()->check(positive);
  CLI::Option* collect_out_option = collect_train->add_option("--out", collect_train_options.out_dir, "Run directory (must not exist unless --overwrite)");
  CLI::Option* collect_threads_option = collect_train->add_option("--threads", collect_train_options.threads, "Threads (0 = all cores)")->capture_default_str();
  std::vector<CLI::Option*> collect_run_options = {
      collect_train->add_option("--seed", collect_train_options.seed, "Seed")->capture_default_str(),
      collect_train->add_option("--start-steps", collect_train_options.start_steps, "Uniform-random warm-up steps")->capture_default_str()->check(non_negative),
      collect_train->add_option("--buffer-size", collect_train_options.buffer_size, "Replay capacity: updates sample from the newest this many transitions (rlkit's 1e6)")->capture_default_str()->check(positive),
      collect_train->add_option("--checkpoint-every", collect_train_options.checkpoint_every, "Steps between evaluated checkpoints")->capture_default_str()->check(positive),
      collect_train->add_option("--state-every", collect_train_options.state_every, "Steps between saved states for --resume (at the next episode end)")->capture_default_str()->check(positive),
      collect_train->add_option("--eval-episodes", collect_train_options.eval_episodes, "Episodes per evaluation")->capture_default_str()->check(positive),
      collect_train->add_option("--hidden", collect_hidden, "Hidden sizes of actor and critics")->capture_default_str()};
  double medium_return = 0;
  CLI::Option* medium_return_option = collect_train->add_option("--medium-return", medium_return, "Return that makes the medium policy (default: 1/3 of D4RL's expert reference)");
  collect_run_options.push_back(medium_return_option);
  collect_run_options.push_back(collect_train->add_flag("--overwrite", collect_train_options.overwrite, "Replace an existing run directory"));
  collect_train->add_option("--resume", collect_resume, "Continue the run in this directory from its last saved state, exactly (with --steps: to that many steps)");
  collect_train->footer("SIGINT/SIGTERM save the state at the end of the current episode and stop (exit 130/143); "
                        "edac collect train --resume DIR continues exactly.");

  edac::collect::CollectDatasetOptions collect_dataset_options;
  CLI::App* collect_dataset = collect_cmd->add_subcommand("dataset", "Write one D4RL-style dataset");
  collect_dataset->add_option("env", collect_dataset_options.env, "halfcheetah, hopper or walker2d")->required();
  collect_dataset->add_option("kind", collect_dataset_options.kind, "random, medium, expert, medium-expert, medium-replay, full-replay")->required();
  collect_dataset->add_option("--out", collect_dataset_options.out, "Output HDF5 file (must not exist unless --overwrite)")->required();
  collect_dataset->add_option("--size", collect_dataset_options.size, "Rows (medium-expert: twice this)")->capture_default_str()->check(positive);
  collect_dataset->add_option("--seed", collect_dataset_options.seed, "Seed")->capture_default_str();
  collect_dataset->add_option("--medium-policy", collect_dataset_options.medium_policy, "Actor file of the medium policy (default: the shipped policies/<env>/medium.safetensors)");
  collect_dataset->add_option("--expert-policy", collect_dataset_options.expert_policy, "Actor file of the expert policy (default: the shipped policies/<env>/expert.safetensors)");
  collect_dataset->add_option("--run", collect_dataset_options.run_dir, "A collect train directory (replay kinds)");
  collect_dataset->add_option("--envs", collect_dataset_options.num_envs, "Parallel env copies (0 = all cores); the data does not depend on it")->capture_default_str();
  collect_dataset->add_flag("--overwrite", collect_dataset_options.overwrite, "Replace an existing file");

  const edac::cli::TrainCommands train_commands = edac::cli::add_train_commands(app);

  EvalOptions eval_options;
  CLI::App* eval_cmd = app.add_subcommand("eval", "Evaluate a policy (actor file, checkpoint or run directory) in its environment");
  eval_cmd->add_option("policy", eval_options.policy, "Actor file, checkpoint (.safetensors) or run directory (its newest checkpoint)")->required();
  eval_cmd->add_flag("--best", eval_options.best, "With a run directory: its best checkpoint");
  eval_cmd->add_option("--env", eval_options.env, "Environment (default: the file's metadata)");
  eval_cmd->add_option("--episodes", eval_options.episodes, "Episodes")->capture_default_str()->check(positive);
  eval_cmd->add_option("--seed", eval_options.seed, "Seed (CORL's eval_seed is 42)")->capture_default_str();
  eval_cmd->add_option("--envs", eval_options.envs, "Parallel env copies (0 = all cores)")->capture_default_str();
  eval_cmd->add_flag("--stochastic", eval_options.stochastic, "Sample actions instead of tanh(mean)");
  eval_cmd->add_flag("--json", eval_options.json, "Print one JSON object");

  CLI::App* dataset_cmd = app.add_subcommand("dataset", "D4RL-format datasets");
  dataset_cmd->require_subcommand(1);
  DatasetOptions dataset_options;
  CLI::App* dataset_info = dataset_cmd->add_subcommand("info", "Rows, transitions, episodes, returns, keys and dtypes");
  dataset_info->add_option("file", dataset_options.file, "A D4RL HDF5 file")->required();
  dataset_info->add_option("--env", dataset_options.env, "Check against this env (default: from the file)");
  dataset_info->add_flag("--json", dataset_options.json, "Print one JSON object");
  CLI::App* dataset_validate = dataset_cmd->add_subcommand("validate", "Check keys, lengths, dims and values");
  dataset_validate->add_option("file", dataset_options.file, "A D4RL HDF5 file")->required();
  dataset_validate->add_option("--env", dataset_options.env, "Check against this env (default: from the file)");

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
  env_run->add_option("--episodes", env_options.episodes, "Episodes")->capture_default_str()->check(positive);
  env_run->add_option("--seed", env_options.seed, "Seed (episode j is reset from it)")->capture_default_str();
  env_run->add_option("--envs", env_options.envs, "Parallel env copies (0 = all cores); results do not depend on it")->capture_default_str()->check(non_negative);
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
    if (const int code = edac::cli::run_train_commands(train_commands); code >= 0) return code;
    if (bench->got_subcommand("update")) return run_bench_update(update_options, hidden, json);
    if (bench->got_subcommand("env")) return run_bench_env(env_bench_options, json);
    if (bench->got_subcommand("data")) return run_bench_data(data_bench_options, json);
    if (collect_cmd->got_subcommand(collect_train)) {
      if (!collect_resume.empty()) {
        for (const CLI::Option* option : collect_run_options)
          if (option->count() > 0)
            throw edac::Error("--resume continues a run as it was started; " + option->get_name() +
                              " cannot be changed (only --steps and --threads can)");
        if (collect_env_option->count() > 0 || collect_out_option->count() > 0)
          throw edac::Error("--resume takes the run directory; do not also give an env or --out");
        return run_collect_train_resume(collect_resume, collect_steps_option->count() > 0 ? collect_train_options.steps : 0,
                                        collect_threads_option->count() > 0 ? collect_train_options.threads : 0);
      }
      if (collect_env_option->count() == 0) throw edac::Error("collect train: the env is required (or --resume DIR)");
      if (collect_out_option->count() == 0) throw edac::Error("collect train: --out is required");
      if (medium_return_option->count() > 0) collect_train_options.medium_return = medium_return;
      return run_collect_train(collect_train_options, collect_hidden);
    }
    if (collect_cmd->got_subcommand(collect_dataset)) return run_collect_dataset(collect_dataset_options);
    if (app.got_subcommand(eval_cmd)) return run_eval(eval_options);
    if (dataset_cmd->got_subcommand(dataset_info)) return run_dataset_info(dataset_options);
    if (dataset_cmd->got_subcommand(dataset_validate)) return run_dataset_validate(dataset_options);
    if (env_cmd->got_subcommand(env_list)) return run_env_list();
    if (env_cmd->got_subcommand(env_info)) return run_env_info(env_options);
    if (env_cmd->got_subcommand(env_run)) return run_env_run(env_options);
  } catch (const edac::Error& e) {
    std::cerr << "edac: error: " << e.what() << "\n";
    return 1;
  } catch (const std::bad_alloc&) {
    std::cerr << "edac: error: out of memory (a smaller ensemble, network, batch or dataset needs less)\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "edac: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
