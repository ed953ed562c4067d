// SAC-N and EDAC's update, one cohesive algorithm in one file (over ~500 lines on purpose): the
// per-member passes, the couplings across members and both update orders share one workspace
// and read best in the order of the equations in sac_n.h (docs/algorithms.md#sac-n-and-edac).
#include "algo/sac_n.h"

#include "algo/batch_check.h"
#include "algo/ensemble_stats.h"
#include "algo/learner_settings.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace edac::algo {

TemperatureMode parse_temperature_mode(const std::string& name) {
  if (name == "learned") return TemperatureMode::learned;
  if (name == "fixed") return TemperatureMode::fixed;
  if (name == "learned-with-floor" || name == "floored") return TemperatureMode::learned_with_floor;
  throw Error("unknown temperature mode '" + name + "'; valid: learned, fixed, learned-with-floor");
}

UpdateOrder parse_update_order(const std::string& name) {
  if (name == "official") return UpdateOrder::official;
  if (name == "corl") return UpdateOrder::corl;
  throw Error("unknown update order '" + name + "'; valid: official, corl");
}

std::string to_string(TemperatureMode mode) {
  switch (mode) {
    case TemperatureMode::learned: return "learned";
    case TemperatureMode::fixed: return "fixed";
    case TemperatureMode::learned_with_floor: return "learned-with-floor";
  }
  return "learned";
}

std::string to_string(UpdateOrder order) { return order == UpdateOrder::official ? "official" : "corl"; }

void SacNConfig::validate() const {
  require(obs_dim >= 1, "obs_dim must be at least 1 (got " + std::to_string(obs_dim) + ")");
  require(act_dim >= 1, "act_dim must be at least 1 (got " + std::to_string(act_dim) + ")");
  require(!critic_hidden.empty() && !actor_hidden.empty(), "hidden layer lists must not be empty");
  for (int h : critic_hidden) require(h >= 1, "critic hidden sizes must be at least 1");
  for (int h : actor_hidden) require(h >= 1, "actor hidden sizes must be at least 1");
  require(std::isfinite(diversity_eps) && diversity_eps > 0, "diversity_eps must be > 0");
  // The keys' own checks, the ones `edac train` runs (algo/learner_settings.cpp).
  LearnerSettings s;
  s.num_critics = num_critics;
  s.eta = eta;
  s.batch_size = batch_size;
  s.actor_learning_rate = actor_learning_rate;
  s.critic_learning_rate = critic_learning_rate;
  s.alpha_learning_rate = alpha_learning_rate;
  s.gamma = gamma;
  s.tau = tau;
  s.max_action = max_action;
  s.reduction = reduction;
  s.temperature = to_string(temperature);
  s.alpha = alpha;
  s.alpha_min = alpha_min;
  s.target_entropy = target_entropy;
  s.update_order = to_string(order);
  check_learner_settings(s);
  require(eta == 0 || num_critics >= 2, "eta > 0 (EDAC) needs num_critics ≥ 2: the diversity term compares members");
}

