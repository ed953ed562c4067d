// Small text helpers for messages.
#pragma once
#include <string>
#include <vector>

namespace edac {

// "a, b, c" for {"a", "b", "c"}: the lists of valid names and of differences in error messages.
inline std::string join(const std::vector<std::string>& items, const std::string& separator = ", ") {
  std::string out;
  for (const auto& item : items) out += (out.empty() ? "" : separator) + item;
  return out;
}

}  // namespace edac
