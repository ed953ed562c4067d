// MuJoCo locomotion environments with gym v2's rules, the ones D4RL's -v2 datasets were
// collected with and its scores assume (docs/environments.md#the-three-environments): observation layout,
// rewards from the x position before and after a step, healthy conditions with strict
// inequalities, the +1 alive reward also on the terminal step, reset noise qpos first then
// qvel, actions clipped to [−1, 1] before use (and the control cost on the clipped action, as
// D4RL's wrapper), truncation at 1000 steps (not a terminal).
//
// Each environment owns its mjModel (compiled from an MJCF string built into the binary) and
// mjData; copies run independently on separate threads.
#pragma once
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/rng.h"

struct mjModel_;
struct mjData_;

namespace edac::env {

struct EnvSpec {
  std::string name;  // halfcheetah, hopper, walker2d
  int obs_dim = 0;
  int act_dim = 0;
  int nq = 0, nv = 0;
  double action_low = -1.0, action_high = 1.0;
  int frame_skip = 1;
  double timestep = 0;  // MuJoCo's step
  double dt = 0;        // one env step = frame_skip · timestep
  int max_episode_steps = 1000;
  double ref_min_score = 0, ref_max_score = 0;  // D4RL's random and expert reference returns
  double ctrl_cost_weight = 0;
  double healthy_reward = 0;
  std::vector<std::string> observation_names, action_names;
};

// reward = forward + healthy − ctrl_cost
struct RewardTerms {
  double forward = 0;    // (x_after − x_before) / dt
  double healthy = 0;    // the alive bonus
  double ctrl_cost = 0;  // weight · Σ clip(a)²
};

struct StepResult {
  std::vector<double> observation;
  double reward = 0;
  bool terminated = false;  // the env's own rule (unhealthy); D4RL's `terminals`
  bool truncated = false;   // the 1000-step time limit; D4RL's `timeouts`
  bool unstable = false;    // MuJoCo warned (bad qpos/qvel/qacc) or the state went non-finite
  RewardTerms terms;
  double x_before = 0, x_after = 0;
  bool done() const { return terminated || truncated || unstable; }
};

struct State {
  std::vector<double> qpos, qvel;
};

class Environment {
 public:
  virtual ~Environment();
  Environment(const Environment&) = delete;
  Environment& operator=(const Environment&) = delete;

  const EnvSpec& spec() const { return spec_; }

  // Starts an episode: MuJoCo's reset (of what a step reads), then the env's noise on qpos (drawn first) and qvel,
  // from a stream seeded by `seed`. Returns the observation.
  std::vector<double> reset(std::uint64_t seed);
  // One env step with `action` (act_dim values, finite; clipped to [−1, 1]).
  StepResult step(std::span<const double> action);

  State state() const;
  // Sets qpos and qvel (then mj_forward), as gym's set_state. Does not start an episode.
  void set_state(const State& state);
  std::vector<double> observation() const;
  // The env's healthy rule on the current state (always true for HalfCheetah).
  virtual bool healthy() const = 0;
  int elapsed_steps() const { return elapsed_steps_; }

  const mjModel_* model() const { return model_; }
  mjData_* data() { return data_; }

 protected:
  Environment(EnvSpec spec, const char* model_xml, const char* model_file_name);
  virtual void write_observation(double* out) const = 0;
  virtual void add_reset_noise(Rng& rng, double* qpos, double* qvel) const = 0;
  const double* qpos() const;
  const double* qvel() const;
  // gym's observation for these envs: qpos without rootx, then qvel, clipped to
  // ±velocity_clip when it is positive (0: unclipped).
  void write_positions_and_velocities(double* out, double velocity_clip) const;
  // qpos += U(±qpos_scale), then qvel += U(±qvel_scale), in that order (gym's draw order).
  static void add_uniform_noise(Rng& rng, int nq, int nv, double qpos_scale, double qvel_scale, double* qpos,
                                double* qvel);

  EnvSpec spec_;

 private:
  void reset_data();  // mj_resetData's effect on everything a step reads (environment.cpp)
  mjModel_* model_ = nullptr;
  mjData_* data_ = nullptr;
  int elapsed_steps_ = 0;
  bool episode_running_ = false;
  std::vector<double> clipped_action_;
};

// The environments edac knows, by their names.
const std::vector<std::string>& env_names();
// Accepts an env name (halfcheetah, hopper, walker2d) or a D4RL id that starts with one
// (hopper-medium-v2, halfcheetah-medium-expert-v0, walker2d-random-v2, ...); throws an Error
// listing the known names otherwise.
std::string resolve_env_name(const std::string& name_or_d4rl_id);
std::unique_ptr<Environment> make_env(const std::string& name_or_d4rl_id);
EnvSpec env_spec(const std::string& name_or_d4rl_id);

// MuJoCo's version as an integer (222 for 2.2.2).
int mujoco_version();

// D4RL's normalised score: 100 · (R − min) / (max − min).
double normalized_score(const EnvSpec& spec, double episode_return);

}  // namespace edac::env
