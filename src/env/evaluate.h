// Parallel evaluation: M episodes of a policy across K environment copies on worker threads.
// Episode j is reset with episode_seed(seed, j) and its policy is reset with the same seed,
// so every result depends only on the seed, not on K or the thread count.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "env/environment.h"

namespace edac::env {

// A policy as the evaluator sees it. Each env copy gets its own instance (from a factory),
// so act() needs no locking.
class Policy {
 public:
  virtual ~Policy() = default;
  // Called at the start of every episode with that episode's seed.
  virtual void reset(std::uint64_t /*episode_seed*/) {}
  virtual void act(std::span<const double> observation, std::span<double> action) = 0;
};
using PolicyFactory = std::function<std::unique_ptr<Policy>(const EnvSpec&)>;

// Uniform actions in [−1, 1] from a stream seeded per episode; all-zero actions.
PolicyFactory random_policy();
PolicyFactory zero_policy();

struct EpisodeResult {
  double episode_return = 0;
  int length = 0;
  double normalized_score = 0;
  bool terminated = false, truncated = false, unstable = false;
};

struct EvaluationResult {
  std::string env;
  std::vector<EpisodeResult> episodes;  // in episode order
  double mean_return = 0, std_return = 0;
  double mean_normalized_score = 0, std_normalized_score = 0;
  double mean_length = 0;
  long long total_steps = 0;
};

std::uint64_t episode_seed(std::uint64_t seed, int episode);

// Runs `episodes` episodes on `num_envs` copies of `env_name` (one worker thread each).
// `on_thread_start` runs once on every worker (e.g. to set up a policy's kernels).
EvaluationResult evaluate(const std::string& env_name, const PolicyFactory& policy, int episodes, std::uint64_t seed,
                          int num_envs, const std::function<void()>& on_thread_start = {});

}  // namespace edac::env
