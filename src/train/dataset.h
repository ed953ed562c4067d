// The dataset of a run: found (a file, or a task name looked up in data_dir), read, checked
// against the env, made into D4RL's transition set, with CORL's reward and observation
// normalisations, and fingerprinted so that a resume can tell it is the same data.
#pragma once
#include <optional>
#include <string>
#include <vector>

#include "data/d4rl.h"
#include "data/transitions.h"
#include "env/environment.h"
#include "train/config.h"

namespace edac::train {

struct PreparedData {
  std::string path;
  data::TransitionSet transitions;
  std::vector<float> obs_mean, obs_std;  // empty unless normalize
  std::string fingerprint;
};

PreparedData prepare_data(const TrainConfig& config, const env::EnvSpec& spec);

// Where a task name's dataset is found: config.dataset if set, else env_name looked up in
// data_dir (or ~/.d4rl/datasets, then ~/.edac/datasets). Throws edac::Error listing the places
// searched and the `edac collect dataset` command that makes it.
std::string resolve_dataset_path(const TrainConfig& config);

// A dataset file read and checked as `edac dataset validate` checks it (every check of
// data::validate): against the env `env_name` names when it is not empty, else the env the file
// names, else without dimensions (`spec` then empty). Here because it joins data and env, which
// know nothing of each other; the CLI's dataset commands and edac.validate_dataset call it.
struct CheckedDataset {
  data::D4rlDataset dataset;
  std::optional<env::EnvSpec> spec;  // the env the dimensions were checked against
};
CheckedDataset read_checked_dataset(const std::string& path, const std::string& env_name);

}  // namespace edac::train
