// Datasets from Python: D4RL HDF5 files and Minari datasets through data::read_dataset, their
// checks through data::validate, D4RL's qlearning_dataset through data::training_transitions,
// and task names resolved to files as `edac train` resolves them (train::resolve_dataset_path).
#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "arrays.h"
#include "bindings.h"
#include "data/dataset.h"
#include "data/transitions.h"
#include "env/environment.h"
#include "errors.h"
#include "train/config.h"
#include "train/dataset.h"

namespace py = pybind11;

namespace edac::python {
namespace {

// An array over `values`, which `owner` keeps alive (no copy).
template <class T, class Owner>
py::array view(const std::shared_ptr<Owner>& owner, const std::vector<T>& values, std::vector<py::ssize_t> shape,
               py::dtype dtype = py::dtype::of<T>()) {
  auto* keep = new std::shared_ptr<Owner>(owner);
  py::capsule release(keep, [](void* p) { delete static_cast<std::shared_ptr<Owner>*>(p); });
  // Writable, as D4RL's arrays are (CORL scales rewards in place): nothing else reads this storage.
  return py::array(dtype, std::move(shape), values.data(), release);
}

// D4RL's flags as numpy bools when every value is 0 or 1 (a view), the stored integers otherwise.
template <class Owner>
py::array flags(const std::shared_ptr<Owner>& owner, const std::vector<std::uint8_t>& values, py::ssize_t rows) {
  const bool boolean = std::all_of(values.begin(), values.end(), [](std::uint8_t v) { return v <= 1; });
  return view(owner, values, {rows}, boolean ? py::dtype("bool") : py::dtype::of<std::uint8_t>());
}

std::shared_ptr<data::D4rlDataset> read(const std::string& path) {
  return reading(path, [&] { return std::make_shared<data::D4rlDataset>(data::read_dataset(path)); });
}

// D4RL's get_dataset dict: observations, actions, rewards (N,), terminals, timeouts (when
// stored), next_observations (when stored), infos/*, metadata/* (scalars as text, arrays as
// float32).
// Paths come as str or os.PathLike (pathlib.Path), as Python's own file functions take them.
using PathArg = std::filesystem::path;

py::dict load_dataset(const PathArg& file) {
  const auto d = read(file.string());
  const py::ssize_t N = d->rows;
  py::dict out;
  out["observations"] = view(d, d->observations, {N, d->obs_dim});
  out["actions"] = view(d, d->actions, {N, d->act_dim});
  out["rewards"] = view(d, d->rewards, {N});
  out["terminals"] = flags(d, d->terminals, N);
  if (d->has_timeouts) out["timeouts"] = flags(d, d->timeouts, N);
  if (d->has_next_observations) out["next_observations"] = view(d, d->next_observations, {N, d->obs_dim});
  if (!d->qpos.empty()) out["infos/qpos"] = view(d, d->qpos, {N, d->nq});
  if (!d->qvel.empty()) out["infos/qvel"] = view(d, d->qvel, {N, d->nv});
  if (!d->action_log_probs.empty()) out["infos/action_log_probs"] = view(d, d->action_log_probs, {N});
  for (const auto& [key, value] : d->metadata) out[py::str("metadata/" + key)] = value;
  // metadata/ arrays (a medium or expert file's behaviour policy, metadata/policy/fc0/weight …)
  // as float32 arrays, as h5py gives D4RL's.
  for (const auto& [key, m] : d->metadata_arrays) {
    py::array_t<float> array(std::vector<py::ssize_t>(m.shape.begin(), m.shape.end()));
    std::copy(m.values.begin(), m.values.end(), array.mutable_data());
    out[py::str("metadata/" + key)] = std::move(array);
  }
  return out;
}

// Checks a dataset as `edac dataset validate` does: against `env` when given, else the env its
// metadata or file name names, else without dimensions.
py::dict validate_dataset(const PathArg& file, const std::string& env_name) {
  const std::string path = file.string();
  const auto [d, spec] = reading(path, [&] { return train::read_checked_dataset(path, env_name); });
  const data::ReturnStats stats = data::return_stats(data::split_episodes(d));
  py::dict out;
  out["path"] = path;
  out["format"] = data::from_minari(d) ? "minari" : "d4rl";
  out["rows"] = d.rows;
  out["obs_dim"] = d.obs_dim;
  out["act_dim"] = d.act_dim;
  out["env"] = spec ? py::object(py::str(spec->name)) : py::object(py::none());
  out["episodes"] = stats.episodes;
  out["mean_return"] = stats.mean;
  return out;
}

// A transition set as D4RL's qlearning_dataset returns it.
py::dict transitions_dict(std::shared_ptr<data::TransitionSet> t) {
  const py::ssize_t N = t->size;
  py::dict out;
  out["observations"] = view(t, t->observations, {N, t->obs_dim});
  out["actions"] = view(t, t->actions, {N, t->act_dim});
  out["next_observations"] = view(t, t->next_observations, {N, t->obs_dim});
  out["rewards"] = view(t, t->rewards, {N});
  py::array_t<bool> terminals(N);
  for (py::ssize_t i = 0; i < N; ++i) terminals.mutable_at(i) = t->terminals[i] != 0.0f;
  out["terminals"] = terminals;
  return out;
}

// The transition set training uses (D4RL's qlearning_dataset for a D4RL file, every step of a
// Minari dataset); with terminate_on_end, a D4RL file's timed-out rows are kept as D4RL keeps them.
py::dict qlearning_dataset(const PathArg& file, bool terminate_on_end, int max_episode_steps) {
  const auto d = read(file.string());
  return transitions_dict(std::make_shared<data::TransitionSet>(
      terminate_on_end && !data::from_minari(*d) ? data::qlearning_dataset(*d, true, max_episode_steps)
                                                 : data::training_transitions(*d, max_episode_steps)));
}

// D4RL's flags from any bool, integer or float array of 0s and 1s; anything else is refused by row.
std::vector<std::uint8_t> flag_input(py::handle input, const std::string& name, py::ssize_t rows) {
  if (!py::isinstance<py::array>(input))
    throw py::type_error(name + " must be a numpy array of " + std::to_string(rows) + " flags");
  const py::array a = py::reinterpret_borrow<py::array>(input);
  const char kind = a.dtype().kind();
  if (kind != 'b' && kind != 'i' && kind != 'u' && kind != 'f')
    throw py::type_error(name + " has dtype " + std::string(py::str(a.dtype())) + "; expected bools or 0/1 numbers");
  const bool column = a.ndim() == 2 && a.shape(1) == 1;
  if (!(a.ndim() == 1 || column) || a.shape(0) != rows)
    throw Error(name + " has shape " + shape_text(std::vector<py::ssize_t>(a.shape(), a.shape() + a.ndim())) + "; expected (" + std::to_string(rows) + ",) or (" + std::to_string(rows) + ", 1)");
  const py::array_t<double> values = py::array_t<double, py::array::forcecast>::ensure(a.attr("reshape")(rows));
  std::vector<std::uint8_t> out(static_cast<std::size_t>(rows));
  for (py::ssize_t i = 0; i < rows; ++i) {
    const double v = values.at(i);
    if (v != 0.0 && v != 1.0) throw Error(name + "[" + std::to_string(i) + "] is " + std::to_string(v) + ", not 0 or 1");
    out[i] = v == 1.0;
  }
  return out;
}

// qlearning_dataset on a dict as get_dataset returns it (D4RL's qlearning_dataset(env, dataset)).
py::dict qlearning_arrays(const py::dict& arrays, bool terminate_on_end, int max_episode_steps) {
  for (const char* key : {"observations", "actions", "rewards", "terminals"})
    if (!arrays.contains(key)) throw Error(std::string("dataset: no '") + key + "' array");
  const CheckedArray<float> obs = float_input(arrays["observations"], "dataset['observations']", {-1, -1}, true);
  const py::ssize_t N = obs.shape[0];
  const CheckedArray<float> act = float_input(arrays["actions"], "dataset['actions']", {N, -1}, true);
  const CheckedArray<float> rew = float_input(arrays["rewards"], "dataset['rewards']", {N}, true, {N, 1});
  data::D4rlDataset d;
  d.rows = N;
  d.obs_dim = static_cast<int>(obs.shape[1]);
  d.act_dim = static_cast<int>(act.shape[1]);
  d.observations.assign(obs.data, obs.data + obs.size());
  d.actions.assign(act.data, act.data + act.size());
  d.rewards.assign(rew.data, rew.data + rew.size());
  d.terminals = flag_input(arrays["terminals"], "dataset['terminals']", N);
  d.has_timeouts = arrays.contains("timeouts");
  if (d.has_timeouts) d.timeouts = flag_input(arrays["timeouts"], "dataset['timeouts']", N);
  return transitions_dict(std::make_shared<data::TransitionSet>(
      data::qlearning_dataset(d, terminate_on_end, max_episode_steps)));
}

// Where `edac train` finds a task's dataset (data_dir, else ~/.d4rl/datasets then ~/.edac/datasets).
std::string resolve_dataset(const std::string& name, const PathArg& data_dir) {
  train::TrainConfig config;
  config.env_name = name;
  config.data_dir = data_dir.string();
  try {
    return train::resolve_dataset_path(config);
  } catch (const Error& e) {
    // Not found in any of the places searched (the message lists them and the command that makes it).
    const data::DatasetName n = data::parse_dataset_name(name);
    if (!n.env.empty() && !n.kind.empty()) throw MissingFile(e.what());
    throw;
  }
}

}  // namespace

void bind_datasets(py::module_& m) {
  m.def("load_dataset", &load_dataset, py::arg("path"),
        "A D4RL HDF5 file or Minari dataset as D4RL's get_dataset dict of numpy arrays (float32 arrays over "
        "the reader's own storage, no further copy)");
  m.def("validate_dataset", &validate_dataset, py::arg("path"), py::arg("env") = "",
        "Checks every value as `edac dataset validate` does; raises edac.Error naming the key and row, "
        "returns a summary dict");
  m.def("_qlearning_dataset", &qlearning_dataset, py::arg("path"), py::arg("terminate_on_end") = false,
        py::arg("max_episode_steps") = 1000);
  m.def("_qlearning_arrays", &qlearning_arrays, py::arg("dataset"), py::arg("terminate_on_end") = false,
        py::arg("max_episode_steps") = 1000);
  m.def("resolve_dataset", &resolve_dataset, py::arg("name"), py::arg("data_dir") = "",
        "The file of a D4RL task name (hopper-medium-v2) as `edac train` finds it; FileNotFoundError listing "
        "the places searched and the `edac collect dataset` command that makes it");
}

}  // namespace edac::python
