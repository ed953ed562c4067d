// HalfCheetah-v2 (gym half_cheetah.py):
//   obs     qpos[1:] (8) + qvel (9), unclipped
//   reward  (x' − x)/dt − 0.1 Σ a²   (reward_run + reward_ctrl), no alive bonus
//   done    never (only the 1000-step time limit)
//   reset   qpos0 + U(−0.1, 0.1), qvel 0.1 · N(0, 1)
#include "env/envs.h"
#include "env/models.h"

namespace edac::env {
namespace {

EnvSpec half_cheetah_spec() {
  EnvSpec s;
  s.name = "halfcheetah";
  s.obs_dim = 17;
  s.act_dim = 6;
  s.nq = 9;
  s.nv = 9;
  s.frame_skip = 5;
  s.timestep = 0.01;  // the model's <option timestep>; the constructor checks they agree
  s.dt = s.timestep * s.frame_skip;
  s.ref_min_score = -280.178953;
  s.ref_max_score = 12135.0;
  s.ctrl_cost_weight = 0.1;
  s.healthy_reward = 0.0;
  s.observation_names = {"rootz",      "rooty",      "bthigh",     "bshin",      "bfoot",     "fthigh",
                         "fshin",      "ffoot",      "vel_rootx",  "vel_rootz",  "vel_rooty", "vel_bthigh",
                         "vel_bshin",  "vel_bfoot",  "vel_fthigh", "vel_fshin",  "vel_ffoot"};
  s.action_names = {"bthigh", "bshin", "bfoot", "fthigh", "fshin", "ffoot"};
  return s;
}

class HalfCheetah final : public Environment {
 public:
  HalfCheetah() : Environment(half_cheetah_spec(), models::half_cheetah_xml, "half_cheetah.xml") {}
  bool healthy() const override { return true; }

 protected:
  void write_observation(double* out) const override { write_positions_and_velocities(out, 0.0); }
  void add_reset_noise(Rng& rng, double* qpos, double* qvel) const override {
    for (int i = 0; i < spec_.nq; ++i) qpos[i] += rng.uniform(-0.1, 0.1);
    for (int i = 0; i < spec_.nv; ++i) qvel[i] += 0.1 * rng.normal();
  }
};

}  // namespace

EnvEntry half_cheetah_entry() {
  return {half_cheetah_spec(), [] { return std::unique_ptr<Environment>(std::make_unique<HalfCheetah>()); }};
}

}  // namespace edac::env
