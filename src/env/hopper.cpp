// Hopper-v2 (gym hopper.py):
//   obs     qpos[1:] (5) + clip(qvel, −10, 10) (6)
//   reward  (x' − x)/dt + 1 − 1e-3 Σ a²   (the +1 also on the terminal step)
//   healthy all finite(qpos, qvel), all |(qpos, qvel)[2:]| < 100, qpos[1] > 0.7, |qpos[2]| < 0.2
//   reset   qpos0 + U(±0.005), qvel U(±0.005)
#include <cmath>

#include "env/envs.h"
#include "env/models.h"

namespace edac::env {
namespace {

EnvSpec hopper_spec() {
  EnvSpec s;
  s.name = "hopper";
  s.obs_dim = 11;
  s.act_dim = 3;
  s.nq = 6;
  s.nv = 6;
  s.frame_skip = 4;
  s.timestep = 0.002;  // the model's <option timestep>; the constructor checks they agree
  s.dt = s.timestep * s.frame_skip;
  s.ref_min_score = -20.272305;
  s.ref_max_score = 3234.3;
  s.ctrl_cost_weight = 1e-3;
  s.healthy_reward = 1.0;
  s.observation_names = {"rootz",     "rooty",     "thigh",     "leg",     "foot",    "vel_rootx",
                         "vel_rootz", "vel_rooty", "vel_thigh", "vel_leg", "vel_foot"};
  s.action_names = {"thigh", "leg", "foot"};
  return s;
}

class Hopper final : public Environment {
 public:
  Hopper() : Environment(hopper_spec(), models::hopper_xml, "hopper.xml") {}

  bool healthy() const override {
    // state_vector = (qpos, qvel); gym checks finiteness of all of it and |s[2:]| < 100.
    for (int i = 0; i < spec_.nq; ++i)
      if (!std::isfinite(qpos()[i]) || (i >= 2 && !(std::abs(qpos()[i]) < 100))) return false;
    for (int i = 0; i < spec_.nv; ++i)
      if (!std::isfinite(qvel()[i]) || !(std::abs(qvel()[i]) < 100)) return false;
    return qpos()[1] > 0.7 && std::abs(qpos()[2]) < 0.2;
  }

 protected:
  void write_observation(double* out) const override { write_positions_and_velocities(out, 10.0); }
  void add_reset_noise(Rng& rng, double* qpos, double* qvel) const override {
    add_uniform_noise(rng, spec_.nq, spec_.nv, 0.005, 0.005, qpos, qvel);
  }
};

}  // namespace

EnvEntry hopper_entry() {
  return {hopper_spec(), [] { return std::unique_ptr<Environment>(std::make_unique<Hopper>()); }};
}

}  // namespace edac::env
