// The parts of the extension edac._edac, one file each; module.cpp calls them in order.
#pragma once
#include <pybind11/pybind11.h>

namespace edac::python {

void bind_errors(pybind11::module_& m);        // errors.cpp: edac.Error, FileNotFoundError
void bind_envs(pybind11::module_& m);          // envs.cpp: the env, specs, normalised scores
void bind_vector_env(pybind11::module_& m);    // vector_env.cpp: make_vec's engine part
void bind_datasets(pybind11::module_& m);      // datasets.cpp
void bind_policies(pybind11::module_& m);      // policies.cpp
void bind_training(pybind11::module_& m);      // training.cpp

}  // namespace edac::python
