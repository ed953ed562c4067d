// The three MJCF models (src/env/models/*.xml), built into the binary by CMake.
#pragma once

namespace edac::env::models {
extern const char* const half_cheetah_xml;
extern const char* const hopper_xml;
extern const char* const walker2d_xml;
}  // namespace edac::env::models
