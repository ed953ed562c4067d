#include "core/data_file.h"

#include <cstdlib>
#include <filesystem>
#include <vector>

#include "core/error.h"

namespace edac {

std::string data_file(const std::string& relative) {
  namespace fs = std::filesystem;
  std::vector<fs::path> roots;
  std::string tried;
  if (const char* dir = std::getenv("EDAC_DATA_DIR"); dir && *dir)
    roots.emplace_back(dir);
  else
    tried = " (EDAC_DATA_DIR is not set)";
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) roots.push_back((exe.parent_path() / EDAC_BIN_TO_DATA).lexically_normal());
  // Last: the build tree's binaries run from a checkout with the files at its root.
  roots.emplace_back(EDAC_SOURCE_DIR);
  for (const fs::path& root : roots) {
    const fs::path candidate = root / relative;
    if (fs::is_regular_file(candidate, ec)) return candidate.string();
    tried += "\n  " + candidate.string();
  }
  throw Error(relative + ": not found; looked in" + tried +
              "\n(set EDAC_DATA_DIR to the folder that holds policies/, or pass the file explicitly)");
}

}  // namespace edac
