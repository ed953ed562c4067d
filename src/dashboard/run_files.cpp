#include "dashboard/run_files.h"

#include <filesystem>

namespace edac::dashboard {
namespace fs = std::filesystem;

namespace {

// The path names only what it spells: no way up, no absolute start, nothing a decoder could
// read differently.
bool plain_relative(const std::string& relative) {
  if (relative.empty() || relative.front() == '/') return false;
  if (relative.find('\0') != std::string::npos || relative.find('\\') != std::string::npos) return false;
  std::size_t start = 0;
  while (true) {
    const std::size_t end = relative.find('/', start);
    const std::string part = relative.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (part.empty() || part == "." || part == "..") return false;
    if (end == std::string::npos) return true;
    start = end + 1;
  }
}

bool inside(const fs::path& path, const fs::path& folder) {
  const fs::path rel = path.lexically_relative(folder);
  return !rel.empty() && *rel.begin() != ".." && rel != ".";
}

}  // namespace

std::optional<std::string> run_file_path(const std::vector<IndexedRun>& runs, const std::string& relative) {
  // The run by its id (which may spell a byte of the folder's name as \xNN), then the file
  // inside its folder.
  for (const IndexedRun& run : runs) {
    const std::string prefix = run.id == "." ? std::string() : run.id + "/";
    if (relative.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string in_run = relative.substr(prefix.size());
    if (!plain_relative(in_run)) return std::nullopt;
    std::error_code ec;
    const fs::path run_dir = fs::canonical(run.dir, ec);
    if (ec) return std::nullopt;
    const fs::path real = fs::canonical(run_dir / in_run, ec);
    if (ec || !fs::is_regular_file(real, ec) || !inside(real, run_dir)) return std::nullopt;
    return real.string();
  }
  return std::nullopt;
}

}  // namespace edac::dashboard
