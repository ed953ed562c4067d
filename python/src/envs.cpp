#include "envs.h"

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "arrays.h"
#include "bindings.h"
#include "core/error.h"
#include "core/text.h"
#include "data/d4rl.h"
#include "env/rollout.h"
#include "render/frame_renderer.h"

namespace py = pybind11;

namespace edac::python {

std::uint64_t EpisodeSeeds::next(std::optional<std::uint64_t> seed) {
  if (seed) {
    base_ = *seed;
    next_episode_ = 0;
  }
  return env::episode_seed(base_, next_episode_++);
}

std::optional<std::uint64_t> seed_argument(py::handle seed) {
  if (seed.is_none()) return std::nullopt;
  if (!py::isinstance<py::int_>(seed) || py::isinstance<py::bool_>(seed))
    throw py::type_error("seed must be an int (or None), not " +
                         std::string(py::str(py::type::handle_of(seed).attr("__name__"))));
  const py::int_ value = py::reinterpret_borrow<py::int_>(seed);
  if (value < py::int_(0) || value >= py::int_(1).attr("__lshift__")(64))
    throw Error("seed " + std::string(py::str(seed)) + " is outside [0, 2**64)");
  return value.cast<std::uint64_t>();
}

py::array_t<std::uint8_t> image_array(const std::uint8_t* bottom_up, int width, int height) {
  py::array_t<std::uint8_t> image({height, width, 3});
  std::uint8_t* out = image.mutable_data();
  const std::size_t row = static_cast<std::size_t>(width) * 3;
  for (int y = 0; y < height; ++y)
    std::memcpy(out + static_cast<std::size_t>(y) * row, bottom_up + static_cast<std::size_t>(height - 1 - y) * row, row);
  return image;
}

void check_no_options(py::handle options) {
  if (options.is_none()) return;
  if (!py::isinstance<py::dict>(options)) throw py::type_error("options must be a dict or None");
  if (py::len(options) > 0)
    throw Error("reset: edac's environments take no options (got " +
                std::string(py::str(py::list(py::reinterpret_borrow<py::object>(options)))) +
                "); set a state with set_state(qpos, qvel)");
}

py::dict spec_dict(const env::EnvSpec& s) {
  py::dict d;
  d["name"] = s.name;
  d["obs_dim"] = s.obs_dim;
  d["act_dim"] = s.act_dim;
  d["nq"] = s.nq;
  d["nv"] = s.nv;
  d["action_low"] = s.action_low;
  d["action_high"] = s.action_high;
  d["frame_skip"] = s.frame_skip;
  d["timestep"] = s.timestep;
  d["dt"] = s.dt;
  d["max_episode_steps"] = s.max_episode_steps;
  d["ref_min_score"] = s.ref_min_score;
  d["ref_max_score"] = s.ref_max_score;
  d["observation_names"] = s.observation_names;
  d["action_names"] = s.action_names;
  return d;
}

const InfoKeys& info_keys() {
  static const InfoKeys* keys = new InfoKeys();  // never destroyed: Python may be gone at exit
  return *keys;
}

namespace {

void set_item(PyObject* dict, const py::str& key, PyObject* value) {
  if (!value || PyDict_SetItem(dict, key.ptr(), value) != 0) {
    Py_XDECREF(value);
    throw py::error_already_set();
  }
  Py_DECREF(value);
}

// Gymnasium's info for a step: the reward terms (reward = forward + healthy + ctrl, ctrl being
// minus the control cost as gym reports it), x before and after, and whether MuJoCo went unstable.
py::dict step_info(const env::StepResult& r, const env::Environment& e) {
  const InfoKeys& k = info_keys();
  py::dict info;
  PyObject* d = info.ptr();
  set_item(d, k.reward_forward, PyFloat_FromDouble(r.terms.forward));
  set_item(d, k.reward_healthy, PyFloat_FromDouble(r.terms.healthy));
  set_item(d, k.reward_ctrl, PyFloat_FromDouble(-r.terms.ctrl_cost));
  set_item(d, k.x_position_before, PyFloat_FromDouble(r.x_before));
  set_item(d, k.x_position, PyFloat_FromDouble(r.x_after));
  set_item(d, k.x_velocity, PyFloat_FromDouble(r.terms.forward));
  set_item(d, k.unstable, PyBool_FromLong(r.unstable));
  set_item(d, k.elapsed_steps, PyLong_FromLong(e.elapsed_steps()));
  return info;
}

}  // namespace

std::unique_ptr<env::Environment> make_env_of_id(const std::string& id) {
  const std::string name = env::resolve_env_name(id);  // an unknown env is an error naming the known ones
  if (id != name) {
    std::string rest = id.substr(name.size() + 1);  // after "hopper-"
    const std::size_t v = rest.rfind('v');
    const bool versioned = v != std::string::npos && v + 1 < rest.size() && (v == 0 || rest[v - 1] == '-') &&
                           std::all_of(rest.begin() + static_cast<long>(v) + 1, rest.end(), [](unsigned char c) { return std::isdigit(c); });
    if (versioned) rest = rest.substr(0, v == 0 ? 0 : v - 1);
    const auto& kinds = data::dataset_kinds();
    if (!versioned || (!rest.empty() && std::find(kinds.begin(), kinds.end(), rest) == kinds.end()))
      throw Error("'" + id + "' is neither an env name (" + join(env::env_names()) + "), a gym id (" + name +
                  "-v2) nor a D4RL id (" + name + "-KIND-v2, KIND one of " + join(kinds) + ")");
  }
  return env::make_env(id);
}

namespace {

// One environment. Python's edac.Env (envs.py) derives from it and adds the spaces and spec.
class PyEnv {
 public:
  explicit PyEnv(const std::string& name) : id_(name), env_(make_env_of_id(name)) {}

