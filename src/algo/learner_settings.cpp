#include "algo/learner_settings.h"

#include <cmath>

#include "algo/reduction.h"
#include "core/error.h"
#include "core/number_text.h"
#include "nn/gemm.h"

namespace edac::algo {
namespace {

using Problem = std::optional<SettingProblem>;
using S = LearnerSettings;

bool positive(double v) { return std::isfinite(v) && v > 0; }
bool unit_interval(double v) { return std::isfinite(v) && v >= 0 && v <= 1; }
Problem fail_if(bool bad, const char* key, std::string what) {
  return bad ? Problem(SettingProblem{key, std::move(what)}) : std::nullopt;
}

}  // namespace

const std::vector<SettingKey>& learner_keys() {
  // Captureless lambdas: each key's check is written beside its declaration.
  static const std::vector<SettingKey> table = {
      {"num_critics", &S::num_critics, "Ensemble size N (SAC-N/EDAC)",
       [](const S& s) { return fail_if(s.num_critics < 1 || s.num_critics > 10000, "num_critics", "must be in [1, 10000]"); }},
      {"eta", &S::eta, "EDAC gradient-diversity weight; empty: 1 for edac, 0 for sac-n (which needs 0)",
       [](const S& s) { return fail_if(s.eta && !(std::isfinite(*s.eta) && *s.eta >= 0), "eta", "must be ≥ 0"); }},
      {"batch_size", &S::batch_size, "Transitions per update",
       [](const S& s) { return fail_if(s.batch_size < 1 || s.batch_size > (1 << 20), "batch_size", "must be in [1, 1048576]"); }},
      {"actor_learning_rate", &S::actor_learning_rate, "Adam learning rate of the actor",
       [](const S& s) { return fail_if(!positive(s.actor_learning_rate), "actor_learning_rate", "must be > 0"); }},
      {"critic_learning_rate", &S::critic_learning_rate, "Adam learning rate of the critics",
       [](const S& s) { return fail_if(!positive(s.critic_learning_rate), "critic_learning_rate", "must be > 0"); }},
      {"alpha_learning_rate", &S::alpha_learning_rate, "Adam learning rate of log alpha",
       [](const S& s) { return fail_if(!positive(s.alpha_learning_rate), "alpha_learning_rate", "must be > 0"); }},
      {"gamma", &S::gamma, "Discount", [](const S& s) { return fail_if(!unit_interval(s.gamma), "gamma", "must be in [0, 1]"); }},
      {"tau", &S::tau, "Polyak rate of the target critics",
       [](const S& s) { return fail_if(!unit_interval(s.tau), "tau", "must be in [0, 1]"); }},
      {"max_action", &S::max_action, "Action bound (actions are max_action * tanh)",
       [](const S& s) { return fail_if(!positive(s.max_action), "max_action", "must be > 0"); }},
      {"hidden_dim", &S::hidden_dim, "Width of every hidden layer",
       [](const S& s) { return fail_if(s.hidden_dim < 1 || s.hidden_dim > 65536, "hidden_dim", "must be in [1, 65536]"); }},
      {"num_hidden_layers", &S::num_hidden_layers, "Hidden layers of the actor and the SAC-N/EDAC critics",
       [](const S& s) {
         return fail_if(s.num_hidden_layers < 1 || s.num_hidden_layers > 64, "num_hidden_layers", "must be in [1, 64]");
       }},
      {"reduction", &S::reduction, "Ensemble reduction: min, mean, mean-K, median, softmin-T, exponential-T",
       [](const S& s) -> Problem {
         try {
           parse_reduction(s.reduction);
         } catch (const Error& e) {
           return SettingProblem{"reduction", std::string("reduction: ") + e.what(), false};
         }
         return std::nullopt;
       }},
      {"temperature", &S::temperature, "Temperature: learned, fixed or learned-with-floor",
       [](const S& s) {
         return fail_if(s.temperature != "learned" && s.temperature != "fixed" && s.temperature != "learned-with-floor",
                        "temperature", "must be learned, fixed or learned-with-floor");
       }},
      {"alpha", &S::alpha, "Initial temperature (learned) or its value (fixed)",
       [](const S& s) { return fail_if(!positive(s.alpha), "alpha", "must be > 0"); }},
      {"alpha_min", &S::alpha_min, "Temperature floor for learned-with-floor",
       [](const S& s) {
         return fail_if(s.temperature == "learned-with-floor" && !positive(s.alpha_min), "alpha_min",
                        "must be > 0 with temperature learned-with-floor");
       }},
      {"target_entropy", &S::target_entropy, "Entropy target of the temperature loss; empty: -|A|",
       [](const S& s) { return fail_if(s.target_entropy && !std::isfinite(*s.target_entropy), "target_entropy", "must be finite"); }},
      {"update_order", &S::update_order, "SAC-N/EDAC update order: official (snu-mllab) or corl",
       [](const S& s) {
         return fail_if(s.update_order != "official" && s.update_order != "corl", "update_order", "must be official or corl");
       }},
      {"precision", &S::precision,
       "GEMM inputs: fp32, or bf16 (rounded to bfloat16, fp32 accumulation, weights and Adam; docs/performance.md#bf16-training)",
       [](const S& s) -> Problem {
         try {
           nn::parse_precision(s.precision);
         } catch (const Error& e) {
           return SettingProblem{"precision", std::string("precision: ") + e.what(), false};
         }
         return std::nullopt;
       }},
      {"cql_n_actions", &S::cql_n_actions, "CQL: sampled actions per group in the penalty",
       [](const S& s) { return fail_if(s.cql_n_actions < 1 || s.cql_n_actions > 1000, "cql_n_actions", "must be in [1, 1000]"); }},
      {"cql_temp", &S::cql_temp, "CQL: logsumexp temperature",
       [](const S& s) { return fail_if(!positive(s.cql_temp), "cql_temp", "must be > 0"); }},
      {"cql_alpha", &S::cql_alpha, "CQL: weight of the conservative penalty",
       [](const S& s) { return fail_if(!(std::isfinite(s.cql_alpha) && s.cql_alpha >= 0), "cql_alpha", "must be ≥ 0"); }},
      {"cql_importance_sample", &S::cql_importance_sample, "CQL: importance-sampled logsumexp",
       [](const S&) { return Problem(); }},
      {"cql_clip_diff_min", &S::cql_clip_diff_min, "CQL: lower clip of the penalty gap",
       [](const S& s) -> Problem {
         if (s.cql_clip_diff_min < s.cql_clip_diff_max) return std::nullopt;
         return SettingProblem{"cql_clip_diff_min", "must be below cql_clip_diff_max (" + format_real(s.cql_clip_diff_max) + ")"};
       }},
      {"cql_clip_diff_max", &S::cql_clip_diff_max, "CQL: upper clip of the penalty gap", [](const S&) { return Problem(); }},
      {"backup_entropy", &S::backup_entropy, "CQL: subtract alpha log pi in the target", [](const S&) { return Problem(); }},
      {"orthogonal_init", &S::orthogonal_init, "CQL: orthogonal critic initialisation", [](const S&) { return Problem(); }},
      {"q_n_hidden_layers", &S::q_n_hidden_layers, "CQL: hidden layers of each critic",
       [](const S& s) {
         return fail_if(s.q_n_hidden_layers < 1 || s.q_n_hidden_layers > 64, "q_n_hidden_layers", "must be in [1, 64]");
       }},
  };
  return table;
}

void check_learner_settings(const LearnerSettings& settings, const std::string& prefix) {
  for (const auto& key : learner_keys()) {
    const std::optional<SettingProblem> problem = key.check(settings);
    if (problem) throw Error(prefix + (problem->shows_value ? problem->key + " " + problem->what : problem->what));
  }
}

}  // namespace edac::algo
