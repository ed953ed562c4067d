#include "collect/collect.h"
#include "collect/d4rl_policy.h"
#include "collect/rows.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "algo/sac_n.h"
#include "core/data_file.h"
#include "core/error.h"
#include "core/text.h"
#include "core/thread_pool.h"
#include "data/d4rl.h"
#include "data/transitions.h"
#include "env/environment.h"
#include "env/rollout.h"
#include "nn/gemm.h"
#include "eval/actor_policy.h"
#include "policy/actor_file.h"
#include "io/run_lock.h"
#include "io/safetensors.h"
#include "io/state_file.h"

namespace edac::collect {
namespace fs = std::filesystem;

namespace {

// A behaviour policy read once from its file, checked against the env.
struct BehaviourPolicy {
  nn::TanhGaussianActor<float> actor;
  std::map<std::string, std::string> metadata;
  std::string path;
};

BehaviourPolicy load_behaviour_policy(const std::string& path, const env::EnvSpec& s) {
  BehaviourPolicy p;
  p.path = path;
  p.actor = policy::load_actor(path, &p.metadata);
  // Walker2d and HalfCheetah share sizes: the policy's own env says which robot it drives.
  if (p.metadata.count("env") && env::resolve_env_name(p.metadata["env"]) != s.name)
    throw Error(path + ": the policy was trained on " + env::resolve_env_name(p.metadata["env"]) +
                " (its metadata), not " + s.name);
  if (p.actor.obs_dim != s.obs_dim || p.actor.act_dim != s.act_dim)
    throw Error(path + ": the policy is for obs " + std::to_string(p.actor.obs_dim) + " / act " +
                std::to_string(p.actor.act_dim) + ", but " + s.name + " has " + std::to_string(s.obs_dim) + " / " +
                std::to_string(s.act_dim));
  return p;
}

// Whole episodes until `size` rows, then cut; episode j from episode_seed(seed, j), so the
// rows do not depend on the number of env copies. policy nullptr: uniform random actions.
data::DatasetBuilder collect_rows(const std::string& env_name, const BehaviourPolicy* policy, std::int64_t size,
                                  std::uint64_t seed, int num_envs) {
  const env::PolicyFactory factory = [policy](const env::EnvSpec& spec) -> std::unique_ptr<env::Policy> {
    if (policy) return std::make_unique<eval::ActorPolicy>(policy->actor, true);
    return std::make_unique<env::UniformPolicy>(spec, "random_actions");
  };
  env::EpisodeRunner runner(env_name, factory, std::max(1, num_envs), nn::init_kernel_thread);
  const env::EnvSpec& s = runner.spec();
  const int K = runner.num_envs();
  data::DatasetBuilder all(s.obs_dim, s.act_dim, s.nq, s.nv, size + s.max_episode_steps);
  for (int first = 0; all.rows() < size; first += K) {
    std::vector<data::DatasetBuilder> batch(K, data::DatasetBuilder(s.obs_dim, s.act_dim, s.nq, s.nv, s.max_episode_steps));
    runner.run(first, K, seed, [&](int j) { return record_rows(batch[j - first], s.max_episode_steps); });
    for (auto& ep : batch) {
      if (all.rows() >= size) break;
      const auto& d = ep.dataset();
      for (std::int64_t i = 0; i < d.rows; ++i) all.append_row(d, i);
    }
  }
  all.truncate(size);
  return all;
}

}  // namespace

DatasetReturn dataset_return(const std::string& env_name, const nn::TanhGaussianActor<float>& actor,
                             std::int64_t size, std::uint64_t seed, int num_envs) {
  const env::PolicyFactory factory = [&actor](const env::EnvSpec&) -> std::unique_ptr<env::Policy> {
    return std::make_unique<eval::ActorPolicy>(actor, true);
  };
  env::EpisodeRunner runner(env_name, factory, std::max(1, num_envs), nn::init_kernel_thread);
  const int K = runner.num_envs();
  // collect_rows' episodes in its order; an episode is in the file whole if it ends by row `size`.
  DatasetReturn r;
  double sum = 0;
  std::int64_t rows = 0;
  for (int first = 0; rows < size; first += K)
    for (const env::EpisodeResult& e : runner.run(first, K, seed)) {
      if (rows >= size) break;
      rows += e.length;
      if (rows <= size) {
        sum += e.episode_return;
        ++r.episodes;
      }
    }
  r.mean_return = r.episodes > 0 ? sum / r.episodes : 0.0;
  return r;
}

CollectDatasetResult collect_dataset(const CollectDatasetOptions& o) {
  const std::string env_name = env::resolve_env_name(o.env);
  if (std::find(data::dataset_kinds().begin(), data::dataset_kinds().end(), o.kind) == data::dataset_kinds().end()) {
    throw Error("unknown dataset kind '" + o.kind + "'; valid: " + join(data::dataset_kinds()));
  }
  require(o.size >= 2, "--size must be at least 2");
  require(!o.out.empty(), "--out is required");
  prepare_output(o.out, false, o.overwrite);
  const int K = o.num_envs > 0 ? o.num_envs : available_cores();
  CollectDatasetResult result;
  data::D4rlDataset out;

  auto policy_for = [&](const std::string& given, const char* which) {
    if (!given.empty()) return given;
    // The shipped one, wherever edac is installed or built (an Error lists where it looked).
    return data_file("policies/" + env_name + "/" + which + ".safetensors");
  };
  const env::EnvSpec spec = env::env_spec(env_name);
  if (o.kind == "random" || o.kind == "medium" || o.kind == "expert") {
    std::optional<BehaviourPolicy> policy;
    if (o.kind != "random")
      policy = load_behaviour_policy(policy_for(o.kind == "medium" ? o.medium_policy : o.expert_policy, o.kind.c_str()),
                                     spec);
    auto rows = collect_rows(env_name, policy ? &*policy : nullptr, o.size, o.seed, K);
    out = rows.dataset();
    out.metadata = base_metadata(env_name, o.kind, o.seed);
    if (policy) {
      out.metadata["algorithm"] = "SAC";
      out.metadata["policy_file"] = fs::path(policy->path).filename().string();
      if (policy->metadata.count("eval_return")) out.metadata["policy_return"] = policy->metadata["eval_return"];
      if (policy->metadata.count("steps")) out.metadata["policy_steps"] = policy->metadata["steps"];
      add_policy_metadata(out, policy->actor, policy->metadata);
    }
  } else if (o.kind == "medium-expert") {
    const BehaviourPolicy medium = load_behaviour_policy(policy_for(o.medium_policy, "medium"), spec);
    const BehaviourPolicy expert = load_behaviour_policy(policy_for(o.expert_policy, "expert"), spec);
    auto first = collect_rows(env_name, &medium, o.size, o.seed, K);
    auto second = collect_rows(env_name, &expert, o.size, o.seed + 1, K);
    // stitch_dataset.py: the first file up to the end of its last complete episode, then the second, cut to 2 × size.
    const auto& a = first.dataset();
    std::int64_t keep = 0;
    for (std::int64_t i = 0; i < a.rows; ++i)
      if (a.terminals[i] || a.timeouts[i]) keep = i + 1;
    first.truncate(keep);
    const auto& b = second.dataset();
    for (std::int64_t i = 0; i < b.rows && first.rows() < 2 * o.size; ++i) first.append_row(b, i);
    out = first.dataset();
    out.metadata = base_metadata(env_name, o.kind, o.seed);
    out.metadata["medium_policy"] = fs::path(medium.path).filename().string();
    out.metadata["expert_policy"] = fs::path(expert.path).filename().string();
    out.metadata["expert_seed"] = std::to_string(o.seed + 1);  // the expert half's episodes
  } else {
    require(!o.run_dir.empty(), "the " + o.kind + " dataset comes from a `edac collect train` run: pass --run DIR");
    const fs::path run(o.run_dir);
    out = data::read_d4rl((run / "buffer.hdf5").string());
    const nlohmann::json summary = read_summary(run);
    const std::string run_env = summary.value("env", std::string());
    if (!run_env.empty() && env::resolve_env_name(run_env) != spec.name)
      throw Error(o.run_dir + ": a " + env::resolve_env_name(run_env) + " run (its collect.json), not " + spec.name +
                  "; its buffer makes " + env::resolve_env_name(run_env) + " " + o.kind + " data");
    // medium-replay: the buffer until the medium checkpoint; full-replay: the replay buffer at
    // the end of training, i.e. its newest buffer_size rows.
    std::int64_t first = 0, rows = out.rows;
    if (o.kind == "medium-replay") {
      rows = summary.value("medium_step", std::int64_t{-1});
      if (rows <= 0)
        throw Error(o.run_dir + ": no medium checkpoint chosen in its collect.json (edac collect select " + o.run_dir +
                    " chooses one)");
      // The buffer holds a row per step: a medium step past its end is a collect.json that does
      // not belong to this buffer (an old run's), refused rather than read past the end.
      if (rows > out.rows)
        throw Error(o.run_dir + ": collect.json's medium_step " + std::to_string(rows) + " is past the " +
                    std::to_string(out.rows) + " rows of buffer.hdf5 (files of two runs?); run edac collect select " +
                    o.run_dir + " again");
      rows = std::min(rows, summary.value("buffer_size", rows));
      first = summary.value("medium_step", rows) - rows;
    } else {
      rows = std::min(rows, summary.value("buffer_size", rows));
      first = out.rows - rows;
    }
    data::DatasetBuilder b(out.obs_dim, out.act_dim, out.nq, out.nv, rows);
    for (std::int64_t i = first; i < first + rows; ++i) b.append_row(out, i);
    out = b.dataset();
    // A replay file is the run's buffer: its seed is the run's training seed (--seed and --size
    // do not apply to it).
    const std::uint64_t run_seed = summary.value("seed", std::uint64_t{0});
    out.metadata = base_metadata(env_name, o.kind, run_seed);
    out.metadata["algorithm"] = "SAC";
  }
  const auto stats = data::return_stats(data::split_episodes(out));
  result.rows = out.rows;
  result.episodes = stats.episodes;
  result.mean_return = stats.mean;
  data::write_d4rl(o.out, out);
  return result;
}

}  // namespace edac::collect
