// Behaviour cloning: the tanh-Gaussian actor fitted to the dataset's actions by maximum
// likelihood,
//   L(θ) = −mean_b log π_θ(a_b | s_b),   θ ← Adam(θ, ∇L)
// with the same actor as SAC-N/EDAC (so the deterministic action tanh(μ(s)) is evaluated the
// same way). The baseline of the paper's Table 1.
#pragma once
#include <cstdint>
#include <vector>

#include "algo/learner.h"
#include "nn/actor.h"
#include "nn/adam.h"

namespace edac::algo {

struct BcConfig {
  int obs_dim = 17;
  int act_dim = 6;
  std::vector<int> actor_hidden = {256, 256, 256};
  int batch_size = 256;
  double actor_learning_rate = 3e-4;
  double max_action = 1.0;
  nn::Precision precision = nn::Precision::fp32;  // of the float GEMMs' inputs (nn/gemm.h)
  std::uint64_t seed = 0;

  void validate() const;
};

class BehaviourCloning final : public Learner {
 public:
  explicit BehaviourCloning(const BcConfig& config);
  UpdateMetrics update(const Batch<float>& batch) override;
  const nn::TanhGaussianActor<float>& actor() const override { return actor_; }
  long long step() const override { return step_; }
  void visit_state(StateVisitor& visitor) override;

 private:
  BcConfig config_;
  nn::TanhGaussianActor<float> actor_;
  nn::AdamState<float> adam_;
  nn::ActorWorkspace<float> ws_, eval_ws_;
  std::vector<float> log_prob_, d_log_prob_, grads_, mean_action_;
  long long step_ = 0;
};

}  // namespace edac::algo
