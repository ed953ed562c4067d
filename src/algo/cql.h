// Conservative Q-learning (Kumar et al., 2020) as CORL runs it on Gym-MuJoCo
// (docs/algorithms.md#cql): SAC with two critics, no entropy in the target, and a conservative
// penalty per critic k that pushes down a soft maximum of Q_k over out-of-data actions and
// pushes up Q_k at the dataset action:
//
//   target   y = r + γ(1 − d) min_k Q'_k(s', a'),  a' ~ π(·|s')            [− α log π' if backup_entropy]
//   critics  L_Q = Σ_k { mean_b (Q_k(s, a) − y)²
//                        + w · mean_b [ τ logsumexp_j (c_kbj / τ) − Q_k(s, a) ] }
//            with n samples each of: uniform actions u_j    c = Q_k(s, u_j) − log 0.5^|A|
//                                    policy actions at s'   c = Q_k(s, a'_j) − log π(a'_j|s')
//                                    policy actions at s    c = Q_k(s, ã_j) − log π(ã_j|s)
//            (the importance-sampled form; without it, c are the raw Q values plus Q_k(s, a))
//   actor    L_π = mean_b [ α log π(ã|s) − min_k Q_k(s, ã) ]
//   α        L_α = −mean_b [ log α · (log π(ã|s) + H̄) ]
//   order    every loss from the start-of-step parameters; steps α → actor → critics, then
//            Polyak targets (CORL's cql.py).
//
// Deviation from CORL, kept on purpose: the actor is edac's tanh-Gaussian (log σ clamped to
// [−5, 2], no learnable log-σ scale and offset), so all learners share one policy format.
#pragma once
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "algo/learner.h"
#include "core/thread_pool.h"
#include "nn/actor.h"
#include "nn/adam.h"
#include "nn/critic_ensemble.h"

namespace edac::algo {

struct CqlConfig {
  int obs_dim = 17;
  int act_dim = 6;
  std::vector<int> actor_hidden = {256, 256, 256};
  std::vector<int> critic_hidden = {256, 256, 256};  // CORL's q_n_hidden_layers: 3
  int batch_size = 256;
  double gamma = 0.99;
  double tau = 5e-3;
  double actor_learning_rate = 3e-5;   // CORL policy_lr
  double critic_learning_rate = 3e-4;  // CORL qf_lr
  double alpha_learning_rate = 3e-5;   // CORL: the policy lr
  double max_action = 1.0;
  bool automatic_entropy_tuning = true;
  double alpha = 1.0;  // initial α (log α = 0), or the fixed value without tuning
  std::optional<double> target_entropy;  // default −act_dim
  bool backup_entropy = false;
  int cql_n_actions = 10;
  double cql_temp = 1.0;
  double cql_alpha = 10.0;  // the conservative weight w
  bool cql_importance_sample = true;
  double cql_clip_diff_min = -std::numeric_limits<double>::infinity();
  double cql_clip_diff_max = std::numeric_limits<double>::infinity();
  bool orthogonal_init = true;
  nn::Precision precision = nn::Precision::fp32;  // of the float GEMMs' inputs (nn/gemm.h)
  std::uint64_t seed = 0;

  void validate() const;
};

class Cql final : public Learner {
 public:
  Cql(const CqlConfig& config, ThreadPool& pool);
  UpdateMetrics update(const Batch<float>& batch) override;
  const nn::TanhGaussianActor<float>& actor() const override { return actor_; }
  long long step() const override { return step_; }
  void visit_state(StateVisitor& visitor) override;

  float alpha() const;
  nn::CriticEnsemble<float>& critics() { return critics_; }

 private:
  void draw_noise();
  void build_inputs(const Batch<float>& batch);
  void critic_member(int k, int thread);

  CqlConfig config_;
  ThreadPool& pool_;
  int B_, A_, n_, in_;
  int per_state_;         // 1 + 3n rows per state: its dataset action and its samples
  int rows_;              // B · per_state_
  int states_per_block_;  // the states a critic's pass takes at once
  int block_rows_ = 0;    // their rows
  nn::GemmBounds gemm_bounds_;  // the largest GEMM operands of an update
  double target_entropy_;

  nn::TanhGaussianActor<float> actor_;
  nn::CriticEnsemble<float> critics_, target_critics_;
  nn::AdamState<float> actor_adam_, critic_adam_, alpha_adam_;
  float log_alpha_ = 0;
  long long step_ = 0;
  Rng noise_rng_;

  // Noise of one update.
  std::vector<float> eps_policy_, eps_next_, uniform_actions_, eps_current_n_, eps_next_n_;
  nn::ActorWorkspace<float> ws_policy_, ws_next_;
  AlignedVector<float> policy_action_, log_prob_policy_, next_action_, log_prob_next_;
  AlignedVector<float> sample_action_, sample_log_prob_;  // 2nB: n at s, then n at s'
  AlignedVector<float> x_all_;      // rows_ × in: per state [s, a], [s, u_j], [s, a'_j], [s, ã_j]
  AlignedVector<float> x_policy_;   // B × in: [s, ã]
  AlignedVector<float> x_next_;     // B × in: [s', a']
  AlignedVector<float> y_;
  AlignedVector<float> q_all_, seed_all_;  // 2 × rows_, state by state (build_inputs)
  AlignedVector<float> q_data_;            // 2 × B: Q_k(s, a) at the dataset actions
  AlignedVector<float> q_policy_, q_next_;  // 2 × B
  AlignedVector<float> policy_weight_, policy_action_grad_;  // 2 × B, 2 × B × A
  std::vector<nn::LayerBuffers<float>> all_hidden_, all_delta_, policy_hidden_, policy_delta_;
  std::vector<double> member_td_, member_cql_, member_ood_;
  // Scratch of one update, sized once: each critic's logsumexp terms and weights (the two
  // critics run on separate threads), their actor-loss seeds, the actor's backward seeds.
  std::vector<double> lse_terms_[2], lse_weights_[2];
  std::vector<float> policy_seed_, d_action_, d_log_prob_;
  std::vector<float> actor_grads_, critic_grads_;
};

}  // namespace edac::algo
