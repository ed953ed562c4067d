// The public C++ policy API: what an application embedding a trained policy relies on.
#include <edac/env.h>
#include <edac/policy.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <thread>

#include "core/data_file.h"
#include "core/error.h"
#include "core/rng.h"
#include "env/rollout.h"
#include "eval/actor_policy.h"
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

TEST(PolicyApi, OnePolicyServesSeveralThreadsAndAMovedFromOneThrows) {
  nn::TanhGaussianActor<float> actor(17, 6, {64, 64});
  const Policy policy = Policy::load(saved_actor(actor));
  std::vector<std::vector<float>> observations(400, std::vector<float>(17));
  for (std::size_t k = 0; k < observations.size(); ++k)
    for (int i = 0; i < 17; ++i) observations[k][i] = std::sin(0.37f * float(k) + 0.11f * float(i));
  std::vector<std::vector<float>> alone;
  for (const auto& obs : observations) alone.push_back(policy.act(obs));
  // Four threads acting on the one shared policy get the very actions it gives one at a time.
  std::vector<int> wrong(4, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      std::vector<float> action(6);
      for (int round = 0; round < 5; ++round)
        for (std::size_t k = 0; k < observations.size(); ++k) {
          policy.act(observations[k], action);
          wrong[t] += action != alone[k];
        }
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(wrong, std::vector<int>(4, 0));

  Policy moved = Policy::load(saved_actor(actor));
  const Policy taken = std::move(moved);
  EXPECT_EQ(taken.act(observations[0]), alone[0]);
  EXPECT_THROW(moved.act(observations[0]), std::runtime_error);  // NOLINT(bugprone-use-after-move)
  EXPECT_THROW(Policy copy = moved, std::runtime_error);          // NOLINT(bugprone-use-after-move)
  moved = taken;  // assigning makes it whole again
  EXPECT_EQ(moved.act(observations[0]), alone[0]);
}

// run_episode is reset + act + step until done, with the callback after every step.
TEST(PublicEnv, RunEpisodeIsTheStepLoop) {
  nn::TanhGaussianActor<float> actor(11, 3, {16});
  const Policy policy = Policy::load(saved_actor(actor));
  Env env = Env::make("hopper-medium-v2");
  EXPECT_EQ(env.name(), "hopper");
  EXPECT_EQ(env.observation_dim(), 11);
  EXPECT_EQ(env.action_dim(), 3);
  int calls = 0;
  double hook_return = 0;
  const EpisodeResult r = run_episode(env, policy, 5, [&](const EpisodeStep& s) {
    EXPECT_EQ(s.t, ++calls);
    EXPECT_EQ(s.observation.size(), 11u);
    EXPECT_EQ(s.action.size(), 3u);
    hook_return += s.result->reward;
  });
  EXPECT_EQ(r.length, calls);
  EXPECT_DOUBLE_EQ(r.episode_return, hook_return);
  EXPECT_DOUBLE_EQ(r.normalized_score, env.normalized_score(r.episode_return));

  std::vector<double> obs = env.reset(5);
  double manual_return = 0;
  int steps = 0;
  for (;;) {
    const std::vector<float> a = policy.act(std::vector<float>(obs.begin(), obs.end()));
    const EnvStep step = env.step(std::vector<double>(a.begin(), a.end()));
    manual_return += step.reward;
    ++steps;
    if (step.done()) break;
    obs = step.observation;
  }
  EXPECT_EQ(steps, r.length);
  EXPECT_DOUBLE_EQ(manual_return, r.episode_return);

  // With episode_seed, the episodes of `edac eval --seed S`: the engine's evaluation gives the same.
  const env::EvaluationResult eval = eval::evaluate_actor(actor, "hopper", 2, 9, 1);
  for (int j = 0; j < 2; ++j) {
    const EpisodeResult e = run_episode(env, policy, episode_seed(9, j));
    EXPECT_DOUBLE_EQ(e.episode_return, eval.episodes[j].episode_return) << "episode " << j;
    EXPECT_EQ(e.length, eval.episodes[j].length);
  }

  nn::TanhGaussianActor<float> wrong(17, 6, {8});
  EXPECT_THROW(run_episode(env, Policy::load(saved_actor(wrong)), 0), std::runtime_error);
  EXPECT_THROW(Env::make("pendulum"), std::runtime_error);
}

TEST(DataFile, EnvironmentFolderFirstThenTheShippedFiles) {
  const auto dir = std::filesystem::temp_directory_path() / ("edac_data_dir_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir / "policies");
  std::ofstream(dir / "policies" / "x.txt") << "x";
  ::setenv("EDAC_DATA_DIR", dir.c_str(), 1);
  EXPECT_EQ(data_file("policies/x.txt"), (dir / "policies" / "x.txt").string());
  // Not in EDAC_DATA_DIR: the source tree's (this test runs from the build tree).
  EXPECT_TRUE(std::filesystem::exists(data_file("policies/hopper/medium.safetensors")));
  try {
    data_file("policies/none.safetensors");
    FAIL();
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find((dir / "policies/none.safetensors").string()), std::string::npos) << m;
    EXPECT_NE(m.find("share/edac/policies/none.safetensors"), std::string::npos) << m;
  }
  ::unsetenv("EDAC_DATA_DIR");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace edac
