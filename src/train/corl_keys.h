// CORL's config keys that are not edac keys: aliases for ours, keys accepted and unused
// (wandb, devices), and keys accepted only at the value edac implements. The config reader
// (config.cpp) consults these after its own table.
#pragma once
#include <map>
#include <string>
#include <vector>

namespace edac::train {

// CORL key names that mean one of ours (CQL's and BC's configs use these).
const std::map<std::string, std::string>& aliases();
// CORL keys with no effect here: accepted with a note saying why.
const std::map<std::string, std::string>& ignored();

// CORL keys edac accepts only at the value it implements.
struct FixedKey {
  const char* name;
  const char* required;
  const char* why;
};
const std::vector<FixedKey>& fixed_keys();

}  // namespace edac::train