template <class T>
SacN<T>::SacN(const SacNConfig& config, ThreadPool& pool)
    : config_((config.validate(), config)),
      pool_(pool),
      reduction_(parse_reduction(config.reduction)),
      target_entropy_(config.target_entropy.value_or(-static_cast<double>(config.act_dim))),
      N_(config.num_critics),
      B_(config.batch_size),
      A_(config.act_dim),
      obs_dim_(config.obs_dim),
      in_(config.obs_dim + config.act_dim),
      actor_(config.obs_dim, config.act_dim, config.actor_hidden, T(config.max_action)),
      critics_(config.num_critics, config.obs_dim, config.act_dim, config.critic_hidden),
      noise_rng_(config.seed, "policy_noise") {
  Rng init_rng(config.seed, "init");
  nn::init_actor_official(actor_, init_rng);
  nn::init_critic_official(critics_, init_rng);
  target_critics_ = critics_;  // the target starts as an exact copy
  actor_adam_ = nn::AdamState<T>(actor_.params.size());
  critic_adam_ = nn::AdamState<T>(critics_.params.size());
  alpha_adam_ = nn::AdamState<T>(1);
  log_alpha_ = T(std::log(config.alpha));

  const std::size_t NB = static_cast<std::size_t>(N_) * B_;
  const std::size_t rows_in = static_cast<std::size_t>(B_) * in_;
  actor_ws_policy_ = nn::ActorWorkspace<T>(actor_, B_);
  actor_ws_next_ = nn::ActorWorkspace<T>(actor_, B_);
  x_data_.assign(rows_in, T(0));
  x_policy_.assign(rows_in, T(0));
  x_next_.assign(rows_in, T(0));
  log_prob_policy_.assign(B_, T(0));
  log_prob_next_.assign(B_, T(0));
  y_.assign(B_, T(0));
  q_data_.assign(NB, T(0));
  q_policy_.assign(NB, T(0));
  q_next_.assign(NB, T(0));
  td_seed_.assign(NB, T(0));
  actor_weight_.assign(NB, T(0));
  action_grad_.assign(NB * A_, T(0));
  diversity_grad_.assign(NB * A_, T(0));
  policy_action_grad_.assign(NB * A_, T(0));
  for (int i = 0; i < N_; ++i) {
    policy_hidden_.emplace_back(critics_.shape, B_);
    data_hidden_.emplace_back(critics_.shape, B_);
    data_delta_.emplace_back(critics_.shape, B_);
  }
  for (int t = 0; t < pool_.num_threads(); ++t) {
    ThreadScratch s;
    s.hidden = nn::LayerBuffers<T>(critics_.shape, B_);
    s.delta = nn::LayerBuffers<T>(critics_.shape, B_);
    s.left.assign(rows_in, T(0));
    s.seed.assign(B_, T(0));
    s.grad.assign(static_cast<std::size_t>(B_) * A_, T(0));
    s.q.assign(B_, T(0));
    s.rows.reserve(B_);
    scratch_.push_back(std::move(s));
  }
  diversity_scratch_.assign(nn::diversity_scratch_size(N_, A_), T(0));
  reduce_order_.assign(N_, 0);
  reduce_weights_.assign(N_, T(0));
  for (int i = 0; i < N_; ++i) {
    diversity_in_.push_back(action_grad_.data() + static_cast<std::size_t>(i) * B_ * A_);
    diversity_out_.push_back(diversity_grad_.data() + static_cast<std::size_t>(i) * B_ * A_);
  }
  d_action_.assign(static_cast<std::size_t>(B_) * A_, T(0));
  d_log_prob_.assign(B_, T(0));
  member_finite_.assign(N_, 1);
  actor_grads_.assign(actor_.params.size(), T(0));
  critic_grads_.assign(critics_.params.size(), T(0));
}

template <class T>
nn::GemmBounds SacN<T>::gemm_bounds() const {
  int width = in_;
  for (int h : config_.critic_hidden) width = std::max(width, h);
  for (int h : config_.actor_hidden) width = std::max(width, h);
  return {B_, std::max(width, 2 * A_)};
}

template <class T>
T SacN<T>::alpha() const {
  return config_.temperature == TemperatureMode::fixed ? T(config_.alpha) : std::exp(log_alpha_);
}

// ---------------------------------------------------------------------------------------
// Boundary checks: shapes and values, once per update, outside the kernels.

template <class T>
void SacN<T>::check_noise(const UpdateNoise<T>& noise, UpdateOrder order) const {
  const std::size_t expected = static_cast<std::size_t>(B_) * A_;
  require(noise.policy.size() == expected && noise.next.size() == expected,
          "update noise must hold batch_size × act_dim values per sample set");
  require(order != UpdateOrder::corl || noise.alpha.size() == expected,
          "the corl update order needs a third noise set for the α loss");
}

