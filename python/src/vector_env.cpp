// edac.make_vec: n copies of an environment stepped together on worker threads (the engine's
// ThreadPool) with the GIL released; copy i always on thread i mod threads (Schedule::by_thread),
// so its simulation state stays in one core's cache from step to step. Episodes reset
// themselves when they end, in one of Gymnasium's two ways (docs/python.md#vector-envs):
// same-step (0.29): the observation returned is then the next episode's first; the last one is
// in info["final_observation"], and that step's info in info["final_info"];
// next-step (1.x): the step that ends an episode returns its last observation, and the copy's
// next step, whatever its action, resets it (reward 0, not terminated or truncated).
//
// What a step holds the GIL for is kept small, since it is the serial part of every step: the
// arrays it returns are made by NumPy's constructor alone, before the copies step, and filled
// by the worker threads (row or element i by the thread that steps copy i); the info dict is
// built from interned keys. The arrays are new each step, as Gymnasium's vector envs return
// copies by default, so an observation kept from one step is never overwritten by the next.
#include <pybind11/numpy.h>

#include <algorithm>
#include <initializer_list>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "arrays.h"
#include "bindings.h"
#include "core/error.h"
#include "core/thread_pool.h"
#include "envs.h"
#include "render/frame_renderer.h"

namespace py = pybind11;

namespace edac::python {
namespace {

// A new C-contiguous array of `type` (NumPy's type number) and `dims`, uninitialised: NumPy's
// constructor with none of the shape and stride handling of py::array around it.
struct NewArray {
  py::object array;
  void* data;
  NewArray(int type, std::initializer_list<Py_intptr_t> dims) {
    const auto& api = py::detail::npy_api::get();
    PyObject* descr = api.PyArray_DescrFromType_(type);  // a new reference, which the constructor takes
    PyObject* a = descr ? api.PyArray_NewFromDescr_(api.PyArray_Type_, descr, static_cast<int>(dims.size()), dims.begin(),
                                                    nullptr, nullptr, 0, nullptr)
                        : nullptr;
    if (!a) throw py::error_already_set();
    array = py::reinterpret_steal<py::object>(a);
    data = py::detail::array_proxy(a)->data;
  }
  double* doubles() const { return static_cast<double*>(data); }
  std::int64_t* int64s() const { return static_cast<std::int64_t*>(data); }
  bool* bools() const { return static_cast<bool*>(data); }
};

// Gymnasium's vector info: beside each key, "_key" says which copies have a value.
py::str mask_key(const py::str& key) {
  std::string mask = "_";
  mask += key.cast<std::string>();
  return py::str(mask);
}

// The keys a vector step adds to the single env's (info_keys()), made once.
struct VectorInfoKeys {
  const InfoKeys& k = info_keys();
  py::str final_observation{"final_observation"}, final_info{"final_info"}, episode_seed{"episode_seed"};
  py::str has_reward_forward = mask_key(k.reward_forward), has_reward_healthy = mask_key(k.reward_healthy),
          has_reward_ctrl = mask_key(k.reward_ctrl), has_x_position_before = mask_key(k.x_position_before),
          has_x_position = mask_key(k.x_position), has_x_velocity = mask_key(k.x_velocity),
          has_unstable = mask_key(k.unstable), has_elapsed_steps = mask_key(k.elapsed_steps),
          has_final_observation = mask_key(final_observation),
          has_final_info = mask_key(final_info), has_episode_seed = mask_key(episode_seed);
  py::object empty_array = py::module_::import("numpy").attr("empty");  // final_info's object array
};
const VectorInfoKeys& vector_info_keys() {
  static const VectorInfoKeys* keys = new VectorInfoKeys();  // never destroyed: Python may be gone at exit
  return *keys;
}

void set_item(py::dict& d, const py::str& key, const py::object& value) {
  if (PyDict_SetItem(d.ptr(), key.ptr(), value.ptr()) != 0) throw py::error_already_set();
}

// The copies' seeds for reset(seed=...): an int S seeds copy i with S + i (Gymnasium's rule), a
// list or tuple of n ints (None: that copy goes on to its next episode) one each.
std::vector<std::optional<std::uint64_t>> copy_seeds(py::handle seed, int n) {
  std::vector<std::optional<std::uint64_t>> seeds(static_cast<std::size_t>(n));
  if (py::isinstance<py::list>(seed) || py::isinstance<py::tuple>(seed)) {
    const py::sequence list = py::reinterpret_borrow<py::sequence>(seed);
    if (static_cast<int>(py::len(list)) != n)
      throw Error("reset: seed is a list of " + std::to_string(py::len(list)) + " seeds; the vector env has " +
                  std::to_string(n) + " copies (pass one per copy, or one int for all)");
    for (int i = 0; i < n; ++i) {
      try {
        seeds[static_cast<std::size_t>(i)] = seed_argument(list[static_cast<std::size_t>(i)]);
      } catch (py::type_error& e) {
        throw py::type_error("seed[" + std::to_string(i) + "]: " + e.what());
      } catch (const Error& e) {
        throw Error("seed[" + std::to_string(i) + "]: " + e.what());
      }
    }
    return seeds;
  }
  const std::optional<std::uint64_t> base = seed_argument(seed);
  if (!base) return seeds;
  if (*base > std::numeric_limits<std::uint64_t>::max() - static_cast<std::uint64_t>(n - 1))
    throw Error("seed " + std::to_string(*base) + " + " + std::to_string(n - 1) + " (the last copy's seed) is outside [0, 2**64)");
  for (int i = 0; i < n; ++i) seeds[static_cast<std::size_t>(i)] = *base + static_cast<std::uint64_t>(i);
  return seeds;
}

// Gymnasium's "_key" mask of the keys every copy has a value for: one read-only array of n trues.
py::array_t<bool> all_true(int n) {
  py::array_t<bool> mask(n);
  std::fill(mask.mutable_data(), mask.mutable_data() + n, true);
  mask.attr("flags").attr("writeable") = false;
  return mask;
}

// One call at a time per VectorEnv: its copies, seeds and thread pool serve one step, reset or
// render at once, and each releases the GIL while its copies run, so a second Python thread
// could otherwise enter the pool mid-round. The lock is taken with the GIL released, so that a
// waiting thread never holds the GIL the running call needs to return its arrays.
class CallLock {
 public:
  explicit CallLock(std::mutex& m) : lock_(m, std::defer_lock) {
    py::gil_scoped_release release;
    lock_.lock();
  }

