// Bad input gets a clear error naming the problem, never silent NaN.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/thread_pool.h"
#include "helpers.h"
#include "nn/gemm.h"

namespace edac {
namespace {

using testing::error_of;

TEST(BadInput, InvalidConfigsNameTheField) {
  ThreadPool pool(1, nn::init_kernel_thread);
  auto expect = [&](algo::SacNConfig c, const std::string& needle) {
    const std::string msg = error_of([&] { algo::SacN<float> l(c, pool); });
    EXPECT_NE(msg.find(needle), std::string::npos) << "expected '" << needle << "' in: " << msg;
  };
  auto c = testing::small_config();
  auto bad = c;
  bad.num_critics = 0;
  expect(bad, "num_critics");
  bad = c;
  bad.batch_size = 0;
  expect(bad, "batch_size");
  bad = c;
  bad.num_critics = 1;
  bad.eta = 1.0;
  expect(bad, "num_critics ≥ 2");
  bad = c;
  bad.eta = -1;
  expect(bad, "eta");
  bad = c;
  bad.critic_learning_rate = 0;
  expect(bad, "critic_learning_rate");
  bad = c;
  bad.gamma = 1.5;
  expect(bad, "gamma");
  bad = c;
  bad.reduction = "max";
  expect(bad, "unknown reduction 'max'");
  bad = c;
  bad.temperature = algo::TemperatureMode::learned_with_floor;
  bad.alpha_min = 0;
  expect(bad, "alpha_min");
}

TEST(BadInput, BatchShapeMismatchNamesTheField) {
  ThreadPool pool(1, nn::init_kernel_thread);
  const auto c = testing::small_config();
  algo::SacN<float> learner(c, pool);
  auto batch = testing::random_batch<float>(c, 1);
  batch.rew.pop_back();
  const std::string msg = error_of([&] { learner.update(batch.view()); });
  EXPECT_NE(msg.find("batch rewards has 4 values, expected 5"), std::string::npos) << msg;
  batch = testing::random_batch<float>(c, 1);
  batch.obs.push_back(0);
  EXPECT_NE(error_of([&] { learner.update(batch.view()); }).find("observations"), std::string::npos);
  EXPECT_EQ(learner.step(), 0);
}

TEST(BadInput, NonFiniteBatchValuesNameFieldAndRow) {
  ThreadPool pool(1, nn::init_kernel_thread);
  const auto c = testing::small_config();
  algo::SacN<float> learner(c, pool);
  auto batch = testing::random_batch<float>(c, 1);
  batch.rew[2] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_NE(error_of([&] { learner.update(batch.view()); }).find("non-finite value in batch rewards at row 2"),
            std::string::npos);
  batch = testing::random_batch<float>(c, 1);
  batch.next[3 * 3 + 1] = std::numeric_limits<float>::infinity();
  EXPECT_NE(error_of([&] { learner.update(batch.view()); }).find("next_observations at row 3, column 1"),
            std::string::npos);
  batch = testing::random_batch<float>(c, 1);
  batch.term[0] = 0.5f;
  EXPECT_NE(error_of([&] { learner.update(batch.view()); }).find("terminals must be 0 or 1"), std::string::npos);
}

TEST(BadInput, NonFiniteLossStopsWithStepAndQuantityAndLeavesParametersUntouched) {
  ThreadPool pool(2, nn::init_kernel_thread);
  const auto c = testing::small_config(3, 1.0);
  algo::SacN<float> learner(c, pool);
  const auto batch = testing::random_batch<float>(c, 1);
  learner.update(batch.view());
  learner.update(batch.view());
  // A critic whose output layer overflows: Q = ±inf, so the TD loss is not finite.
  const auto& s = learner.critics().shape;
  learner.critics().params[s.weight_offset[s.num_layers() - 1]] = 3e38f;
  learner.critics().params[s.weight_offset[s.num_layers() - 1] + 1] = 3e38f;
  const auto before_actor = learner.actor().params;
  const auto before_critics = learner.critics().params;
  const auto before_targets = learner.target_critics().params;
  try {
    learner.update(batch.view());
    FAIL() << "no error";
  } catch (const NonFiniteError& e) {
    EXPECT_EQ(e.step(), 3);
    EXPECT_FALSE(e.quantity().empty());
    EXPECT_NE(std::string(e.what()).find("at update 3"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(before_actor == learner.actor().params);
  EXPECT_TRUE(before_critics == learner.critics().params);
  EXPECT_TRUE(before_targets == learner.target_critics().params);
  EXPECT_EQ(learner.step(), 2);
}

}  // namespace
}  // namespace edac
