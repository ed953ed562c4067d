#include "env/environment.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>

#include "core/error.h"

namespace edac::env {
namespace {

// MuJoCo's default error handler exits the process; ours throws, so a failure becomes an
// edac::Error. Warnings are read from mjData's counters instead of being printed.
void throw_mujoco_error(const char* message) { throw Error(std::string("MuJoCo: ") + message); }
void ignore_mujoco_warning(const char*) {}

void install_mujoco_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = throw_mujoco_error;
    mju_user_warning = ignore_mujoco_warning;
  });
}

mjModel* compile_model(const char* xml, const char* file_name) {
  install_mujoco_handlers();
  // mjVFS holds 2000 file slots (~2 MB): on the heap, not the stack.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const int size = static_cast<int>(std::strlen(xml));
  if (mj_makeEmptyFileVFS(vfs.get(), file_name, size) != 0) throw Error(std::string("cannot stage model ") + file_name);
  const int index = mj_findFileVFS(vfs.get(), file_name);
  std::memcpy(vfs->filedata[index], xml, size);
  char error[1000] = "";
  mjModel* model = mj_loadXML(file_name, vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (!model) throw Error(std::string("the built-in model ") + file_name + " does not compile: " + error);
  return model;
}

int instability_warnings(const mjData* d) {
  return d->warning[mjWARN_BADQPOS].number + d->warning[mjWARN_BADQVEL].number + d->warning[mjWARN_BADQACC].number +
         d->warning[mjWARN_BADCTRL].number;
}

}  // namespace

Environment::Environment(EnvSpec spec, const char* model_xml, const char* model_file_name) : spec_(std::move(spec)) {
  model_ = compile_model(model_xml, model_file_name);
  data_ = mj_makeData(model_);
  if (model_->nq != spec_.nq || model_->nv != spec_.nv || model_->nu != spec_.act_dim)
    throw Error("model " + std::string(model_file_name) + " has unexpected dimensions");
  if (model_->opt.timestep != spec_.timestep)
    throw Error("model " + std::string(model_file_name) + " has timestep " + std::to_string(model_->opt.timestep) +
                ", its spec says " + std::to_string(spec_.timestep));
  clipped_action_.assign(spec_.act_dim, 0.0);
}

Environment::~Environment() {
  if (data_) mj_deleteData(data_);
  if (model_) mj_deleteModel(model_);
}

const double* Environment::qpos() const { return data_->qpos; }
const double* Environment::qvel() const { return data_->qvel; }

void Environment::write_positions_and_velocities(double* out, double velocity_clip) const {
  for (int i = 1; i < model_->nq; ++i) *out++ = data_->qpos[i];
  for (int i = 0; i < model_->nv; ++i)
    *out++ = velocity_clip > 0 ? std::clamp(data_->qvel[i], -velocity_clip, velocity_clip) : data_->qvel[i];
}

void Environment::add_uniform_noise(Rng& rng, int nq, int nv, double qpos_scale, double qvel_scale, double* qpos,
                                    double* qvel) {
  for (int i = 0; i < nq; ++i) qpos[i] += rng.uniform(-qpos_scale, qpos_scale);
  for (int i = 0; i < nv; ++i) qvel[i] += rng.uniform(-qvel_scale, qvel_scale);
}

// What mj_resetData does that can change a later step: time, the state and its inputs, the
// solver's warm start and the warning counters (the instability check reads them), without
// clearing the rest of mjData's buffers (megabytes of constraint arrays, and 100 µs, twice a
// hopper step), which mj_forward rewrites before anything reads them. Models with actuator
// activations, mocap bodies or user data do not occur here; for them it is MuJoCo's own reset.
void Environment::reset_data() {
  mjData* d = data_;
  const mjModel* m = model_;
  if (m->na > 0 || m->nmocap > 0 || m->nuserdata > 0) {
    mj_resetData(m, d);
    return;
  }
  d->time = 0;
  std::copy(m->qpos0, m->qpos0 + m->nq, d->qpos);
  std::fill(d->qvel, d->qvel + m->nv, 0.0);
  std::fill(d->qacc_warmstart, d->qacc_warmstart + m->nv, 0.0);
  std::fill(d->qfrc_applied, d->qfrc_applied + m->nv, 0.0);
  std::fill(d->xfrc_applied, d->xfrc_applied + 6 * m->nbody, 0.0);
  std::fill(d->ctrl, d->ctrl + m->nu, 0.0);
  std::memset(d->warning, 0, sizeof d->warning);
}

