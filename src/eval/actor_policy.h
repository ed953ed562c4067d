// Evaluating an actor in the environments: a policy adapter for env::evaluate, deterministic
// (max_action · tanh(μ), as D4RL scores are reported) or sampled.
#pragma once
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "core/rng.h"
#include "env/rollout.h"
#include "nn/actor.h"

namespace edac::eval {

class ActorPolicy final : public env::Policy {
 public:
  ActorPolicy(nn::TanhGaussianActor<float> actor, bool stochastic);
  void reset(std::uint64_t episode_seed) override;
  void act(std::span<const double> observation, std::span<double> action) override;
  // log π of the last sampled action (0 for the deterministic policy).
  double log_prob() const override { return last_log_prob_; }

 private:
  nn::TanhGaussianActor<float> actor_;
  nn::ActorWorkspace<float> ws_;
  bool stochastic_;
  std::vector<float> obs_, act_, noise_;
  Rng rng_;
  double last_log_prob_ = 0;
};

// `episodes` episodes of `actor` on `num_envs` env copies; results depend only on the seed.
env::EvaluationResult evaluate_actor(const nn::TanhGaussianActor<float>& actor, const std::string& env_name,
                                     int episodes, std::uint64_t seed, int num_envs, bool stochastic = false);

}  // namespace edac::eval
