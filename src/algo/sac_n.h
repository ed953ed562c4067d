// SAC-N and EDAC (An et al., NeurIPS 2021) as one learner: N critics with a pessimistic
// reduction over the ensemble, plus EDAC's ensemble gradient-diversity term with weight eta
// (eta = 0 is SAC-N). Equations as the official code (docs/algorithms.md#sac-n-and-edac):
//
//   target    y   = r + γ(1 − d) [ red_j Q'_j(s', a') − α log π(a'|s') ],  a' ~ π(·|s')
//   critics   L_Q = Σ_i mean_b (Q_i(s, a) − y)²  +  η · L_div
//             L_div = mean_b 1/(N−1) Σ_{i≠j} cos(∇_a Q_i(s, a), ∇_a Q_j(s, a))   (dataset actions)
//   actor     L_π = mean_b [ α log π(ã|s) − red_j Q_j(s, ã) ],  ã = reparameterised sample
//   α         L_α = −mean_b [ log α · (log π(ã|s) + H̄) ],  H̄ = −|A| by default
//   target    φ' ← (1 − τ) φ' + τ φ after every step
//
// Update order (UpdateOrder):
//   official  every loss from the start-of-step parameters, then steps α → actor → critics →
//             targets (snu-mllab/EDAC). The default.
//   corl      α step; actor loss with the new α and its step; critic loss with the updated
//             actor and α; critic step; targets (CORL's edac.py / sac_n.py).
#pragma once
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "algo/learner.h"
#include "algo/reduction.h"
#include "core/rng.h"
#include "core/thread_pool.h"
#include "nn/actor.h"
#include "nn/adam.h"
#include "nn/critic_ensemble.h"
#include "nn/gemm.h"

namespace edac::algo {

enum class TemperatureMode {
  learned,             // log α learned by Adam (default)
  fixed,               // α held at `alpha`
  learned_with_floor,  // learned, but α never drops below `alpha_min`
};
enum class UpdateOrder { official, corl };

TemperatureMode parse_temperature_mode(const std::string& name);
UpdateOrder parse_update_order(const std::string& name);
std::string to_string(TemperatureMode mode);
std::string to_string(UpdateOrder order);

struct SacNConfig {
  int obs_dim = 17;
  int act_dim = 6;
  int num_critics = 10;
  double eta = 0.0;  // EDAC diversity weight; 0 = SAC-N
  std::vector<int> critic_hidden = {256, 256, 256};
  std::vector<int> actor_hidden = {256, 256, 256};
  int batch_size = 256;
  double gamma = 0.99;
  double tau = 5e-3;
  double actor_learning_rate = 3e-4;
  double critic_learning_rate = 3e-4;
  double alpha_learning_rate = 3e-4;
  double max_action = 1.0;
  std::string reduction = "min";  // for the target and the actor loss; see reduction.h
  TemperatureMode temperature = TemperatureMode::learned;
  double alpha = 1.0;      // initial α when learned (log α = 0), the value when fixed
  double alpha_min = 0.0;  // floor for learned_with_floor
  std::optional<double> target_entropy;  // default −act_dim
  UpdateOrder order = UpdateOrder::official;
  double diversity_eps = 1e-10;  // ĝ = g / (‖g‖ + eps), as the official code
  nn::Precision precision = nn::Precision::fp32;  // of the float GEMMs' inputs (nn/gemm.h)
  std::uint64_t seed = 0;

