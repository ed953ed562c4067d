// The extension edac._edac; the package edac (python/edac/__init__.py) re-exports it.
#include <pybind11/pybind11.h>

#include "bindings.h"

PYBIND11_MODULE(_edac, m) {
  m.doc() = "edac's engine from Python: environments, datasets, policies and training (docs/python.md)";
  m.attr("__version__") = EDAC_VERSION;
  edac::python::bind_errors(m);
  edac::python::bind_envs(m);
  edac::python::bind_vector_env(m);
  edac::python::bind_datasets(m);
  edac::python::bind_policies(m);
  edac::python::bind_training(m);
}
