// The behaviour policy inside a D4RL medium or expert file: rlkit's TanhGaussianPolicy under
// metadata/policy/ (docs/d4rl.md#behaviour-policy-metadata). Written into the datasets edac
// makes, and read back from any D4RL-format file, D4RL's own among them, as an edac actor.
#pragma once
#include <cstdint>
#include <map>
#include <string>

#include "data/d4rl.h"
#include "nn/actor.h"

namespace edac::collect {

// Adds `actor` to `dataset` as D4RL holds its policies: fc0 … and last_fc, last_fc_log_std with
// PyTorch (out, in) float32 weights, nonlinearity and output_distribution, edac's log-std
// bounds beside them (rlkit's are [−20, 2]), and metadata/iteration as rlkit counts it (one
// per 1000 environment steps) when `actor_metadata` gives the policy's steps.
void add_policy_metadata(data::D4rlDataset& dataset, const nn::TanhGaussianActor<float>& actor,
                         const std::map<std::string, std::string>& actor_metadata);

struct DatasetPolicy {
  nn::TanhGaussianActor<float> actor;
  std::map<std::string, std::string> metadata;  // for the actor file: env, source, iteration …
  double log_std_min = -20, log_std_max = 2;    // the file's bounds (rlkit's when it names none)
  // Of the first `checked_rows` observations of the file, those where the policy's raw log σ,
  // clamped to the file's bounds and to edac's [−5, 2], differs in some dimension: there edac's
  // sampled actions are not the file's policy's (deterministic ones, tanh(mean), are the same).
  std::int64_t checked_rows = 0, rows_outside_bounds = 0;
};

// The behaviour policy of a D4RL-format file as an edac actor. Throws edac::Error naming the
// file and the key for a file without metadata/policy/ (random, medium-expert and replay files
// have none), a layer missing or of the wrong shape for the file's observations and actions,
// another nonlinearity or output distribution, or a non-finite weight.
DatasetPolicy policy_of_dataset(const data::D4rlDataset& dataset);

}  // namespace edac::collect
