// The one rollout: an environment, a policy and a seed make an episode, with an optional hook
// after every step (datasets record rows there, online training updates there). Evaluation,
// dataset collection, online SAC, `edac env run` and the examples all run episodes through it.
//
// Episode j of a seed is reset with episode_seed(seed, j) and its policy is reset with the
// same seed, so results depend only on the seed, never on how many env copies or threads run
// the episodes (EpisodeRunner).
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "env/environment.h"

namespace edac::env {

// A policy as an episode sees it. Each env copy gets its own instance (from a factory), so
// act() needs no locking.
class Policy {
 public:
  virtual ~Policy() = default;
  // Called at the start of every episode with that episode's seed.
  virtual void reset(std::uint64_t /*episode_seed*/) {}
  virtual void act(std::span<const double> observation, std::span<double> action) = 0;
  // log π of the last action act() returned (datasets record it as action_log_probs).
  virtual double log_prob() const { return 0.0; }
};
using PolicyFactory = std::function<std::unique_ptr<Policy>(const EnvSpec&)>;

// Uniform actions in the env's action box from a stream named `stream` and seeded per
// episode (`edac env run --policy random` uses "random_policy", random datasets
// "random_actions"); log_prob() is the box's uniform density.
class UniformPolicy final : public Policy {
 public:
  UniformPolicy(const EnvSpec& spec, std::string stream);
  void reset(std::uint64_t episode_seed) override;
  void act(std::span<const double> observation, std::span<double> action) override;
  double log_prob() const override { return log_prob_; }
  // −|A| · log(high − low).
  static double box_log_prob(const EnvSpec& spec);

 private:
  double low_, high_, log_prob_;
  std::string stream_;
  Rng rng_;
};

PolicyFactory random_policy();  // UniformPolicy on "random_policy"
PolicyFactory zero_policy();    // all-zero actions

// What the step hook sees after each step.
struct StepRecord {
  int t = 0;                              // steps of this episode, this one included
  std::span<const double> observation;    // before the step
  std::span<const double> action;         // as the policy returned it (the env clips it)
  double log_prob = 0;                    // the policy's log_prob() of that action
  const State* before = nullptr;          // qpos and qvel before the step
  const StepResult* result = nullptr;     // reward, next observation, flags
};
// Returns false to end the episode after this step (online training stopping at its step count).
using StepHook = std::function<bool(const StepRecord&)>;

struct EpisodeResult {
  double episode_return = 0;
  int length = 0;
  double normalized_score = 0;
  bool terminated = false, truncated = false, unstable = false;
  bool stopped = false;  // the hook ended it
};

// One episode from reset(seed) to its end (terminated, truncated, unstable or stopped by the hook).
EpisodeResult rollout(Environment& env, Policy& policy, std::uint64_t seed, const StepHook& hook = {});

std::uint64_t episode_seed(std::uint64_t seed, int episode);

// Episodes on K env copies, one worker thread each, each copy with its own policy.
class EpisodeRunner {
 public:
  // `on_thread_start` runs once on every worker (e.g. to set up a policy's kernels).
  EpisodeRunner(const std::string& env_name, const PolicyFactory& policy, int num_envs,
                const std::function<void()>& on_thread_start = {});
  ~EpisodeRunner();
  // Episodes [first, first + count) of `seed`, in parallel; `hook_for(j)` (may be empty)
  // gives episode j's step hook. Results in episode order.
  std::vector<EpisodeResult> run(int first, int count, std::uint64_t seed,
                                 const std::function<StepHook(int episode)>& hook_for = {});
  const EnvSpec& spec() const;
  int num_envs() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct EvaluationResult {
  std::string env;
  std::vector<EpisodeResult> episodes;  // in episode order
  double mean_return = 0, std_return = 0;  // population std, as numpy's default
  double mean_normalized_score = 0, std_normalized_score = 0;
  double mean_length = 0;
  long long total_steps = 0;
};

// `episodes` episodes of `seed` on min(num_envs, episodes) copies of `env_name`, summarised.
EvaluationResult evaluate(const std::string& env_name, const PolicyFactory& policy, int episodes, std::uint64_t seed,
                          int num_envs, const std::function<void()>& on_thread_start = {});

}  // namespace edac::env