 private:
  std::unique_lock<std::mutex> lock_;
};

// Gymnasium's autoreset modes, by the names its metadata gives them.
enum class Autoreset { same_step, next_step };

Autoreset parse_autoreset(const std::string& mode) {
  if (mode == "same-step") return Autoreset::same_step;
  if (mode == "next-step") return Autoreset::next_step;
  throw Error("make_vec: autoreset_mode '" + mode +
              "' is not one of 'same-step' (Gymnasium 0.29's vector envs) and 'next-step' (Gymnasium 1.x's)");
}

class VectorEnv {
 public:
  VectorEnv(const std::string& name, int num_envs, int threads, const std::string& autoreset_mode)
      : autoreset_(parse_autoreset(autoreset_mode)) {
    if (num_envs < 1) throw Error("make_vec: num_envs must be at least 1 (got " + std::to_string(num_envs) + ")");
    if (threads < 0) throw Error("make_vec: threads must be 0 (one per env, up to the cores) or more");
    for (int i = 0; i < num_envs; ++i) envs_.push_back(make_env_of_id(name));
    seeds_.resize(num_envs);
    ended_.assign(static_cast<std::size_t>(num_envs), 0);
    all_true_ = all_true(num_envs);
    // More threads than copies would only wake idle workers at every step.
    const int workers = std::min(num_envs, threads > 0 ? threads : available_cores());
    pool_ = std::make_unique<ThreadPool>(std::max(1, workers));
    id_ = name;
  }

  int num_envs() const { return static_cast<int>(envs_.size()); }
  const env::EnvSpec& spec() const { return envs_[0]->spec(); }

