// edac.Policy: an actor file (or a checkpoint) loaded by the engine's actor-file reader, acting
// deterministically as `edac eval` does, and an actor to and from a dict of numpy arrays in
// the actor file's layout, so that an actor trained elsewhere can be written as an actor file.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "arrays.h"
#include "bindings.h"
#include "collect/d4rl_policy.h"
#include "core/text.h"
#include "data/d4rl.h"
#include "errors.h"
#include "kernel_threads.h"
#include "nn/actor.h"
#include "policy/actor_file.h"

namespace py = pybind11;

namespace edac::python {
namespace {

class PyPolicy {
 public:
  PyPolicy(nn::TanhGaussianActor<float> actor, std::map<std::string, std::string> metadata)
      : actor_(std::move(actor)), metadata_(std::move(metadata)) {}

  static PyPolicy load(const std::filesystem::path& file) {
    const std::string path = file.string();  // str or os.PathLike (pathlib.Path), as open() takes
    std::map<std::string, std::string> metadata;
    auto actor = reading(path, [&] { return policy::load_actor(path, &metadata); });
    return PyPolicy(std::move(actor), std::move(metadata));
  }

  // A D4RL-format medium or expert file's behaviour policy (metadata/policy/, rlkit's layout),
  // as `edac dataset policy` writes it.
  static PyPolicy from_dataset(const std::filesystem::path& file) {
    const std::string path = file.string();
    collect::DatasetPolicy p = reading(path, [&] { return collect::policy_of_dataset(data::read_d4rl(path)); });
    return PyPolicy(std::move(p.actor), std::move(p.metadata));
  }

  // Arrays named as in an actor file (actor.hidden.{l}.weight [in, out], ...); obs_dim,
  // act_dim and hidden default to what the shapes say, max_action to 1. The engine's checks of
  // an actor file apply: every tensor its network needs, exactly its shape, finite values.
  static PyPolicy from_arrays(const py::dict& arrays, std::map<std::string, std::string> metadata) {
    io::TensorFile file;
    for (const auto& [key, value] : arrays) {
      if (!py::isinstance<py::str>(key)) throw py::type_error("arrays: keys must be tensor names (str)");
      const std::string name = key.cast<std::string>();
      const CheckedArray<float> a = float_input(value, "arrays['" + name + "']", {-1, -1}, true, {-1});
      io::Tensor t;
      t.shape.assign(a.shape.begin(), a.shape.end());
      t.values.assign(a.data, a.data + a.size());
      file.tensors[name] = std::move(t);
    }
    auto shape_of = [&](const std::string& name) -> const std::vector<std::int64_t>& {
      const auto it = file.tensors.find(name);
      if (it == file.tensors.end())
        throw Error("arrays: no '" + name + "' (an actor's arrays are actor.hidden.{l}.weight / .bias, "
                    "actor.mean.weight / .bias and actor.log_std.weight / .bias; Policy.to_arrays shows them)");
      return it->second.shape;
    };
    // Each layer's weight is [in, out] and its bias [out]. A weight whose first dimension is its
    // bias's length looks like PyTorch's Linear.weight, [out, in]: named itself, with the fix,
    // before the shapes inferred from it would blame the bias.
    for (const auto& [name, t] : file.tensors) {
      const std::string suffix = ".weight";
      if (name.size() <= suffix.size() || name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) continue;
      const auto bias = file.tensors.find(name.substr(0, name.size() - suffix.size()) + ".bias");
      if (bias == file.tensors.end() || t.shape.size() != 2 || bias->second.shape.size() != 1 ||
          t.shape[1] == bias->second.shape[0] || t.shape[0] != bias->second.shape[0])
        continue;
      throw Error("arrays['" + name + "'] has shape (" + std::to_string(t.shape[0]) + ", " + std::to_string(t.shape[1]) +
                  ") but its bias has " + std::to_string(bias->second.shape[0]) +
                  " values; an actor file's weights are [in, out] and this looks like [out, in], PyTorch's "
                  "Linear.weight: pass its transpose");
    }
    if (!metadata.count("obs_dim")) metadata["obs_dim"] = std::to_string(shape_of("actor.hidden.0.weight").at(0));
    if (!metadata.count("act_dim")) metadata["act_dim"] = std::to_string(shape_of("actor.mean.weight").back());
    if (!metadata.count("hidden")) {
      std::string hidden;
      for (int l = 0; file.tensors.count("actor.hidden." + std::to_string(l) + ".weight"); ++l) {
        if (l > 0) hidden += ",";
        hidden += std::to_string(shape_of("actor.hidden." + std::to_string(l) + ".weight").back());
      }
      metadata["hidden"] = hidden;
    }
    if (!metadata.count("max_action")) metadata["max_action"] = "1";
    if (!metadata.count("format")) metadata["format"] = "edac-actor-v1";
    file.metadata = metadata;
    nn::TanhGaussianActor<float> actor = policy::actor_from_tensors(file, "arrays");
    // Every array must be one the actor reads: a misspelt or extra name is not silently dropped.
    const io::TensorFile used = policy::actor_tensors(actor);
    std::vector<std::string> unused;
    for (const auto& [name, t] : file.tensors)
      if (!used.tensors.count(name)) unused.push_back("'" + name + "'");
    if (!unused.empty())
      throw Error("arrays: " + join(unused) + (unused.size() == 1 ? " is" : " are") +
                  " not an array of this actor (its arrays are actor.hidden.{l}.weight / .bias, actor.mean.weight / "
                  ".bias and actor.log_std.weight / .bias; Policy.to_arrays shows them)");
    return PyPolicy(std::move(actor), std::move(metadata));
  }

