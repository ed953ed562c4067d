#include "train/value_parse.h"

#include "core/number_text.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>

namespace edac::train {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool parse_bool(const std::string& text, bool& out) {
  const std::string t = lower(text);
  if (t == "true" || t == "yes" || t == "on" || t == "1") return out = true, true;
  if (t == "false" || t == "no" || t == "off" || t == "0") return out = false, true;
  return false;
}

bool parse_real(const std::string& text, double& out) {
  const std::string t = lower(text);
  if (t == ".inf" || t == "+.inf" || t == "inf") return out = INFINITY, true;
  if (t == "-.inf" || t == "-inf") return out = -INFINITY, true;
  double v = 0;
  const std::size_t used = read_number_prefix(text, v);
  if (used == 0 || used != text.size() || std::isnan(v)) return false;
  out = v;
  return true;
}

bool parse_integer(const std::string& text, long long& out) {
  std::size_t used = 0;
  try {
    out = std::stoll(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == text.size() && used > 0) return true;
  // 1e6 and 1000000.0 are integers too, as Python's YAML would read them in CORL.
  double d = 0;
  if (!parse_real(text, d) || std::floor(d) != d || std::abs(d) > 9.0e18) return false;
  out = static_cast<long long>(d);
  return true;
}

}  // namespace edac::train
