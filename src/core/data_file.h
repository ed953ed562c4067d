// The files edac ships beside its binary (the behaviour policies under policies/), found from
// any working directory.
#pragma once
#include <string>

namespace edac {

// The path of `relative` (e.g. "policies/hopper/medium.safetensors"), searched in order in
// $EDAC_DATA_DIR when set, the install's share folder relative to the running executable
// (<prefix>/bin/edac → <prefix>/share/edac), and the source tree this binary was built from.
// Throws an Error naming every place it looked.
std::string data_file(const std::string& relative);

}  // namespace edac
