// Config values from text, as YAML and Python would read them in CORL's configs: booleans in
// their YAML spellings, reals with .inf, integers also written as 1e6 or 1000000.0.
#pragma once
#include <string>

namespace edac::train {

std::string lower(std::string s);
bool parse_bool(const std::string& text, bool& out);
bool parse_real(const std::string& text, double& out);    // NaN is refused
bool parse_integer(const std::string& text, long long& out);

}  // namespace edac::train
