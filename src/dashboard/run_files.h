// Which file of a run a dashboard URL may name: only regular files inside a run folder under the
// runs root, after every symlink is resolved. Everything else is "not found", so that a refusal
// says nothing about what exists outside.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "dashboard/run_index.h"

namespace edac::dashboard {

// The real path of `relative` (the URL path after /files/, already percent-decoded: a run's id,
// then a path inside that run's folder), or nothing when no run's id starts it, or the path in
// the run is empty, absolute, has a "." or ".." or empty component, a NUL or a backslash, does
// not exist, is not a regular file, or resolves (through a symlink) outside the run's folder.
std::optional<std::string> run_file_path(const std::vector<IndexedRun>& runs, const std::string& relative);

}  // namespace edac::dashboard
