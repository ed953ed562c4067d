// edac.make_vec: n copies of an environment stepped together on worker threads (the engine's
// ThreadPool) with the GIL released. Episodes reset themselves when they end (the observation
// returned is then the next episode's first; the last one is in info["final_observation"]).
#include <pybind11/numpy.h>

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "arrays.h"
#include "bindings.h"
#include "core/error.h"
#include "core/thread_pool.h"
#include "envs.h"

namespace py = pybind11;

namespace edac::python {
namespace {

class VectorEnv {
 public:
  VectorEnv(const std::string& name, int num_envs, int threads) {
    if (num_envs < 1) throw Error("make_vec: num_envs must be at least 1 (got " + std::to_string(num_envs) + ")");
    if (threads < 0) throw Error("make_vec: threads must be 0 (one per env, up to the cores) or more");
    for (int i = 0; i < num_envs; ++i) envs_.push_back(env::make_env(name));
    seeds_.resize(num_envs);
    results_.resize(num_envs);
    const int workers = threads > 0 ? threads : std::min(num_envs, available_cores());
    pool_ = std::make_unique<ThreadPool>(std::max(1, workers));
    id_ = name;
  }

  int num_envs() const { return static_cast<int>(envs_.size()); }
  const env::EnvSpec& spec() const { return envs_[0]->spec(); }

  // Env i starts from seed + i, as Gymnasium's vector envs seed their copies.
  py::tuple reset(py::handle seed) {
    std::optional<std::uint64_t> base = seed_argument(seed);
    if (!base && !seeded_) base = 0;  // never seeded: as seed 0, which still gives each copy its own episodes
    seeded_ = true;
    const int n = num_envs(), D = spec().obs_dim;
    std::vector<std::uint64_t> episode_seeds(n);
    for (int i = 0; i < n; ++i)
      episode_seeds[i] = seeds_[i].next(base ? std::optional<std::uint64_t>(*base + static_cast<std::uint64_t>(i)) : std::nullopt);
    py::array_t<double> obs({n, D});
    double* out = obs.mutable_data();
    {
      py::gil_scoped_release release;
      pool_->run(n, [&](std::size_t i, int) {
        const std::vector<double> o = envs_[i]->reset(episode_seeds[i]);
        std::copy(o.begin(), o.end(), out + i * D);
      });
    }
    py::dict info;
    info["episode_seed"] = py::array_t<std::uint64_t>(n, episode_seeds.data());
    return py::make_tuple(obs, info);
  }

  py::tuple step(py::handle actions) {
    const int n = num_envs(), D = spec().obs_dim, A = spec().act_dim;
    // All actions are checked before any env steps, so a refusal leaves every env as it was.
    const CheckedArray<double> a = double_input(actions, "actions", {n, A}, /*finite=*/true);
    py::array_t<double> obs({n, D}), final_obs({n, D}), reward(n), forward(n), healthy(n), ctrl(n), x_before(n),
        x_after(n);
    py::array_t<bool> terminated(n), truncated(n), unstable(n), ended(n);
    double* o = obs.mutable_data();
    double* fo = final_obs.mutable_data();
    {
      py::gil_scoped_release release;
      pool_->run(n, [&](std::size_t i, int) {
        env::StepResult r = envs_[i]->step({a.data + i * A, static_cast<std::size_t>(A)});
        if (r.done()) {
          std::copy(r.observation.begin(), r.observation.end(), fo + i * D);
          r.observation = envs_[i]->reset(seeds_[i].next(std::nullopt));
        } else {
          std::fill(fo + i * D, fo + (i + 1) * D, 0.0);
        }
        std::copy(r.observation.begin(), r.observation.end(), o + i * D);
        results_[i] = std::move(r);
      });
    }
    for (int i = 0; i < n; ++i) {
      const env::StepResult& r = results_[i];
      reward.mutable_at(i) = r.reward;
      terminated.mutable_at(i) = r.terminated;
      truncated.mutable_at(i) = r.truncated || r.unstable;
      unstable.mutable_at(i) = r.unstable;
      ended.mutable_at(i) = r.done();
      forward.mutable_at(i) = r.terms.forward;
      healthy.mutable_at(i) = r.terms.healthy;
      ctrl.mutable_at(i) = -r.terms.ctrl_cost;
      x_before.mutable_at(i) = r.x_before;
      x_after.mutable_at(i) = r.x_after;
    }
    py::dict info;
    info["reward_forward"] = forward;
    info["reward_healthy"] = healthy;
    info["reward_ctrl"] = ctrl;
    info["x_position_before"] = x_before;
    info["x_position"] = x_after;
    info["x_velocity"] = forward;
    info["unstable"] = unstable;
    info["final_observation"] = final_obs;
    info["_final_observation"] = ended;
    return py::make_tuple(obs, reward, terminated, truncated, info);
  }

  const std::string& id() const { return id_; }
  int threads() const { return pool_->num_threads(); }

 private:
  std::string id_;
  std::vector<std::unique_ptr<env::Environment>> envs_;
  std::vector<EpisodeSeeds> seeds_;
  std::vector<env::StepResult> results_;
  std::unique_ptr<ThreadPool> pool_;
  bool seeded_ = false;
};

}  // namespace

void bind_vector_env(py::module_& m) {
  py::class_<VectorEnv>(m, "_VectorEnv", "n copies of an env stepped on worker threads; use edac.make_vec")
      .def(py::init<const std::string&, int, int>(), py::arg("id"), py::arg("num_envs"), py::arg("threads") = 0)
      .def("reset", &VectorEnv::reset, py::kw_only(), py::arg("seed") = py::none(),
           "Resets every copy (copy i from seed + i): (observations (n, obs_dim), info)")
      .def("step", &VectorEnv::step, py::arg("actions"),
           "Steps every copy with actions (n, act_dim): (observations, rewards, terminated, truncated, info); "
           "an ended episode resets itself, its last observation in info['final_observation']")
      .def_property_readonly("num_envs", &VectorEnv::num_envs)
      .def_property_readonly("threads", &VectorEnv::threads)
      .def_property_readonly("_id", &VectorEnv::id)
      .def_property_readonly("_spec", [](const VectorEnv& v) { return spec_dict(v.spec()); });
}

}  // namespace edac::python
