#include "core/memory_limit.h"

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace edac {
namespace {
namespace fs = std::filesystem;

// The lowest limit in `file` of the folder for `path` under `mount` and of every folder above
// it up to the mount. A limit that does not parse ("max": none) or is not positive counts as none.
double lowest_limit(const fs::path& mount, const std::string& path, const char* file, double bytes) {
  fs::path dir = mount / fs::path(path).relative_path();
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) dir = mount;  // a cgroup namespace: the mount is our own cgroup
  for (;;) {
    std::ifstream in(dir / file);
    double limit = 0;
    if (in >> limit && limit > 0) bytes = std::min(bytes, limit);
    if (dir == mount || !dir.has_parent_path() || dir.parent_path() == dir) break;
    dir = dir.parent_path();
  }
  return bytes;
}

}  // namespace

double cgroup_limited_bytes(double bytes, const std::string& proc_self_cgroup, const std::string& cgroup_root) {
  const fs::path root(cgroup_root);
  std::istringstream cgroups(proc_self_cgroup);
  std::error_code ec;
  for (std::string line; std::getline(cgroups, line);) {
    // hierarchy-ID:controllers:path
    const auto first = line.find(':'), second = line.find(':', first + 1);
    if (first == std::string::npos || second == std::string::npos) continue;
    const std::string controllers = line.substr(first + 1, second - first - 1), path = line.substr(second + 1);
    if (controllers.empty()) {  // v2 (unified), mounted alone or, on a hybrid machine, under unified/
      const fs::path mount = fs::exists(root / "cgroup.controllers", ec) ? root : root / "unified";
      bytes = lowest_limit(mount, path, "memory.max", bytes);
    } else {
      std::istringstream names(controllers);
      for (std::string name; std::getline(names, name, ',');)
        if (name == "memory") bytes = lowest_limit(root / "memory", path, "memory.limit_in_bytes", bytes);
    }
  }
  return bytes;
}

double usable_memory_bytes() {
  const double physical = static_cast<double>(sysconf(_SC_PHYS_PAGES)) * static_cast<double>(sysconf(_SC_PAGESIZE));
  std::ifstream in("/proc/self/cgroup");
  std::ostringstream text;
  text << in.rdbuf();
  return cgroup_limited_bytes(physical, text.str(), "/sys/fs/cgroup");
}

}  // namespace edac
