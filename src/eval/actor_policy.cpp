#include "eval/actor_policy.h"

#include "nn/gemm.h"

namespace edac::eval {

ActorPolicy::ActorPolicy(nn::TanhGaussianActor<float> actor, bool stochastic)
    : actor_(std::move(actor)), ws_(actor_, 1), stochastic_(stochastic), obs_(actor_.obs_dim), act_(actor_.act_dim),
      noise_(actor_.act_dim) {}

void ActorPolicy::reset(std::uint64_t episode_seed) { rng_ = Rng(episode_seed, "behaviour_noise"); }

void ActorPolicy::act(std::span<const double> observation, std::span<double> action) {
  for (int i = 0; i < actor_.obs_dim; ++i) obs_[i] = static_cast<float>(observation[i]);
  if (stochastic_) {
    for (auto& e : noise_) e = static_cast<float>(rng_.normal());
    float log_prob = 0;
    nn::actor_sample(actor_, 1, obs_.data(), noise_.data(), ws_, act_.data(), actor_.act_dim, &log_prob);
    last_log_prob_ = log_prob;
  } else {
    nn::actor_deterministic(actor_, 1, obs_.data(), ws_, act_.data());
    last_log_prob_ = 0;
  }
  for (int k = 0; k < actor_.act_dim; ++k) action[k] = act_[k];
}

env::EvaluationResult evaluate_actor(const nn::TanhGaussianActor<float>& actor, const std::string& env_name,
                                     int episodes, std::uint64_t seed, int num_envs, bool stochastic) {
  return env::evaluate(
      env_name, [&](const env::EnvSpec&) { return std::make_unique<ActorPolicy>(actor, stochastic); }, episodes, seed,
      num_envs, nn::init_kernel_thread);
}

}  // namespace edac::eval