template <class T>
void SacN<T>::draw_noise(UpdateNoise<T>& noise) {
  const std::size_t n = static_cast<std::size_t>(B_) * A_;
  auto fill = [&](std::vector<T>& v) {
    v.resize(n);  // allocates only the first time
    for (auto& x : v) x = T(noise_rng_.normal());
  };
  fill(noise.policy);
  fill(noise.next);
  if (config_.order == UpdateOrder::corl) fill(noise.alpha);
}

template <class T>
UpdateNoise<T> SacN<T>::draw_noise() {
  UpdateNoise<T> noise;
  draw_noise(noise);
  return noise;
}

// ---------------------------------------------------------------------------------------
// Building blocks.

template <class T>
void SacN<T>::load_inputs(const Batch<T>& batch) {
  for (int b = 0; b < B_; ++b) {
    const T* s = batch.observations.data() + static_cast<std::size_t>(b) * obs_dim_;
    const T* a = batch.actions.data() + static_cast<std::size_t>(b) * A_;
    const T* s_next = batch.next_observations.data() + static_cast<std::size_t>(b) * obs_dim_;
    T* row = x_data_.data() + static_cast<std::size_t>(b) * in_;
    std::copy(s, s + obs_dim_, row);
    std::copy(a, a + A_, row + obs_dim_);
    std::copy(s, s + obs_dim_, x_policy_.data() + static_cast<std::size_t>(b) * in_);
    std::copy(s_next, s_next + obs_dim_, x_next_.data() + static_cast<std::size_t>(b) * in_);
  }
}

// Draws actions for `obs` straight into the action columns of the critic input x.
template <class T>
void SacN<T>::sample_policy(const T* obs, const std::vector<T>& noise, nn::ActorWorkspace<T>& ws, T* x,
                            T* log_prob) {
  nn::actor_sample(actor_, B_, obs, noise.data(), ws, x + obs_dim_, in_, log_prob);
}

template <class T>
void SacN<T>::forward_policy_path(int i) {
  nn::mlp_forward(critics_.shape, critics_.member(i), B_, x_policy_.data(), in_, policy_hidden_[i].layers(),
                  q_policy_.data() + static_cast<std::size_t>(i) * B_);
}

template <class T>
void SacN<T>::forward_data_path(int i, ThreadScratch& scratch) {
  const std::size_t off = static_cast<std::size_t>(i) * B_;
  nn::mlp_forward(target_critics_.shape, target_critics_.member(i), B_, x_next_.data(), in_, scratch.hidden.layers(),
                  q_next_.data() + off);
  nn::mlp_forward(critics_.shape, critics_.member(i), B_, x_data_.data(), in_, data_hidden_[i].layers(),
                  q_data_.data() + off);
}

// ∂/∂ã of member i's share of −mean_b red_j Q_j(s, ã): only rows where the reduction gives
// member i weight (for min, the rows where it is the minimum) go through its backward pass.
template <class T>
void SacN<T>::policy_action_gradient(int i, ThreadScratch& scratch) {
  const std::size_t off = static_cast<std::size_t>(i) * B_;
  T* out = policy_action_grad_.data() + off * A_;
  std::fill(out, out + static_cast<std::size_t>(B_) * A_, T(0));
  std::vector<int>& rows = scratch.rows;  // reserved for B rows
  rows.clear();
  for (int b = 0; b < B_; ++b)
    if (actor_weight_[off + b] != T(0)) rows.push_back(b);
  if (rows.empty()) return;
  const int R = static_cast<int>(rows.size());
  const nn::MlpShape& shape = critics_.shape;
  const T inv_B = T(1) / T(B_);
  const T* const* hidden = policy_hidden_[i].layers();
  if (R == B_) {
    for (int b = 0; b < B_; ++b) scratch.seed[b] = -actor_weight_[off + b] * inv_B;
    nn::mlp_backward_deltas(shape, critics_.member(i), B_, hidden, scratch.seed.data(), scratch.delta.layers());
    nn::mlp_input_gradient(shape, critics_.member(i), B_, scratch.delta.layer(0), obs_dim_, A_, out, A_);
    return;
  }
  for (int l = 0; l < shape.num_hidden(); ++l) {
    const int w = shape.width(l);
    for (int k = 0; k < R; ++k)
      std::copy_n(hidden[l] + static_cast<std::size_t>(rows[k]) * w, w,
                  scratch.hidden.layer(l) + static_cast<std::size_t>(k) * w);
  }
  for (int k = 0; k < R; ++k) scratch.seed[k] = -actor_weight_[off + rows[k]] * inv_B;
  nn::mlp_backward_deltas(shape, critics_.member(i), R, scratch.hidden.layers(), scratch.seed.data(),
                          scratch.delta.layers());
  nn::mlp_input_gradient(shape, critics_.member(i), R, scratch.delta.layer(0), obs_dim_, A_, scratch.grad.data(), A_);
  for (int k = 0; k < R; ++k)
    std::copy_n(scratch.grad.data() + static_cast<std::size_t>(k) * A_, A_,
                out + static_cast<std::size_t>(rows[k]) * A_);
}

