#include "algo/bc.h"

#include "algo/batch_check.h"
#include "algo/learner_settings.h"
#include "algo/registry.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace edac::algo {

void BcConfig::validate() const {
  require(obs_dim >= 1 && act_dim >= 1, "bc: observation and action dimensions must be at least 1");
  require(!actor_hidden.empty(), "bc: the actor needs at least one hidden layer");
  LearnerSettings s;  // the keys' own checks, as `edac train` runs them
  s.batch_size = batch_size;
  s.actor_learning_rate = actor_learning_rate;
  s.max_action = max_action;
  check_learner_settings(s, "bc: ");
}

BehaviourCloning::BehaviourCloning(const BcConfig& config)
    : config_((config.validate(), config)),
      actor_(config.obs_dim, config.act_dim, config.actor_hidden, static_cast<float>(config.max_action)),
      adam_(actor_.params.size()),
      ws_(actor_, config.batch_size),
      eval_ws_(actor_, config.batch_size),
      log_prob_(config.batch_size),
      d_log_prob_(config.batch_size),
      grads_(actor_.params.size()),
      mean_action_(static_cast<std::size_t>(config.batch_size) * config.act_dim) {
  Rng init_rng(config.seed, "init");
  nn::init_actor_official(actor_, init_rng);
}

UpdateMetrics BehaviourCloning::update(const Batch<float>& batch) {
  const int B = config_.batch_size, A = config_.act_dim;
  check_batch(batch, B, config_.obs_dim, A, BatchUse::state_action);
  int width = std::max(config_.obs_dim, 2 * A);
  for (int h : config_.actor_hidden) width = std::max(width, h);
  const nn::PrecisionScope scope(config_.precision, {B, width});
  const float* obs = batch.observations.data();

  // L = −mean_b log π(a_b|s_b).
  nn::actor_log_prob(actor_, B, obs, batch.actions.data(), ws_, log_prob_.data());
  double loss = 0;
  for (int b = 0; b < B; ++b) loss -= log_prob_[b];
  loss /= B;
  std::fill(d_log_prob_.begin(), d_log_prob_.end(), -1.0f / static_cast<float>(B));
  std::fill(grads_.begin(), grads_.end(), 0.0f);
  nn::actor_log_prob_backward(actor_, B, obs, ws_, d_log_prob_.data(), grads_.data());
  if (!std::isfinite(loss) || !nn::all_finite(grads_.size(), grads_.data()))
    throw NonFiniteError(step_ + 1, std::isfinite(loss) ? "bc actor gradient" : "bc loss");

  // The deterministic action's error, what evaluation will use (a diagnostic, not a loss).
  nn::actor_deterministic(actor_, B, obs, eval_ws_, mean_action_.data());
  double squared_error = 0;
  for (std::size_t i = 0; i < mean_action_.size(); ++i) {
    const double d = mean_action_[i] - batch.actions[i];
    squared_error += d * d;
  }

  nn::adam_step(adam_, config_.actor_learning_rate, actor_.params.size(), actor_.params.data(), grads_.data());
  ++step_;
  return {{"actor_loss", loss}, {"action_mse", squared_error / (static_cast<double>(B) * A)}};
}

void BehaviourCloning::visit_state(StateVisitor& v) {
  v.tensor("actor", actor_.params);
  visit_adam(v, "optim.actor", adam_);
  v.counter("step", step_);
  check_optimizer_steps(step_, {{"optim.actor", &adam_, true}});
}

LearnerEntry bc_entry() {
  LearnerEntry e;
  e.name = "bc";
  e.summary = "Behaviour cloning: the tanh-Gaussian actor fitted to the dataset's actions";
  e.keys = {"batch_size", "actor_learning_rate", "max_action", "hidden_dim", "num_hidden_layers", "precision"};
  e.make = [](const LearnerSettings& c, const LearnerContext& context, ThreadPool&) -> std::unique_ptr<Learner> {
    BcConfig b;
    b.obs_dim = context.obs_dim;
    b.act_dim = context.act_dim;
    b.actor_hidden = std::vector<int>(c.num_hidden_layers, c.hidden_dim);
    b.batch_size = c.batch_size;
    b.actor_learning_rate = c.actor_learning_rate;
    b.max_action = c.max_action;
    b.precision = nn::parse_precision(c.precision);
    nn::require_precision_supported(b.precision);
    b.seed = context.seed;
    return std::make_unique<BehaviourCloning>(b);
  };
  e.estimated_bytes = [](const LearnerSettings& c, const LearnerContext& context) {
    const double width = c.hidden_dim;
    return network_bytes(1, mlp_parameter_count(context.obs_dim, width, c.num_hidden_layers, 2.0 * context.act_dim),
                         c.batch_size, c.num_hidden_layers, width);
  };
  // log π(a|s) forward and backward (delta chain and weight gradients), and the deterministic
  // forward of the diagnostic.
  e.update_flops = [](const LearnerSettings& c, const LearnerContext& context) {
    const double B = c.batch_size, h = c.hidden_dim;
    const double Ma = mlp_macs_per_row(context.obs_dim, h, c.num_hidden_layers, 2.0 * context.act_dim);
    return 2 * (B * Ma + B * (Ma - context.obs_dim * h) + B * Ma + B * Ma);
  };
  return e;
}

}  // namespace edac::algo
