// A one-step offline bandit with a closed-form optimum and a narrow data distribution.
//   state s ~ U[−1, 1] (irrelevant), action a ∈ [−1, 1], every transition terminal, so Q*(s, a) = r(a):
//   r(a) = 1 − 4(a − 0.4)²  on the data's support [0.2, 0.6]   (optimum a* = 0.4, Q* = 1)
//   r(a) = −1               off it (a cliff the data never shows)
// SAC-N / EDAC must recover a* and keep out-of-distribution Q-values low; a single critic
// extrapolates the parabola upwards and overestimates them.
#include <gtest/gtest.h>

#include <cmath>

#include "core/thread_pool.h"
#include "nn/gemm.h"
#include "helpers.h"

namespace edac {
namespace {

constexpr double kOptimum = 0.4;
double true_reward(double a) { return std::abs(a - kOptimum) <= 0.2 ? 1 - 4 * (a - kOptimum) * (a - kOptimum) : -1.0; }

struct Trained {
  std::unique_ptr<ThreadPool> pool;
  std::unique_ptr<algo::SacN<float>> learner;
};

Trained train_bandit(int num_critics, double eta, int updates, std::uint64_t seed, double gamma = 0.0,
                     nn::Precision precision = nn::Precision::fp32) {
  algo::SacNConfig c;
  c.obs_dim = 1;
  c.act_dim = 1;
  c.num_critics = num_critics;
  c.eta = eta;
  c.batch_size = 128;
  c.critic_hidden = {64, 64};
  c.actor_hidden = {64, 64};
  c.actor_learning_rate = c.critic_learning_rate = c.alpha_learning_rate = 1e-3;
  c.seed = seed;
  c.gamma = gamma;
  c.precision = precision;
  Trained t;
  t.pool = std::make_unique<ThreadPool>(2, nn::init_kernel_thread);
  t.learner = std::make_unique<algo::SacN<float>>(c, *t.pool);

  const int rows = 5000;
  Rng data(seed, "bandit_data");
  std::vector<float> obs(rows), act(rows), rew(rows);
  for (int i = 0; i < rows; ++i) {
    obs[i] = float(data.uniform(-1, 1));
    act[i] = float(data.uniform(kOptimum - 0.2, kOptimum + 0.2));
    rew[i] = float(true_reward(act[i]));
  }
  Rng sampler(seed, "sampling");
  std::vector<float> bo(128), ba(128), br(128), bn(128), bt(128, gamma == 0.0 ? 1.f : 0.f);
  for (int k = 0; k < updates; ++k) {
    for (int b = 0; b < 128; ++b) {
      const auto i = sampler.below(rows);
      bo[b] = obs[i];
      ba[b] = act[i];
      br[b] = rew[i];
      bn[b] = float(data.uniform(-1, 1));
    }
    t.learner->update(algo::Batch<float>{bo, ba, br, bn, bt});
  }
  return t;
}

// Q-values of every member at (s, a).
std::vector<float> q_members(const algo::SacN<float>& l, float s, float a) {
  const auto& critics = l.critics();
  std::vector<float> out;
  const float x[2] = {s, a};
  nn::LayerBuffers<float> hidden(critics.shape, 1);
  for (int i = 0; i < critics.num_members; ++i) {
    float q = 0;
    nn::mlp_forward(critics.shape, critics.member(i), 1, x, 2, hidden.layers(), &q);
    out.push_back(q);
  }
  return out;
}

float q_min(const algo::SacN<float>& l, float s, float a) {
  const auto q = q_members(l, s, a);
  return *std::min_element(q.begin(), q.end());
}

float policy_action(const algo::SacN<float>& l, float s) {
  nn::ActorWorkspace<float> ws(l.actor(), 1);
  float a = 0;
  nn::actor_deterministic(l.actor(), 1, &s, ws, &a);
  return a;
}

const float kStates[] = {-0.8f, -0.3f, 0.0f, 0.4f, 0.9f};
const float kOodActions[] = {-0.9f, -0.6f, -0.3f, 0.0f, 0.8f, 0.9f, 0.97f};  // ≥ 0.4 from the data

// Mean over states and out-of-distribution actions of Q_min − Q*, with Q* = −1 + γ/(1−γ)
// there (one off-data step, then the in-data optimum, whose reward is 1, for ever).
double mean_ood_overestimation(const algo::SacN<float>& l, double gamma) {
  const double q_true = -1.0 + gamma / (1.0 - gamma);
  double sum = 0;
  int n = 0;
  for (float s : kStates)
    for (float a : kOodActions) {
      sum += q_min(l, s, a) - q_true;
      ++n;
    }
  return sum / n;
}

class BanditLearning : public ::testing::TestWithParam<std::tuple<int, double, const char*>> {};

TEST_P(BanditLearning, RecoversOptimumAndStaysPessimisticOutOfDistribution) {
  const auto [N, eta, precision_name] = GetParam();
  const nn::Precision precision = nn::parse_precision(precision_name);
  try {
    nn::require_precision_supported(precision);
  } catch (const Error& e) {
    GTEST_SKIP() << e.what();
  }
  const Trained t = train_bandit(N, eta, 2500, 11, 0.0, precision);
  const auto& l = *t.learner;
  for (float s : kStates) {
    // The greedy action is the closed-form optimum (the data spans ±0.2 around it).
    EXPECT_NEAR(policy_action(l, s), kOptimum, 0.05) << "state " << s;
    // The pessimistic value at the optimum is close to Q* = 1 and not above it.
    const float q_star = q_min(l, s, float(kOptimum));
    EXPECT_GT(q_star, 0.9f) << "state " << s;
    EXPECT_LT(q_star, 1.02f) << "state " << s;
    // No action 0.4 or more away from the data looks as good as the optimum.
    for (float a : kOodActions) EXPECT_LT(q_min(l, s, a), q_star - 0.1f) << "state " << s << " action " << a;
  }
}

INSTANTIATE_TEST_SUITE_P(SacNAndEdac, BanditLearning,
                         ::testing::Values(std::make_tuple(10, 0.0, "fp32"), std::make_tuple(10, 1.0, "fp32"),
                                           std::make_tuple(10, 0.0, "bf16"), std::make_tuple(10, 1.0, "bf16")),
                         [](const ::testing::TestParamInfo<BanditLearning::ParamType>& p) {
                           return std::string(std::get<1>(p.param) > 0 ? "edac" : "sac_n") + "_" +
                                  std::get<2>(p.param);
                         });

TEST(BanditLearning, WithBootstrappingASingleCriticOverestimatesWhereEnsemblesDoNot) {
  // The same bandit, repeated (no terminals, γ = 0.9): the actor's actions at s' enter the
  // target, so errors off the data are bootstrapped. Measured at 3000 updates, seed 11:
  // the single critic sits ~0.3 above both ensembles off the data.
  const double gamma = 0.9;
  const Trained single = train_bandit(1, 0.0, 3000, 11, gamma);
  const Trained sac_n = train_bandit(10, 0.0, 3000, 11, gamma);
  const Trained edac = train_bandit(10, 1.0, 3000, 11, gamma);
  const double over_single = mean_ood_overestimation(*single.learner, gamma);
  const double over_sac_n = mean_ood_overestimation(*sac_n.learner, gamma);
  const double over_edac = mean_ood_overestimation(*edac.learner, gamma);
  EXPECT_GT(over_single, over_sac_n + 0.15);
  EXPECT_GT(over_single, over_edac + 0.15);
  // All three still act in the data: the optimum's value dominates for the ensembles.
  for (const Trained* t : {&sac_n, &edac}) EXPECT_NEAR(policy_action(*t->learner, 0.0f), kOptimum, 0.05);
}

}  // namespace
}  // namespace edac