  py::tuple reset(py::handle seed, py::handle options) {
    const CallLock one_at_a_time(busy_);
    check_no_options(options);
    const int n = num_envs(), D = spec().obs_dim;
    std::vector<std::optional<std::uint64_t>> seeds = copy_seeds(seed, n);
    // Never seeded: as seed 0, which still gives each copy its own episodes (copy i: seed i).
    if (!seeded_)
      for (int i = 0; i < n; ++i)
        if (!seeds[static_cast<std::size_t>(i)]) seeds[static_cast<std::size_t>(i)] = static_cast<std::uint64_t>(i);
    seeded_ = true;
    std::fill(ended_.begin(), ended_.end(), 0);  // every copy starts a new episode: none to reset next step
    std::vector<std::uint64_t> episode_seeds(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) episode_seeds[static_cast<std::size_t>(i)] = seeds_[i].next(seeds[static_cast<std::size_t>(i)]);
    py::array_t<double> obs({n, D});
    double* out = obs.mutable_data();
    {
      py::gil_scoped_release release;
      pool_->run(static_cast<std::size_t>(n), [&](std::size_t i, int) {
        const std::vector<double> o = envs_[i]->reset(episode_seeds[i]);
        std::copy(o.begin(), o.end(), out + i * static_cast<std::size_t>(D));
      }, Schedule::by_thread);
    }
    py::dict info;
    info["episode_seed"] = py::array_t<std::uint64_t>(n, episode_seeds.data());
    info["_episode_seed"] = all_true_;
    return py::make_tuple(obs, info);
  }

