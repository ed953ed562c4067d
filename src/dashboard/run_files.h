// Which file of a run a dashboard URL may name: only regular files inside a run folder under the
// runs root, after every symlink is resolved. Everything else is "not found", so that a refusal
// says nothing about what exists outside.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "dashboard/run_index.h"

namespace edac::dashboard {

// The real path of `relative` (the URL path after /files/, already percent-decoded) under
// `root`, or nothing when it is empty, absolute, has a "." or ".." or empty component, a NUL or
// a backslash, does not exist, is not a regular file, or resolves (through a symlink) outside
// every run folder of `runs`.
std::optional<std::string> run_file_path(const std::string& root, const std::vector<IndexedRun>& runs,
                                         const std::string& relative);

}  // namespace edac::dashboard