  py::array act(py::handle observation) {
    const int D = actor_.obs_dim, A = actor_.act_dim;
    const CheckedArray<float> obs = float_input(observation, "observation", {D}, true, {-1, D});
    const int B = static_cast<int>(obs.shape.size() == 1 ? 1 : obs.shape[0]);
    if (ws_.rows != B) ws_ = nn::ActorWorkspace<float>(actor_, B);
    std::vector<float> action(static_cast<std::size_t>(B) * A);
    if (B > 0) {
      OneKernelThread one;
      nn::actor_deterministic(actor_, B, obs.data, ws_, action.data());
    }
    if (obs.shape.size() == 1) return owned_array(std::move(action), {A});
    return owned_array(std::move(action), {B, A});
  }

  py::dict to_arrays() const {
    const io::TensorFile file = policy::actor_tensors(actor_);
    py::dict out;
    for (const auto& [name, t] : file.tensors) {
      std::vector<py::ssize_t> shape(t.shape.begin(), t.shape.end());
      out[py::str(name)] = owned_array(std::vector<float>(t.values), shape);
    }
    return out;
  }

  // Writes an actor file that `edac eval` and edac::Policy read; `metadata` is added to the
  // file's own (env, where the actor came from, ...).
  void save(const std::filesystem::path& path, std::map<std::string, std::string> metadata) const {
    for (const auto& [k, v] : metadata_)
      if (!metadata.count(k)) metadata[k] = v;
    policy::save_actor(path.string(), actor_, std::move(metadata));
  }

  int obs_dim() const { return actor_.obs_dim; }
  int act_dim() const { return actor_.act_dim; }
  float max_action() const { return actor_.max_action; }
  std::vector<int> hidden() const {
    return std::vector<int>(actor_.shape.sizes.begin() + 1, actor_.shape.sizes.end() - 1);
  }
  const std::map<std::string, std::string>& metadata() const { return metadata_; }

 private:
  nn::TanhGaussianActor<float> actor_;
  nn::ActorWorkspace<float> ws_;
  std::map<std::string, std::string> metadata_;
};

}  // namespace

void bind_policies(py::module_& m) {
  py::class_<PyPolicy>(m, "Policy", "A trained actor: deterministic actions max_action · tanh(μ(s))")
      .def_static("load", &PyPolicy::load, py::arg("path"),
                  "An actor file (edac collect train, edac export, Policy.save) or a training checkpoint")
      .def_static("from_dataset", &PyPolicy::from_dataset, py::arg("path"),
                  "The behaviour policy a D4RL-format medium or expert file holds in metadata/policy/ "
                  "(D4RL's files and edac's; as `edac dataset policy` writes it)")
      .def_static("from_arrays", &PyPolicy::from_arrays, py::arg("arrays"),
                  py::arg("metadata") = std::map<std::string, std::string>{},
                  "An actor from a dict of float32/float64 arrays named as in an actor file (see to_arrays); "
                  "obs_dim, act_dim and hidden default to what the shapes say, max_action to 1")
      .def("act", &PyPolicy::act, py::arg("observation"),
           "The deterministic action (float32) for one observation (obs_dim,) or a batch (N, obs_dim)")
      .def("to_arrays", &PyPolicy::to_arrays, "The actor's tensors as a dict of float32 arrays, as its file holds them")
      .def("save", &PyPolicy::save, py::arg("path"), py::arg("metadata") = std::map<std::string, std::string>{},
           "Writes an actor file that `edac eval` reads")
      .def_property_readonly("obs_dim", &PyPolicy::obs_dim)
      .def_property_readonly("act_dim", &PyPolicy::act_dim)
      .def_property_readonly("max_action", &PyPolicy::max_action)
      .def_property_readonly("hidden", &PyPolicy::hidden)
      .def_property_readonly("metadata", &PyPolicy::metadata);
}

}  // namespace edac::python