  // Throws edac::Error naming the first invalid field.
  void validate() const;
};

// The reparameterisation noise of one update (each B × act_dim).
template <class T>
struct UpdateNoise {
  std::vector<T> policy;  // ε for ã ~ π(·|s) (actor and α losses)
  std::vector<T> next;    // ε for a' ~ π(·|s') (target)
  std::vector<T> alpha;   // ε for the α loss's own sample (corl order only)
};

struct UpdateStats {
  long long step = 0;         // updates done, this one included
  double critic_loss = 0;     // Σ_i mean_b (Q_i − y)²
  double diversity_loss = 0;  // L_div (before η); 0 when N = 1
  double mean_cosine = 0;     // mean cosine similarity of members' action gradients
  double actor_loss = 0;
  double alpha_loss = 0;      // 0 when the temperature is fixed
  double alpha = 0;           // α used by this update's losses
  double entropy = 0;         // −mean log π(ã|s)
  double q_mean = 0, q_std = 0, q_min = 0;  // across the ensemble at dataset (s, a), batch-averaged;
                                            // q_std the sample std (algo/ensemble_stats.h)
  double target_mean = 0;     // mean y
};

// Gradients at the current parameters (official order), for checks and tests.
template <class T>
struct Gradients {
  std::vector<T> actor;     // actor.params layout
  std::vector<T> critics;   // critics.params layout
  T log_alpha = 0;
  UpdateStats losses;
};

template <class T>
class SacN {
 public:
  SacN(const SacNConfig& config, ThreadPool& pool);

  // One gradient step on `batch`, with noise drawn from the learner's policy-noise stream.
  // Throws NonFiniteError (parameters untouched where the order allows: all of them in the
  // official order) if a loss or gradient is not finite.
  UpdateStats update(const Batch<T>& batch);
  // The same step with the given noise.
  UpdateStats update(const Batch<T>& batch, const UpdateNoise<T>& noise);

  // Losses and gradients at the current parameters, official order, nothing stepped.
  Gradients<T> compute_gradients(const Batch<T>& batch, const UpdateNoise<T>& noise);
  UpdateNoise<T> draw_noise();
  void draw_noise(UpdateNoise<T>& into);  // into reused buffers

  const SacNConfig& config() const { return config_; }
  nn::TanhGaussianActor<T>& actor() { return actor_; }
  nn::CriticEnsemble<T>& critics() { return critics_; }
  nn::CriticEnsemble<T>& target_critics() { return target_critics_; }
  const nn::TanhGaussianActor<T>& actor() const { return actor_; }
  const nn::CriticEnsemble<T>& critics() const { return critics_; }
  const nn::CriticEnsemble<T>& target_critics() const { return target_critics_; }
  T log_alpha() const { return log_alpha_; }
  void set_log_alpha(T value) { log_alpha_ = value; }
  T alpha() const;
  double target_entropy() const { return target_entropy_; }
  long long step() const { return step_; }
  Rng& noise_rng() { return noise_rng_; }
  nn::AdamState<T>& actor_optimizer() { return actor_adam_; }
  nn::AdamState<T>& critic_optimizer() { return critic_adam_; }
  nn::AdamState<T>& alpha_optimizer() { return alpha_adam_; }
  void set_step(long long step) { step_ = step; }

 private:
  struct ThreadScratch {
    nn::LayerBuffers<T> hidden, delta;   // target forward; gathered rows of the policy path
    AlignedVector<T> left, seed, grad, q;
    std::vector<int> rows;  // rows a member's actor-loss weight touches
  };

  // The largest GEMM operands of an update: B rows, the widest layer or input.
  nn::GemmBounds gemm_bounds() const;
  template <class F>
  void run(std::size_t count, F&& task) {
    run_with_precision(pool_, config_.precision, gemm_bounds(), count, task);
  }
  // The corl order needs the third (α) noise set too.
  void check_noise(const UpdateNoise<T>& noise, UpdateOrder order) const;
  void load_inputs(const Batch<T>& batch);
  void sample_policy(const T* obs, const std::vector<T>& noise, nn::ActorWorkspace<T>& ws, T* x, T* log_prob);

  // Per-member work, run across the pool.
  void forward_policy_path(int member);
  void forward_data_path(int member, ThreadScratch& scratch);
  void policy_action_gradient(int member, ThreadScratch& scratch);
  void td_deltas(int member);
  void critic_gradients(int member, ThreadScratch& scratch, T* grads);
  void step_critic(int member, const nn::AdamStepScalars& scalars, const T* grads);

