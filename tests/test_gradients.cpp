// Double-precision gradient checks of every loss against central finite differences.
#include <gtest/gtest.h>

#include "core/thread_pool.h"
#include "helpers.h"
#include "nn/gemm.h"

namespace edac {
namespace {

using testing::check_gradient;
using testing::random_batch;
using testing::small_config;

// Finite differences in double with h = 1e-6 are accurate to ~1e-9 relative; ReLU kinks
// are the only other source of error and the fixed seeds keep them away. 1e-6 leaves room.
constexpr double kTolerance = 1e-6;

struct Fixture {
  algo::SacNConfig config;
  ThreadPool pool;
  algo::SacN<double> learner;
  testing::OwnedBatch<double> batch;
  algo::UpdateNoise<double> noise;
  Fixture(algo::SacNConfig c, int threads = 2)
      : config(c), pool(threads, nn::init_kernel_thread), learner(c, pool), batch(random_batch<double>(c, 7)) {
    noise = learner.draw_noise();
    Rng rng(99, "test_weights");
    std::vector<double> p(learner.critics().params.begin(), learner.critics().params.end());
    testing::randomise(p, rng, 0.6);
    std::copy(p.begin(), p.end(), learner.critics().params.begin());
    std::vector<double> t(learner.target_critics().params.size());
    testing::randomise(t, rng, 0.6);
    std::copy(t.begin(), t.end(), learner.target_critics().params.begin());
    std::vector<double> a(learner.actor().params.size());
    testing::randomise(a, rng, 0.5);
    std::copy(a.begin(), a.end(), learner.actor().params.begin());
    learner.set_log_alpha(std::log(0.3));
  }
  algo::UpdateStats losses() { return learner.compute_gradients(batch.view(), noise).losses; }
};

TEST(Gradients, TdLossMatchesFiniteDifferences) {
  Fixture f(small_config(4, 0.0));
  const auto g = f.learner.compute_gradients(f.batch.view(), f.noise);
  auto r = check_gradient<double>(f.learner.critics().params, g.critics, [&] { return f.losses().critic_loss; });
  EXPECT_LT(r.max_error, kTolerance) << "coordinate " << r.worst << " fd " << r.worst_fd << " analytic "
                                     << r.worst_analytic;
}

TEST(Gradients, TdPlusDiversityLossMatchesFiniteDifferencesOnEveryLayer) {
  auto c = small_config(4, 2.5);
  Fixture f(c);
  const auto g = f.learner.compute_gradients(f.batch.view(), f.noise);
  auto loss = [&] {
    const auto s = f.losses();
    return s.critic_loss + c.eta * s.diversity_loss;
  };
  auto r = check_gradient<double>(f.learner.critics().params, g.critics, loss);
  EXPECT_LT(r.max_error, kTolerance) << "coordinate " << r.worst << " fd " << r.worst_fd << " analytic "
                                     << r.worst_analytic;
}

TEST(Gradients, DiversityLossAloneMatchesAndLeavesBiasesUntouched) {
  // Gradient of L_div alone = (gradient with eta) − (gradient without), both exact.
  auto c = small_config(3, 1.0);
  Fixture with(c);
  auto c0 = c;
  c0.eta = 0.0;
  Fixture without(c0);
  std::copy(with.learner.critics().params.begin(), with.learner.critics().params.end(),
            without.learner.critics().params.begin());
  std::copy(with.learner.target_critics().params.begin(), with.learner.target_critics().params.end(),
            without.learner.target_critics().params.begin());
  std::copy(with.learner.actor().params.begin(), with.learner.actor().params.end(),
            without.learner.actor().params.begin());
  without.noise = with.noise;
  const auto g1 = with.learner.compute_gradients(with.batch.view(), with.noise);
  const auto g0 = without.learner.compute_gradients(without.batch.view(), without.noise);
  std::vector<double> div(g1.critics.size());
  for (std::size_t k = 0; k < div.size(); ++k) div[k] = g1.critics[k] - g0.critics[k];
  auto r = check_gradient<double>(with.learner.critics().params, div, [&] { return with.losses().diversity_loss; });
  EXPECT_LT(r.max_error, 1e-5) << "coordinate " << r.worst << " fd " << r.worst_fd << " analytic "
                               << r.worst_analytic;

  // Biases get exactly zero from the diversity term (ReLU: the tangent ignores biases).
  const nn::MlpShape& s = with.learner.critics().shape;
  for (int m = 0; m < c.num_critics; ++m)
    for (int l = 0; l < s.num_layers(); ++l)
      for (int j = 0; j < s.sizes[l + 1]; ++j) {
        const std::size_t k = m * s.num_params + s.bias_offset[l] + j;
        EXPECT_NEAR(div[k], 0.0, 1e-15) << "member " << m << " layer " << l;
      }
  // ... and something non-zero reaches the weights of every layer.
  for (int l = 0; l < s.num_layers(); ++l) {
    double sum = 0;
    for (std::size_t k = 0; k < std::size_t(s.sizes[l]) * s.sizes[l + 1]; ++k)
      sum += std::abs(div[s.weight_offset[l] + k]);
    EXPECT_GT(sum, 1e-8) << "layer " << l;
  }
}

class ActorGradientThroughReduction : public ::testing::TestWithParam<const char*> {};

TEST_P(ActorGradientThroughReduction, MatchesFiniteDifferences) {
  auto c = small_config(5, 1.0);
  c.reduction = GetParam();
  Fixture f(c);
  const auto g = f.learner.compute_gradients(f.batch.view(), f.noise);
  auto r = check_gradient<double>(f.learner.actor().params, g.actor, [&] { return f.losses().actor_loss; });
  EXPECT_LT(r.max_error, kTolerance) << GetParam() << ": coordinate " << r.worst << " fd " << r.worst_fd
                                     << " analytic " << r.worst_analytic;
}

INSTANTIATE_TEST_SUITE_P(Reductions, ActorGradientThroughReduction,
                         ::testing::Values("min", "mean", "mean-2.0", "median", "softmin-0.5", "exponential-3"));

TEST(Gradients, MedianWithEvenEnsembleMatches) {
  auto c = small_config(4, 0.0);
  c.reduction = "median";
  Fixture f(c);
  const auto g = f.learner.compute_gradients(f.batch.view(), f.noise);
  auto r = check_gradient<double>(f.learner.actor().params, g.actor, [&] { return f.losses().actor_loss; });
  EXPECT_LT(r.max_error, kTolerance);
}

TEST(Gradients, TemperatureLossMatchesFiniteDifference) {
  Fixture f(small_config(3, 0.0));
  const auto g = f.learner.compute_gradients(f.batch.view(), f.noise);
  const double h = 1e-6, la = f.learner.log_alpha();
  f.learner.set_log_alpha(la + h);
  const double up = f.losses().alpha_loss;
  f.learner.set_log_alpha(la - h);
  const double down = f.losses().alpha_loss;
  f.learner.set_log_alpha(la);
  EXPECT_NEAR((up - down) / (2 * h), g.log_alpha, 1e-8);
}

TEST(Gradients, CheckNoticesACorruptedGradient) {
  // The checker itself must fail when the analytic gradient is off in one weight.
  Fixture f(small_config(3, 1.0));
  auto g = f.learner.compute_gradients(f.batch.view(), f.noise);
  const nn::MlpShape& s = f.learner.critics().shape;
  g.critics[s.num_params + s.weight_offset[1] + 3] += 1e-3;  // member 1, layer 1
  auto r = check_gradient<double>(f.learner.critics().params, g.critics, [&] {
    const auto st = f.losses();
    return st.critic_loss + 1.0 * st.diversity_loss;
  });
  EXPECT_GT(r.max_error, 1e-4);
  EXPECT_EQ(r.worst, s.num_params + s.weight_offset[1] + 3);

  auto ga = f.learner.compute_gradients(f.batch.view(), f.noise);
  ga.actor[f.learner.actor().shape.weight_offset[2] + 1] *= 1.01;
  auto ra = check_gradient<double>(f.learner.actor().params, ga.actor, [&] { return f.losses().actor_loss; });
  EXPECT_GT(ra.max_error, 1e-4);
}

TEST(Gradients, FloatAndDoublePathsAgree) {
  // The float path (oneDNN GEMMs) computes the same gradients as the double reference.
  auto c = small_config(4, 1.0, 16);
  c.critic_hidden = {32, 32, 32};
  c.actor_hidden = {32, 32};
  ThreadPool pool(2, nn::init_kernel_thread);
  algo::SacN<double> d(c, pool);
  algo::SacN<float> f(c, pool);
  const auto bd = random_batch<double>(c, 3);
  const auto bf = random_batch<float>(c, 3);
  const auto nd = d.draw_noise();
  algo::UpdateNoise<float> nf;
  nf.policy.assign(nd.policy.begin(), nd.policy.end());
  nf.next.assign(nd.next.begin(), nd.next.end());
  const auto gd = d.compute_gradients(bd.view(), nd);
  const auto gf = f.compute_gradients(bf.view(), nf);
  auto rel = [](const auto& a, const auto& b) {
    double num = 0, den = 0;
    for (std::size_t k = 0; k < a.size(); ++k) {
      num += (double(a[k]) - double(b[k])) * (double(a[k]) - double(b[k]));
      den += double(a[k]) * double(a[k]);
    }
    return std::sqrt(num / den);
  };
  // float rounding through ~4 layers: relative L2 error well under 1e-4.
  EXPECT_LT(rel(gd.critics, gf.critics), 1e-4);
  EXPECT_LT(rel(gd.actor, gf.actor), 1e-4);
  EXPECT_NEAR(gd.losses.critic_loss, gf.losses.critic_loss, 1e-5 * std::abs(gd.losses.critic_loss));
}

}  // namespace
}  // namespace edac
