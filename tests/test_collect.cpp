// Weights files, online SAC collection and the dataset recipes.
#include <gtest/gtest.h>
#include <algorithm>
#include <map>
#include "eval/actor_policy.h"
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/data_file.h"
#include "core/error.h"
#include "core/rng.h"
#include "data/d4rl.h"
#include "data/transitions.h"
#include "env/environment.h"
#include "nn/actor.h"
#include "collect/collect.h"
#include "collect/d4rl_policy.h"
#include "policy/actor_file.h"
#include "io/run_lock.h"
#include "io/safetensors.h"
#include "helpers.h"

namespace edac {
namespace {

using testing::error_of;

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("edac_test_collect_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir.parent_path());
  return dir;
}

TEST(Safetensors, RoundTripAndCleanErrorsOnDamage) {
  const auto path = (fresh_dir("st") += ".safetensors").string();
  io::TensorFile f;
  f.metadata["note"] = "hello";
  f.tensors["a"] = {{2, 3}, {1, 2, 3, 4, 5, 6}};
  f.tensors["b.c"] = {{1}, {-7.5f}};
  io::write_safetensors(path, f);
  // Header: 8-byte little-endian length, then JSON, data 8-byte aligned.
  std::ifstream in(path, std::ios::binary);
  unsigned char len[8];
  in.read(reinterpret_cast<char*>(len), 8);
  EXPECT_EQ((8 + len[0]) % 8, 0);
  const auto back = io::read_safetensors(path);
  EXPECT_EQ(back.metadata.at("note"), "hello");
  EXPECT_EQ(back.tensors.at("a").shape, (std::vector<std::int64_t>{2, 3}));
  EXPECT_EQ(back.tensors.at("a").values, f.tensors["a"].values);
  EXPECT_EQ(back.tensors.at("b.c").values[0], -7.5f);

  const auto size = fs::file_size(path);
  fs::resize_file(path, size - 3);
  EXPECT_THROW(io::read_safetensors(path), Error);
  fs::resize_file(path, 5);
  EXPECT_THROW(io::read_safetensors(path), Error);
  std::ofstream(path, std::ios::binary) << std::string("\x10\0\0\0\0\0\0\0{not json at all", 24);
  try {
    io::read_safetensors(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("malformed safetensors header: parse error"), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find("json.exception"), std::string::npos) << e.what();  // the library's tag
  }
}

TEST(PolicyIo, ActorRoundTripsWithNamedTensors) {
  nn::TanhGaussianActor<float> actor(11, 3, {16, 8});
  Rng rng(1, "init");
  nn::init_actor_official(actor, rng);
  for (auto& p : actor.params) p += float(rng.uniform(-0.1, 0.1));
  const auto path = (fresh_dir("actor") += ".safetensors").string();
  policy::save_actor(path, actor, {{"env", "hopper"}});
  std::map<std::string, std::string> meta;
  const auto back = policy::load_actor(path, &meta);
  EXPECT_EQ(back.params, actor.params);
  EXPECT_EQ(meta.at("env"), "hopper");
  EXPECT_EQ(meta.at("hidden"), "16,8");
  const auto file = io::read_safetensors(path);
  EXPECT_EQ(file.tensors.at("actor.hidden.0.weight").shape, (std::vector<std::int64_t>{11, 16}));
  EXPECT_EQ(file.tensors.at("actor.mean.weight").shape, (std::vector<std::int64_t>{8, 3}));
  EXPECT_EQ(file.tensors.at("actor.log_std.bias").shape, (std::vector<std::int64_t>{3}));
  // The mean head's weights are the first A output columns.
  const auto& s = actor.shape;
  EXPECT_EQ(file.tensors.at("actor.mean.weight").values[1 * 3 + 2], actor.params[s.weight_offset[2] + 1 * 6 + 2]);
  EXPECT_EQ(file.tensors.at("actor.log_std.weight").values[1 * 3 + 2], actor.params[s.weight_offset[2] + 1 * 6 + 5]);
  // A wrong shape is named.
  auto broken = file;
  broken.tensors["actor.hidden.1.bias"].shape = {7};
  broken.tensors["actor.hidden.1.bias"].values.resize(7);
  io::write_safetensors(path, broken);
  try {
    policy::load_actor(path);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'actor.hidden.1.bias' has shape (7), expected (8)"), std::string::npos)
        << e.what();
  }
}

collect::CollectTrainOptions tiny_train(const fs::path& dir, int threads) {
  collect::CollectTrainOptions o;
  o.env = "hopper";
  o.steps = 2500;
  o.start_steps = 500;
  o.batch_size = 64;
  o.checkpoint_every = 1000;
  o.eval_episodes = 2;
  o.select_dataset_rows = 3000;
  o.hidden = {32, 32};
  o.threads = threads;
  o.out_dir = dir.string();
  return o;
}

// Targets no checkpoint reaches: medium is the lowest data return, expert the highest.
collect::SelectTargets extreme_targets() {
  collect::SelectTargets t;
  t.medium_return = -1e9;
  t.expert_return = 1e9;
  return t;
}

TEST(CollectTrain, WritesPoliciesAndBufferDeterministicallyWhateverTheThreads) {
  const auto a = fresh_dir("train_a"), b = fresh_dir("train_b");
  const auto ra = collect::collect_train(tiny_train(a, 1), extreme_targets());
  const auto rb = collect::collect_train(tiny_train(b, 2), extreme_targets());
  ASSERT_EQ(ra.checkpoints.size(), 3u);  // 1000, 2000 and the last step
  EXPECT_EQ(ra.checkpoints.back().step, 2500);
  EXPECT_EQ(ra.selection.medium.chosen.step, rb.selection.medium.chosen.step);
  EXPECT_EQ(ra.selection.medium.chosen.mean_return, rb.selection.medium.chosen.mean_return);
  EXPECT_TRUE(fs::exists(a / "medium.safetensors"));
  EXPECT_TRUE(fs::exists(a / "expert.safetensors"));
  EXPECT_TRUE(fs::exists(a / "training_log.jsonl"));
  const auto da = data::read_d4rl((a / "buffer.hdf5").string());
  const auto db = data::read_d4rl((b / "buffer.hdf5").string());
  EXPECT_EQ(da.rows, 2500);
  EXPECT_EQ(da.observations, db.observations);
  EXPECT_EQ(da.actions, db.actions);
  EXPECT_EQ(policy::load_actor((a / "expert.safetensors").string()).params,
            policy::load_actor((b / "expert.safetensors").string()).params);
  EXPECT_NO_THROW(data::validate(da, data::ExpectedDims{11, 3, 6, 6}));
  // Warm-up actions are uniform with log-prob −|A| ln 2; afterwards they come from the policy.
  EXPECT_FLOAT_EQ(da.action_log_probs[10], float(-3 * std::log(2.0)));
  EXPECT_NE(da.action_log_probs[2000], da.action_log_probs[10]);
  // Refuses to overwrite the run directory.
  EXPECT_THROW(collect::collect_train(tiny_train(a, 1)), Error);
  // And a directory name its files could not record, before anything is made.
  auto bad_name = tiny_train(fs::path(::testing::TempDir()) / "bad\xffname", 1);
  try {
    collect::collect_train(bad_name);
    ADD_FAILURE() << "a non-UTF-8 --out was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not UTF-8"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(bad_name.out_dir));
}

TEST(CollectDataset, RandomFollowsD4rlsEpisodeRulesAndReplaysFromQposQvel) {
  const auto dir = fresh_dir("random");
  fs::create_directories(dir);
  collect::CollectDatasetOptions o;
  o.env = "halfcheetah";
  o.kind = "random";
  o.size = 2500;
  o.num_envs = 1;
  o.out = (dir / "one.hdf5").string();
  const auto r = collect::collect_dataset(o);
  EXPECT_EQ(r.rows, 2500);
  EXPECT_EQ(r.episodes, 2);
  const auto d = data::read_d4rl(o.out);
  EXPECT_EQ(d.metadata.at("kind"), "random");
  // HalfCheetah never terminates: timeouts at rows 999 and 1999, then a partial episode.
  for (std::int64_t i = 0; i < d.rows; ++i) {
    EXPECT_EQ(d.terminals[i], 0);
    EXPECT_EQ(d.timeouts[i], (i == 999 || i == 1999) ? 1 : 0) << i;
  }
  const auto episodes = data::split_episodes(d);
  ASSERT_EQ(episodes.size(), 3u);
  EXPECT_TRUE(episodes[2].partial);
  EXPECT_FLOAT_EQ(d.action_log_probs[0], float(-6 * std::log(2.0)));
  // D4RL's consistency check: the observation rebuilt from infos/qpos, infos/qvel matches.
  auto e = env::make_env("halfcheetah");
  for (std::int64_t i : {0, 1, 500, 1000, 2400}) {
    env::State s{std::vector<double>(d.qpos.begin() + i * 9, d.qpos.begin() + (i + 1) * 9),
                 std::vector<double>(d.qvel.begin() + i * 9, d.qvel.begin() + (i + 1) * 9)};
    e->set_state(s);
    const auto obs = e->observation();
    double sq = 0;
    for (int k = 0; k < 17; ++k) sq += (obs[k] - d.observations[i * 17 + k]) * (obs[k] - d.observations[i * 17 + k]);
    EXPECT_LT(sq, 1e-8) << "row " << i;
  }
  // Rewards follow from consecutive x positions within an episode (float32 storage: 1e-3).
  for (std::int64_t i : {3, 700, 1500}) {
    double cost = 0;
    for (int k = 0; k < 6; ++k) cost += d.actions[i * 6 + k] * d.actions[i * 6 + k];
    EXPECT_NEAR(d.rewards[i], (d.qpos[(i + 1) * 9] - d.qpos[i * 9]) / 0.05 - 0.1 * cost, 1e-3) << i;
  }
  // The data does not depend on the number of envs; an existing file is not overwritten.
  o.num_envs = 3;
  o.out = (dir / "three.hdf5").string();
  collect::collect_dataset(o);
  const auto d3 = data::read_d4rl(o.out);
  EXPECT_EQ(d3.observations, d.observations);
  EXPECT_EQ(d3.rewards, d.rewards);
  const auto before = fs::file_size(o.out);
  EXPECT_THROW(collect::collect_dataset(o), Error);
  EXPECT_EQ(fs::file_size(o.out), before);
}

TEST(CollectDataset, PolicyKindsMediumExpertAndReplays) {
  const auto run_dir = fresh_dir("kinds_run");
  const std::int64_t medium_step = collect::collect_train(tiny_train(run_dir, 2), extreme_targets()).selection.medium.chosen.step;
  const auto dir = fresh_dir("kinds");
  fs::create_directories(dir);
  collect::CollectDatasetOptions o;
  o.env = "hopper";
  o.size = 1500;
  o.medium_policy = (run_dir / "medium.safetensors").string();
  o.expert_policy = (run_dir / "expert.safetensors").string();
  o.run_dir = run_dir.string();

  o.kind = "medium";
  o.out = (dir / "medium.hdf5").string();
  collect::collect_dataset(o);
  const auto medium = data::read_d4rl(o.out);
  EXPECT_EQ(medium.rows, 1500);
  EXPECT_EQ(medium.metadata.at("policy_file"), "medium.safetensors");
  EXPECT_NO_THROW(data::validate(medium, data::ExpectedDims{11, 3, 6, 6}));
  // The behaviour policy is in the file as D4RL holds its own: rlkit's layer names, (out, in)
  // weights. Run as rlkit runs it, tanh(last_fc(relu(fc1(relu(fc0(s)))))), it acts as the actor file.
  {
    const auto& m = medium.metadata_arrays;
    ASSERT_EQ(m.at("policy/fc0/weight").shape, (std::vector<std::uint64_t>{32, 11}));
    ASSERT_EQ(m.at("policy/fc1/weight").shape, (std::vector<std::uint64_t>{32, 32}));
    ASSERT_EQ(m.at("policy/last_fc/weight").shape, (std::vector<std::uint64_t>{3, 32}));
    ASSERT_EQ(m.at("policy/last_fc_log_std/bias").shape, (std::vector<std::uint64_t>{3}));
    EXPECT_EQ(medium.metadata.at("policy/nonlinearity"), "relu");
    EXPECT_EQ(medium.metadata.at("policy/output_distribution"), "tanh_gaussian");
    EXPECT_EQ(medium.metadata.at("policy/log_std_min"), "-5");
    std::map<std::string, std::string> actor_meta;
    const auto actor = policy::load_actor((run_dir / "medium.safetensors").string(), &actor_meta);
    EXPECT_EQ(medium.metadata.at("iteration"), std::to_string(std::stoll(actor_meta.at("steps")) / 1000));
    auto layer = [&](const std::string& name, const std::vector<double>& x, bool relu) {
      const auto& w = m.at("policy/" + name + "/weight");
      const auto& b = m.at("policy/" + name + "/bias");
      std::vector<double> y(w.shape[0]);
      for (std::size_t j = 0; j < w.shape[0]; ++j) {
        double sum = b.values[j];
        for (std::size_t i = 0; i < w.shape[1]; ++i) sum += w.values[j * w.shape[1] + i] * x[i];
        y[j] = relu ? std::max(sum, 0.0) : sum;
      }
      return y;
    };
    nn::ActorWorkspace<float> ws(actor, 1);
    for (std::int64_t row = 0; row < 20; ++row) {
      const float* obs = medium.observations.data() + row * 11;
      const auto mean = layer("last_fc", layer("fc1", layer("fc0", std::vector<double>(obs, obs + 11), true), true), false);
      float action[3];
      nn::actor_deterministic(actor, 1, obs, ws, action);
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(std::tanh(mean[k]), action[k], 1e-5) << "row " << row << ", action " << k;
    }
    // Read back from the file (edac dataset policy), it is the actor, bit for bit.
    const collect::DatasetPolicy back = collect::policy_of_dataset(medium);
    EXPECT_EQ(back.actor.params, actor.params);
    EXPECT_EQ(back.actor.shape.sizes, actor.shape.sizes);
    EXPECT_EQ(back.metadata.at("env"), "hopper");
    EXPECT_EQ(back.metadata.at("d4rl_iteration"), medium.metadata.at("iteration"));
    EXPECT_EQ(back.log_std_min, -5.0);
    EXPECT_EQ(back.checked_rows, 1500);
    // A file that names no bounds has rlkit's; the states where edac's clamp changes the policy
    // are those whose raw log σ is outside [−5, 2].
    auto rlkit_bounds = medium;
    rlkit_bounds.metadata.erase("policy/log_std_min");
    const collect::DatasetPolicy rlkit = collect::policy_of_dataset(rlkit_bounds);
    EXPECT_EQ(rlkit.log_std_min, -20.0);
    std::int64_t outside = 0;
    for (std::int64_t row = 0; row < 1500; ++row) {
      const float* obs = medium.observations.data() + row * 11;
      const auto log_std =
          layer("last_fc_log_std", layer("fc1", layer("fc0", std::vector<double>(obs, obs + 11), true), true), false);
      outside += std::any_of(log_std.begin(), log_std.end(), [](double v) { return v < -5; });  // both clamp at 2
    }
    EXPECT_EQ(rlkit.rows_outside_bounds, outside);
    // What is not a policy edac runs is refused, naming the file and the key.
    auto other = medium;
    other.metadata["policy/nonlinearity"] = "tanh";
    EXPECT_NE(error_of([&] { collect::policy_of_dataset(other); })
                  .find("metadata/policy/nonlinearity is 'tanh'; edac's actors are relu"),
              std::string::npos);
    auto narrow = medium;
    narrow.metadata_arrays["policy/fc1/bias"].shape = {31};
    narrow.metadata_arrays["policy/fc1/bias"].values.pop_back();
    EXPECT_NE(error_of([&] { collect::policy_of_dataset(narrow); })
                  .find("metadata/policy/fc1/bias has shape (31); its weight's 32 rows need (32)"),
              std::string::npos);
    auto gap = medium;
    gap.metadata_arrays["policy/fc3/weight"] = gap.metadata_arrays["policy/fc1/weight"];
    EXPECT_NE(error_of([&] { collect::policy_of_dataset(gap); })
                  .find("metadata/policy/fc3/weight follows no metadata/policy/fc2/weight"),
              std::string::npos);
    auto wrong_input = medium;
    wrong_input.obs_dim = 12;
    EXPECT_NE(error_of([&] { collect::policy_of_dataset(wrong_input); })
                  .find("metadata/policy/fc0/weight has shape (32, 11); its 32 rows and the file's observations (12) "
                        "as inputs need (32, 12)"),
              std::string::npos);
    auto short_values = medium;
    short_values.metadata_arrays["policy/last_fc/bias"].values.pop_back();
    EXPECT_NE(error_of([&] { collect::policy_of_dataset(short_values); })
                  .find("metadata/policy/last_fc/bias holds 2 values, not its shape's 3"),
              std::string::npos);
    auto headless = medium;
    headless.metadata_arrays.erase("policy/last_fc_log_std/weight");
    EXPECT_NE(error_of([&] { collect::policy_of_dataset(headless); })
                  .find("metadata/policy/last_fc_log_std/weight is missing"),
              std::string::npos);
    auto broken = medium;
    broken.metadata_arrays["policy/fc0/weight"].values[5] = std::nan("");
    EXPECT_NE(error_of([&] { collect::policy_of_dataset(broken); })
                  .find(o.out + ": metadata/policy/fc0/weight has a non-finite value at index 5"),
              std::string::npos);
  }
  // Hopper terminates: terminal rows are unhealthy states, and never also timeouts.
  std::int64_t terminals = 0;
  for (std::int64_t i = 0; i < medium.rows; ++i) {
    terminals += medium.terminals[i];
    EXPECT_FALSE(medium.terminals[i] && medium.timeouts[i]);
  }
  EXPECT_GT(terminals, 0);

  o.kind = "medium-expert";
  o.out = (dir / "me.hdf5").string();
  collect::collect_dataset(o);
  const auto me = data::read_d4rl(o.out);
  EXPECT_LE(me.rows, 3000);
  EXPECT_GT(me.rows, 1500);
  EXPECT_NE(error_of([&] { collect::policy_of_dataset(me); }).find("has no behaviour policy"), std::string::npos);

  o.kind = "full-replay";
  o.out = (dir / "full.hdf5").string();
  EXPECT_EQ(collect::collect_dataset(o).rows, 2500);
  o.kind = "medium-replay";
  o.out = (dir / "mr.hdf5").string();
  EXPECT_EQ(collect::collect_dataset(o).rows, medium_step);  // the buffer until the medium checkpoint

  // A replay capacity below the steps: full-replay is the buffer at the end (its newest rows),
  // medium-replay the buffer at the medium checkpoint, and updates only saw the newest rows
  // (so the policies differ once the buffer is full).
  const auto capped_dir = fresh_dir("kinds_capped");
  auto capped_options = tiny_train(capped_dir, 2);
  capped_options.buffer_size = 800;
  const std::int64_t capped_medium_step = collect::collect_train(capped_options, extreme_targets()).selection.medium.chosen.step;
  EXPECT_NE(policy::load_actor((capped_dir / "policies/step_000002500.safetensors").string()).params,
            policy::load_actor((run_dir / "policies/step_000002500.safetensors").string()).params);
  const auto capped_buffer = data::read_d4rl((capped_dir / "buffer.hdf5").string());
  const auto uncapped_buffer = data::read_d4rl((run_dir / "buffer.hdf5").string());
  ASSERT_EQ(capped_buffer.rows, 2500);
  // Until the buffer is full the capped run trains exactly as the uncapped one: the same
  // actions up to step 801 (row 800, chosen after the update at step 800).
  const std::size_t full_rows = 801 * 3;
  EXPECT_TRUE(std::equal(capped_buffer.actions.begin(), capped_buffer.actions.begin() + full_rows,
                         uncapped_buffer.actions.begin()));
  EXPECT_FALSE(std::equal(capped_buffer.actions.begin() + full_rows, capped_buffer.actions.end(),
                          uncapped_buffer.actions.begin() + full_rows));
  o.run_dir = capped_dir.string();
  o.kind = "full-replay";
  o.out = (dir / "full_capped.hdf5").string();
  EXPECT_EQ(collect::collect_dataset(o).rows, 800);
  const auto full_capped = data::read_d4rl(o.out);
  EXPECT_EQ(full_capped.rewards.front(), capped_buffer.rewards[1700]);
  EXPECT_EQ(full_capped.rewards.back(), capped_buffer.rewards[2499]);
  o.kind = "medium-replay";
  o.out = (dir / "mr_capped.hdf5").string();
  EXPECT_EQ(collect::collect_dataset(o).rows, std::min<std::int64_t>(800, capped_medium_step));
  EXPECT_EQ(data::read_d4rl(o.out).rewards.back(), capped_buffer.rewards[static_cast<std::size_t>(capped_medium_step - 1)]);
  o.run_dir = run_dir.string();

  // A replay file is its run's: the run's seed in its metadata, and no other env's data.
  o.kind = "full-replay";
  o.seed = 7;
  o.out = (dir / "full_seed.hdf5").string();
  collect::collect_dataset(o);
  EXPECT_EQ(data::read_d4rl(o.out).metadata.at("seed"), "0");  // tiny_train's seed, not 7
  o.seed = 0;
  o.env = "walker2d";
  o.out = (dir / "full_walker.hdf5").string();
  EXPECT_NE(error_of([&] { collect::collect_dataset(o); }).find("a hopper run (its collect.json), not walker2d"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(o.out));
  // A behaviour policy drives the robot its metadata names, even where another has its sizes.
  o.kind = "medium";
  o.medium_policy = data_file("policies/halfcheetah/medium.safetensors");
  EXPECT_NE(error_of([&] { collect::collect_dataset(o); }).find("was trained on halfcheetah (its metadata), not walker2d"),
            std::string::npos);
  o.env = "hopper";
  o.medium_policy = (run_dir / "medium.safetensors").string();
  // A collect.json whose medium step lies past its buffer (files of two runs) is refused, not read past the end.
  {
    nlohmann::json summary;
    std::ifstream(run_dir / "collect.json") >> summary;
    summary["medium_step"] = 99999;
    std::ofstream(run_dir / "collect.json") << summary.dump();
  }
  o.kind = "medium-replay";
  o.out = (dir / "mr_past.hdf5").string();
  EXPECT_NE(error_of([&] { collect::collect_dataset(o); }).find("medium_step 99999 is past the 2500 rows of buffer.hdf5"),
            std::string::npos);

  // Without a policy file, the shipped expert is used (found from any working directory).
  o.kind = "expert";
  o.expert_policy.clear();
  o.out = (dir / "x.hdf5").string();
  collect::collect_dataset(o);
  EXPECT_EQ(data::read_d4rl(o.out).metadata.at("policy_file"), "expert.safetensors");
  o.kind = "superb";
  EXPECT_THROW(collect::collect_dataset(o), Error);
}

TEST(CollectTrain, OverwriteLeavesNothingOfTheOldRun) {
  const auto dir = fresh_dir("overwrite");
  collect::collect_train(tiny_train(dir, 2), extreme_targets());
  ASSERT_TRUE(fs::exists(dir / "policies/step_000002500.safetensors"));
  auto shorter = tiny_train(dir, 2);
  shorter.steps = 1000;
  shorter.overwrite = true;
  const auto r = collect::collect_train(shorter, extreme_targets());
  std::vector<std::string> policies;
  for (const auto& entry : fs::directory_iterator(dir / "policies")) policies.push_back(entry.path().filename().string());
  EXPECT_EQ(policies, std::vector<std::string>{"step_000001000.safetensors"});
  EXPECT_LE(r.selection.medium.chosen.step, 1000);
  EXPECT_EQ(data::read_d4rl((dir / "buffer.hdf5").string()).rows, 1000);
}

// A collect run whose directory is removed and made anew under it (by hand, or by another job's
// cleanup) stops at its next write and leaves nothing in the new directory.
TEST(CollectTrain, StopsWhenItsDirectoryIsReplaced) {
  // Replaced after the first checkpoint (the next write is a checkpoint) and after the last
  // (the next is the buffer).
  for (const std::int64_t replaced_at : {1000, 2500}) {
    const auto dir = fresh_dir("replaced");
    const std::string error = error_of([&] {
      collect::collect_train(tiny_train(dir, 1), extreme_targets(), [&](const collect::CheckpointRecord& rec) {
        if (rec.step != replaced_at) return;
        fs::remove_all(dir);
        fs::create_directories(dir);
      });
    });
    EXPECT_NE(error.find(dir.string() + " was removed, moved or replaced while this run worked in it"), std::string::npos)
        << "replaced at " << replaced_at << ": " << error;
    EXPECT_TRUE(fs::is_empty(dir)) << replaced_at;
  }
}

TEST(SelectPolicies, ChoosesByTheReturnOfTheDataEachCheckpointMakes) {
  const auto dir = fresh_dir("select");
  collect::collect_train(tiny_train(dir, 2), extreme_targets());
  collect::SelectOptions o;
  o.run_dir = dir.string();
  o.episodes = 3;
  o.dataset_rows = 3000;
  o.finalists = 3;  // every checkpoint: the choice is then the arg-min over all of them
  o.threads = 2;
  o.targets = extreme_targets();
  const collect::Selection s = collect::select_policies(o);
  ASSERT_EQ(s.checkpoints.size(), 3u);
  // A finalist's data return is that of the dataset `collect dataset` makes from it (3000
  // rows, seed 0): make each one and read its mean return.
  std::vector<double> final_returns;
  for (const auto& c : s.checkpoints) {
    collect::CollectDatasetOptions d;
    d.env = "hopper";
    d.kind = "medium";
    d.medium_policy = c.file;
    d.size = 3000;
    d.out = (dir / ("data-" + std::to_string(c.step) + ".hdf5")).string();
    final_returns.push_back(collect::collect_dataset(d).mean_return);
  }
  const auto lowest = std::min_element(final_returns.begin(), final_returns.end()) - final_returns.begin();
  const auto highest = std::max_element(final_returns.begin(), final_returns.end()) - final_returns.begin();
  EXPECT_EQ(s.medium.chosen.step, s.checkpoints[static_cast<std::size_t>(lowest)].step);
  EXPECT_EQ(s.expert.chosen.step, s.checkpoints[static_cast<std::size_t>(highest)].step);
  // (The file holds rewards as float32, the estimate sums them in double.)
  EXPECT_NEAR(s.expert.chosen.mean_return, final_returns[static_cast<std::size_t>(highest)],
              1e-5 * std::abs(final_returns[static_cast<std::size_t>(highest)]));
  EXPECT_FALSE(s.medium.within_tolerance);
  // A target at a checkpoint's own final data return is met within tolerance.
  o.targets.expert_return = final_returns[1];
  o.targets.medium_return = final_returns[1];
  const collect::Selection met = collect::select_policies(o);
  EXPECT_EQ(met.expert.chosen.step, s.checkpoints[1].step);
  EXPECT_TRUE(met.expert.within_tolerance);
  // Of the medium candidates within ±2 points, the one whose step is nearest D4RL's
  // hopper-medium-replay rows (402 000): here the latest such checkpoint.
  const double points = (3234.3 + 20.272305) / 100.0;
  std::int64_t latest_within = 0;
  for (std::size_t i = 0; i < final_returns.size(); ++i)
    if (std::abs(final_returns[i] - final_returns[1]) <= 2.0 * points) latest_within = s.checkpoints[i].step;
  EXPECT_EQ(met.medium.chosen.step, latest_within);
  EXPECT_TRUE(met.medium.within_tolerance);
  // The files say what was chosen, and medium-replay follows the medium step.
  std::map<std::string, std::string> meta;
  policy::load_actor((dir / "medium.safetensors").string(), &meta);
  EXPECT_EQ(meta.at("selected_as"), "medium");
  EXPECT_EQ(meta.at("steps"), std::to_string(met.medium.chosen.step));
  std::ifstream summary(dir / "collect.json");
  EXPECT_EQ(nlohmann::json::parse(summary).at("medium_step").get<std::int64_t>(), met.medium.chosen.step);
  EXPECT_TRUE(fs::exists(dir / "selection.json"));
  // The same choice on one thread.
  o.threads = 1;
  EXPECT_EQ(collect::select_policies(o).medium.chosen.mean_return, met.medium.chosen.mean_return);
  // Not beside another process on the run (a collect train resuming it, another select): the
  // choice it wrote stays as it is.
  const auto text_of = [](const fs::path& path) {
    std::ifstream in(path);
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
  };
  const std::string chosen = text_of(dir / "selection.json");
  {
    const io::RunDirectoryLock other(dir.string());
    EXPECT_NE(error_of([&] { collect::select_policies(o); }).find(" is in use by another edac process"), std::string::npos);
    // Also while a resume has removed collect.json: the run is named as busy, not as unfinished.
    fs::rename(dir / "collect.json", dir / "collect.json.aside");
    EXPECT_NE(error_of([&] { collect::select_policies(o); }).find(" is in use by another edac process"), std::string::npos);
    fs::rename(dir / "collect.json.aside", dir / "collect.json");
  }
  EXPECT_EQ(text_of(dir / "selection.json"), chosen);
}

}  // namespace
}  // namespace edac