// Seed-1 deltas of member i at dataset (s, a), shared by the TD backward and the diversity
// term, and the member's action gradient g_i = ∂Q_i/∂a.
template <class T>
void SacN<T>::td_deltas(int i) {
  const nn::MlpShape& shape = critics_.shape;
  nn::mlp_backward_deltas(shape, critics_.member(i), B_, data_hidden_[i].layers(), static_cast<const T*>(nullptr),
                          data_delta_[i].layers());
  if (N_ >= 2)
    nn::mlp_input_gradient(shape, critics_.member(i), B_, data_delta_[i].layer(0), obs_dim_, A_,
                           action_grad_.data() + static_cast<std::size_t>(i) * B_ * A_, A_);
}

template <class T>
void SacN<T>::critic_gradients(int i, ThreadScratch& scratch, T* grads) {
  const std::size_t P = critics_.member_size();
  T* g = grads + static_cast<std::size_t>(i) * P;
  std::fill(g, g + P, T(0));
  const std::size_t off = static_cast<std::size_t>(i) * B_;
  const T eta = T(config_.eta);
  const T* r = eta != T(0) ? diversity_grad_.data() + off * A_ : nullptr;
  // The policy-path activations are no longer needed: their buffers take the tangents.
  nn::critic_member_gradients(critics_, critics_.member(i), B_, x_data_.data(), td_seed_.data() + off, eta, r,
                              data_hidden_[i].layers(), data_delta_[i].layers(), policy_hidden_[i].layers(),
                              scratch.left.data(), g);
  member_finite_[i] = nn::all_finite(P, g) ? 1 : 0;
}

template <class T>
void SacN<T>::step_critic(int i, const nn::AdamStepScalars& scalars, const T* grads) {
  const std::size_t P = critics_.member_size();
  const std::size_t off = static_cast<std::size_t>(i) * P;
  nn::adam_update_with_polyak(nn::AdamConfig{config_.critic_learning_rate}, scalars, P, critics_.params.data() + off,
                              grads + off, critic_adam_.m.data() + off, critic_adam_.v.data() + off,
                              target_critics_.params.data() + off, T(config_.tau));
}

// y_b = r_b + γ (1 − d_b) [ red_j Q'_j(s'_b, a'_b) − α log π(a'_b | s'_b) ]
template <class T>
void SacN<T>::compute_targets(const Batch<T>& batch, T alpha, UpdateStats& stats) {
  const T gamma = T(config_.gamma);
  double sum = 0;
  for (int b = 0; b < B_; ++b) {
    const T q_next = reduce_ensemble(reduction_, N_, q_next_.data() + b, B_, static_cast<T*>(nullptr), reduce_order_.data());
    y_[b] = batch.rewards[b] + gamma * (T(1) - batch.terminals[b]) * (q_next - alpha * log_prob_next_[b]);
    sum += y_[b];
  }
  stats.target_mean = sum / B_;
}