  py::tuple reset(py::handle seed, py::handle options) {
    check_no_options(options);
    const std::uint64_t episode_seed = seeds_.next(seed_argument(seed));
    const std::vector<double> obs = env_->reset(episode_seed);
    py::dict info;
    info["episode_seed"] = episode_seed;
    return py::make_tuple(copy_array(obs), info);
  }

  py::tuple step(py::handle action) {
    const env::EnvSpec& s = env_->spec();
    // Finiteness is the env's own check, which names the actuator.
    const CheckedArray<double> a = double_input(action, "action", {s.act_dim}, /*finite=*/false);
    const env::StepResult r = env_->step({a.data, static_cast<std::size_t>(s.act_dim)});
    // An unstable simulation cannot go on: it ends the episode as truncated (info["unstable"]).
    return py::make_tuple(copy_array(r.observation), r.reward, r.terminated, r.truncated || r.unstable,
                          step_info(r, *env_));
  }

  py::tuple get_state() const {
    const env::State st = env_->state();
    return py::make_tuple(copy_array(st.qpos), copy_array(st.qvel));
  }

  void set_state(py::handle qpos, py::handle qvel) {
    const env::EnvSpec& s = env_->spec();
    const CheckedArray<double> p = double_input(qpos, "qpos", {s.nq}, true);
    const CheckedArray<double> v = double_input(qvel, "qvel", {s.nv}, true);
    env_->set_state({std::vector<double>(p.data, p.data + s.nq), std::vector<double>(v.data, v.data + s.nv)});
  }

  // The C++ baseline of bench/python_env.py: every row of `actions` stepped here in one call
  // (resets at episode ends), so the benchmark times the same steps without Python around them.
  void bench_steps(py::handle actions) {
    const env::EnvSpec& s = env_->spec();
    const CheckedArray<double> a = double_input(actions, "actions", {-1, s.act_dim}, true);
    for (py::ssize_t t = 0; t < a.rows(); ++t)
      if (env_->step({a.data + t * s.act_dim, static_cast<std::size_t>(s.act_dim)}).done())
        env_->reset(seeds_.next(std::nullopt));
  }

