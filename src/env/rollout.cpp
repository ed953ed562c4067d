#include "env/rollout.h"

#include <cmath>

#include "core/error.h"
#include "core/thread_pool.h"

namespace edac::env {
namespace {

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

UniformPolicy::UniformPolicy(const EnvSpec& spec, std::string stream)
    : low_(spec.action_low), high_(spec.action_high), log_prob_(box_log_prob(spec)), stream_(std::move(stream)) {}

double UniformPolicy::box_log_prob(const EnvSpec& spec) {
  return -spec.act_dim * std::log(spec.action_high - spec.action_low);
}

void UniformPolicy::reset(std::uint64_t episode_seed) { rng_ = Rng(episode_seed, stream_); }

void UniformPolicy::act(std::span<const double>, std::span<double> action) {
  for (auto& a : action) a = rng_.uniform(low_, high_);
}

PolicyFactory random_policy() {
  return [](const EnvSpec& spec) { return std::make_unique<UniformPolicy>(spec, "random_policy"); };
}
PolicyFactory zero_policy() {
  return [](const EnvSpec&) { return std::make_unique<ZeroPolicy>(); };
}

EpisodeResult rollout(Environment& env, Policy& policy, std::uint64_t seed, const StepHook& hook) {
  const EnvSpec& spec = env.spec();
  std::vector<double> obs = env.reset(seed), action(spec.act_dim);
  policy.reset(seed);
  State before;
  EpisodeResult e;
  for (;;) {
    policy.act(obs, action);
    if (hook) before = env.state();  // only datasets need it
    StepResult step = env.step(action);
    e.episode_return += step.reward;
    ++e.length;
    bool go_on = true;
    if (hook) go_on = hook(StepRecord{e.length, obs, action, policy.log_prob(), &before, &step});
    if (step.done() || !go_on) {
      e.terminated = step.terminated;
      e.truncated = step.truncated;
      e.unstable = step.unstable;
      e.stopped = !step.done();
      break;
    }
    obs = std::move(step.observation);
  }
  e.normalized_score = normalized_score(spec, e.episode_return);
  return e;
}

std::uint64_t episode_seed(std::uint64_t seed, int episode) {
  Rng rng(seed ^ (0x9e3779b97f4a7c15ULL * static_cast<std::uint64_t>(episode + 1)), "eval_episode");
  return rng.next_u64();
}

struct EpisodeRunner::Impl {
  std::vector<std::unique_ptr<Environment>> envs;
  std::vector<std::unique_ptr<Policy>> policies;
  ThreadPool pool;
  Impl(int copies, const std::function<void()>& on_thread_start) : pool(copies, on_thread_start) {}
};

EpisodeRunner::EpisodeRunner(const std::string& env_name, const PolicyFactory& make_policy, int num_envs,
                             const std::function<void()>& on_thread_start) {
  require(num_envs >= 1, "the number of parallel envs must be at least 1 (got " + std::to_string(num_envs) + ")");
  impl_ = std::make_unique<Impl>(num_envs, on_thread_start);
  for (int k = 0; k < num_envs; ++k) {
    impl_->envs.push_back(make_env(env_name));
    impl_->policies.push_back(make_policy(impl_->envs.back()->spec()));
  }
}

EpisodeRunner::~EpisodeRunner() = default;

const EnvSpec& EpisodeRunner::spec() const { return impl_->envs[0]->spec(); }
int EpisodeRunner::num_envs() const { return static_cast<int>(impl_->envs.size()); }

std::vector<EpisodeResult> EpisodeRunner::run(int first, int count, std::uint64_t seed,
                                              const std::function<StepHook(int)>& hook_for) {
  std::vector<EpisodeResult> results(static_cast<std::size_t>(count));
  impl_->pool.run(results.size(), [&](std::size_t i, int worker) {
    const int j = first + static_cast<int>(i);
    results[i] = rollout(*impl_->envs[worker], *impl_->policies[worker], episode_seed(seed, j),
                         hook_for ? hook_for(j) : StepHook{});
  });
  return results;
}

EvaluationResult evaluate(const std::string& env_name, const PolicyFactory& make_policy, int episodes,
                          std::uint64_t seed, int num_envs, const std::function<void()>& on_thread_start) {
  require(episodes >= 1, "episodes must be at least 1 (got " + std::to_string(episodes) + ")");
  EpisodeRunner runner(env_name, make_policy, std::min(num_envs, episodes), on_thread_start);
  EvaluationResult result;
  result.env = runner.spec().name;
  result.episodes = runner.run(0, episodes, seed);
  summarise(result);
  return result;
}

}  // namespace edac::env
