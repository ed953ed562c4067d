// Kernel-level checks against independent plain-loop computations.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/rng.h"
#include "nn/adam.h"
#include "nn/critic_ensemble.h"
#include "nn/gemm.h"
#include "nn/mlp.h"

namespace edac {
namespace {

TEST(Gemm, OneDnnMatchesReferenceForEveryTransposeAndAccumulation) {
  Rng rng(5, "gemm");
  const int M = 37, N = 29, K = 53, pad = 3;
  for (int ta = 0; ta < 2; ++ta)
    for (int tb = 0; tb < 2; ++tb)
      for (float beta : {0.0f, 1.0f}) {
        const int lda = (ta ? M : K) + pad, ldb = (tb ? K : N) + pad, ldc = N + pad;
        std::vector<float> A((ta ? K : M) * lda), Bm((tb ? N : K) * ldb), C(M * ldc);
        for (auto& x : A) x = float(rng.uniform(-1, 1));
        for (auto& x : Bm) x = float(rng.uniform(-1, 1));
        for (auto& x : C) x = float(rng.uniform(-1, 1));
        std::vector<double> Ad(A.begin(), A.end()), Bd(Bm.begin(), Bm.end()), Cd(C.begin(), C.end());
        nn::gemm(ta, tb, M, N, K, 0.5f, A.data(), lda, Bm.data(), ldb, beta, C.data(), ldc);
        nn::gemm(bool(ta), bool(tb), M, N, K, 0.5, Ad.data(), lda, Bd.data(), ldb, double(beta), Cd.data(), ldc);
        for (int i = 0; i < M; ++i)
          for (int j = 0; j < N; ++j)
            ASSERT_NEAR(C[i * ldc + j], Cd[i * ldc + j], 1e-5) << "ta " << ta << " tb " << tb << " beta " << beta;
      }
}

// An independent forward of one MLP row: plain loops over the stored layout.
double reference_forward(const nn::MlpShape& s, const std::vector<double>& p, const std::vector<double>& x) {
  std::vector<double> h = x;
  for (int l = 0; l < s.num_layers(); ++l) {
    std::vector<double> z(s.sizes[l + 1]);
    for (int j = 0; j < s.sizes[l + 1]; ++j) {
      double acc = p[s.bias_offset[l] + j];
      for (int i = 0; i < s.sizes[l]; ++i) acc += h[i] * p[s.weight_offset[l] + i * s.sizes[l + 1] + j];
      z[j] = (l < s.num_hidden() && acc < 0) ? 0.0 : acc;
    }
    h = z;
  }
  return h[0];
}

TEST(Mlp, ForwardMatchesPlainLoops) {
  nn::MlpShape s({5, 8, 7, 1});
  Rng rng(2, "mlp");
  std::vector<double> p(s.num_params);
  for (auto& v : p) v = rng.uniform(-0.7, 0.7);
  const int B = 9;
  std::vector<double> x(B * 5), out(B);
  for (auto& v : x) v = rng.uniform(-1, 1);
  nn::LayerBuffers<double> hidden(s, B);
  nn::mlp_forward(s, p.data(), B, x.data(), 5, hidden.layers(), out.data());
  for (int b = 0; b < B; ++b)
    EXPECT_NEAR(out[b], reference_forward(s, p, std::vector<double>(x.begin() + b * 5, x.begin() + b * 5 + 5)), 1e-13);
}

TEST(Mlp, ALargeBatchInRowBlocksGivesEachRowsForwardAndTheSumOfEachRowsGradient) {
  // A batch of more than one row block (256 rows, nn/mlp.cpp), with a partial last block, and
  // both output kinds: one column (a GEMV) and several (a GEMM seeded per column).
  for (const int out : {1, 3}) {
    nn::MlpShape s({5, 8, 7, out});
    Rng rng(4, "blocks");
    std::vector<double> p(s.num_params);
    for (auto& v : p) v = rng.uniform(-0.7, 0.7);
    const int B = 600;
    std::vector<double> x(B * 5), y(B * out), seed(B * out);
    for (auto& v : x) v = rng.uniform(-1, 1);
    for (auto& v : seed) v = rng.uniform(-1, 1);
    nn::LayerBuffers<double> hidden(s, B), delta(s, B);
    nn::mlp_forward(s, p.data(), B, x.data(), 5, hidden.layers(), y.data());
    std::vector<double> grads(s.num_params, 0.0), summed(s.num_params, 0.0);
    nn::mlp_backward(s, p.data(), B, x.data(), 5, hidden.layers(), seed.data(), delta.layers(), grads.data());
    nn::LayerBuffers<double> row_hidden(s, 1), row_delta(s, 1);
    for (int b = 0; b < B; ++b) {
      std::vector<double> row_out(out);
      nn::mlp_forward(s, p.data(), 1, x.data() + b * 5, 5, row_hidden.layers(), row_out.data());
      if (out == 1) {
        ASSERT_NEAR(y[b], reference_forward(s, p, std::vector<double>(x.begin() + b * 5, x.begin() + b * 5 + 5)), 1e-13);
      }
      for (int j = 0; j < out; ++j) ASSERT_EQ(y[b * out + j], row_out[j]) << "row " << b;
      nn::mlp_backward(s, p.data(), 1, x.data() + b * 5, 5, row_hidden.layers(), seed.data() + b * out,
                       row_delta.layers(), summed.data());
      for (int l = 0; l < s.num_hidden(); ++l)
        for (int k = 0; k < s.width(l); ++k)
          ASSERT_EQ(delta.layer(l)[b * s.width(l) + k], row_delta.layer(l)[k]) << "row " << b << " layer " << l;
    }
    for (std::size_t i = 0; i < grads.size(); ++i) EXPECT_NEAR(grads[i], summed[i], 1e-11) << "out " << out << " param " << i;
    // mlp_backward is mlp_backward_deltas then mlp_weight_gradients.
    std::vector<double> two_step(s.num_params, 0.0);
    nn::LayerBuffers<double> delta2(s, B);
    nn::mlp_backward_deltas(s, p.data(), B, hidden.layers(), seed.data(), delta2.layers());
    nn::mlp_weight_gradients(s, B, x.data(), 5, hidden.layers(), delta2.layers(), seed.data(), two_step.data());
    for (std::size_t i = 0; i < grads.size(); ++i) EXPECT_NEAR(grads[i], two_step[i], 1e-11);
  }
}

TEST(Critic, ALargeBatchsTdAndDiversityGradientIsTheSumOfEachRowsInRowBlocks) {
  // EDAC's member gradient (TD seed e and diversity direction r, nn/critic_ensemble.cpp) takes
  // a batch of more than one row block a block at a time.
  nn::CriticEnsemble<double> critics(1, 4, 2, {8, 7});
  Rng rng(9, "critic_blocks");
  for (auto& v : critics.params) v = rng.uniform(-0.6, 0.6);
  const nn::MlpShape& s = critics.shape;
  const int B = 600, in = 6, A = 2;
  std::vector<double> x(B * in), e(B), r(B * A), q(B);
  for (auto& v : x) v = rng.uniform(-1, 1);
  for (auto& v : e) v = rng.uniform(-1, 1);
  for (auto& v : r) v = rng.uniform(-1, 1);
  auto member_gradient = [&](int first, int rows, std::vector<double>& grads) {
    nn::LayerBuffers<double> hidden(s, rows), delta(s, rows), tangent(s, rows);
    std::vector<double> left(static_cast<std::size_t>(rows) * in), out(rows);
    const double* xs = x.data() + first * in;
    nn::mlp_forward(s, critics.member(0), rows, xs, in, hidden.layers(), out.data());
    nn::mlp_backward_deltas(s, critics.member(0), rows, hidden.layers(), static_cast<const double*>(nullptr),
                            delta.layers());
    nn::critic_member_gradients(critics, critics.member(0), rows, xs, e.data() + first, 0.7, r.data() + first * A,
                                hidden.layers(), delta.layers(), tangent.layers(), left.data(), grads.data());
  };
  std::vector<double> blocked(s.num_params, 0.0), summed(s.num_params, 0.0);
  member_gradient(0, B, blocked);
  for (int b = 0; b < B; ++b) member_gradient(b, 1, summed);
  for (std::size_t i = 0; i < blocked.size(); ++i) EXPECT_NEAR(blocked[i], summed[i], 1e-11) << "param " << i;
}

TEST(Mlp, TangentIsTheDirectionalDerivativeAlongTheActionColumns) {
  // φ = w_oᵀ ḣ_L from a tangent [0; r] equals r · ∂Q/∂a and the finite difference of Q
  // along [0; r]: the identity EDAC's exact double backward rests on.
  nn::MlpShape s({6, 9, 8, 7, 1});
  const int obs = 4, A = 2, B = 6;
  Rng rng(8, "tangent");
  std::vector<double> p(s.num_params);
  for (auto& v : p) v = rng.uniform(-0.6, 0.6);
  std::vector<double> x(B * 6), r(B * A), q(B), dq(B * A);
  for (auto& v : x) v = rng.uniform(-1, 1);
  for (auto& v : r) v = rng.uniform(-1, 1);
  nn::LayerBuffers<double> hidden(s, B), delta(s, B), tangent(s, B);
  nn::mlp_forward(s, p.data(), B, x.data(), 6, hidden.layers(), q.data());
  nn::mlp_backward_deltas(s, p.data(), B, hidden.layers(), static_cast<const double*>(nullptr), delta.layers());
  nn::mlp_input_gradient(s, p.data(), B, delta.layer(0), obs, A, dq.data(), A);
  nn::mlp_tangent_forward(s, p.data(), B, r.data(), A, obs, A, hidden.layers(), tangent.layers());
  const double* w_out = p.data() + s.weight_offset[3];
  for (int b = 0; b < B; ++b) {
    double phi = 0;
    for (int k = 0; k < 7; ++k) phi += w_out[k] * tangent.layer(2)[b * 7 + k];
    double dot = 0;
    for (int k = 0; k < A; ++k) dot += r[b * A + k] * dq[b * A + k];
    std::vector<double> xp(x.begin() + b * 6, x.begin() + b * 6 + 6), xm = xp;
    const double h = 1e-6;
    for (int k = 0; k < A; ++k) {
      xp[obs + k] += h * r[b * A + k];
      xm[obs + k] -= h * r[b * A + k];
    }
    const double fd = (reference_forward(s, p, xp) - reference_forward(s, p, xm)) / (2 * h);
    EXPECT_NEAR(phi, dot, 1e-13);
    EXPECT_NEAR(phi, fd, 1e-8);
  }
}

TEST(Diversity, LossMatchesPairwiseCosineDefinition) {
  // Independent O(N²) form: mean_b 1/(N−1) Σ_{i≠j} cos(g_i, g_j), with ĝ = g/(‖g‖+eps).
  const int N = 4, B = 3, A = 3;
  Rng rng(4, "div");
  std::vector<std::vector<double>> g(N, std::vector<double>(B * A));
  for (auto& gi : g)
    for (auto& v : gi) v = rng.uniform(-1, 1);
  std::vector<const double*> ptr;
  for (auto& gi : g) ptr.push_back(gi.data());
  std::vector<double> scratch(nn::diversity_scratch_size(N, A));
  double cosine = 0;
  const double loss = nn::gradient_diversity_loss(N, B, A, ptr.data(), 1e-10, static_cast<double* const*>(nullptr), &cosine,
                                                  scratch.data());
  double expected = 0;
  for (int b = 0; b < B; ++b)
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j) {
        if (i == j) continue;
        double dot = 0, ni = 0, nj = 0;
        for (int k = 0; k < A; ++k) {
          dot += g[i][b * A + k] * g[j][b * A + k];
          ni += g[i][b * A + k] * g[i][b * A + k];
          nj += g[j][b * A + k] * g[j][b * A + k];
        }
        expected += dot / ((std::sqrt(ni) + 1e-10) * (std::sqrt(nj) + 1e-10)) / (N - 1);
      }
  expected /= B;
  EXPECT_NEAR(loss, expected, 1e-14);
  EXPECT_NEAR(cosine, expected / N, 1e-14);

