// Constructors of the concrete environments (one file each).
#pragma once
#include <memory>

#include "env/environment.h"

namespace edac::env {
std::unique_ptr<Environment> make_half_cheetah();
std::unique_ptr<Environment> make_hopper();
std::unique_ptr<Environment> make_walker2d();
}  // namespace edac::env
