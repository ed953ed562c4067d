// Numbers as text: the shortest text that reads back to the same double. format_number writes
// it as the JSON rows do (metrics.csv, progress lines, checkpoint metadata, so the CSV and the
// JSONL agree); format_real as YAML wants it (config.yaml, messages about config values):
// always recognisable as a float (1.0), and .inf / -.inf.
#pragma once
#include <cmath>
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

}  // namespace edac
