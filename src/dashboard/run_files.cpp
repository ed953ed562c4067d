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

std::optional<std::string> run_file_path(const std::string& root, const std::vector<IndexedRun>& runs,
                                         const std::string& relative) {
  if (!plain_relative(relative)) return std::nullopt;
  std::error_code ec;
  const fs::path real = fs::canonical(fs::path(root) / relative, ec);
  if (ec || !fs::is_regular_file(real, ec)) return std::nullopt;
  for (const IndexedRun& run : runs) {
    const fs::path run_dir = fs::canonical(run.dir, ec);
    if (!ec && inside(real, run_dir)) return real.string();
  }
  return std::nullopt;
}

}  // namespace edac::dashboard