// L_TD = Σ_i mean_b (Q_i − y)²; its seed per member and row is ∂L_TD/∂Q_ib = 2 (Q_ib − y_b) / B.
template <class T>
void SacN<T>::compute_td_seeds(UpdateStats& stats) {
  double loss = 0;
  const T scale = T(2) / T(B_);
  for (int i = 0; i < N_; ++i) {
    double member_loss = 0;
    for (int b = 0; b < B_; ++b) {
      const std::size_t k = static_cast<std::size_t>(i) * B_ + b;
      const T diff = q_data_[k] - y_[b];
      member_loss += static_cast<double>(diff) * diff;
      td_seed_[k] = scale * diff;
    }
    loss += member_loss / B_;
  }
  stats.critic_loss = loss;
  const EnsembleQStats q = ensemble_q_stats(q_data_.data(), N_, static_cast<std::size_t>(B_), B_);
  stats.q_mean = q.mean;
  stats.q_std = q.std;
  stats.q_min = q.min;
}

// L_π = mean_b [ α log π(ã_b|s_b) − red_j Q_j(s_b, ã_b) ]; keeps ∂red/∂Q_ib per member and row.
template <class T>
void SacN<T>::compute_actor_seeds(T alpha, UpdateStats& stats) {
  double loss = 0, log_prob_sum = 0;
  for (int b = 0; b < B_; ++b) {
    const T q = reduce_ensemble(reduction_, N_, q_policy_.data() + b, B_, reduce_weights_.data(), reduce_order_.data());
    for (int i = 0; i < N_; ++i) actor_weight_[static_cast<std::size_t>(i) * B_ + b] = reduce_weights_[i];
    loss += alpha * log_prob_policy_[b] - q;
    log_prob_sum += log_prob_policy_[b];
  }
  stats.actor_loss = loss / B_;
  stats.entropy = -log_prob_sum / B_;
  stats.alpha = alpha;
}

// L_α = −mean_b [ log α · (log π(ã_b|s_b) + H̄) ], log π detached; ∂L_α/∂log α = −mean(log π + H̄).
template <class T>
void SacN<T>::compute_alpha_loss(const T* log_prob, UpdateStats& stats, T* grad) const {
  if (config_.temperature == TemperatureMode::fixed) {
    stats.alpha_loss = 0;
    *grad = 0;
    return;
  }
  double sum = 0;
  for (int b = 0; b < B_; ++b) sum += static_cast<double>(log_prob[b]) + target_entropy_;
  const double mean = sum / B_;
  stats.alpha_loss = -static_cast<double>(log_alpha_) * mean;
  *grad = T(-mean);
}

template <class T>
void SacN<T>::compute_diversity(UpdateStats& stats) {
  if (N_ < 2) {
    stats.diversity_loss = 0;
    stats.mean_cosine = 0;
    return;
  }
  T cosine = 0;
  const T loss = nn::gradient_diversity_loss(N_, B_, A_, diversity_in_.data(), T(config_.diversity_eps),
                                             config_.eta != 0 ? diversity_out_.data() : nullptr, &cosine,
                                             diversity_scratch_.data());
  stats.diversity_loss = loss;
  stats.mean_cosine = cosine;
}

// Backward of L_π through the reparameterised sample: ∂L/∂ã = Σ_i (policy-path gradients,
// summed in member order), ∂L/∂log π = α / B.
template <class T>
void SacN<T>::actor_gradients(const T* obs, T alpha, T* grads) {
  const std::size_t n = static_cast<std::size_t>(B_) * A_;
  std::fill(d_action_.begin(), d_action_.end(), T(0));
  for (int i = 0; i < N_; ++i) {
    const T* gi = policy_action_grad_.data() + static_cast<std::size_t>(i) * n;
    for (std::size_t k = 0; k < n; ++k) d_action_[k] += gi[k];
  }
  std::fill(d_log_prob_.begin(), d_log_prob_.end(), alpha / T(B_));
  std::fill(grads, grads + actor_.params.size(), T(0));
  nn::actor_backward(actor_, B_, obs, actor_ws_policy_, d_action_.data(), A_, d_log_prob_.data(), grads);
}

