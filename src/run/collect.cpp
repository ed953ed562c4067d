#include "run/collect.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "algo/sac_n.h"
#include "core/error.h"
#include "core/thread_pool.h"
#include "data/d4rl.h"
#include "data/transitions.h"
#include "env/environment.h"
#include "env/evaluate.h"
#include "nn/gemm.h"
#include "run/evaluation.h"
#include "run/policy_io.h"

namespace edac::run {
namespace fs = std::filesystem;

namespace {

void prepare_output(const fs::path& path, bool is_dir, bool overwrite) {
  if (fs::exists(path)) {
    const bool non_empty = is_dir ? !fs::is_empty(path) : true;
    if (non_empty && !overwrite)
      throw Error(path.string() + " already exists; refusing to overwrite it (pass --overwrite to replace it)");
  }
  if (is_dir) fs::create_directories(path);
  else if (path.has_parent_path()) fs::create_directories(path.parent_path());
}

// D4RL's marking (collect_data.py): a timeout at the step limit, even if the robot fell on
// it; otherwise a terminal when the env terminated. An unstable simulation is cut like a timeout.
void mark(const env::StepResult& r, int steps_in_episode, int max_steps, bool& terminal, bool& timeout) {
  timeout = steps_in_episode >= max_steps || r.unstable;
  terminal = r.terminated && !timeout;
}

// The rows of one episode of `policy` (nullptr: uniform random actions) from `seed`.
data::DatasetBuilder run_episode(env::Environment& e, ActorPolicy* policy, std::uint64_t seed) {
  const env::EnvSpec& s = e.spec();
  data::DatasetBuilder out(s.obs_dim, s.act_dim, s.nq, s.nv, s.max_episode_steps);
  std::vector<double> obs = e.reset(seed), action(s.act_dim);
  Rng random(seed, "random_actions");
  if (policy) policy->reset(seed);
  const double uniform_log_prob = -s.act_dim * std::log(s.action_high - s.action_low);
  for (int t = 1;; ++t) {
    double log_prob = uniform_log_prob;
    if (policy) {
      policy->act(obs, action);
      log_prob = policy->last_log_prob();
    } else {
      for (auto& a : action) a = random.uniform(s.action_low, s.action_high);
    }
    const env::State before = e.state();
    const env::StepResult r = e.step(action);
    bool terminal = false, timeout = false;
    mark(r, t, s.max_episode_steps, terminal, timeout);
    out.append(obs.data(), action.data(), r.reward, r.observation.data(), terminal, timeout, before.qpos.data(),
                    before.qvel.data(), log_prob);
    if (r.done()) break;
    obs = r.observation;
  }
  return out;
}

// A behaviour policy read once from its file, checked against the env.
struct BehaviourPolicy {
  nn::TanhGaussianActor<float> actor;
  std::map<std::string, std::string> metadata;
  std::string path;
};

BehaviourPolicy load_behaviour_policy(const std::string& path, const env::EnvSpec& s) {
  BehaviourPolicy p;
  p.path = path;
  p.actor = load_actor(path, &p.metadata);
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
  const int K = std::max(1, num_envs);
  std::vector<std::unique_ptr<env::Environment>> envs;
  std::vector<std::unique_ptr<ActorPolicy>> policies;
  for (int k = 0; k < K; ++k) {
    envs.push_back(env::make_env(env_name));
    if (policy) policies.push_back(std::make_unique<ActorPolicy>(policy->actor, true));
  }
  const env::EnvSpec& s = envs[0]->spec();
  data::DatasetBuilder all(s.obs_dim, s.act_dim, s.nq, s.nv, size + s.max_episode_steps);
  ThreadPool pool(K, nn::init_kernel_thread);
  for (int first = 0; all.rows() < size; first += K) {
    std::vector<data::DatasetBuilder> batch(K, data::DatasetBuilder(s.obs_dim, s.act_dim, s.nq, s.nv));
    pool.run(K, [&](std::size_t k, int worker) {
      batch[k] = run_episode(*envs[worker], policy ? policies[worker].get() : nullptr,
                             env::episode_seed(seed, first + static_cast<int>(k)));
    });
    for (auto& ep : batch) {
      if (all.rows() >= size) break;
      const auto& d = ep.dataset();
      for (std::int64_t i = 0; i < d.rows; ++i) all.append_row(d, i);
    }
  }
  all.truncate(size);
  return all;
}

std::map<std::string, std::string> base_metadata(const std::string& env, const std::string& kind, std::uint64_t seed) {
  return {{"env", env}, {"kind", kind}, {"seed", std::to_string(seed)}, {"edac_version", EDAC_VERSION},
          {"version", "v2"}};
}

}  // namespace

const std::vector<std::string>& dataset_kinds() {
  static const std::vector<std::string> kinds = {"random",        "medium",      "expert",
                                                 "medium-expert", "medium-replay", "full-replay"};
  return kinds;
}

CollectTrainResult collect_train(const CollectTrainOptions& o, const std::function<void(const CheckpointRecord&)>& progress) {
  require(o.steps >= 1, "--steps must be at least 1");
  require(o.checkpoint_every >= 1, "--checkpoint-every must be at least 1");
  require(!o.out_dir.empty(), "--out is required");
  const fs::path dir(o.out_dir);
  prepare_output(dir, true, o.overwrite);
  fs::create_directories(dir / "policies");

  auto e = env::make_env(o.env);
  const env::EnvSpec spec = e->spec();
  const double medium_return = o.medium_return.value_or(spec.ref_max_score / 3.0);

  algo::SacNConfig config;
  config.obs_dim = spec.obs_dim;
  config.act_dim = spec.act_dim;
  config.num_critics = 2;
  config.eta = 0;
  config.critic_hidden = config.actor_hidden = o.hidden;
  config.batch_size = o.batch_size;
  config.seed = o.seed;
  const int threads = o.threads > 0 ? o.threads : available_cores();
  ThreadPool pool(threads, nn::init_kernel_thread);
  algo::SacN<float> learner(config, pool);

  data::DatasetBuilder buffer(spec.obs_dim, spec.act_dim, spec.nq, spec.nv, o.steps);
  Rng sampler(o.seed, "sampling"), random(o.seed, "random_actions"), noise(o.seed, "behaviour_noise");
  data::SampledBatch batch;
  CollectTrainResult result;
  std::ofstream log(dir / "training_log.jsonl");
  const auto start = std::chrono::steady_clock::now();

  int episode = 0, t = 0;
  std::vector<double> obs = e->reset(env::episode_seed(o.seed, episode)), action(spec.act_dim);
  nn::ActorWorkspace<float> ws(learner.actor(), 1);
  std::vector<float> obs_f(spec.obs_dim), act_f(spec.act_dim), eps(spec.act_dim);
  const double uniform_log_prob = -spec.act_dim * std::log(2.0);
  for (std::int64_t step = 1; step <= o.steps; ++step) {
    double log_prob = uniform_log_prob;
    if (step <= o.start_steps) {
      for (auto& a : action) a = random.uniform(-1.0, 1.0);
    } else {
      for (int i = 0; i < spec.obs_dim; ++i) obs_f[i] = static_cast<float>(obs[i]);
      for (auto& x : eps) x = static_cast<float>(noise.normal());
      float lp = 0;
      nn::actor_sample(learner.actor(), 1, obs_f.data(), eps.data(), ws, act_f.data(), spec.act_dim, &lp);
      for (int k = 0; k < spec.act_dim; ++k) action[k] = act_f[k];
      log_prob = lp;
    }
    const env::State before = e->state();
    const env::StepResult r = e->step(action);
    ++t;
    bool terminal = false, timeout = false;
    mark(r, t, spec.max_episode_steps, terminal, timeout);
    buffer.append(obs.data(), action.data(), r.reward, r.observation.data(), terminal, timeout, before.qpos.data(),
                  before.qvel.data(), log_prob);
    if (r.done()) {
      obs = e->reset(env::episode_seed(o.seed, ++episode));
      t = 0;
    } else {
      obs = r.observation;
    }

    if (step >= o.start_steps && buffer.rows() >= 1) {
      buffer.sample(sampler, o.batch_size, batch);
      learner.update({batch.observations, batch.actions, batch.rewards, batch.next_observations, batch.terminals});
    }

    if (step % o.checkpoint_every == 0 || step == o.steps) {
      const auto snapshot = learner.actor();
      const auto eval = evaluate_actor(snapshot, o.env, o.eval_episodes, o.seed + 7777, std::min(threads, o.eval_episodes));
      CheckpointRecord rec;
      rec.step = step;
      rec.eval_return = eval.mean_return;
      rec.normalized_score = eval.mean_normalized_score;
      char name[64];
      std::snprintf(name, sizeof(name), "step_%08lld.safetensors", static_cast<long long>(step));
      rec.file = (dir / "policies" / name).string();
      std::map<std::string, std::string> meta = base_metadata(spec.name, "checkpoint", o.seed);
      meta["steps"] = std::to_string(step);
      meta["eval_return"] = std::to_string(eval.mean_return);
      meta["eval_normalized_score"] = std::to_string(eval.mean_normalized_score);
      meta["eval_episodes"] = std::to_string(o.eval_episodes);
      save_actor(rec.file, snapshot, meta);
      result.checkpoints.push_back(rec);
      if (result.medium_step < 0 && eval.mean_return >= medium_return) {
        result.medium_step = step;
        result.medium = rec;
        fs::copy_file(rec.file, dir / "medium.safetensors", fs::copy_options::overwrite_existing);
      }
      if (result.expert.file.empty() || rec.eval_return > result.expert.eval_return) {
        result.expert = rec;
        fs::copy_file(rec.file, dir / "expert.safetensors", fs::copy_options::overwrite_existing);
      }
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      log << nlohmann::json{{"step", step}, {"eval_return", eval.mean_return},
                            {"normalized_score", eval.mean_normalized_score}, {"alpha", learner.alpha()},
                            {"seconds", seconds}}.dump()
          << "\n";
      log.flush();
      if (progress) progress(rec);
    }
  }
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  data::D4rlDataset full = buffer.dataset();
  full.metadata = base_metadata(spec.name, "full-replay", o.seed);
  full.metadata["algorithm"] = "SAC";
  data::write_d4rl((dir / "buffer.hdf5").string(), full);
  nlohmann::json summary{{"env", spec.name},
                         {"steps", o.steps},
                         {"seed", o.seed},
                         {"hidden", o.hidden},
                         {"medium_return_threshold", medium_return},
                         {"medium_step", result.medium_step},
                         {"medium_eval_return", result.medium.eval_return},
                         {"expert_step", result.expert.step},
                         {"expert_eval_return", result.expert.eval_return},
                         {"seconds", result.seconds}};
  write_file_atomically((dir / "collect.json").string(), summary.dump(2) + "\n");
  return result;
}

CollectDatasetResult collect_dataset(const CollectDatasetOptions& o) {
  const std::string env_name = env::resolve_env_name(o.env);
  if (std::find(dataset_kinds().begin(), dataset_kinds().end(), o.kind) == dataset_kinds().end()) {
    std::string list;
    for (const auto& k : dataset_kinds()) list += (list.empty() ? "" : ", ") + k;
    throw Error("unknown dataset kind '" + o.kind + "'; valid: " + list);
  }
  require(o.size >= 2, "--size must be at least 2");
  require(!o.out.empty(), "--out is required");
  prepare_output(o.out, false, o.overwrite);
  const int K = o.num_envs > 0 ? o.num_envs : available_cores();
  CollectDatasetResult result;
  data::D4rlDataset out;

  auto policy_for = [&](const std::string& given, const char* which) {
    if (!given.empty()) return given;
    throw Error("the " + o.kind + " dataset needs a " + which + " policy: pass --" + which +
                "-policy FILE (the shipped ones are policies/" + env_name + "/" + which + ".safetensors)");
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
      out.metadata["policy"] = fs::path(policy->path).filename().string();
      if (policy->metadata.count("eval_return")) out.metadata["policy_return"] = policy->metadata["eval_return"];
      if (policy->metadata.count("steps")) out.metadata["policy_steps"] = policy->metadata["steps"];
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
  } else {
    require(!o.run_dir.empty(), "the " + o.kind + " dataset comes from a `edac collect train` run: pass --run DIR");
    const fs::path run(o.run_dir);
    out = data::read_d4rl((run / "buffer.hdf5").string());
    std::int64_t rows = out.rows;
    if (o.kind == "medium-replay") {
      std::ifstream in(run / "collect.json");
      if (!in) throw Error((run / "collect.json").string() + ": missing (not a collect train directory?)");
      const auto summary = nlohmann::json::parse(in);
      rows = summary.at("medium_step").get<std::int64_t>();
      if (rows <= 0) throw Error(o.run_dir + ": that run never reached the medium return; no medium-replay data");
    }
    data::DatasetBuilder b(out.obs_dim, out.act_dim, out.nq, out.nv, rows);
    for (std::int64_t i = 0; i < rows; ++i) b.append_row(out, i);
    out = b.dataset();
    out.metadata = base_metadata(env_name, o.kind, o.seed);
    out.metadata["algorithm"] = "SAC";
  }
  const auto stats = data::return_stats(data::split_episodes(out));
  result.rows = out.rows;
  result.episodes = stats.episodes;
  result.mean_return = stats.mean;
  data::write_d4rl(o.out, out);
  return result;
}

}  // namespace edac::run
