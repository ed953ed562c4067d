// Small text helpers for messages.
#pragma once
#include <string>
#include <vector>

namespace edac {

// "a, b, c" for {"a", "b", "c"}: the lists of valid names and of differences in error messages.
inline std::string join(const std::vector<std::string>& items, const std::string& separator = ", ") {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) out += (i == 0 ? "" : separator) + items[i];
  return out;
}

}  // namespace edac