  // The current state as a (height, width, 3) uint8 picture, rows top to bottom, from the track
  // camera: what `edac render` draws, without its text. The renderer (and its OpenGL context)
  // is made at the first call, so an env works without EGL until it is asked for a picture.
  // The GIL stays held: the picture is of the state no other thread is stepping.
  py::array_t<std::uint8_t> render(int width, int height) {
    if (!renderer_ || renderer_->width() != width || renderer_->height() != height) {
      renderer_.reset();
      renderer_ = std::make_unique<render::FrameRenderer>(env_->model(), width, height);
      frame_.resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3);
    }
    renderer_->draw(env_->data(), frame_.data());
    return image_array(frame_.data(), width, height);
  }

  py::array_t<double> observation() const { return copy_array(env_->observation()); }
  double normalized_score(double episode_return) const { return env::normalized_score(env_->spec(), episode_return); }
  const env::EnvSpec& spec() const { return env_->spec(); }
  const std::string& id() const { return id_; }
  int elapsed_steps() const { return env_->elapsed_steps(); }

 private:
  std::string id_;
  std::unique_ptr<env::Environment> env_;
  EpisodeSeeds seeds_;
  std::unique_ptr<render::FrameRenderer> renderer_;  // after env_: freed before the model it draws
  std::vector<std::uint8_t> frame_;
};

}  // namespace

void bind_envs(py::module_& m) {
  py::class_<PyEnv>(m, "_Env", "The engine's environment; use edac.make or edac.Env")
      .def(py::init<const std::string&>(), py::arg("id"))
      .def("reset", &PyEnv::reset, py::kw_only(), py::arg("seed") = py::none(), py::arg("options") = py::none(),
           "Starts an episode: (observation, info). reset(seed=S) starts episode 0 of S, as `edac env run --seed S`; "
           "a later reset() the next episode of the same S.")
      .def("step", &PyEnv::step, py::arg("action"),
           "One step: (observation, reward, terminated, truncated, info)")
      .def("get_state", &PyEnv::get_state, "(qpos, qvel) copies of the simulator state")
      .def("set_state", &PyEnv::set_state, py::arg("qpos"), py::arg("qvel"),
           "Sets qpos and qvel (then mj_forward), as gym's set_state")
      .def("_render", &PyEnv::render, py::arg("width"), py::arg("height"),
           "The current state as a (height, width, 3) uint8 array; use render() with render_mode='rgb_array'")
      .def("_observation", &PyEnv::observation)
      .def("_bench_steps", &PyEnv::bench_steps, py::arg("actions"))
      .def("normalized_score", &PyEnv::normalized_score, py::arg("episode_return"),
           "D4RL's normalised score, 100 · (R − random) / (expert − random)")
      .def_property_readonly("_spec", [](const PyEnv& e) { return spec_dict(e.spec()); })
      .def_property_readonly("_id", &PyEnv::id)
      .def_property_readonly("elapsed_steps", &PyEnv::elapsed_steps);

  m.def("env_names", &env::env_names, "The environments edac knows");
  m.def("resolve_env_name", &env::resolve_env_name, py::arg("name_or_d4rl_id"),
        "halfcheetah, hopper or walker2d for an env name or a D4RL id");
  m.def(
      "env_spec", [](const std::string& name) { return spec_dict(env::env_spec(name)); }, py::arg("name_or_d4rl_id"),
      "An env's constants as a dict, without making it");
  m.def(
      "normalized_score",
      [](const std::string& name, double episode_return) {
        return env::normalized_score(env::env_spec(name), episode_return);
      },
      py::arg("name_or_d4rl_id"), py::arg("episode_return"),
      "D4RL's normalised score of a return: 100 · (R − random) / (expert − random)");
}

}  // namespace edac::python
