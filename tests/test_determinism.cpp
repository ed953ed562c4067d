// Same seed (and binary): bit-identical weights after k updates, whatever the thread count.
#include <gtest/gtest.h>

#include <cstring>

#include "core/thread_pool.h"
#include "helpers.h"
#include "nn/gemm.h"

namespace edac {
namespace {

struct Snapshot {
  std::vector<float> actor, critics, targets, actor_m, critic_v;
  float log_alpha;
  bool operator==(const Snapshot& o) const {
    auto same = [](const std::vector<float>& a, const std::vector<float>& b) {
      return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
    };
    return same(actor, o.actor) && same(critics, o.critics) && same(targets, o.targets) && same(actor_m, o.actor_m) &&
           same(critic_v, o.critic_v) && std::memcmp(&log_alpha, &o.log_alpha, sizeof(float)) == 0;
  }
};

Snapshot train(const algo::SacNConfig& c, int threads, int updates) {
  ThreadPool pool(threads, nn::init_kernel_thread);
  algo::SacN<float> learner(c, pool);
  for (int k = 0; k < updates; ++k) {
    const auto batch = testing::random_batch<float>(c, 1000 + k);
    learner.update(batch.view());
  }
  auto copy = [](const auto& v) { return std::vector<float>(v.begin(), v.end()); };
  return {copy(learner.actor().params),   copy(learner.critics().params),   copy(learner.target_critics().params),
          copy(learner.actor_optimizer().m), copy(learner.critic_optimizer().v), learner.log_alpha()};
}

algo::SacNConfig bench_like_config(double eta) {
  auto c = testing::small_config(6, eta, 64);
  c.critic_hidden = {64, 64, 64};
  c.actor_hidden = {64, 64, 64};
  return c;
}

TEST(Determinism, SameSeedSameThreadsBitIdentical) {
  const auto c = bench_like_config(1.0);
  EXPECT_TRUE(train(c, 2, 15) == train(c, 2, 15));
}

TEST(Determinism, ThreadCountDoesNotChangeResults) {
  for (double eta : {0.0, 1.0}) {
    const auto c = bench_like_config(eta);
    EXPECT_TRUE(train(c, 1, 12) == train(c, 2, 12)) << "eta " << eta;
    EXPECT_TRUE(train(c, 1, 12) == train(c, 3, 12)) << "eta " << eta;
  }
}

TEST(Determinism, CorlOrderIsDeterministicToo) {
  auto c = bench_like_config(1.0);
  c.order = algo::UpdateOrder::corl;
  EXPECT_TRUE(train(c, 1, 10) == train(c, 2, 10));
}

TEST(Determinism, DifferentSeedsDiffer) {
  auto c = bench_like_config(1.0);
  auto d = c;
  d.seed = c.seed + 1;
  EXPECT_FALSE(train(c, 2, 3) == train(d, 2, 3));
}

TEST(Determinism, UpdateOrdersDiffer) {
  // The corl order uses the updated actor and α for the critic loss: a different algorithm.
  auto c = bench_like_config(1.0);
  auto d = c;
  d.order = algo::UpdateOrder::corl;
  EXPECT_FALSE(train(c, 1, 3) == train(d, 1, 3));
}

}  // namespace
}  // namespace edac