template <class T>
void SacN<T>::step_alpha(T grad) {
  if (config_.temperature == TemperatureMode::fixed) return;
  nn::adam_step(alpha_adam_, config_.alpha_learning_rate, 1, &log_alpha_, &grad);
  if (config_.temperature == TemperatureMode::learned_with_floor)
    log_alpha_ = std::max(log_alpha_, T(std::log(config_.alpha_min)));
}

template <class T>
void SacN<T>::step_actor(const T* grads) {
  nn::adam_step(actor_adam_, config_.actor_learning_rate, actor_.params.size(), actor_.params.data(), grads);
}

template <class T>
void SacN<T>::check_finite(const UpdateStats& stats, bool critic_side, bool actor_side) const {
  const long long step = step_ + 1;
  auto check = [&](double v, const char* name) {
    if (!std::isfinite(v)) throw NonFiniteError(step, name);
  };
  if (critic_side) {
    check(stats.critic_loss, "critic_loss");
    check(stats.diversity_loss, "diversity_loss");
    check(stats.target_mean, "td_target");
    for (int i = 0; i < N_; ++i)
      if (!member_finite_[i]) throw NonFiniteError(step, "critic gradient (member " + std::to_string(i) + ")");
  }
  if (actor_side) {
    check(stats.actor_loss, "actor_loss");
    check(stats.alpha_loss, "alpha_loss");
    check(stats.entropy, "policy log-probability");
    if (!nn::all_finite(actor_grads_.size(), actor_grads_.data())) throw NonFiniteError(step, "actor gradient");
  }
}

// ---------------------------------------------------------------------------------------
// The update.

template <class T>
UpdateStats SacN<T>::update(const Batch<T>& batch) {
  draw_noise(noise_);
  return update(batch, noise_);
}

template <class T>
UpdateStats SacN<T>::update(const Batch<T>& batch, const UpdateNoise<T>& noise) {
  check_batch(batch, B_, obs_dim_, A_);
  check_noise(noise, config_.order);
  const nn::PrecisionScope scope(config_.precision, gemm_bounds());
  UpdateStats stats = config_.order == UpdateOrder::official ? update_official(batch, noise) : update_corl(batch, noise);
  stats.step = ++step_;
  return stats;
}

// Losses and gradients of all three learners from the start-of-step parameters, in the
// paper's order; nothing is stepped. Leaves the gradients in actor_grads_ / critic_grads_.
template <class T>
void SacN<T>::gradients_official(const Batch<T>& batch, const UpdateNoise<T>& noise, T alpha, UpdateStats& stats,
                                 T* alpha_grad) {
  load_inputs(batch);

  // 1. Policy samples: ã ~ π(·|s) (reparameterised) and a' ~ π(·|s').
  run(2, [&](std::size_t task, int) {
    if (task == 0)
      sample_policy(batch.observations.data(), noise.policy, actor_ws_policy_, x_policy_.data(), log_prob_policy_.data());
    else
      sample_policy(batch.next_observations.data(), noise.next, actor_ws_next_, x_next_.data(), log_prob_next_.data());
  });

  // 2. Every member: Q_i(s, ã), Q'_i(s', a'), Q_i(s, a).
  run(N_, [&](std::size_t i, int t) {
    forward_policy_path(static_cast<int>(i));
    forward_data_path(static_cast<int>(i), scratch_[t]);
  });

  // 3. Losses: target y, TD loss, actor loss, temperature loss.
  compute_targets(batch, alpha, stats);
  compute_td_seeds(stats);
  compute_actor_seeds(alpha, stats);
  compute_alpha_loss(log_prob_policy_.data(), stats, alpha_grad);

  // 4. Every member: the actor loss's action gradient, the seed-1 deltas and ∂Q_i/∂a.
  run(N_, [&](std::size_t i, int t) {
    policy_action_gradient(static_cast<int>(i), scratch_[t]);
    td_deltas(static_cast<int>(i));
  });

  // 5. The diversity term couples the members, per sample.
  compute_diversity(stats);

  // 6. Gradients: the actor (task 0, the longest, starts first) and every critic member.
  run(N_ + 1, [&](std::size_t task, int t) {
    if (task == 0)
      actor_gradients(batch.observations.data(), alpha, actor_grads_.data());
    else
      critic_gradients(static_cast<int>(task) - 1, scratch_[t], critic_grads_.data());
  });
}

