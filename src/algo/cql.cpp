#include "algo/cql.h"

#include "algo/batch_check.h"
#include "algo/ensemble_stats.h"
#include "algo/learner_settings.h"
#include "algo/registry.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "nn/mlp.h"

namespace edac::algo {

void CqlConfig::validate() const {
  require(obs_dim >= 1 && act_dim >= 1, "cql: observation and action dimensions must be at least 1");
  require(!actor_hidden.empty() && !critic_hidden.empty(), "cql: hidden layer lists must not be empty");
  LearnerSettings s;  // the keys' own checks, as `edac train` runs them
  s.batch_size = batch_size;
  s.gamma = gamma;
  s.tau = tau;
  s.actor_learning_rate = actor_learning_rate;
  s.critic_learning_rate = critic_learning_rate;
  s.alpha_learning_rate = alpha_learning_rate;
  s.max_action = max_action;
  s.alpha = alpha;
  s.target_entropy = target_entropy;
  s.cql_n_actions = cql_n_actions;
  s.cql_temp = cql_temp;
  s.cql_alpha = cql_alpha;
  s.cql_clip_diff_min = cql_clip_diff_min;
  s.cql_clip_diff_max = cql_clip_diff_max;
  check_learner_settings(s, "cql: ");
}

Cql::Cql(const CqlConfig& config, ThreadPool& pool)
    : config_((config.validate(), config)),
      pool_(pool),
      B_(config.batch_size),
      A_(config.act_dim),
      n_(config.cql_n_actions),
      in_(config.obs_dim + config.act_dim),
      per_state_(1 + 3 * config.cql_n_actions),
      rows_(config.batch_size * per_state_),
      // Whole states per block, about 256 rows (nn/mlp.cpp's row block).
      states_per_block_(std::max(1, 256 / per_state_)),
      target_entropy_(config.target_entropy.value_or(-static_cast<double>(config.act_dim))),
      actor_(config.obs_dim, config.act_dim, config.actor_hidden, static_cast<float>(config.max_action)),
      critics_(2, config.obs_dim, config.act_dim, config.critic_hidden),
      noise_rng_(config.seed, "policy_noise") {
  int width = std::max(in_, 2 * A_);
  for (int h : config.critic_hidden) width = std::max(width, h);
  for (int h : config.actor_hidden) width = std::max(width, h);
  block_rows_ = std::min(states_per_block_, B_) * per_state_;
  gemm_bounds_ = {std::max(block_rows_, B_), width};
  Rng init_rng(config.seed, "init");
  nn::init_actor_official(actor_, init_rng);
  if (config.orthogonal_init)
    nn::init_critic_orthogonal(critics_, init_rng);
  else
    nn::init_critic_official(critics_, init_rng);
  target_critics_ = critics_;
  actor_adam_ = nn::AdamState<float>(actor_.params.size());
  critic_adam_ = nn::AdamState<float>(critics_.params.size());
  alpha_adam_ = nn::AdamState<float>(1);
  log_alpha_ = static_cast<float>(std::log(config.alpha));

  const std::size_t BA = static_cast<std::size_t>(B_) * A_, nBA = BA * n_;
  eps_policy_.resize(BA);
  eps_next_.resize(BA);
  uniform_actions_.resize(nBA);
  eps_current_n_.resize(nBA);
  eps_next_n_.resize(nBA);
  ws_policy_ = nn::ActorWorkspace<float>(actor_, B_);
  ws_next_ = nn::ActorWorkspace<float>(actor_, B_);
  policy_action_.assign(BA, 0);
  log_prob_policy_.assign(B_, 0);
  next_action_.assign(BA, 0);
  log_prob_next_.assign(B_, 0);
  sample_action_.assign(2 * nBA, 0);
  sample_log_prob_.assign(2 * static_cast<std::size_t>(n_) * B_, 0);
  x_all_.assign(static_cast<std::size_t>(rows_) * in_, 0);
  x_policy_.assign(static_cast<std::size_t>(B_) * in_, 0);
  x_next_.assign(static_cast<std::size_t>(B_) * in_, 0);
  y_.assign(B_, 0);
  q_all_.assign(2 * static_cast<std::size_t>(rows_), 0);
  seed_all_.assign(2 * static_cast<std::size_t>(rows_), 0);
  q_data_.assign(2 * static_cast<std::size_t>(B_), 0);
  q_policy_.assign(2 * static_cast<std::size_t>(B_), 0);
  q_next_.assign(2 * static_cast<std::size_t>(B_), 0);
  policy_weight_.assign(2 * static_cast<std::size_t>(B_), 0);
  policy_action_grad_.assign(2 * BA, 0);
  for (int k = 0; k < 2; ++k) {
    // One block of states (and the B rows of the target forward, which uses them too).
    all_hidden_.emplace_back(critics_.shape, std::max(block_rows_, B_));
    all_delta_.emplace_back(critics_.shape, block_rows_);
    policy_hidden_.emplace_back(critics_.shape, B_);
    policy_delta_.emplace_back(critics_.shape, B_);
  }
  member_td_.assign(2, 0);
  const std::size_t terms = 3 * static_cast<std::size_t>(n_) + 1;  // the logsumexp's terms, at most
  for (int k = 0; k < 2; ++k) {
    lse_terms_[k].assign(terms, 0.0);
    lse_weights_[k].assign(terms, 0.0);
  }
  policy_seed_.assign(2 * static_cast<std::size_t>(B_), 0.0f);
  d_action_.assign(BA, 0.0f);
  d_log_prob_.assign(B_, 0.0f);
  member_cql_.assign(2, 0);
  member_ood_.assign(2, 0);
  actor_grads_.assign(actor_.params.size(), 0);
  critic_grads_.assign(critics_.params.size(), 0);
}

float Cql::alpha() const {
  return config_.automatic_entropy_tuning ? std::exp(log_alpha_) : static_cast<float>(config_.alpha);
}

void Cql::draw_noise() {
  for (auto& e : eps_policy_) e = static_cast<float>(noise_rng_.normal());
  for (auto& e : eps_next_) e = static_cast<float>(noise_rng_.normal());
  for (auto& u : uniform_actions_) u = static_cast<float>(noise_rng_.uniform(-1.0, 1.0) * config_.max_action);
  for (auto& e : eps_current_n_) e = static_cast<float>(noise_rng_.normal());
  for (auto& e : eps_next_n_) e = static_cast<float>(noise_rng_.normal());
}

// Rows of x_all, state by state: row b(1 + 3n) is [s_b, a_b], then for each of the three sample
// groups g (uniform, policy at s', policy at s) row b(1 + 3n) + 1 + g·n + j is [s_b, action_gbj].
// A state's rows are contiguous, so a block of states goes through its critic's forward, its
// penalty and its backward in one pass, in cache (docs/performance.md#row-blocks).
void Cql::build_inputs(const Batch<float>& batch) {
  const int O = config_.obs_dim;
  const float* s = batch.observations.data();
  auto put = [&](float* row, const float* obs, const float* act) {
    std::copy(obs, obs + O, row);
    std::copy(act, act + A_, row + O);
  };
  for (int b = 0; b < B_; ++b) {
    const float* obs = s + static_cast<std::size_t>(b) * O;
    const std::size_t first = static_cast<std::size_t>(b) * per_state_;
    put(&x_all_[first * in_], obs, &batch.actions[static_cast<std::size_t>(b) * A_]);
    put(&x_policy_[static_cast<std::size_t>(b) * in_], obs, &policy_action_[static_cast<std::size_t>(b) * A_]);
    put(&x_next_[static_cast<std::size_t>(b) * in_], &batch.next_observations[static_cast<std::size_t>(b) * O],
        &next_action_[static_cast<std::size_t>(b) * A_]);
    const float* groups[3] = {uniform_actions_.data(), sample_action_.data() + static_cast<std::size_t>(n_) * B_ * A_,
                              sample_action_.data()};
    for (int g = 0; g < 3; ++g)
      for (int j = 0; j < n_; ++j) {
        const std::size_t sample = static_cast<std::size_t>(b) * n_ + j;
        const std::size_t row = first + 1 + static_cast<std::size_t>(g) * n_ + j;
        put(&x_all_[row * in_], obs, groups[g] + sample * A_);
      }
  }
}

// Critic k, one block of states at a time: its forward on the block's rows, the TD and
// conservative seeds of those states, and the backward into its gradient.
void Cql::critic_member(int k, int) {
  const nn::MlpShape& shape = critics_.shape;
  const float* params = critics_.member(k);
  float* q = q_all_.data() + static_cast<std::size_t>(k) * rows_;
  float* seed = seed_all_.data() + static_cast<std::size_t>(k) * rows_;
  float* grads = critic_grads_.data() + static_cast<std::size_t>(k) * critics_.member_size();
  std::fill(grads, grads + critics_.member_size(), 0.0f);

  const double inv_B = 1.0 / B_, w = config_.cql_alpha, temp = config_.cql_temp;
  // The uniform actions' density on [−max_action, max_action]^A (CORL's log 0.5^A at its only
  // max_action, 1).
  const double log_uniform_density = A_ * std::log(0.5 / config_.max_action);
  // Without importance sampling the logsumexp also includes Q_k(s, a) itself (CORL).
  const int count = 3 * n_ + (config_.cql_importance_sample ? 0 : 1);
  std::vector<double>& c = lse_terms_[k];
  std::vector<double>& weight = lse_weights_[k];
  double td = 0, cql = 0, ood_sum = 0;
  for (int b0 = 0; b0 < B_; b0 += states_per_block_) {
    const int states = std::min(states_per_block_, B_ - b0);
    const std::size_t r0 = static_cast<std::size_t>(b0) * per_state_;
    const int rows = states * per_state_;
    const float* x = x_all_.data() + r0 * in_;
    nn::mlp_forward(shape, params, rows, x, in_, all_hidden_[k].layers(), q + r0);
    for (int b = b0; b < b0 + states; ++b) {
      const float* qb = q + static_cast<std::size_t>(b) * per_state_;  // Q(s, a), then the samples
      float* seed_b = seed + static_cast<std::size_t>(b) * per_state_;
      q_data_[static_cast<std::size_t>(k) * B_ + b] = qb[0];
      // TD: ∂/∂Q of mean_b (Q − y)² is 2(Q − y)/B.
      const double diff = qb[0] - y_[b];
      td += diff * diff;
      double seed_data = 2.0 * diff * inv_B;
      // c_j: the logsumexp's terms (CORL's cql_cat_q).
      for (int g = 0; g < 3; ++g)
        for (int j = 0; j < n_; ++j) {
          const std::size_t sample = static_cast<std::size_t>(b) * n_ + j;
          double correction = 0;
          if (config_.cql_importance_sample)
            correction = g == 0 ? log_uniform_density : sample_log_prob_[(g == 1 ? static_cast<std::size_t>(n_) * B_ : 0) + sample];
          c[g * n_ + j] = qb[1 + g * n_ + j] - correction;
        }
      if (!config_.cql_importance_sample) c[count - 1] = qb[0];
      double top = -INFINITY;
      for (int j = 0; j < count; ++j) top = std::max(top, c[j] / temp);
      double total = 0;
      for (int j = 0; j < count; ++j) total += (weight[j] = std::exp(c[j] / temp - top));
      const double ood = temp * (top + std::log(total));
      ood_sum += ood;
      // Penalty w · clamp(ood − Q(s, a)); where the clamp holds, no gradient.
      const double gap = ood - qb[0];
      const double clamped = std::clamp(gap, config_.cql_clip_diff_min, config_.cql_clip_diff_max);
      cql += clamped;
      const bool active = gap > config_.cql_clip_diff_min && gap < config_.cql_clip_diff_max;
      const double scale = active ? w * inv_B : 0.0;
      // ∂ood/∂c_j = softmax_j(c / τ).
      for (int j = 0; j < 3 * n_; ++j) seed_b[1 + j] = static_cast<float>(scale * weight[j] / total);
      seed_data -= scale;
      if (!config_.cql_importance_sample) seed_data += scale * weight[count - 1] / total;
      seed_b[0] = static_cast<float>(seed_data);
    }
    nn::mlp_backward(shape, params, rows, x, in_, all_hidden_[k].layers(), seed + r0, all_delta_[k].layers(), grads);
  }
  member_td_[k] = td * inv_B;
  member_cql_[k] = w * cql * inv_B;
  member_ood_[k] = ood_sum * inv_B;

  // The actor loss's ∂(−w_kb Q_k(s_b, ã_b)/B)/∂ã_b through this critic.
  float* policy_seed = policy_seed_.data() + static_cast<std::size_t>(k) * B_;
  for (int b = 0; b < B_; ++b) policy_seed[b] = -policy_weight_[static_cast<std::size_t>(k) * B_ + b] * static_cast<float>(inv_B);
  nn::mlp_backward_deltas(shape, params, B_, policy_hidden_[k].layers(), policy_seed, policy_delta_[k].layers());
  nn::mlp_input_gradient(shape, params, B_, policy_delta_[k].layer(0), config_.obs_dim, A_,
                         policy_action_grad_.data() + static_cast<std::size_t>(k) * B_ * A_, A_);
}

UpdateMetrics Cql::update(const Batch<float>& batch) {
  const int O = config_.obs_dim;
  check_batch(batch, B_, O, A_);
  const nn::PrecisionScope scope(config_.precision, gemm_bounds_);

  draw_noise();
  const float alpha = this->alpha();
  const double inv_B = 1.0 / B_;

  // Policy samples: ã ~ π(·|s) (actor and α losses), a' ~ π(·|s') (target), and n more at
  // each for the penalty (from the same heads: the parameters have not changed).
  nn::actor_sample(actor_, B_, batch.observations.data(), eps_policy_.data(), ws_policy_, policy_action_.data(), A_,
                   log_prob_policy_.data());
  nn::actor_sample(actor_, B_, batch.next_observations.data(), eps_next_.data(), ws_next_, next_action_.data(), A_,
                   log_prob_next_.data());
  const std::size_t nB = static_cast<std::size_t>(n_) * B_;
  nn::actor_resample(actor_, B_, n_, ws_policy_, eps_current_n_.data(), sample_action_.data(), sample_log_prob_.data());
  nn::actor_resample(actor_, B_, n_, ws_next_, eps_next_n_.data(), sample_action_.data() + nB * A_,
                     sample_log_prob_.data() + nB);
  build_inputs(batch);

  // Q'_k(s', a') and Q_k(s, ã) for both critics.
  run_with_precision(pool_, config_.precision, gemm_bounds_, 2, [&](std::size_t task, int) {
    const int k = static_cast<int>(task);
    nn::mlp_forward(critics_.shape, target_critics_.member(k), B_, x_next_.data(), in_, all_hidden_[k].layers(),
                    q_next_.data() + static_cast<std::size_t>(k) * B_);
    nn::mlp_forward(critics_.shape, critics_.member(k), B_, x_policy_.data(), in_, policy_hidden_[k].layers(),
                    q_policy_.data() + static_cast<std::size_t>(k) * B_);
  });

  // y = r + γ(1 − d) min_k Q'_k(s', a') [− α log π(a'|s')].
  double target_sum = 0, actor_loss = 0, alpha_grad = 0, entropy = 0;
  for (int b = 0; b < B_; ++b) {
    double next_q = std::min(q_next_[b], q_next_[B_ + b]);
    if (config_.backup_entropy) next_q -= alpha * log_prob_next_[b];
    y_[b] = static_cast<float>(batch.rewards[b] + config_.gamma * (1.0 - batch.terminals[b]) * next_q);
    target_sum += y_[b];
    // Actor: α log π(ã|s) − min_k Q_k(s, ã); the minimum's gradient goes to the smaller critic.
    const bool first = q_policy_[b] <= q_policy_[B_ + b];
    policy_weight_[b] = first ? 1.0f : 0.0f;
    policy_weight_[B_ + b] = first ? 0.0f : 1.0f;
    actor_loss += alpha * log_prob_policy_[b] - std::min(q_policy_[b], q_policy_[B_ + b]);
    // α: −log α (log π + H̄), so ∂/∂log α = −(log π + H̄).
    alpha_grad -= log_prob_policy_[b] + target_entropy_;
    entropy -= log_prob_policy_[b];
  }
  alpha_grad *= inv_B;

  run_with_precision(pool_, config_.precision, gemm_bounds_, 2, [&](std::size_t task, int thread) { critic_member(static_cast<int>(task), thread); });

  std::vector<float>& d_action = d_action_;
  for (std::size_t i = 0; i < d_action.size(); ++i)
    d_action[i] = policy_action_grad_[i] + policy_action_grad_[static_cast<std::size_t>(B_) * A_ + i];
  std::fill(d_log_prob_.begin(), d_log_prob_.end(), static_cast<float>(alpha * inv_B));
  std::fill(actor_grads_.begin(), actor_grads_.end(), 0.0f);
  nn::actor_backward(actor_, B_, batch.observations.data(), ws_policy_, d_action.data(), A_, d_log_prob_.data(),
                     actor_grads_.data());

  // Q statistics at the dataset actions.
  const EnsembleQStats q = ensemble_q_stats(q_data_.data(), 2, static_cast<std::size_t>(B_), B_);
  const double td_loss = member_td_[0] + member_td_[1], cql_loss = member_cql_[0] + member_cql_[1];
  const long long step = step_ + 1;
  if (!std::isfinite(td_loss) || !std::isfinite(cql_loss)) throw NonFiniteError(step, "cql critic loss");
  if (!std::isfinite(actor_loss)) throw NonFiniteError(step, "cql actor loss");
  if (!nn::all_finite(critic_grads_.size(), critic_grads_.data())) throw NonFiniteError(step, "cql critic gradient");
  if (!nn::all_finite(actor_grads_.size(), actor_grads_.data())) throw NonFiniteError(step, "cql actor gradient");

  // Steps, in CORL's order: α, actor, critics (with the Polyak target update).
  const double log_alpha_before = log_alpha_;
  if (config_.automatic_entropy_tuning) {
    const float g = static_cast<float>(alpha_grad);
    nn::adam_step(alpha_adam_, config_.alpha_learning_rate, 1, &log_alpha_, &g);
  }
  nn::adam_step(actor_adam_, config_.actor_learning_rate, actor_.params.size(), actor_.params.data(),
                actor_grads_.data());
  const nn::AdamConfig critic_cfg{config_.critic_learning_rate};
  const nn::AdamStepScalars critic_scalars = nn::begin_adam_step(critic_adam_, critic_cfg);
  run_with_precision(pool_, config_.precision, gemm_bounds_, 2, [&](std::size_t task, int) {
    const std::size_t P = critics_.member_size(), off = task * P;
    nn::adam_update_with_polyak(critic_cfg, critic_scalars, P, critics_.params.data() + off,
                                critic_grads_.data() + off, critic_adam_.m.data() + off, critic_adam_.v.data() + off,
                                target_critics_.params.data() + off, static_cast<float>(config_.tau));
  });
  step_ = step;

  return {{"critic_loss", td_loss},
          {"cql_loss", cql_loss},
          {"cql_ood_q", 0.5 * (member_ood_[0] + member_ood_[1])},
          {"actor_loss", actor_loss * inv_B},
          {"alpha_loss", config_.automatic_entropy_tuning ? log_alpha_before * alpha_grad : 0.0},
          {"alpha", alpha},
          {"entropy", entropy * inv_B},
          {"q_mean", q.mean},
          {"q_std", q.std},
          {"q_min", q.min},
          {"target_mean", target_sum * inv_B}};
}

void Cql::visit_state(StateVisitor& v) {
  v.tensor("actor", actor_.params);
  v.tensor("critics", critics_.params);
  v.tensor("target_critics", target_critics_.params);
  visit_adam(v, "optim.actor", actor_adam_);
  visit_adam(v, "optim.critics", critic_adam_);
  visit_adam(v, "optim.log_alpha", alpha_adam_);
  v.scalar("log_alpha", log_alpha_);
  v.counter("step", step_);
  v.rng("rng.policy_noise", noise_rng_);
  check_optimizer_steps(step_, {{"optim.actor", &actor_adam_, true},
                                {"optim.critics", &critic_adam_, true},
                                {"optim.log_alpha", &alpha_adam_, config_.automatic_entropy_tuning}});
}

namespace {

std::unique_ptr<Learner> make_cql(const LearnerSettings& c, const LearnerContext& context, ThreadPool& pool) {
  CqlConfig q;
  q.obs_dim = context.obs_dim;
  q.act_dim = context.act_dim;
  q.actor_hidden = std::vector<int>(c.num_hidden_layers, c.hidden_dim);
  q.critic_hidden = std::vector<int>(c.q_n_hidden_layers, c.hidden_dim);
  q.batch_size = c.batch_size;
  q.gamma = c.gamma;
  q.tau = c.tau;
  q.actor_learning_rate = c.actor_learning_rate;
  q.critic_learning_rate = c.critic_learning_rate;
  q.alpha_learning_rate = c.alpha_learning_rate;
  q.max_action = c.max_action;
  q.automatic_entropy_tuning = c.temperature != "fixed";
  q.alpha = c.alpha;
  q.target_entropy = c.target_entropy;
  q.backup_entropy = c.backup_entropy;
  q.cql_n_actions = c.cql_n_actions;
  q.cql_temp = c.cql_temp;
  q.cql_alpha = c.cql_alpha;
  q.cql_importance_sample = c.cql_importance_sample;
  q.cql_clip_diff_min = c.cql_clip_diff_min;
  q.cql_clip_diff_max = c.cql_clip_diff_max;
  q.orthogonal_init = c.orthogonal_init;
  q.precision = nn::parse_precision(c.precision);
  nn::require_precision_supported(q.precision);
  q.seed = context.seed;
  return std::make_unique<Cql>(q, pool);
}

}  // namespace

LearnerEntry cql_entry() {
  LearnerEntry e;
  e.name = "cql";
  e.summary = "CQL as CORL runs it on Gym-MuJoCo: two critics and the conservative logsumexp penalty";
  e.keys = {"batch_size", "actor_learning_rate", "critic_learning_rate", "alpha_learning_rate", "gamma", "tau",
            "max_action", "hidden_dim", "num_hidden_layers", "temperature", "alpha", "target_entropy", "cql_n_actions",
            "cql_temp", "cql_alpha", "cql_importance_sample", "cql_clip_diff_min", "cql_clip_diff_max",
            "backup_entropy", "orthogonal_init", "q_n_hidden_layers", "precision"};
  e.make = make_cql;
  // The actor, and two critics that see the data and 3 × cql_n_actions sampled actions a row.
  e.estimated_bytes = [](const LearnerSettings& c, const LearnerContext& context) {
    const double B = c.batch_size, width = c.hidden_dim;
    const double actor = mlp_parameter_count(context.obs_dim, width, c.num_hidden_layers, 2.0 * context.act_dim);
    const double critic = mlp_parameter_count(context.obs_dim + context.act_dim, width, c.q_n_hidden_layers, 1);
    return network_bytes(1, actor, B, c.num_hidden_layers, width) +
           network_bytes(2, critic, B * (1 + 3.0 * c.cql_n_actions), c.q_n_hidden_layers, width);
  };
  // Two critics; the penalty's 3n sampled actions per state go through both in one pass:
  // forwards 2·(2B + B(1 + 3n))·M_c, backward 2·B(1 + 3n)·(chain + M_c), the actor loss B rows
  // through the smaller critic, and the actor's forwards at s, s' and its backward.
  e.update_flops = [](const LearnerSettings& c, const LearnerContext& context) {
    const double B = c.batch_size, A = context.act_dim, h = c.hidden_dim, in = context.obs_dim + context.act_dim;
    const double rows = B * (1 + 3.0 * c.cql_n_actions);
    const double Mc = mlp_macs_per_row(in, h, c.q_n_hidden_layers, 1);
    const double Ma = mlp_macs_per_row(context.obs_dim, h, c.num_hidden_layers, 2 * A);
    const double chain = Mc - in * h - h;
    const double macs = 2 * (2 * B + rows) * Mc + 2 * rows * (chain + Mc) + B * (chain + A * h) + 2 * B * Ma +
                        B * (Ma - context.obs_dim * h) + B * Ma;
    return 2 * macs;
  };
  return e;
}

}  // namespace edac::algo
