// The public edac::Env and edac::run_episode (include/edac/env.h) over env::Environment and
// env::rollout, with an env::Policy adapter over edac::Policy.
#include <edac/env.h>
#include <edac/policy.h>

#include "core/error.h"
#include "env/environment.h"
#include "env/rollout.h"

namespace edac {

struct Env::Impl {
  std::unique_ptr<env::Environment> env;
};

namespace {

EnvStep public_step(const env::StepResult& r) {
  return {r.observation, r.reward, r.terminated, r.truncated || r.unstable};
}

// edac::Policy works in float, the environments in double.
class PublicPolicyAdapter final : public env::Policy {
 public:
  explicit PublicPolicyAdapter(const edac::Policy& policy)
      : policy_(policy), obs_(policy.observation_dim()), action_(policy.action_dim()) {}
  void act(std::span<const double> observation, std::span<double> action) override {
    for (std::size_t i = 0; i < obs_.size(); ++i) obs_[i] = static_cast<float>(observation[i]);
    policy_.act(obs_, action_);
    for (std::size_t i = 0; i < action_.size(); ++i) action[i] = action_[i];
  }

 private:
  const edac::Policy& policy_;
  std::vector<float> obs_, action_;
};

}  // namespace

Env::Env(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Env::Env(Env&&) noexcept = default;
Env& Env::operator=(Env&&) noexcept = default;
Env::~Env() = default;

Env Env::make(const std::string& name_or_d4rl_id) {
  return Env(std::make_unique<Impl>(Impl{env::make_env(name_or_d4rl_id)}));
}

const std::string& Env::name() const { return impl_->env->spec().name; }
int Env::observation_dim() const { return impl_->env->spec().obs_dim; }
int Env::action_dim() const { return impl_->env->spec().act_dim; }
int Env::max_episode_steps() const { return impl_->env->spec().max_episode_steps; }

std::vector<double> Env::reset(std::uint64_t seed) { return impl_->env->reset(seed); }

EnvStep Env::step(std::span<const double> action) { return public_step(impl_->env->step(action)); }

double Env::normalized_score(double episode_return) const {
  return env::normalized_score(impl_->env->spec(), episode_return);
}

EpisodeResult run_episode(Env& env, const Policy& policy, std::uint64_t seed, const StepCallback& on_step) {
  const env::EnvSpec& spec = env.impl_->env->spec();
  if (policy.observation_dim() != spec.obs_dim || policy.action_dim() != spec.act_dim)
    throw Error("run_episode: the policy is for obs " + std::to_string(policy.observation_dim()) + " / act " +
                std::to_string(policy.action_dim()) + ", but " + spec.name + " has " + std::to_string(spec.obs_dim) +
                " / " + std::to_string(spec.act_dim));
  PublicPolicyAdapter adapter(policy);
  env::StepHook hook;
  if (on_step) {
    hook = [&](const env::StepRecord& r) {
      const EnvStep result = public_step(*r.result);
      on_step(EpisodeStep{r.t, r.observation, r.action, &result});
      return true;
    };
  }
  const env::EpisodeResult r = env::rollout(*env.impl_->env, adapter, seed, hook);
  return {r.episode_return, r.length, r.normalized_score};
}

std::uint64_t episode_seed(std::uint64_t seed, int episode) { return env::episode_seed(seed, episode); }

}  // namespace edac