  py::tuple step(py::handle actions) {
    const CallLock one_at_a_time(busy_);
    const int n = num_envs(), A = spec().act_dim;
    const std::size_t D = static_cast<std::size_t>(spec().obs_dim);
    // All actions are checked before any env steps, so a refusal leaves every env as it was.
    const CheckedArray<double> a = double_input(actions, "actions", {n, A}, /*finite=*/true);
    constexpr int F = py::detail::npy_api::NPY_DOUBLE_, B = py::detail::npy_api::NPY_BOOL_,
                  I = py::detail::npy_api::NPY_INT64_;
    const Py_intptr_t rows = n, cols = static_cast<Py_intptr_t>(D);
    const bool next_step = autoreset_ == Autoreset::next_step;
    const Py_intptr_t final_rows = next_step ? 0 : rows;  // next-step has no final_observation
    const NewArray obs(F, {rows, cols}), final_obs(F, {final_rows, cols}), reward(F, {rows}), forward(F, {rows}),
        healthy(F, {rows}), ctrl(F, {rows}), x_before(F, {rows}), x_after(F, {rows}), terminated(B, {rows}),
        truncated(B, {rows}), unstable(B, {rows}), ended(B, {rows}), stepped(B, {rows}), elapsed(I, {rows});
    std::vector<std::uint64_t> reset_seeds(static_cast<std::size_t>(n), 0);  // next-step: the new episodes' seeds
    {
      py::gil_scoped_release release;
      pool_->run(static_cast<std::size_t>(n), [&](std::size_t i, int) {
        if (next_step && ended_[i]) {
          // Gymnasium 1.x: this step only resets the copy whose episode ended at the last one.
          reset_seeds[i] = seeds_[i].next(std::nullopt);
          const std::vector<double> o = envs_[i]->reset(reset_seeds[i]);
          std::copy(o.begin(), o.end(), obs.doubles() + i * D);
          reward.doubles()[i] = forward.doubles()[i] = healthy.doubles()[i] = ctrl.doubles()[i] = 0;
          x_before.doubles()[i] = x_after.doubles()[i] = 0;
          elapsed.int64s()[i] = 0;
          terminated.bools()[i] = truncated.bools()[i] = unstable.bools()[i] = ended.bools()[i] = false;
          stepped.bools()[i] = false;
          ended_[i] = 0;
          return;
        }
        stepped.bools()[i] = true;
        env::StepResult r = envs_[i]->step({a.data + i * static_cast<std::size_t>(A), static_cast<std::size_t>(A)});
        reward.doubles()[i] = r.reward;
        terminated.bools()[i] = r.terminated;
        truncated.bools()[i] = r.truncated || r.unstable;  // an unstable simulation cannot go on
        unstable.bools()[i] = r.unstable;
        ended.bools()[i] = r.done();
        forward.doubles()[i] = r.terms.forward;
        healthy.doubles()[i] = r.terms.healthy;
        ctrl.doubles()[i] = -r.terms.ctrl_cost;
        x_before.doubles()[i] = r.x_before;
        x_after.doubles()[i] = r.x_after;
        elapsed.int64s()[i] = envs_[i]->elapsed_steps();  // before a same-step reset: the episode's length
        if (next_step) {
          ended_[i] = r.done();  // reset at the copy's next step; this one returns the last observation
        } else {
          double* final_row = final_obs.doubles() + i * D;
          if (r.done()) {
            std::copy(r.observation.begin(), r.observation.end(), final_row);
            r.observation = envs_[i]->reset(seeds_[i].next(std::nullopt));
          } else {
            std::fill(final_row, final_row + D, 0.0);
          }
        }
        std::copy(r.observation.begin(), r.observation.end(), obs.doubles() + i * D);
      }, Schedule::by_thread);
    }
    const VectorInfoKeys& v = vector_info_keys();
    const InfoKeys& k = v.k;
    py::dict info;
    // Gymnasium's vector info holds a key when some copy's info has it, with "_key" saying which:
    // next-step, a copy that reset has its reset info (episode_seed) instead of a step's.
    const int num_stepped = static_cast<int>(std::count(stepped.bools(), stepped.bools() + n, true));
    if (num_stepped > 0) {
      if (num_stepped < n) stepped.array.attr("flags").attr("writeable") = false;  // one mask for every key
      const py::object& has = num_stepped == n ? static_cast<const py::object&>(all_true_) : stepped.array;
      set_item(info, k.reward_forward, forward.array);
      set_item(info, v.has_reward_forward, has);
      set_item(info, k.reward_healthy, healthy.array);
      set_item(info, v.has_reward_healthy, has);
      set_item(info, k.reward_ctrl, ctrl.array);
      set_item(info, v.has_reward_ctrl, has);
      set_item(info, k.x_position_before, x_before.array);
      set_item(info, v.has_x_position_before, has);
      set_item(info, k.x_position, x_after.array);
      set_item(info, v.has_x_position, has);
      set_item(info, k.x_velocity, forward.array);  // the forward reward term is the x velocity
      set_item(info, v.has_x_velocity, has);
      set_item(info, k.unstable, unstable.array);
      set_item(info, v.has_unstable, has);
      set_item(info, k.elapsed_steps, elapsed.array);
      set_item(info, v.has_elapsed_steps, has);
    }
    if (next_step) {
      if (num_stepped < n) {
        py::array_t<bool> has_seed(n);
        for (int i = 0; i < n; ++i) has_seed.mutable_data()[i] = !stepped.bools()[i];
        set_item(info, v.episode_seed, py::array_t<std::uint64_t>(n, reset_seeds.data()));
        set_item(info, v.has_episode_seed, has_seed);
      }
      return py::make_tuple(obs.array, reward.array, terminated.array, truncated.array, std::move(info));
    }
    set_item(info, v.final_observation, final_obs.array);
    set_item(info, v.has_final_observation, ended.array);
    // Gymnasium 0.29's final_info: for a copy whose episode ended, the info dict the single env
    // gives at that step; None for the others.
    py::object final_info = v.empty_array(n, "object");
    for (int i = 0; i < n; ++i) {
      if (!ended.bools()[i]) continue;
      py::dict d;
      set_item(d, k.reward_forward, py::float_(forward.doubles()[i]));
      set_item(d, k.reward_healthy, py::float_(healthy.doubles()[i]));
      set_item(d, k.reward_ctrl, py::float_(ctrl.doubles()[i]));
      set_item(d, k.x_position_before, py::float_(x_before.doubles()[i]));
      set_item(d, k.x_position, py::float_(x_after.doubles()[i]));
      set_item(d, k.x_velocity, py::float_(forward.doubles()[i]));
      set_item(d, k.unstable, py::bool_(unstable.bools()[i]));
      set_item(d, k.elapsed_steps, py::int_(elapsed.int64s()[i]));
      final_info[py::int_(i)] = d;
    }
    set_item(info, v.final_info, final_info);
    set_item(info, v.has_final_info, ended.array);
    return py::make_tuple(obs.array, reward.array, terminated.array, truncated.array, std::move(info));
  }

