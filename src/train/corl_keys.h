// CORL's config keys that are not edac keys: aliases for ours, keys accepted and unused
// (wandb, devices), and keys accepted only at the value edac implements. The config reader
// (config.cpp) consults these after its own table.
#pragma once
#include <map>
#include <set>
#include <string>
#include <vector>

#include "train/config.h"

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

// A CORL file names its script (its `name:`, as config.cpp reads it) but leaves out the keys
// whose script defaults differ from edac's, or that one script key sets two of: those are set
// as that script runs, each with a note, unless the file (`keys_in_file`, edac names) sets
// them. CQL (cql.py): with normalize_reward, reward_scale 5.0 and reward_bias −1.0 (its
// dataclass declares both twice; the later values win); the α learning rate = policy_lr, and
// evaluation seeded with `seed`; BC (any_percent_bc.py): evaluation seeded with `seed`.
void apply_corl_script_defaults(TrainConfig& config, const std::string& algorithm, const std::set<std::string>& keys_in_file,
                                const std::string& where, std::vector<std::string>& notes, ConfigOrigins* origins);

}  // namespace edac::train
