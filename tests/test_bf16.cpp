// precision bf16 (nn/gemm.h): what a bf16 GEMM computes, and how far a bf16 update's losses and
// gradients are from fp32's on the shapes edac trains (docs/performance.md#bf16-training).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "core/error.h"
#include "core/thread_pool.h"
#include "helpers.h"
#include "nn/gemm.h"

namespace edac {
namespace {

bool bf16_available(std::string* why) {
  try {
    nn::require_precision_supported(nn::Precision::bf16);
    return true;
  } catch (const Error& e) {
    *why = e.what();
    return false;
  }
}
#define REQUIRE_BF16()                          \
  do {                                          \
    std::string why;                            \
    if (!bf16_available(&why)) GTEST_SKIP() << why; \
  } while (0)

std::uint32_t bits(float x) {
  std::uint32_t u;
  std::memcpy(&u, &x, sizeof u);
  return u;
}

TEST(Bf16, RoundingIsToNearestEvenKeepsEightBitsAndKeepsNaN) {
  EXPECT_EQ(nn::round_to_bf16(1.0f), 1.0f);
  EXPECT_EQ(nn::round_to_bf16(-3.5f), -3.5f);
  // 1 + 2^-8 lies halfway between 1 and 1 + 2^-7: ties go to the even mantissa (1).
  EXPECT_EQ(nn::round_to_bf16(1.0f + 0.00390625f), 1.0f);
  // 1 + 3·2^-8 lies halfway between 1 + 2^-7 and 1 + 2^-6: ties go to 1 + 2^-6.
  EXPECT_EQ(nn::round_to_bf16(1.0f + 3 * 0.00390625f), 1.0f + 0.015625f);
  EXPECT_EQ(bits(nn::round_to_bf16(1.1f)) & 0xffffu, 0u);
  EXPECT_TRUE(std::isnan(nn::round_to_bf16(std::nanf(""))));
  EXPECT_TRUE(std::isinf(nn::round_to_bf16(INFINITY)));
  Rng rng(3, "bf16");
  for (int i = 0; i < 10000; ++i) {
    const float x = static_cast<float>(rng.normal() * std::exp(rng.uniform(-20, 20)));
    EXPECT_LE(std::abs(nn::round_to_bf16(x) - x), std::abs(x) * (1.0f / 256)) << x;  // half an ulp of 8 bits
  }
}

TEST(Bf16, GemmIsTheExactProductOfTheRoundedInputsWithFp32Accumulation) {
  REQUIRE_BF16();
  Rng rng(5, "bf16_gemm");
  struct Case {
    bool ta, tb;
    int M, N, K;
    float beta;
    int ldc_pad;
  };
  // Every transpose the kernels use, beta 0 and 1 (weight gradients accumulate), and a C with
  // a leading dimension wider than N (the input-gradient columns); row counts that are not a
  // multiple of 32 go through the padded path.
  for (const Case c : {Case{false, false, 37, 50, 23, 0.f, 0}, Case{false, true, 64, 6, 256, 0.f, 17},
                       Case{true, false, 23, 256, 130, 1.f, 0}, Case{false, false, 300, 256, 256, 0.f, 0},
                       Case{false, true, 45, 6, 64, 1.f, 11}}) {
    const int lda = c.ta ? c.M : c.K, ldb = c.tb ? c.K : c.N, ldc = c.N + c.ldc_pad;
    std::vector<float> A(static_cast<std::size_t>(c.M) * c.K), B(static_cast<std::size_t>(c.K) * c.N),
        C(static_cast<std::size_t>(c.M) * ldc);
    for (auto& x : A) x = static_cast<float>(rng.normal());
    for (auto& x : B) x = static_cast<float>(rng.normal());
    for (auto& x : C) x = static_cast<float>(rng.normal());
    const std::vector<float> C0 = C;
    {
      const nn::PrecisionScope scope(nn::Precision::bf16);
      nn::gemm(c.ta, c.tb, c.M, c.N, c.K, 1.0f, A.data(), lda, B.data(), ldb, c.beta, C.data(), ldc);
    }
    double worst = 0;
    for (int i = 0; i < c.M; ++i)
      for (int j = 0; j < c.N; ++j) {
        double exact = 0, magnitude = 0;
        for (int k = 0; k < c.K; ++k) {
          const double a = nn::round_to_bf16(c.ta ? A[k * lda + i] : A[i * lda + k]);
          const double b = nn::round_to_bf16(c.tb ? B[j * ldb + k] : B[k * ldb + j]);
          exact += a * b;
          magnitude += std::abs(a * b);
        }
        exact += c.beta * C0[i * ldc + j];
        // fp32 accumulation: error ~ K · 2^-24 · Σ|a·b|, far below bf16's own 2^-9.
        worst = std::max(worst, std::abs(C[i * ldc + j] - exact) / (magnitude + 1e-30));
      }
    EXPECT_LT(worst, c.K * 6e-8) << "M " << c.M << " N " << c.N << " K " << c.K;
    for (int i = 0; i < c.M; ++i)  // the padding of C is not written
      for (int j = c.N; j < ldc; ++j) EXPECT_EQ(C[i * ldc + j], C0[i * ldc + j]);
  }
}

TEST(Bf16, AGemmWithASharedBIsBitIdenticalToOneThatRoundsBItself) {
  // The row blocks of a large batch share each layer's weights, rounded once (nn::share_b).
  REQUIRE_BF16();
  Rng rng(6, "bf16_shared");
  for (const bool tb : {false, true}) {
    const int M = 70, N = 48, K = 33, ldb = tb ? K + 5 : N + 3;
    std::vector<float> A(static_cast<std::size_t>(M) * K), B(static_cast<std::size_t>(tb ? N : K) * ldb);
    for (auto& x : A) x = static_cast<float>(rng.normal());
    for (auto& x : B) x = static_cast<float>(rng.normal());
    std::vector<float> own(static_cast<std::size_t>(M) * N), shared(own.size());
    const nn::PrecisionScope scope(nn::Precision::bf16);
    nn::gemm(false, tb, M, N, K, 1.0f, A.data(), K, B.data(), ldb, 0.0f, own.data(), N);
    const nn::SharedB<float> b = nn::share_b(3, tb, K, N, B.data(), ldb);
    // The slot's copy is made once: another GEMM in between, with its own B, does not touch it.
    std::vector<float> other(own.size());
    nn::gemm(false, false, M, N, K, 1.0f, A.data(), K, A.data(), N, 0.0f, other.data(), N);
    nn::gemm(false, M, N, K, 1.0f, A.data(), K, b, 0.0f, shared.data(), N);
    for (std::size_t i = 0; i < own.size(); ++i) ASSERT_EQ(bits(own[i]), bits(shared[i])) << "tb " << tb << " at " << i;
    // A shared B of another shape is refused, not misread.
    EXPECT_THROW(nn::gemm(false, M, N + 1, K, 1.0f, A.data(), K, b, 0.0f, shared.data(), N + 1), Error);
  }
}

// Relative L2 distance of two gradient vectors.
double relative_error(const std::vector<float>& a, const std::vector<float>& b) {
  double diff = 0, norm = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    diff += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
    norm += double(b[i]) * b[i];
  }
  return std::sqrt(diff / norm);
}

// The tolerance the docs state: on halfcheetah's shapes (3 × 256 networks, B = 256, N = 10) a
// bf16 update's gradients are within 3 % (relative L2) of fp32's, its TD and actor losses within
// 1 % and its diversity loss within 3 %.
TEST(Bf16, UpdateGradientsAgreeWithFp32WithinTheStatedTolerance) {
  REQUIRE_BF16();
  for (const double eta : {0.0, 1.0}) {
    algo::SacNConfig c;
    c.obs_dim = 17;
    c.act_dim = 6;
    c.num_critics = 10;
    c.eta = eta;
    c.batch_size = 256;
    c.seed = 4;
    ThreadPool pool(2, nn::init_kernel_thread);
    algo::SacN<float> fp32(c, pool);
    c.precision = nn::Precision::bf16;
    algo::SacN<float> bf16(c, pool);
    const auto batch = testing::random_batch<float>(c, 8);
    const algo::UpdateNoise<float> noise = fp32.draw_noise();
    const algo::Gradients<float> g32 = fp32.compute_gradients(batch.view(), noise);
    const algo::Gradients<float> g16 = bf16.compute_gradients(batch.view(), noise);
    EXPECT_LT(relative_error(g16.critics, g32.critics), 0.03) << "eta " << eta;
    EXPECT_LT(relative_error(g16.actor, g32.actor), 0.03) << "eta " << eta;
    std::printf("eta %g: critic gradient %.4f, actor gradient %.4f relative L2 from fp32\n", eta,
                relative_error(g16.critics, g32.critics), relative_error(g16.actor, g32.actor));
    EXPECT_NEAR(g16.losses.critic_loss, g32.losses.critic_loss, 0.01 * std::abs(g32.losses.critic_loss));
    EXPECT_NEAR(g16.losses.actor_loss, g32.losses.actor_loss, 0.01 * std::abs(g32.losses.actor_loss) + 1e-3);
    if (eta > 0) {
      // The cosines compare action gradients that came through bf16 backward GEMMs.
      EXPECT_NEAR(g16.losses.diversity_loss, g32.losses.diversity_loss, 0.03 * std::abs(g32.losses.diversity_loss));
    }
    // Not the fp32 result: bf16 really ran.
    EXPECT_GT(relative_error(g16.critics, g32.critics), 1e-5);
  }
}

// Same seed, same result in bf16 too, whatever the thread count (resume relies on it).
TEST(Bf16, UpdatesAreBitIdenticalAcrossRunsAndThreadCounts) {
  REQUIRE_BF16();
  auto train = [](int threads) {
    algo::SacNConfig c = testing::small_config(5, 1.0, 32);
    c.critic_hidden = c.actor_hidden = {64, 64};
    c.precision = nn::Precision::bf16;
    ThreadPool pool(threads, nn::init_kernel_thread);
    algo::SacN<float> learner(c, pool);
    for (int k = 0; k < 5; ++k) learner.update(testing::random_batch<float>(c, 20 + k).view());
    std::vector<float> all(learner.critics().params.begin(), learner.critics().params.end());
    all.insert(all.end(), learner.actor().params.begin(), learner.actor().params.end());
    return all;
  };
  const std::vector<float> once = train(2);
  EXPECT_TRUE(once == train(2));
  EXPECT_TRUE(once == train(1));
}

TEST(Bf16, UnknownPrecisionNamesBoth) {
  try {
    nn::parse_precision("fp16");
    FAIL();
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "unknown precision 'fp16'; valid: fp32, bf16");
  }
}

}  // namespace
}  // namespace edac