template <class T>
Gradients<T> SacN<T>::compute_gradients(const Batch<T>& batch, const UpdateNoise<T>& noise) {
  check_batch(batch, B_, obs_dim_, A_);
  check_noise(noise, UpdateOrder::official);  // the gradients are the official order's
  const nn::PrecisionScope scope(config_.precision, gemm_bounds());
  Gradients<T> out;
  gradients_official(batch, noise, alpha(), out.losses, &out.log_alpha);
  out.actor.assign(actor_grads_.begin(), actor_grads_.end());
  out.critics.assign(critic_grads_.begin(), critic_grads_.end());
  return out;
}

template <class T>
UpdateStats SacN<T>::update_official(const Batch<T>& batch, const UpdateNoise<T>& noise) {
  const T alpha = this->alpha();
  UpdateStats stats;
  T alpha_grad = 0;
  gradients_official(batch, noise, alpha, stats, &alpha_grad);
  check_finite(stats, true, true);

  // Steps: α → actor → critics, then the Polyak target update (fused with the critic step).
  step_alpha(alpha_grad);
  const nn::AdamStepScalars critic_scalars =
      nn::begin_adam_step(critic_adam_, nn::AdamConfig{config_.critic_learning_rate});
  run(N_ + 1, [&](std::size_t task, int) {
    if (task == 0)
      step_actor(actor_grads_.data());
    else
      step_critic(static_cast<int>(task) - 1, critic_scalars, critic_grads_.data());
  });
  return stats;
}

template <class T>
UpdateStats SacN<T>::update_corl(const Batch<T>& batch, const UpdateNoise<T>& noise) {
  UpdateStats stats;
  load_inputs(batch);

  // α step, from a fresh sample at s.
  T alpha_grad = 0;
  sample_policy(batch.observations.data(), noise.alpha, actor_ws_next_, x_next_.data(), log_prob_next_.data());
  compute_alpha_loss(log_prob_next_.data(), stats, &alpha_grad);
  if (!std::isfinite(stats.alpha_loss)) throw NonFiniteError(step_ + 1, "alpha_loss");
  step_alpha(alpha_grad);
  const T alpha = this->alpha();

  // Actor step, with the refreshed α.
  sample_policy(batch.observations.data(), noise.policy, actor_ws_policy_, x_policy_.data(), log_prob_policy_.data());
  run(N_, [&](std::size_t i, int) { forward_policy_path(static_cast<int>(i)); });
  compute_actor_seeds(alpha, stats);
  run(N_, [&](std::size_t i, int t) { policy_action_gradient(static_cast<int>(i), scratch_[t]); });
  actor_gradients(batch.observations.data(), alpha, actor_grads_.data());
  check_finite(stats, false, true);
  step_actor(actor_grads_.data());

  // Critic step, with the updated actor and α.
  sample_policy(batch.next_observations.data(), noise.next, actor_ws_next_, x_next_.data(), log_prob_next_.data());
  run(N_, [&](std::size_t i, int t) { forward_data_path(static_cast<int>(i), scratch_[t]); });
  compute_targets(batch, alpha, stats);
  compute_td_seeds(stats);
  run(N_, [&](std::size_t i, int) { td_deltas(static_cast<int>(i)); });
  compute_diversity(stats);
  run(N_, [&](std::size_t i, int t) { critic_gradients(static_cast<int>(i), scratch_[t], critic_grads_.data()); });
  check_finite(stats, true, false);
  const nn::AdamStepScalars critic_scalars =
      nn::begin_adam_step(critic_adam_, nn::AdamConfig{config_.critic_learning_rate});
  run(N_, [&](std::size_t i, int) { step_critic(static_cast<int>(i), critic_scalars, critic_grads_.data()); });
  return stats;
}

template class SacN<float>;
template class SacN<double>;

}  // namespace edac::algo
