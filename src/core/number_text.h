// Numbers as text: the shortest text that reads back to the same double. format_number writes
// it as the JSON rows do (metrics.csv, progress lines, checkpoint metadata, so the CSV and the
// JSONL agree); format_real as YAML wants it (config.yaml, messages about config values):
// always recognisable as a float (1.0), and .inf / -.inf. Reading: read_number_prefix is the one
// text-to-double conversion of flags, config values, sweep resources and API parameters.
#pragma once
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>

namespace edac {

inline std::string format_number(double v) { return nlohmann::json(v).dump(); }

inline std::string format_real(double v) {
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  std::string s = format_number(v);
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

// The number at the start of `text` (strtod's forms, C locale); the count of characters it
// used, 0 where there is none or it is out of range (as std::stod would refuse it).
inline std::size_t read_number_prefix(const std::string& text, double& value) {
  if (text.empty()) return 0;
  const char* begin = text.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(begin, &end);
  if (end == begin || errno == ERANGE) return 0;
  value = v;
  return static_cast<std::size_t>(end - begin);
}

// Whether all of `text` is one finite number; `value` is set only where it is.
inline bool read_finite_number(const std::string& text, double& value) {
  double v = 0;
  const std::size_t used = read_number_prefix(text, v);
  if (used == 0 || used != text.size() || !std::isfinite(v)) return false;
  value = v;
  return true;
}

}  // namespace edac
