// A number for JSON output: JSON has no NaN or infinity, so those (a score not yet evaluated,
// a rate not yet measured) are null. Every JSON writer of edac uses this one rule.
#pragma once
#include <cmath>
#include <nlohmann/json.hpp>

namespace edac::io {

inline nlohmann::json json_number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

}  // namespace edac::io
