// A checkpoint's critic ensemble, evaluated on (observation, action) pairs: the rollout viewer's
// min / mean / max Q and the minimum-of-N-critics panel of a real run.
#pragma once
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "io/safetensors.h"
#include "nn/mlp.h"
#include "train/config.h"

namespace edac::dashboard {

class CheckpointCritics {
 public:
  // The critics of `file` (a checkpoint of a run with `config`), or nothing with `why` set: the
  // learner keeps none (BC), or they do not match the config's width. Training keeps them as one
  // block, "learner.critics"; its size says how many members of the run's width there are
  // (SAC-N and EDAC: num_critics of num_hidden_layers; CQL: two of q_n_hidden_layers), so
  // nothing here names a learner.
  static std::optional<CheckpointCritics> load(const io::TensorFile& file, const train::TrainConfig& config, int obs_dim,
                                               int act_dim, std::string& why);
  int members() const { return members_; }
  // Q_i(obs, action) for every member i. `obs` as the critics saw it in training (normalised
  // when the run's config says normalize).
  std::vector<double> q_values(std::span<const double> obs, std::span<const double> action);

 private:
  nn::MlpShape shape_;
  int members_ = 0;
  std::vector<float> params_;
  nn::LayerBuffers<float> buffers_;
};

}  // namespace edac::dashboard