std::vector<double> Environment::reset(std::uint64_t seed) {
  reset_data();
  Rng rng(seed, "env_reset");
  std::vector<double> qpos(model_->qpos0, model_->qpos0 + model_->nq), qvel(model_->nv, 0.0);
  add_reset_noise(rng, qpos.data(), qvel.data());
  set_state({qpos, qvel});
  elapsed_steps_ = 0;
  episode_running_ = true;
  return observation();
}

State Environment::state() const {
  return {std::vector<double>(data_->qpos, data_->qpos + model_->nq),
          std::vector<double>(data_->qvel, data_->qvel + model_->nv)};
}

void Environment::set_state(const State& s) {
  if (static_cast<int>(s.qpos.size()) != model_->nq || static_cast<int>(s.qvel.size()) != model_->nv)
    throw Error(spec_.name + ": set_state needs qpos of " + std::to_string(model_->nq) + " and qvel of " +
                std::to_string(model_->nv) + " values (got " + std::to_string(s.qpos.size()) + " and " +
                std::to_string(s.qvel.size()) + ")");
  std::copy(s.qpos.begin(), s.qpos.end(), data_->qpos);
  std::copy(s.qvel.begin(), s.qvel.end(), data_->qvel);
  mj_forward(model_, data_);
}

std::vector<double> Environment::observation() const {
  std::vector<double> obs(spec_.obs_dim);
  write_observation(obs.data());
  return obs;
}

StepResult Environment::step(std::span<const double> action) {
  if (!episode_running_) throw Error(spec_.name + ": the episode has ended (or never started); call reset first");
  if (static_cast<int>(action.size()) != spec_.act_dim)
    throw Error(spec_.name + ": action has " + std::to_string(action.size()) + " values, expected " +
                std::to_string(spec_.act_dim));
  for (int k = 0; k < spec_.act_dim; ++k) {
    if (!std::isfinite(action[k]))
      throw Error(spec_.name + ": action[" + std::to_string(k) + "] (" + spec_.action_names[k] + ") is not finite");
    clipped_action_[k] = std::clamp(action[k], spec_.action_low, spec_.action_high);
  }

  StepResult r;
  r.x_before = data_->qpos[0];
  const int warnings_before = instability_warnings(data_);
  std::copy(clipped_action_.begin(), clipped_action_.end(), data_->ctrl);
  for (int i = 0; i < spec_.frame_skip; ++i) mj_step(model_, data_);
  r.x_after = data_->qpos[0];
  ++elapsed_steps_;

  double squared = 0;
  for (double a : clipped_action_) squared += a * a;
  r.terms.forward = (r.x_after - r.x_before) / spec_.dt;
  r.terms.healthy = spec_.healthy_reward;  // paid on the terminal step too, as gym v2
  r.terms.ctrl_cost = spec_.ctrl_cost_weight * squared;
  r.reward = r.terms.forward + r.terms.healthy - r.terms.ctrl_cost;

  bool finite = true;
  for (int i = 0; i < model_->nq; ++i) finite = finite && std::isfinite(data_->qpos[i]);
  for (int i = 0; i < model_->nv; ++i) finite = finite && std::isfinite(data_->qvel[i]);
  r.unstable = !finite || instability_warnings(data_) != warnings_before || !std::isfinite(r.reward);
  r.terminated = !healthy();
  r.truncated = !r.terminated && elapsed_steps_ >= spec_.max_episode_steps;
  r.observation = observation();
  if (r.done()) episode_running_ = false;
  return r;
}

int mujoco_version() { return mj_version(); }

double normalized_score(const EnvSpec& spec, double episode_return) {
  return 100.0 * (episode_return - spec.ref_min_score) / (spec.ref_max_score - spec.ref_min_score);
}

}  // namespace edac::env
