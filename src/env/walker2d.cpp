// Walker2d-v2 (gym walker2d.py):
//   obs     qpos[1:] (8) + clip(qvel, −10, 10) (9)
//   reward  (x' − x)/dt + 1 − 1e-3 Σ a²   (the +1 also on the terminal step)
//   healthy 0.8 < qpos[1] < 2.0 and −1 < qpos[2] < 1 (v2 has no finiteness check; NaN fails it)
//   reset   qpos0 + U(±0.005), qvel U(±0.005)

#include "env/envs.h"
#include "env/models.h"

namespace edac::env {
namespace {

EnvSpec walker2d_spec() {
  EnvSpec s;
  s.name = "walker2d";
  s.obs_dim = 17;
  s.act_dim = 6;
  s.nq = 9;
  s.nv = 9;
  s.frame_skip = 4;
  s.timestep = 0.002;  // the model's <option timestep>; the constructor checks they agree
  s.dt = s.timestep * s.frame_skip;
  s.ref_min_score = 1.629008;
  s.ref_max_score = 4592.3;
  s.ctrl_cost_weight = 1e-3;
  s.healthy_reward = 1.0;
  s.observation_names = {"rootz",          "rooty",         "thigh",          "leg",           "foot",
                         "thigh_left",     "leg_left",      "foot_left",      "vel_rootx",     "vel_rootz",
                         "vel_rooty",      "vel_thigh",     "vel_leg",        "vel_foot",      "vel_thigh_left",
                         "vel_leg_left",   "vel_foot_left"};
  s.action_names = {"thigh", "leg", "foot", "thigh_left", "leg_left", "foot_left"};
  return s;
}

class Walker2d final : public Environment {
 public:
  Walker2d() : Environment(walker2d_spec(), models::walker2d_xml, "walker2d.xml") {}

  bool healthy() const override {
    const double height = qpos()[1], angle = qpos()[2];
    return height > 0.8 && height < 2.0 && angle > -1.0 && angle < 1.0;
  }

 protected:
  void write_observation(double* out) const override { write_positions_and_velocities(out, 10.0); }
  void add_reset_noise(Rng& rng, double* qpos, double* qvel) const override {
    add_uniform_noise(rng, spec_.nq, spec_.nv, 0.005, 0.005, qpos, qvel);
  }
};

}  // namespace

EnvEntry walker2d_entry() {
  return {walker2d_spec(), [] { return std::unique_ptr<Environment>(std::make_unique<Walker2d>()); }};
}

}  // namespace edac::env
