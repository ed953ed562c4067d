// The environments edac knows, one file each; registry.cpp lists them, one line each.
#pragma once
#include <functional>
#include <memory>

#include "env/environment.h"

namespace edac::env {

// An env's constants (known without compiling its model) and its constructor.
struct EnvEntry {
  EnvSpec spec;
  std::function<std::unique_ptr<Environment>()> make;
};

EnvEntry half_cheetah_entry();
EnvEntry hopper_entry();
EnvEntry walker2d_entry();

}  // namespace edac::env