  // The C++ baseline of bench/python_env.py: rounds of actions (rounds, n, act_dim) stepped here,
  // one pool run per round as step() does, ended episodes reset, with no Python between rounds:
  // make_vec's rate without its Python part, to tell the cost of that part from the pool's.
  void bench_steps(py::handle actions) {
    const CallLock one_at_a_time(busy_);
    const int n = num_envs(), A = spec().act_dim;
    const CheckedArray<double> a = double_input(actions, "actions", {-1, n, A}, /*finite=*/true);
    const std::size_t round_size = static_cast<std::size_t>(n) * static_cast<std::size_t>(A);
    py::gil_scoped_release release;
    for (py::ssize_t t = 0; t < a.rows(); ++t)
      pool_->run(static_cast<std::size_t>(n), [&](std::size_t i, int) {
        const double* action = a.data + static_cast<std::size_t>(t) * round_size + i * static_cast<std::size_t>(A);
        if (envs_[i]->step({action, static_cast<std::size_t>(A)}).done()) envs_[i]->reset(seeds_[i].next(std::nullopt));
      }, Schedule::by_thread);
  }

  // Each copy's current state as a (height, width, 3) uint8 array, drawn on the worker threads
  // (each copy has its own renderer and OpenGL context, made at the first call).
  py::tuple render(int width, int height) {
    const CallLock one_at_a_time(busy_);
    const std::size_t n = envs_.size();
    if (renderers_.empty() || renderers_[0]->width() != width || renderers_[0]->height() != height) {
      renderers_.clear();
      std::vector<std::unique_ptr<render::FrameRenderer>> made;  // kept only when every copy has one
      for (std::size_t i = 0; i < n; ++i)
        made.push_back(std::make_unique<render::FrameRenderer>(envs_[i]->model(), width, height));
      renderers_ = std::move(made);
      frames_.assign(n, std::vector<std::uint8_t>(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3));
    }
    {
      py::gil_scoped_release release;
      pool_->run(n, [&](std::size_t i, int) { renderers_[i]->draw(envs_[i]->data(), frames_[i].data()); }, Schedule::by_thread);
    }
    py::tuple out(n);
    for (std::size_t i = 0; i < n; ++i) out[i] = image_array(frames_[i].data(), width, height);
    return out;
  }

  const std::string& id() const { return id_; }
  int threads() const { return pool_->num_threads(); }

 private:
  std::string id_;
  std::vector<std::unique_ptr<env::Environment>> envs_;
  std::vector<EpisodeSeeds> seeds_;
  py::array_t<bool> all_true_;
  std::vector<std::unique_ptr<render::FrameRenderer>> renderers_;  // after envs_: freed before the models they draw
  std::vector<std::vector<std::uint8_t>> frames_;
  std::unique_ptr<ThreadPool> pool_;
  Autoreset autoreset_;
  std::vector<char> ended_;  // next-step: the copies whose episode ended at the last step
  bool seeded_ = false;
  std::mutex busy_;
};

}  // namespace

void bind_vector_env(py::module_& m) {
  py::class_<VectorEnv>(m, "_VectorEnv", "n copies of an env stepped on worker threads; use edac.make_vec")
      .def(py::init<const std::string&, int, int, const std::string&>(), py::arg("id"), py::arg("num_envs"),
           py::arg("threads") = 0, py::arg("autoreset_mode") = "same-step")
      .def("reset", &VectorEnv::reset, py::kw_only(), py::arg("seed") = py::none(), py::arg("options") = py::none(),
           "Resets every copy: (observations (n, obs_dim), info). seed=S seeds copy i with S + i; "
           "seed=[s0, s1, ...] gives each copy its own (None: its next episode)")
      .def("step", &VectorEnv::step, py::arg("actions"),
           "Steps every copy with actions (n, act_dim): (observations, rewards, terminated, truncated, info); "
           "an ended episode resets itself: in the same step (same-step, its last observation in "
           "info['final_observation']) or at the copy's next step (next-step)")
      .def("_bench_steps", &VectorEnv::bench_steps, py::arg("actions"))
      .def("_render", &VectorEnv::render, py::arg("width"), py::arg("height"),
           "Each copy's state as a (height, width, 3) uint8 array; use render() with render_mode='rgb_array'")
      .def_property_readonly("num_envs", &VectorEnv::num_envs)
      .def_property_readonly("threads", &VectorEnv::threads)
      .def_property_readonly("_id", &VectorEnv::id)
      .def_property_readonly("_spec", [](const VectorEnv& v) { return spec_dict(v.spec()); });
}

}  // namespace edac::python
