// The learner and env registries: a learner added in one place trains through `edac train`'s
// own code paths (config, validation, memory check, loop, metrics, checkpoints, resume), and
// unknown names are errors that list what is registered.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "algo/registry.h"
#include "collect/collect.h"
#include "core/error.h"
#include "env/environment.h"
#include "helpers.h"
#include "nn/actor.h"
#include "train/config.h"
#include "train/train.h"

namespace edac {
namespace {
namespace fs = std::filesystem;

// A toy learner: its actor never changes; each update records the batch's mean reward and
// counts. Enough to show every piece of the run loop works with a learner it was not written for.
class ToyLearner final : public algo::Learner {
 public:
  ToyLearner(int obs_dim, int act_dim, int hidden) : actor_(obs_dim, act_dim, {hidden}) {}
  algo::UpdateMetrics update(const algo::Batch<float>& batch) override {
    double sum = 0;
    for (float r : batch.rewards) sum += r;
    ++step_;
    return {{"batch_reward_mean", sum / static_cast<double>(batch.rewards.size())}};
  }
  const nn::TanhGaussianActor<float>& actor() const override { return actor_; }
  long long step() const override { return step_; }
  void visit_state(algo::StateVisitor& visitor) override {
    visitor.tensor("actor", actor_.params);
    visitor.counter("step", step_);
  }

 private:
  nn::TanhGaussianActor<float> actor_;
  long long step_ = 0;
};

algo::LearnerEntry toy_entry() {
  algo::LearnerEntry e;
  e.name = "toy";
  e.summary = "a test learner";
  e.keys = {"batch_size", "hidden_dim"};
  e.validate = [](const algo::LearnerSettings& s) -> std::optional<algo::SettingProblem> {
    if (s.hidden_dim > 64) return algo::SettingProblem{"hidden_dim", "must be at most 64 for the toy learner"};
    return std::nullopt;
  };
  e.make = [](const algo::LearnerSettings& s, const algo::LearnerContext& c, ThreadPool&) -> std::unique_ptr<algo::Learner> {
    return std::make_unique<ToyLearner>(c.obs_dim, c.act_dim, s.hidden_dim);
  };
  e.estimated_bytes = [](const algo::LearnerSettings&, const algo::LearnerContext&) { return 1e6; };
  return e;
}

std::vector<nlohmann::json> read_rows(const fs::path& path) {
  std::vector<nlohmann::json> rows;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) rows.push_back(nlohmann::json::parse(line));
  return rows;
}

TEST(LearnerRegistry, AToyLearnerRegisteredInOnePlaceTrainsAndResumesThroughEdacTrain) {
  if (algo::learner_names().back() != "toy") algo::register_learner(toy_entry());
  EXPECT_THROW(algo::register_learner(toy_entry()), Error);  // a name is registered once

  const fs::path dir = fs::temp_directory_path() / ("edac_registry_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  collect::CollectDatasetOptions data;
  data.env = "hopper";
  data.kind = "random";
  data.size = 600;
  data.out = (dir / "random.hdf5").string();
  data.num_envs = 1;
  collect::collect_dataset(data);

  train::TrainConfig c;
  c.algorithm = "toy";
  c.env_name = "hopper-random-v2";
  c.dataset = data.out;
  c.batch_size = 16;
  c.hidden_dim = 8;
  c.num_epochs = 2;
  c.num_updates_on_epoch = 10;
  c.eval_every = 1;
  c.eval_episodes = 1;
  c.threads = 1;
  c.progress = "none";
  c.run_dir = (dir / "run").string();

  // The learner's own check runs where every config is validated.
  train::TrainConfig too_wide = c;
  too_wide.hidden_dim = 65;
  try {
    train::validate(too_wide);
    ADD_FAILURE() << "hidden_dim 65 was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "config: hidden_dim = 65 (the default) must be at most 64 for the toy learner");
  }

  const train::TrainResult first = train::train(c, false, {});
  EXPECT_EQ(first.status, train::RunState::finished);
  EXPECT_EQ(first.updates, 20);
  std::vector<nlohmann::json> rows = read_rows(dir / "run" / "metrics.jsonl");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_TRUE(rows[0].contains("batch_reward_mean"));
  EXPECT_TRUE(rows[1].contains("normalized_score"));
  // Random hopper steps earn about 1 (alive bonus) minus small costs.
  EXPECT_GT(rows[0]["batch_reward_mean"].get<double>(), -1.0);
  EXPECT_LT(rows[0]["batch_reward_mean"].get<double>(), 3.0);

  // Extended by one epoch from its checkpoint, with the toy learner's own state.
  const train::TrainResult extended = train::resume(c.run_dir, {{"num_epochs", "3"}}, {});
  EXPECT_EQ(extended.status, train::RunState::finished);
  EXPECT_EQ(extended.updates, 30);
  rows = read_rows(dir / "run" / "metrics.jsonl");
  EXPECT_EQ(rows.size(), 3u);

  // A run whose directory is removed and made anew under it (by hand, or by another job's
  // cleanup) stops at its next write and leaves nothing in the new directory.
  train::TrainConfig replaced = c;
  replaced.run_dir = (dir / "replaced").string();
  train::TrainHooks hooks;
  hooks.epoch_done = [&](const std::string&) {
    fs::remove_all(replaced.run_dir);
    fs::create_directories(replaced.run_dir);
  };
  const std::string error = testing::error_of([&] { train::train(replaced, false, hooks); });
  EXPECT_NE(error.find(replaced.run_dir + " was removed, moved or replaced while this run worked in it"), std::string::npos)
      << error;
  EXPECT_TRUE(fs::is_empty(replaced.run_dir));
  fs::remove_all(dir);
}

TEST(LearnerRegistry, AnUnknownLearnerIsAnErrorListingTheRegisteredOnes) {
  try {
    algo::find_learner("sacn");
    ADD_FAILURE() << "an unknown learner was found";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("unknown algorithm 'sacn'; did you mean 'sac-n'?"), std::string::npos) << what;
    EXPECT_NE(what.find("edac, sac-n, cql, bc"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace edac