  // Couplings across members, per sample.
  void compute_targets(const Batch<T>& batch, T alpha, UpdateStats& stats);
  void compute_td_seeds(UpdateStats& stats);
  void compute_actor_seeds(T alpha, UpdateStats& stats);
  void compute_alpha_loss(const T* log_prob, UpdateStats& stats, T* grad) const;
  void compute_diversity(UpdateStats& stats);
  void actor_gradients(const T* obs, T alpha, T* grads);

  void step_alpha(T grad);
  void step_actor(const T* grads);
  void check_finite(const UpdateStats& stats, bool critic_side, bool actor_side) const;

  void gradients_official(const Batch<T>& batch, const UpdateNoise<T>& noise, T alpha, UpdateStats& stats,
                          T* alpha_grad);
  UpdateStats update_official(const Batch<T>& batch, const UpdateNoise<T>& noise);
  UpdateStats update_corl(const Batch<T>& batch, const UpdateNoise<T>& noise);

  SacNConfig config_;
  ThreadPool& pool_;
  Reduction reduction_;
  double target_entropy_;
  int N_, B_, A_, obs_dim_, in_;

  nn::TanhGaussianActor<T> actor_;
  nn::CriticEnsemble<T> critics_, target_critics_;
  nn::AdamState<T> actor_adam_, critic_adam_, alpha_adam_;
  T log_alpha_ = 0;
  long long step_ = 0;
  Rng noise_rng_;

  // Workspace, sized once for batch_size rows: no update allocates an array.
  nn::ActorWorkspace<T> actor_ws_policy_, actor_ws_next_;
  AlignedVector<T> x_data_, x_policy_, x_next_;  // B × (obs + act): [s, a], [s, ã], [s', a']
  AlignedVector<T> log_prob_policy_, log_prob_next_, y_;
  AlignedVector<T> q_data_, q_policy_, q_next_;  // N × B
  AlignedVector<T> td_seed_, actor_weight_;      // N × B
  AlignedVector<T> action_grad_, diversity_grad_, policy_action_grad_;  // N × B × A
  std::vector<nn::LayerBuffers<T>> policy_hidden_;  // Q_i(s, ã) activations; reused for EDAC tangents
  std::vector<nn::LayerBuffers<T>> data_hidden_, data_delta_;
  std::vector<ThreadScratch> scratch_;
  std::vector<unsigned char> member_finite_;
  std::vector<T> actor_grads_, critic_grads_;
  UpdateNoise<T> noise_;                 // this update's noise (update(batch))
  std::vector<int> reduce_order_;        // N: the reduction's sort scratch
  std::vector<T> reduce_weights_;        // N: ∂red/∂Q_i of one row
  std::vector<const T*> diversity_in_;   // N: members' action gradients
  std::vector<T*> diversity_out_;        // N: their diversity gradients
  AlignedVector<T> diversity_scratch_;   // nn::gradient_diversity_loss's workspace
  AlignedVector<T> d_action_, d_log_prob_;  // B × A, B: the actor loss's seeds
};

extern template class SacN<float>;
extern template class SacN<double>;

// SacN<float> behind the run loop's Learner interface.
class SacNLearner final : public Learner {
 public:
  SacNLearner(const SacNConfig& config, ThreadPool& pool) : sac_(config, pool) {}
  UpdateMetrics update(const Batch<float>& batch) override;
  const nn::TanhGaussianActor<float>& actor() const override { return sac_.actor(); }
  long long step() const override { return sac_.step(); }
  void visit_state(StateVisitor& visitor) override;
  SacN<float>& sac() { return sac_; }

 private:
  SacN<float> sac_;
};

// The metrics of one SAC-N/EDAC update, by name (shared by online SAC and the run loop).
UpdateMetrics to_metrics(const UpdateStats& stats);

}  // namespace edac::algo
