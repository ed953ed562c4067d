// SacN<float> behind the Learner interface, and the registry entries of `edac` and `sac-n`:
// one learner, two names, since SAC-N is EDAC with eta = 0.
#include <cmath>
#include <functional>
#include <string>

#include "algo/registry.h"
#include "algo/reduction.h"
#include "algo/sac_n.h"

namespace edac::algo {

UpdateMetrics to_metrics(const UpdateStats& s) {
  return {{"critic_loss", s.critic_loss}, {"diversity_loss", s.diversity_loss}, {"mean_cosine", s.mean_cosine},
          {"actor_loss", s.actor_loss},   {"alpha_loss", s.alpha_loss},         {"alpha", s.alpha},
          {"entropy", s.entropy},         {"q_mean", s.q_mean},                 {"q_std", s.q_std},
          {"q_min", s.q_min},             {"target_mean", s.target_mean}};
}

UpdateMetrics SacNLearner::update(const Batch<float>& batch) { return to_metrics(sac_.update(batch)); }

void SacNLearner::visit_state(StateVisitor& v) {
  v.tensor("actor", sac_.actor().params);
  v.tensor("critics", sac_.critics().params);
  v.tensor("target_critics", sac_.target_critics().params);
  visit_adam(v, "optim.actor", sac_.actor_optimizer());
  visit_adam(v, "optim.critics", sac_.critic_optimizer());
  visit_adam(v, "optim.log_alpha", sac_.alpha_optimizer());
  float log_alpha = sac_.log_alpha();
  v.scalar("log_alpha", log_alpha);
  sac_.set_log_alpha(log_alpha);
  long long step = sac_.step();
  v.counter("step", step);
  sac_.set_step(step);
  v.rng("rng.policy_noise", sac_.noise_rng());
  const bool temperature_learned = sac_.config().temperature != TemperatureMode::fixed;
  check_optimizer_steps(step, {{"optim.actor", &sac_.actor_optimizer(), true},
                               {"optim.critics", &sac_.critic_optimizer(), true},
                               {"optim.log_alpha", &sac_.alpha_optimizer(), temperature_learned}});
}

namespace {

// Both names read the same keys; eta is the only difference.
const std::vector<std::string> kSacNKeys = {
    "num_critics", "eta", "batch_size", "actor_learning_rate", "critic_learning_rate", "alpha_learning_rate",
    "gamma",       "tau", "max_action", "hidden_dim",          "num_hidden_layers",    "reduction",
    "temperature", "alpha", "alpha_min", "target_entropy",     "update_order", "precision"};

std::unique_ptr<Learner> make_sac_n(const LearnerSettings& c, const LearnerContext& context, ThreadPool& pool) {
  SacNConfig s;
  s.obs_dim = context.obs_dim;
  s.act_dim = context.act_dim;
  s.num_critics = c.num_critics;
  s.eta = c.eta.value();  // make() gets settings after resolve_defaults
  s.critic_hidden = s.actor_hidden = std::vector<int>(c.num_hidden_layers, c.hidden_dim);
  s.batch_size = c.batch_size;
  s.gamma = c.gamma;
  s.tau = c.tau;
  s.actor_learning_rate = c.actor_learning_rate;
  s.critic_learning_rate = c.critic_learning_rate;
  s.alpha_learning_rate = c.alpha_learning_rate;
  s.max_action = c.max_action;
  s.reduction = c.reduction;
  s.temperature = parse_temperature_mode(c.temperature);
  s.alpha = c.alpha;
  s.alpha_min = c.alpha_min;
  s.target_entropy = c.target_entropy;
  s.order = parse_update_order(c.update_order);
  s.precision = nn::parse_precision(c.precision);
  nn::require_precision_supported(s.precision);
  s.seed = context.seed;
  return std::make_unique<SacNLearner>(s, pool);
}

// The actor and N critics, each with targets, gradients, Adam moments and B-row activations.
double sac_n_bytes(const LearnerSettings& c, const LearnerContext& context) {
  const double B = c.batch_size, width = c.hidden_dim, layers = c.num_hidden_layers;
  const double actor = mlp_parameter_count(context.obs_dim, width, layers, 2.0 * context.act_dim);
  const double critic = mlp_parameter_count(context.obs_dim + context.act_dim, width, layers, 1);
  return network_bytes(1, actor, B, layers, width) + network_bytes(c.num_critics, critic, B, layers, width);
}

// The model FLOP count of one update (registry.h), with M_c, M_a the multiply-adds per row of
// one critic member and of the actor, h the hidden width, L the hidden layers:
//   critic ensemble forwards: target (s', a'), (s, a), (s, ã)        3·N·B·M_c
//   TD backward at (s, a): delta chain + ∂Q/∂a + weight gradients    N·B·(M_c − in·h − h) + N·B·A·h + N·B·M_c
//   EDAC tangent forward from [0; r] (eta > 0)                       N·B·(A·h + (L − 1)·h²)
//   actor-loss backward through the members the reduction weights    R·(M_c − in·h − h + A·h),
//                                                                    R = B for min, B or 2B for median, N·B otherwise
//   actor: forwards at s and s', backward at s                       2·B·M_a + B·(M_a − obs·h) + B·M_a
double sac_n_update_flops(const LearnerSettings& c, const LearnerContext& context) {
  const double N = c.num_critics, B = c.batch_size, A = context.act_dim, h = c.hidden_dim, L = c.num_hidden_layers;
  const double in = context.obs_dim + context.act_dim;
  const double Mc = mlp_macs_per_row(in, h, L, 1), Ma = mlp_macs_per_row(context.obs_dim, h, L, 2 * A);
  const double chain = Mc - in * h - h;  // the delta chain below the output layer
  const Reduction r = parse_reduction(c.reduction);
  double R = N * B;
  if (r.kind == Reduction::Kind::min) R = B;
  if (r.kind == Reduction::Kind::median) R = c.num_critics % 2 == 1 ? B : 2 * B;
  double macs = 3 * N * B * Mc;
  macs += N * B * chain + N * B * A * h + N * B * Mc;
  if (c.eta.value_or(0) > 0) macs += N * B * (A * h + (L - 1) * h * h);
  macs += R * (chain + A * h);
  macs += 2 * B * Ma + B * (Ma - context.obs_dim * h) + B * Ma;
  return 2 * macs;
}

// The two names differ only in eta's default and the check that goes with it.
LearnerEntry sac_n_family_entry(std::string name, std::string summary, double default_eta,
                                std::function<std::optional<SettingProblem>(const LearnerSettings&)> validate) {
  LearnerEntry e;
  e.name = std::move(name);
  e.summary = std::move(summary);
  e.keys = kSacNKeys;
  e.resolve_defaults = [default_eta](LearnerSettings& s) {
    if (!s.eta) s.eta = default_eta;
  };
  e.validate = std::move(validate);
  e.make = make_sac_n;
  e.estimated_bytes = sac_n_bytes;
  e.update_flops = sac_n_update_flops;
  return e;
}

}  // namespace

LearnerEntry edac_entry() {
  return sac_n_family_entry(
      "edac", "EDAC: N critics with a pessimistic reduction and the ensemble gradient-diversity term (eta)", 1.0,
      [](const LearnerSettings& s) -> std::optional<SettingProblem> {
        if (s.num_critics < 2 && *s.eta != 0)  // eta resolved: 1 unless set
          return SettingProblem{"num_critics",
                                "must be at least 2 for EDAC with eta > 0 (the diversity term compares critics)"};
        return std::nullopt;
      });
}

LearnerEntry sac_n_entry() {
  return sac_n_family_entry(
      "sac-n", "SAC-N: N critics with a pessimistic reduction (EDAC with eta = 0)", 0.0,
      [](const LearnerSettings& s) -> std::optional<SettingProblem> {
        if (s.eta && *s.eta != 0)
          return SettingProblem{"eta", "must be 0 for sac-n (SAC-N is EDAC with eta = 0); use algorithm edac for eta > 0"};
        return std::nullopt;
      });
}

}  // namespace edac::algo
