// The MuJoCo locomotion environments edac trains and evaluates on (halfcheetah, hopper,
// walker2d with gym v2's rules, as D4RL's -v2 datasets), for applications that drive one with
// a policy:
//
//   #include <edac/env.h>
//   #include <edac/policy.h>
//   edac::Env env = edac::Env::make("hopper-medium-v2");        // an env name or a D4RL id
//   edac::Policy policy = edac::Policy::load("policies/hopper/expert.safetensors");
//   edac::EpisodeResult r = edac::run_episode(env, policy, /*seed=*/0);
//   // r.episode_return, r.length, r.normalized_score (D4RL's 100 · (R − random) / (expert − random))
//
// run_episode is the same rollout `edac eval` uses: `edac eval --seed S` resets its episode j
// with episode_seed(S, j), so run_episode(env, policy, episode_seed(S, j)) is that episode. Errors throw std::runtime_error with the reason. These come with the edac
// engine (MuJoCo): inside the edac build, link edac_engine; the installed edac::policy alone
// has no environments.
#pragma once
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace edac {

class Policy;

struct EnvStep {
  std::vector<double> observation;
  double reward = 0;
  bool terminated = false;  // the env's own rule (e.g. the hopper fell); D4RL's `terminals`
  bool truncated = false;   // the time limit (1000 steps) or an unstable simulation
  bool done() const { return terminated || truncated; }
};

struct EpisodeResult {
  double episode_return = 0;
  int length = 0;
  double normalized_score = 0;
};

// What a step callback sees: the step number (1 for the first), the observation acted on,
// the action, and the step's result.
struct EpisodeStep {
  int t = 0;
  std::span<const double> observation;
  std::span<const double> action;
  const EnvStep* result = nullptr;
};
using StepCallback = std::function<void(const EpisodeStep&)>;

class Env {
 public:
  // Accepts halfcheetah, hopper, walker2d or a D4RL id starting with one; an unknown name
  // throws, listing the known ones.
  static Env make(const std::string& name_or_d4rl_id);
  Env(Env&&) noexcept;
  Env& operator=(Env&&) noexcept;
  ~Env();

  const std::string& name() const;
  int observation_dim() const;
  int action_dim() const;
  int max_episode_steps() const;

  // Starts an episode with the reset noise drawn from `seed`; returns the first observation.
  std::vector<double> reset(std::uint64_t seed);
  // One step; `action` has action_dim() finite values and is clipped to [−1, 1].
  EnvStep step(std::span<const double> action);

  // D4RL's normalised score of an episode return.
  double normalized_score(double episode_return) const;

 private:
  friend EpisodeResult run_episode(Env&, const Policy&, std::uint64_t, const StepCallback&);
  struct Impl;
  explicit Env(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// One episode from env.reset(seed) until it terminates or is truncated, acting with the
// policy's deterministic action; `on_step` (optional) runs after every step.
EpisodeResult run_episode(Env& env, const Policy& policy, std::uint64_t seed, const StepCallback& on_step = {});

// The reset seed of episode `episode` (0, 1, ...) of `edac eval --seed seed` (and of `edac env
// run`, `edac render`, the Python env's reset(seed=seed) followed by reset()s).
std::uint64_t episode_seed(std::uint64_t seed, int episode);

}  // namespace edac