  // All gradients parallel: L = N (the maximum); a zero gradient gives finite values.
  for (auto& gi : g)
    for (int b = 0; b < B; ++b)
      for (int k = 0; k < A; ++k) gi[b * A + k] = (k + 1) * (b + 1.0);
  EXPECT_NEAR(nn::gradient_diversity_loss(N, B, A, ptr.data(), 1e-10, static_cast<double* const*>(nullptr), &cosine,
                                                  scratch.data()),
              double(N), 1e-9);
  std::fill(g[0].begin(), g[0].end(), 0.0);
  std::vector<std::vector<double>> r(N, std::vector<double>(B * A));
  std::vector<double*> rp;
  for (auto& ri : r) rp.push_back(ri.data());
  const double l0 = nn::gradient_diversity_loss(N, B, A, ptr.data(), 1e-10, rp.data(), &cosine, scratch.data());
  EXPECT_TRUE(std::isfinite(l0));
  for (auto& ri : r)
    for (double v : ri) EXPECT_TRUE(std::isfinite(v));
}

}  // namespace
}  // namespace edac

namespace edac {
namespace {

TEST(Adam, MatchesPyTorchFormulaStepByStepAndPolyakFollows) {
  // torch.optim.Adam, recomputed by hand: m, v moments; p -= lr/(1−β1^t) · m / (√v/√(1−β2^t) + eps).
  const nn::AdamConfig cfg{1e-2, 0.9, 0.999, 1e-8};
  double p = 0.5, target = 0.5, m = 0, v = 0;
  double ref_p = 0.5, ref_m = 0, ref_v = 0, ref_target = 0.5;
  const double grads[] = {0.3, -1.2, 0.05, 2.0};
  for (int t = 1; t <= 4; ++t) {
    const double g = grads[t - 1];
    nn::adam_update_with_polyak(cfg, nn::adam_step_scalars(cfg, t), 1, &p, &g, &m, &v, &target, 0.005);
    ref_m = 0.9 * ref_m + 0.1 * g;
    ref_v = 0.999 * ref_v + 0.001 * g * g;
    const double denom = std::sqrt(ref_v) / std::sqrt(1 - std::pow(0.999, t)) + 1e-8;
    ref_p -= 1e-2 / (1 - std::pow(0.9, t)) * ref_m / denom;
    ref_target = 0.995 * ref_target + 0.005 * ref_p;
    EXPECT_NEAR(p, ref_p, 1e-15) << "step " << t;
    EXPECT_NEAR(target, ref_target, 1e-15) << "step " << t;
  }
  // The first step moves by lr·sign(g) (up to eps): Adam's scale invariance.
  double q = 1.0, mq = 0, vq = 0;
  const double g = 1e-3;
  nn::adam_update(cfg, nn::adam_step_scalars(cfg, 1), 1, &q, &g, &mq, &vq);
  EXPECT_NEAR(q, 1.0 - 1e-2, 1e-7);
}

TEST(Adam, FiniteCheckFindsNaNAndInfinity) {
  std::vector<float> v(1000, 1.0f);
  EXPECT_TRUE(nn::all_finite(v.size(), v.data()));
  v[517] = std::numeric_limits<float>::infinity();
  EXPECT_FALSE(nn::all_finite(v.size(), v.data()));
  v[517] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(nn::all_finite(v.size(), v.data()));
  v[517] = std::numeric_limits<float>::max();
  EXPECT_TRUE(nn::all_finite(v.size(), v.data()));
}

}  // namespace
}  // namespace edac
