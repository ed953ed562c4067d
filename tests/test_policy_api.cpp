// The public C++ policy API: what an application embedding a trained policy relies on.
#include <edac/policy.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "core/rng.h"
#include "nn/actor.h"
#include "policy/actor_file.h"

namespace edac {
namespace {

std::string saved_actor(nn::TanhGaussianActor<float>& actor) {
  Rng rng(3, "init");
  nn::init_actor_official(actor, rng);
  for (auto& p : actor.params) p += float(rng.uniform(-0.2, 0.2));
  const auto path = (std::filesystem::temp_directory_path() / ("edac_policy_api_" + std::to_string(::getpid()) +
                                                               ".safetensors")).string();
  policy::save_actor(path, actor, {{"env", "walker2d"}});
  return path;
}

TEST(PolicyApi, ActsLikeTheActorsDeterministicAction) {
  nn::TanhGaussianActor<float> actor(17, 6, {32, 32});
  const auto path = saved_actor(actor);
  const Policy policy = Policy::load(path);
  EXPECT_EQ(policy.observation_dim(), 17);
  EXPECT_EQ(policy.action_dim(), 6);
  EXPECT_EQ(policy.metadata().at("env"), "walker2d");
  std::vector<float> obs(17);
  for (int i = 0; i < 17; ++i) obs[i] = 0.1f * float(i) - 0.8f;
  const auto a = policy.act(obs);
  // The same action, recomputed from the stored layout by plain loops: tanh(mean head).
  const auto& s = actor.shape;
  std::vector<double> h(obs.begin(), obs.end());
  for (int l = 0; l < s.num_layers(); ++l) {
    std::vector<double> z(s.sizes[l + 1]);
    for (int j = 0; j < s.sizes[l + 1]; ++j) {
      double acc = actor.params[s.bias_offset[l] + j];
      for (int i = 0; i < s.sizes[l]; ++i) acc += h[i] * actor.params[s.weight_offset[l] + i * s.sizes[l + 1] + j];
      z[j] = l < s.num_hidden() ? std::max(acc, 0.0) : acc;
    }
    h = z;
  }
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(a[k], std::tanh(h[k]), 1e-5);
  // Copies act alike and independently.
  Policy copy = policy;
  EXPECT_EQ(copy.act(obs), a);
}

TEST(PolicyApi, BadInputIsAnExceptionWithTheReason) {
  nn::TanhGaussianActor<float> actor(11, 3, {8});
  const auto path = saved_actor(actor);
  const Policy policy = Policy::load(path);
  std::vector<float> short_obs(10, 0.f);
  try {
    policy.act(short_obs);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("observation has 10 values, expected 11"), std::string::npos);
  }
  std::vector<float> nan_obs(11, 0.f);
  nan_obs[4] = std::nanf("");
  EXPECT_THROW(policy.act(nan_obs), std::runtime_error);
  EXPECT_THROW(Policy::load(path + ".missing"), std::runtime_error);
}

}  // namespace
}  // namespace edac
