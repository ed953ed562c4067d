#include "env/evaluate.h"

#include <cmath>

#include "core/error.h"
#include "core/thread_pool.h"

namespace edac::env {
namespace {

class RandomPolicy final : public Policy {
 public:
  void reset(std::uint64_t episode_seed) override { rng_ = Rng(episode_seed, "random_policy"); }
  void act(std::span<const double>, std::span<double> action) override {
    for (auto& a : action) a = rng_.uniform(-1.0, 1.0);
  }

 private:
  Rng rng_;
};

class ZeroPolicy final : public Policy {
 public:
  void act(std::span<const double>, std::span<double> action) override {
    for (auto& a : action) a = 0.0;
  }
};

void summarise(EvaluationResult& r) {
  const double n = static_cast<double>(r.episodes.size());
  double sr = 0, sn = 0, sl = 0;
  for (const auto& e : r.episodes) {
    sr += e.episode_return;
    sn += e.normalized_score;
    sl += e.length;
    r.total_steps += e.length;
  }
  r.mean_return = sr / n;
  r.mean_normalized_score = sn / n;
  r.mean_length = sl / n;
  double vr = 0, vn = 0;
  for (const auto& e : r.episodes) {
    vr += (e.episode_return - r.mean_return) * (e.episode_return - r.mean_return);
    vn += (e.normalized_score - r.mean_normalized_score) * (e.normalized_score - r.mean_normalized_score);
  }
  // Population std over the evaluated episodes, as numpy's default (D4RL-style reports).
  r.std_return = std::sqrt(vr / n);
  r.std_normalized_score = std::sqrt(vn / n);
}

}  // namespace

PolicyFactory random_policy() {
  return [](const EnvSpec&) { return std::make_unique<RandomPolicy>(); };
}
PolicyFactory zero_policy() {
  return [](const EnvSpec&) { return std::make_unique<ZeroPolicy>(); };
}

std::uint64_t episode_seed(std::uint64_t seed, int episode) {
  Rng rng(seed ^ (0x9e3779b97f4a7c15ULL * static_cast<std::uint64_t>(episode + 1)), "eval_episode");
  return rng.next_u64();
}

EvaluationResult evaluate(const std::string& env_name, const PolicyFactory& make_policy, int episodes,
                          std::uint64_t seed, int num_envs, const std::function<void()>& on_thread_start) {
  require(episodes >= 1, "episodes must be at least 1 (got " + std::to_string(episodes) + ")");
  require(num_envs >= 1, "the number of parallel envs must be at least 1 (got " + std::to_string(num_envs) + ")");
  const int copies = std::min(num_envs, episodes);
  std::vector<std::unique_ptr<Environment>> envs;
  std::vector<std::unique_ptr<Policy>> policies;
  for (int k = 0; k < copies; ++k) {
    envs.push_back(make_env(env_name));
    policies.push_back(make_policy(envs.back()->spec()));
  }
  EvaluationResult result;
  result.env = envs[0]->spec().name;
  result.episodes.resize(episodes);
  ThreadPool pool(copies, on_thread_start);
  pool.run(episodes, [&](std::size_t j, int worker) {
    Environment& env = *envs[worker];
    Policy& policy = *policies[worker];
    const std::uint64_t s = episode_seed(seed, static_cast<int>(j));
    std::vector<double> obs = env.reset(s);
    policy.reset(s);
    std::vector<double> action(env.spec().act_dim);
    EpisodeResult& e = result.episodes[j];
    for (;;) {
      policy.act(obs, action);
      StepResult step = env.step(action);
      e.episode_return += step.reward;
      ++e.length;
      if (step.done()) {
        e.terminated = step.terminated;
        e.truncated = step.truncated;
        e.unstable = step.unstable;
        break;
      }
      obs = std::move(step.observation);
    }
    e.normalized_score = normalized_score(env.spec(), e.episode_return);
  });
  summarise(result);
  return result;
}

}  // namespace edac::env
