// edac.train: `edac train` in-process, through the same resolution (train::resolve_new_run,
// train::resume) and the same loop (train::train), so a config gives the same run directory
// bit for bit as the command line. The GIL is released while it trains; the loop's stop poll
// takes it back briefly to see Ctrl-C (PyErr_CheckSignals), so KeyboardInterrupt checkpoints
// and stops the run as SIGINT does in the CLI, and is raised once the checkpoint is written.
#include <pybind11/stl.h>

#include <chrono>
#include <filesystem>
#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "bindings.h"
#include "errors.h"
#include "kernel_threads.h"
#include "train/dataset.h"
#include "train/resolve.h"
#include "train/train.h"

namespace py = pybind11;

namespace edac::python {
namespace {

py::object number_or_none(double v) { return std::isfinite(v) ? py::object(py::float_(v)) : py::object(py::none()); }

// What `edac train --json` prints.
py::dict result_dict(const train::TrainResult& r) {
  py::dict d;
  d["run_dir"] = r.run_dir;
  d["status"] = train::run_state_name(r.status);
  d["updates"] = r.updates;
  d["epochs"] = r.epochs;
  d["last_normalized_score"] = number_or_none(r.last_score);
  d["last_return"] = number_or_none(r.last_return);
  d["best_normalized_score"] = number_or_none(r.best_score);
  d["best_return"] = number_or_none(r.best_return);
  d["best_epoch"] = r.best_epoch;
  d["wall_s"] = r.wall_s;
  d["dataset"] = r.dataset_path;
  return d;
}

py::dict train_from_python(const std::string& preset, const std::string& config_file,
                           const std::vector<std::pair<std::string, std::string>>& overrides, const std::string& resume,
                           bool overwrite, bool print_config, const py::object& callback) {
  // A Python exception raised while training (Ctrl-C, or the callback's own), re-raised at the end.
  std::unique_ptr<py::error_already_set> pending;
  bool stop = false;
  train::TrainHooks hooks;
  // Polled after every update; Python's signal flags are read every 20 ms, so that the loop
  // does not wait for the GIL on each update while other Python threads hold it.
  auto last_signal_check = std::chrono::steady_clock::now();
  hooks.stop_requested = [&] {
    const auto now = std::chrono::steady_clock::now();
    if (!pending && now - last_signal_check >= std::chrono::milliseconds(20)) {
      last_signal_check = now;
      py::gil_scoped_acquire gil;
      if (PyErr_CheckSignals() != 0) pending = std::make_unique<py::error_already_set>();
    }
    return stop || pending != nullptr;
  };
  hooks.message = [](const std::string& line) {
    py::gil_scoped_acquire gil;
    py::module_::import("sys").attr("stderr").attr("write")(line + "\n");
  };
  if (!callback.is_none()) {
    hooks.epoch_done = [&](const std::string& row) {
      py::gil_scoped_acquire gil;
      if (pending) return;
      try {
        // False from the callback stops the run after this epoch (checkpointed, status interrupted).
        const py::object answer = callback(py::module_::import("json").attr("loads")(row));
        if (answer.is(py::bool_(false))) stop = true;
      } catch (py::error_already_set& e) {
        pending = std::make_unique<py::error_already_set>(std::move(e));
      }
    };
  }

  train::TrainResult result;
  {
    RestoreKernelThreads restore;  // the loop sets one OpenMP thread on this thread, as on its workers
    if (!resume.empty()) {
      if (!preset.empty() || !config_file.empty() || overwrite || print_config)
        throw Error("resume continues a run as it was configured; it cannot be combined with a config, a preset, "
                    "overwrite or print_config");
      std::error_code ec;
      if (!std::filesystem::exists(resume, ec)) throw MissingFile(resume + ": no such run directory to resume");
      py::gil_scoped_release release;
      result = train::resume(resume, overrides, hooks);
    } else {
      train::ResolvedConfig resolved = [&] {
        const auto resolve = [&] {
          return train::resolve_new_run({preset, config_file, overrides}, [](const std::string& note) {
            py::gil_scoped_acquire gil;
            py::module_::import("sys").attr("stderr").attr("write")("edac: note: " + note + "\n");
          });
        };
        py::gil_scoped_release release;
        return config_file.empty() ? resolve() : reading(config_file, resolve);
      }();
      if (print_config) {
        train::resolve_defaults(resolved.config);
        py::dict d;
        d["config"] = train::to_yaml(resolved.config, /*only_keys_read=*/true);
        return d;
      }
      // A dataset that is not there is FileNotFoundError, as for the other files edac reads:
      // found the way the loop finds it, before anything is written.
      try {
        train::resolve_dataset_path(resolved.config);
      } catch (const Error& e) {
        std::error_code ec;
        const std::string& file = resolved.config.dataset;
        if (file.empty() || !std::filesystem::exists(file, ec)) throw MissingFile(e.what());
        throw;
      }
      py::gil_scoped_release release;
      result = train::train(resolved.config, overwrite, hooks);
    }
  }
  if (pending) throw std::move(*pending);
  return result_dict(result);
}

}  // namespace

void bind_training(py::module_& m) {
  m.def("_train", &train_from_python, py::arg("preset"), py::arg("config_file"), py::arg("overrides"),
        py::arg("resume"), py::arg("overwrite"), py::arg("print_config"), py::arg("callback"));
  m.def("preset_names", &train::preset_names, "The built-in presets (edac/hopper-medium, ...)");
}

}  // namespace edac::python
