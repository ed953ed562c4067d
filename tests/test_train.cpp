// The training side below the command line: configs (YAML, CORL keys, overrides, presets,
// errors), the run-directory lock, the BC and CQL learners, observation-normalisation folding, orthogonal init and
// the TensorBoard record checksum.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>

#include "algo/bc.h"
#include "algo/cql.h"
#include "core/error.h"
#include "core/memory_limit.h"
#include "core/thread_pool.h"
#include "helpers.h"
#include "nn/actor.h"
#include "nn/critic_ensemble.h"
#include "nn/gemm.h"
#include "io/run_lock.h"
#include "io/tensorboard.h"
#include "data/d4rl.h"
#include "env/environment.h"
#include "train/config.h"
#include "train/dataset.h"
#include "train/resolve.h"

namespace edac {
namespace {

using train::TrainConfig;

using testing::error_of;

TrainConfig from_yaml(const std::string& text, std::vector<std::string>* notes_out = nullptr) {
  TrainConfig c;
  std::vector<std::string> notes;
  train::apply_yaml(c, text, "cfg.yaml", notes);
  if (notes_out) *notes_out = notes;
  return c;
}

TEST(TrainConfig, CorlEdacConfigRunsUnchangedWithNotesForLoggingKeys) {
  // The shape of CORL's configs/offline/edac/hopper/medium_v2.yaml.
  std::vector<std::string> notes;
  const TrainConfig c = from_yaml(R"(actor_learning_rate: 0.0003
alpha_learning_rate: 0.0003
batch_size: 256
buffer_size: 1000000
checkpoints_path: null
critic_learning_rate: 0.0003
deterministic_torch: false
device: cuda
env_name: hopper-medium-v2
eta: 1.0
eval_episodes: 10
eval_every: 5
eval_seed: 42
gamma: 0.99
group: edac-hopper-medium-v2-multiseed-v0
hidden_dim: 256
log_every: 100
max_action: 1.0
name: EDAC
normalize_reward: false
num_critics: 50
num_epochs: 3000
num_updates_on_epoch: 1000
project: CORL
tau: 0.005
train_seed: 10
)",
                                  &notes);
  EXPECT_EQ(c.num_critics, 50);
  EXPECT_EQ(c.eta, 1.0);
  EXPECT_EQ(c.env_name, "hopper-medium-v2");
  EXPECT_EQ(c.num_epochs, 3000);
  EXPECT_EQ(c.buffer_size, 1000000);
  EXPECT_NO_THROW(train::validate(c));
  std::string all;
  for (const auto& n : notes) all += n + "\n";
  for (const char* key : {"project", "group", "name", "device", "checkpoints_path", "deterministic_torch", "log_every"})
    EXPECT_NE(all.find(std::string("'") + key + "'"), std::string::npos) << key << " should get a note";
}

TEST(TrainConfig, CorlCqlKeysMapToOurs) {
  // CORL's cql.py names: steps instead of epochs, CQL-specific spellings.
  const TrainConfig c = from_yaml(R"(env: hopper-medium-v2
seed: 3
discount: 0.98
soft_target_update_rate: 0.01
policy_lr: 3.0e-05
qf_lr: 0.0003
max_timesteps: 1000000
eval_freq: 5000
n_episodes: 7
use_automatic_entropy_tuning: true
alpha_multiplier: 1.0
target_update_period: 1
cql_lagrange: false
cql_target_action_gap: -1.0
cql_max_target_backup: false
cql_clip_diff_min: -.inf
cql_clip_diff_max: .inf
bc_steps: 0
policy_log_std_multiplier: 1.0
orthogonal_init: true
normalize: true
normalize_reward: true
q_n_hidden_layers: 3
reward_scale: 1.0
reward_bias: 0.0
load_model: ""
)");
  EXPECT_EQ(c.env_name, "hopper-medium-v2");
  EXPECT_EQ(c.train_seed, 3);
  EXPECT_EQ(c.gamma, 0.98);
  EXPECT_EQ(c.tau, 0.01);
  EXPECT_EQ(c.actor_learning_rate, 3e-5);
  EXPECT_EQ(c.num_epochs, 1000);  // 1M updates of 1000 per epoch
  EXPECT_EQ(c.eval_every, 5);     // every 5000 updates
  EXPECT_EQ(c.eval_episodes, 7);
  EXPECT_TRUE(std::isinf(c.cql_clip_diff_min) && c.cql_clip_diff_min < 0);
  EXPECT_TRUE(c.normalize && c.normalize_reward);
  // Values edac does not implement are refused, not ignored.
  EXPECT_NE(error_of([] { from_yaml("cql_lagrange: true\n"); }).find("not implemented"), std::string::npos);
  EXPECT_NE(error_of([] { from_yaml("bc_steps: 1000\n"); }).find("bc_steps"), std::string::npos);
}

TEST(TrainData, NormalizeRewardScalesByCorlsSegmentRange) {
  // Three timed-out hopper episodes of 1000 rows, reward 1 but 101 at row 999 (its timeout row)
  // and 51 at row 1500: the episodes return 1100, 1050 and 1000 (range 100). qlearning_dataset
  // drops rows 999, 1999 and 2999, so CORL's 1000-row segments are rows 0-998 + 1000 (return
  // 1000) and 1001-1998 + 2000-2001 (1050), with 997 rows left over: range 50, scale 1000 / 50.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("edac_test_normalize_reward_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  Rng rng(7, "normalize_reward");
  data::D4rlDataset d;
  d.rows = 3000;
  d.obs_dim = 11;
  d.act_dim = 3;
  for (int i = 0; i < d.rows; ++i) {
    for (int k = 0; k < 11; ++k) d.observations.push_back(float(rng.uniform(-1, 1)));
    for (int k = 0; k < 3; ++k) d.actions.push_back(float(rng.uniform(-0.9, 0.9)));
  }
  d.rewards.assign(d.rows, 1.0f);
  d.rewards[999] = 101;
  d.rewards[1500] = 51;
  d.terminals.assign(d.rows, 0);
  d.timeouts.assign(d.rows, 0);
  d.timeouts[999] = d.timeouts[1999] = d.timeouts[2999] = 1;
  d.has_timeouts = true;
  const std::string path = (dir / "hopper_medium-v2.hdf5").string();
  data::write_d4rl(path, d);

  TrainConfig c = from_yaml("env_name: hopper-medium-v2\nnormalize_reward: true\nreward_scale: 5\nreward_bias: -1\n");
  c.dataset = path;
  const train::PreparedData p = train::prepare_data(c, env::env_spec(c.env_name));
  ASSERT_EQ(p.transitions.size, 2997);
  EXPECT_FLOAT_EQ(p.transitions.rewards[0], 1 * (1000.0 / 50) * 5 - 1);
  EXPECT_FLOAT_EQ(p.transitions.rewards[1499], 51 * (1000.0 / 50) * 5 - 1);  // row 1500: one row dropped before it

  // Returns the segments cannot tell apart (rewards 0): an error naming the rule, not a division by zero.
  std::fill(d.rewards.begin(), d.rewards.end(), 0.0f);
  data::write_d4rl(path, d, {});
  const std::string error = error_of([&] { train::prepare_data(c, env::env_spec(c.env_name)); });
  EXPECT_NE(error.find("normalize_reward needs segments (CORL's: up to a terminal or 1000 rows) of different "
                       "returns; this data has 2 segments, all of return 0"),
            std::string::npos)
      << error;
  std::filesystem::remove_all(dir);
}

TEST(TrainConfig, CorlFilesTrainTheAlgorithmTheirNameSays) {
  // CORL's SAC-N files have no algorithm and no eta: without its name, edac would train EDAC.
  std::vector<std::string> notes;
  const TrainConfig sac_n = from_yaml("name: SAC-N\nnum_critics: 10\nenv_name: halfcheetah-medium-v2\n", &notes);
  EXPECT_EQ(sac_n.algorithm, "sac-n");
  ASSERT_FALSE(notes.empty());
  EXPECT_NE(notes[0].find("training sac-n, as CORL's 'name' says"), std::string::npos) << notes[0];
  // An algorithm key chooses; the name is then a wandb name.
  EXPECT_EQ(from_yaml("name: SAC-N\nalgorithm: edac\n").algorithm, "edac");
  // A name that is no learner is only a wandb name.
  EXPECT_EQ(from_yaml("name: my-run\n").algorithm, "edac");

  // CORL's cql.py: reward_scale 5 and reward_bias -1 by default, policy_lr is also the α lr,
  // and seed also seeds the evaluation; a key the file sets stays as set.
  const TrainConfig cql = from_yaml("name: CQL\nseed: 3\npolicy_lr: 3.0e-05\nnormalize_reward: true\n");
  EXPECT_EQ(cql.algorithm, "cql");
  EXPECT_EQ(cql.reward_scale, 5.0);
  EXPECT_EQ(cql.reward_bias, -1.0);
  EXPECT_EQ(cql.alpha_learning_rate, 3e-5);
  EXPECT_EQ(cql.eval_seed, 3);
  const TrainConfig set = from_yaml("name: CQL\nreward_scale: 1.0\nreward_bias: 0.0\neval_seed: 42\nseed: 3\n");
  EXPECT_EQ(set.reward_scale, 1.0);
  EXPECT_EQ(set.reward_bias, 0.0);
  EXPECT_EQ(set.eval_seed, 42);
  EXPECT_EQ(from_yaml("name: BC\nseed: 5\n").eval_seed, 5);
  // Without normalize_reward cql.py never reads them: edac's defaults stay (and the run id).
  EXPECT_EQ(from_yaml("name: CQL\nnormalize_reward: false\n").reward_scale, 1.0);

  // As in CORL, reward_scale and reward_bias belong to normalize_reward: without it, a note.
  std::vector<std::string> resolved_notes;
  train::resolve_new_run({"", "", {{"reward_scale", "2"}}}, [&](const std::string& n) { resolved_notes.push_back(n); });
  ASSERT_EQ(resolved_notes.size(), 1u);
  EXPECT_NE(resolved_notes[0].find("not used"), std::string::npos) << resolved_notes[0];

  // A learner key the chosen learner does not read: a note naming it, where it was set.
  resolved_notes.clear();
  train::resolve_new_run({"", "", {{"algorithm", "cql"}, {"num_critics", "10"}}},
                         [&](const std::string& n) { resolved_notes.push_back(n); });
  ASSERT_EQ(resolved_notes.size(), 1u);
  EXPECT_EQ(resolved_notes[0], "--num_critics: 'num_critics' accepted and not used (cql does not read it)");
}

TEST(TrainConfig, OneKeyUnderTwoSpellingsInAFileIsRefused) {
  const std::string seed = error_of([] { from_yaml("seed: 3\ntrain_seed: 7\n"); });
  EXPECT_NE(seed.find("cfg.yaml:2:1: key 'train_seed' appears twice: 'seed' at cfg.yaml:1:1 sets train_seed too"),
            std::string::npos)
      << seed;
  const std::string env = error_of([] { from_yaml("env: hopper-medium-v2\nenv-name: walker2d-medium-v2\n"); });
  EXPECT_NE(env.find("appears twice: 'env' at cfg.yaml:1:1 sets env_name too"), std::string::npos) << env;
}

TEST(TrainConfig, ErrorsNameTheKeyAndTheLineAndColumn) {
  const std::string malformed = error_of([] { from_yaml("eta: 1.0\nnum_critics: [3, 4\n"); });
  EXPECT_NE(malformed.find("cfg.yaml:"), std::string::npos) << malformed;
  EXPECT_NE(malformed.find("malformed YAML"), std::string::npos) << malformed;

  const std::string wrong_type = error_of([] { from_yaml("eta: 1.0\nnum_critics: ten\n"); });
  EXPECT_NE(wrong_type.find("cfg.yaml:2:14"), std::string::npos) << wrong_type;
  EXPECT_NE(wrong_type.find("num_critics: expected an integer, got 'ten'"), std::string::npos) << wrong_type;

  const std::string unknown = error_of([] { from_yaml("num_critic: 5\n"); });
  EXPECT_NE(unknown.find("unknown key 'num_critic'"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("did you mean 'num_critics'"), std::string::npos) << unknown;

  EXPECT_NE(error_of([] { from_yaml("eta: 1\neta: 2\n"); }).find("appears twice"), std::string::npos);
  EXPECT_NE(error_of([] { from_yaml("eta: [1, 2]\n"); }).find("expected a single value"), std::string::npos);
  EXPECT_NE(error_of([] { from_yaml("- eta\n"); }).find("mapping"), std::string::npos);
  EXPECT_NE(error_of([] { from_yaml("normalize: maybe\n"); }).find("expected true or false"), std::string::npos);
  EXPECT_NE(error_of([] { from_yaml("batch_size: 2.5\n"); }).find("expected an integer"), std::string::npos);

  // yaml-cpp guards its recursion but names it only "bad file".
  std::string deep = "eta:\n";
  for (int i = 1; i < 1000; ++i) deep += std::string(2 * static_cast<std::size_t>(i), ' ') + "b:\n";
  const std::string nested = error_of([&] { from_yaml(deep); });
  EXPECT_NE(nested.find("levels deep (a config is a flat mapping"), std::string::npos) << nested;
  const std::string flow = error_of([&] { from_yaml("eta: " + std::string(5000, '[') + std::string(5000, ']') + "\n"); });
  EXPECT_NE(flow.find("levels deep"), std::string::npos) << flow;
}

TEST(TrainConfig, TextTheRunsFilesCannotRecordIsRefused) {
  auto invalid = [](const std::function<void(TrainConfig&)>& change) {
    TrainConfig c;
    change(c);
    return error_of([&] { train::validate(c); });
  };
  const std::string bad_byte = invalid([](TrainConfig& c) { c.run_dir = "runs/a\xff"; });
  EXPECT_NE(bad_byte.find("run_dir = 'runs/a\\xff'"), std::string::npos) << bad_byte;
  EXPECT_NE(bad_byte.find("not UTF-8 (\\xff) at byte 6"), std::string::npos) << bad_byte;
  const std::string newline = invalid([](TrainConfig& c) { c.dataset = "data/a\nb.hdf5"; });
  EXPECT_NE(newline.find("dataset"), std::string::npos) << newline;
  EXPECT_NE(newline.find("control character (\\x0a)"), std::string::npos) << newline;
  // Overlong forms and surrogates are not UTF-8 either; other scripts are.
  EXPECT_NE(invalid([](TrainConfig& c) { c.run_dir = "\xc0\xaf"; }).find("not UTF-8"), std::string::npos);
  EXPECT_NE(invalid([](TrainConfig& c) { c.run_dir = "\xed\xa0\x80"; }).find("not UTF-8"), std::string::npos);
  EXPECT_EQ(invalid([](TrainConfig& c) { c.run_dir = "runs/h\xc3\xbcpfer-\xe8\xb7\xb3"; }), "");
}

TEST(TrainConfig, ValidationNamesTheKey) {
  auto invalid = [](const std::function<void(TrainConfig&)>& change) {
    TrainConfig c;
    change(c);
    return error_of([&] { train::validate(c); });
  };
  EXPECT_NE(invalid([](TrainConfig& c) { c.num_critics = 0; }).find("num_critics"), std::string::npos);
  EXPECT_NE(invalid([](TrainConfig& c) { c.eta = -1; }).find("eta"), std::string::npos);
  EXPECT_NE(invalid([](TrainConfig& c) { c.batch_size = 0; }).find("batch_size"), std::string::npos);
  EXPECT_NE(invalid([](TrainConfig& c) { c.critic_learning_rate = 0; }).find("critic_learning_rate"), std::string::npos);
  EXPECT_NE(invalid([](TrainConfig& c) { c.algorithm = "td3"; }).find("algorithm"), std::string::npos);
  EXPECT_NE(invalid([](TrainConfig& c) { c.reduction = "max"; }).find("reduction"), std::string::npos);
  EXPECT_NE(invalid([](TrainConfig& c) { c.num_critics = 1; }).find("at least 2"), std::string::npos);
  EXPECT_NE(invalid([](TrainConfig& c) { c.algorithm = "sac-n", c.eta = 1.0; }).find("must be 0 for sac-n"),
            std::string::npos);
  // Without eta, each algorithm gets its own: SAC-N is EDAC with eta = 0.
  TrainConfig sac_n;
  sac_n.algorithm = "sac-n";
  EXPECT_EQ(invalid([](TrainConfig& c) { c.algorithm = "sac-n"; }), "");
  train::resolve_defaults(sac_n);
  EXPECT_EQ(sac_n.eta, 0.0);
  TrainConfig edac;
  train::resolve_defaults(edac);
  EXPECT_EQ(edac.eta, 1.0);
  EXPECT_EQ(invalid([](TrainConfig&) {}), "");
}

TEST(RunDirectoryLock, OneHolderAtATimeAndReleasedWhenDropped) {
  const std::string dir = ::testing::TempDir() + "/edac_lock_test";
  std::filesystem::create_directories(dir);
  {
    const io::RunDirectoryLock first(dir);
    const std::string refused = error_of([&] { io::RunDirectoryLock second(dir); });
    EXPECT_NE(refused.find(dir + " is in use by another edac process (pid " + std::to_string(::getpid()) + ")"),
              std::string::npos)
        << refused;
  }
  EXPECT_EQ(error_of([&] { io::RunDirectoryLock again(dir); }), "");
  // The flock holds a file: a directory made anew (or moved away) is no longer guarded by it.
  const io::RunDirectoryLock held(dir);
  EXPECT_TRUE(held.guards_its_path());
  std::filesystem::remove_all(dir);
  EXPECT_FALSE(held.guards_its_path());
  std::filesystem::create_directories(dir);
  const io::RunDirectoryLock other(dir);  // a second run can take the new directory's lock
  EXPECT_FALSE(held.guards_its_path());
  EXPECT_TRUE(other.guards_its_path());
  std::filesystem::remove_all(dir);
}

TEST(TrainConfig, ValidationPointsAtWhereTheValueWasSet) {
  auto invalid = [](const std::string& yaml, const std::vector<std::pair<std::string, std::string>>& overrides) {
    return error_of([&] {
      TrainConfig c;
      std::vector<std::string> notes;
      train::ConfigOrigins origins;
      train::apply_yaml(c, yaml, "my.yaml", notes, &origins);
      for (const auto& [k, v] : overrides) train::apply_override(c, k, v, notes, &origins);
      train::validate(c, origins);
    });
  };
  EXPECT_EQ(invalid("algorithm: edac\nnum_critics: 0\n", {}), "my.yaml:2:14: num_critics = 0 must be in [1, 10000]");
  // The last source to set a key is the one named; aliases name the key they set.
  EXPECT_EQ(invalid("num_critics: 0\n", {{"num-critics", "-3"}}), "--num-critics: num_critics = -3 must be in [1, 10000]");
  EXPECT_EQ(invalid("discount: 1.5\n", {}), "my.yaml:1:11: gamma = 1.5 must be in [0, 1]");
  EXPECT_EQ(invalid("algorithm: td3\n", {}), "my.yaml:1:12: algorithm = 'td3' must be edac, sac-n, cql or bc");
  // CORL's step counts become epochs, which must fit.
  EXPECT_EQ(invalid("max_timesteps: 1e15\n", {}),
            "my.yaml:1:16: max_timesteps (1000000000000000) is more than 1e9 epochs of 1000 updates");
  // A combination names the key it reports, with its own origin; an unset key is marked as the default.
  EXPECT_EQ(invalid("algorithm: sac-n\n", {{"eta", "2"}}),
            "--eta: eta = 2.0 must be 0 for sac-n (SAC-N is EDAC with eta = 0); use algorithm edac for eta > 0");
  EXPECT_EQ(invalid("temperature: learned-with-floor\n", {}),
            "config: alpha_min = 0.0 (the default) must be > 0 with temperature learned-with-floor");
  EXPECT_EQ(invalid("reduction: softmin-0\n", {}).rfind("my.yaml:1:12: reduction: ", 0), 0u);
}

TEST(TrainConfig, StepCountsUseTheFinalUpdatesPerEpochWhateverTheOrderOfTheKeys) {
  auto resolved = [](const std::vector<std::pair<std::string, std::string>>& overrides) {
    return train::resolve_new_run({"cql/halfcheetah-medium", "", overrides}).config;
  };
  for (const TrainConfig& c :
       {resolved({{"max_timesteps", "1000000"}, {"eval_freq", "5000"}, {"num_updates_on_epoch", "500"}}),
        resolved({{"num_updates_on_epoch", "500"}, {"max_timesteps", "1000000"}, {"eval_freq", "5000"}})}) {
    EXPECT_EQ(c.num_epochs, 2000);  // 1M updates, whichever key came first
    EXPECT_EQ(c.eval_every, 10);
  }
  // A later num_epochs replaces an earlier max_timesteps, and the other way round.
  EXPECT_EQ(resolved({{"max_timesteps", "1000000"}, {"num_epochs", "7"}}).num_epochs, 7);
  EXPECT_EQ(resolved({{"num_epochs", "7"}, {"max_timesteps", "1000000"}}).num_epochs, 1000);
  // 1500 updates are 3 epochs of 500: not refused as no multiple of the default 1000.
  EXPECT_EQ(resolved({{"max_timesteps", "1500"}, {"num_updates_on_epoch", "500"}}).num_epochs, 3);
  EXPECT_EQ(error_of([&] { resolved({{"max_timesteps", "1500"}}); }),
            "--max_timesteps: max_timesteps (1500) must be a multiple of num_updates_on_epoch (1000)");
}

TEST(TrainConfig, OverridesAcceptBothSpellingsAndBooleanFlags) {
  const auto pairs = train::parse_override_args(
      {"--eta", "0.5", "--batch-size=128", "--normalize", "--target_entropy", "-3", "--reduction", "mean-2"});
  ASSERT_EQ(pairs.size(), 5u);
  TrainConfig c;
  std::vector<std::string> notes;
  for (const auto& [k, v] : pairs) train::apply_override(c, k, v, notes);
  EXPECT_EQ(c.eta, 0.5);
  EXPECT_EQ(c.batch_size, 128);
  EXPECT_TRUE(c.normalize);
  ASSERT_TRUE(c.target_entropy.has_value());
  EXPECT_EQ(*c.target_entropy, -3.0);
  EXPECT_EQ(c.reduction, "mean-2");
  EXPECT_NE(error_of([] { train::parse_override_args({"--eta"}); }).find("missing value"), std::string::npos);
  EXPECT_NE(error_of([] { train::parse_override_args({"eta", "1"}); }).find("unexpected argument"), std::string::npos);
  EXPECT_NE(error_of([&] { train::apply_override(c, "etaa", "1", notes); }).find("did you mean 'eta'"), std::string::npos);
}

TEST(TrainConfig, ResolvedYamlReadsBackToTheSameConfig) {
  TrainConfig c;
  c.algorithm = "cql";
  c.dataset = "/data/with \"quotes\"/x.hdf5";
  c.target_entropy = -2.5;
  c.cql_clip_diff_min = -INFINITY;
  c.actor_learning_rate = 3e-5;
  c.tau = 0.1 + 0.2;  // not exactly representable in short decimal: must survive the round trip
  const std::string yaml = train::to_yaml(c);
  const TrainConfig back = from_yaml(yaml);
  EXPECT_EQ(train::to_yaml(back), yaml);
  EXPECT_EQ(back.dataset, c.dataset);
  EXPECT_EQ(back.tau, c.tau);
  EXPECT_EQ(train::config_fingerprint(back), train::config_fingerprint(c));
  TrainConfig other = c;
  other.eta = 2;
  EXPECT_NE(train::config_fingerprint(other), train::config_fingerprint(c));
  other = c;
  other.threads = 7;  // does not change results
  EXPECT_EQ(train::config_fingerprint(other), train::config_fingerprint(c));
}

TEST(TrainConfig, EveryPresetLoadsAndValidatesWithThePapersEnsembleSizes) {
  const auto names = train::preset_names();
  EXPECT_EQ(names.size(), 4u * 18u);
  for (const auto& name : names) {
    const TrainConfig c = from_yaml(train::preset_text(name));
    EXPECT_NO_THROW(train::validate(c)) << name;
    EXPECT_EQ(name.substr(0, name.find('/')), c.algorithm) << name;
  }
  auto preset = [](const std::string& name) { return from_yaml(train::preset_text(name)); };
  // docs/algorithms.md#per-dataset-n-and-eta.
  EXPECT_EQ(preset("edac/hopper-medium").num_critics, 50);
  EXPECT_EQ(preset("edac/hopper-medium").eta, 1.0);
  EXPECT_EQ(preset("edac/halfcheetah-random").eta, 0.0);
  EXPECT_EQ(preset("edac/walker2d-expert").eta, 5.0);
  EXPECT_EQ(preset("edac/halfcheetah-medium-expert").eta, 5.0);
  EXPECT_EQ(preset("sac-n/hopper-medium").num_critics, 500);
  EXPECT_EQ(preset("sac-n/hopper-medium-replay").num_critics, 200);
  EXPECT_EQ(preset("sac-n/walker2d-expert").num_critics, 100);
  EXPECT_EQ(preset("sac-n/walker2d-medium").num_critics, 20);
  EXPECT_EQ(preset("cql/hopper-medium").cql_alpha, 10.0);
  EXPECT_TRUE(preset("cql/hopper-medium").normalize_reward);
  EXPECT_FALSE(preset("cql/walker2d-medium").normalize_reward);
  EXPECT_NE(error_of([] { train::preset_text("edac/hoper-medium"); }).find("did you mean 'edac/hopper-medium'"),
            std::string::npos);
}

TEST(TrainConfig, HelpListsEveryKeyWithTypeAndDefault) {
  const std::string help = train::options_help();
  for (const auto& o : train::train_options()) {
    EXPECT_NE(help.find(o.name), std::string::npos) << o.name;
    EXPECT_FALSE(o.help.empty()) << o.name;
  }
  EXPECT_NE(help.find("num_critics"), std::string::npos);
  EXPECT_NE(help.find("[10]"), std::string::npos);
}

// ---------------------------------------------------------------------------------------

TEST(ActorLogProb, GradientMatchesCentralDifferences) {
  nn::TanhGaussianActor<double> actor(3, 2, {6, 5});
  Rng rng(7, "test");
  testing::randomise(actor.params, rng, 0.6);
  const int B = 6;
  std::vector<double> obs(B * 3), act(B * 2);
  for (auto& x : obs) x = rng.uniform(-1, 1);
  for (auto& a : act) a = rng.uniform(-0.97, 0.97);
  nn::ActorWorkspace<double> ws(actor, B);
  std::vector<double> lp(B), d(B);
  for (int b = 0; b < B; ++b) d[b] = 0.3 + 0.1 * b;  // an arbitrary weighting of the rows
  auto loss = [&] {
    nn::actor_log_prob(actor, B, obs.data(), act.data(), ws, lp.data());
    double s = 0;
    for (int b = 0; b < B; ++b) s += d[b] * lp[b];
    return s;
  };
  loss();
  std::vector<double> grads(actor.params.size(), 0.0);
  nn::actor_log_prob_backward(actor, B, obs.data(), ws, d.data(), grads.data());
  const auto r = testing::check_gradient(actor.params, grads, loss);
  EXPECT_LT(r.max_error, 1e-6) << "coordinate " << r.worst << ": fd " << r.worst_fd << " analytic " << r.worst_analytic;

  // And the density is the one actor_sample uses: evaluate log π at a sampled action.
  std::vector<double> noise(B * 2), sampled(B * 2), lp_sample(B), lp_given(B);
  for (auto& e : noise) e = rng.normal() * 0.5;
  nn::actor_sample(actor, B, obs.data(), noise.data(), ws, sampled.data(), 2, lp_sample.data());
  nn::actor_log_prob(actor, B, obs.data(), sampled.data(), ws, lp_given.data());
  for (int b = 0; b < B; ++b) EXPECT_NEAR(lp_given[b], lp_sample[b], 1e-6);
}

TEST(FoldInputNormalization, RawObservationsGiveTheSameActionsAsNormalisedOnes) {
  nn::TanhGaussianActor<float> actor(4, 2, {8, 8});
  Rng rng(3, "test");
  testing::randomise(actor.params, rng, 0.5);
  const std::vector<float> mean = {1.5f, -2.0f, 0.0f, 10.0f}, std_dev = {0.5f, 2.0f, 1.0f, 0.01f};
  const auto folded = nn::fold_input_normalization(actor, mean.data(), std_dev.data());
  nn::ActorWorkspace<float> ws(actor, 1);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<float> raw(4), normalised(4), a1(2), a2(2);
    for (int k = 0; k < 4; ++k) {
      raw[k] = mean[k] + std_dev[k] * static_cast<float>(rng.normal());
      normalised[k] = (raw[k] - mean[k]) / std_dev[k];
    }
    nn::actor_deterministic(actor, 1, normalised.data(), ws, a1.data());
    nn::actor_deterministic(folded, 1, raw.data(), ws, a2.data());
    for (int k = 0; k < 2; ++k) EXPECT_NEAR(a1[k], a2[k], 2e-5);
  }
}

TEST(OrthogonalInit, WeightsAreGainScaledSemiOrthogonalAndBiasesZero) {
  nn::CriticEnsemble<double> critics(2, 5, 3, {16, 4});
  Rng rng(11, "init");
  nn::init_critic_orthogonal(critics, rng);
  const nn::MlpShape& s = critics.shape;
  for (int m = 0; m < 2; ++m)
    for (int l = 0; l < s.num_layers(); ++l) {
      const int in = s.sizes[l], out = s.sizes[l + 1];
      const double gain = l == s.num_hidden() ? 1e-2 : std::sqrt(2.0);
      const double* W = critics.member(m) + s.weight_offset[l];
      // PyTorch's (out, in) matrix has orthonormal rows when out ≤ in, columns otherwise.
      const bool rows = out <= in;
      const int n = rows ? out : in, len = rows ? in : out;
      for (int a = 0; a < n; ++a)
        for (int b = 0; b < n; ++b) {
          double dot = 0;
          for (int k = 0; k < len; ++k) {
            const double x = rows ? W[static_cast<std::size_t>(k) * out + a] : W[static_cast<std::size_t>(a) * out + k];
            const double y = rows ? W[static_cast<std::size_t>(k) * out + b] : W[static_cast<std::size_t>(b) * out + k];
            dot += x * y;
          }
          EXPECT_NEAR(dot, a == b ? gain * gain : 0.0, 1e-9) << "member " << m << " layer " << l;
        }
      const double* bias = critics.member(m) + s.bias_offset[l];
      for (int j = 0; j < out; ++j) EXPECT_EQ(bias[j], 0.0);
    }
}

TEST(MemoryLimit, TheLowestCgroupLimitOfEitherVersionOrOfAnAncestorCounts) {
  namespace fs = std::filesystem;
  const fs::path root = fs::path(::testing::TempDir()) / "edac_cgroups";
  fs::remove_all(root);
  auto limit = [&](const fs::path& dir, const char* file, const std::string& value) {
    fs::create_directories(root / dir);
    std::ofstream(root / dir / file) << value << "\n";
  };
  const double gib = 1024.0 * 1024.0 * 1024.0, physical = 64 * gib;
  // cgroup v1 (this development machine's kind): a Slurm job's limit above its step's.
  limit("memory", "memory.limit_in_bytes", "9223372036854771712");  // the root: no limit
  limit("memory/slurm/job_7", "memory.limit_in_bytes", std::to_string(8 * gib));
  limit("memory/slurm/job_7/step_0", "memory.limit_in_bytes", "9223372036854771712");
  EXPECT_EQ(cgroup_limited_bytes(physical, "5:cpu:/\n4:memory,hugetlb:/slurm/job_7/step_0\n", root.string()), 8 * gib);
  // A cgroup namespace: the path is not under the mount, which is the process's own cgroup.
  limit("memory", "memory.limit_in_bytes", std::to_string(3 * gib));
  EXPECT_EQ(cgroup_limited_bytes(physical, "4:memory:/elsewhere/abc\n", root.string()), 3 * gib);
  fs::remove_all(root);
  // cgroup v2: memory.max of the cgroup or an ancestor; "max" is no limit.
  std::ofstream((fs::create_directories(root), root / "cgroup.controllers")) << "memory\n";
  limit("user.slice", "memory.max", std::to_string(2 * gib));
  limit("user.slice/session", "memory.max", "max");
  EXPECT_EQ(cgroup_limited_bytes(physical, "0::/user.slice/session\n", root.string()), 2 * gib);
  EXPECT_EQ(cgroup_limited_bytes(physical, "0::/\n", root.string()), physical);
  fs::remove_all(root);
}

TEST(TensorBoard, Crc32cMatchesTheCastagnoliCheckValue) {
  // The standard check value of CRC-32C over "123456789".
  EXPECT_EQ(io::crc32c("123456789", 9), 0xE3069283u);
  EXPECT_EQ(io::crc32c("", 0), 0u);
}

// ---------------------------------------------------------------------------------------
// Learners on the one-step bandit of test_learning.cpp: data actions in [0.2, 0.6], reward
// peaked at 0.4, a cliff outside the data.

constexpr double kOptimum = 0.4;
double bandit_reward(double a) { return std::abs(a - kOptimum) <= 0.2 ? 1 - 4 * (a - kOptimum) * (a - kOptimum) : -1.0; }

struct BanditData {
  std::vector<float> obs, act, rew, next, term;
};

BanditData bandit_batch(Rng& rng, int B) {
  BanditData d;
  d.obs.resize(B);
  d.act.resize(B);
  d.rew.resize(B);
  d.next.resize(B);
  d.term.assign(B, 1.0f);
  for (int b = 0; b < B; ++b) {
    d.obs[b] = static_cast<float>(rng.uniform(-1, 1));
    d.act[b] = static_cast<float>(rng.uniform(kOptimum - 0.2, kOptimum + 0.2));
    d.rew[b] = static_cast<float>(bandit_reward(d.act[b]));
    d.next[b] = static_cast<float>(rng.uniform(-1, 1));
  }
  return d;
}

float deterministic_action(const nn::TanhGaussianActor<float>& actor, float s) {
  nn::ActorWorkspace<float> ws(actor, 1);
  float a = 0;
  nn::actor_deterministic(actor, 1, &s, ws, &a);
  return a;
}

TEST(BehaviourCloning, FitsTheDatasetActionsMeanAndSpread) {
  nn::init_kernel_thread();
  algo::BcConfig c;
  c.obs_dim = 1;
  c.act_dim = 1;
  c.actor_hidden = {32, 32};
  c.batch_size = 128;
  c.actor_learning_rate = 3e-3;
  c.seed = 5;
  algo::BehaviourCloning bc(c);
  Rng rng(5, "data");
  double first_loss = 0, last_loss = 0;
  for (int k = 0; k < 1500; ++k) {
    const BanditData d = bandit_batch(rng, 128);
    const auto m = bc.update(algo::Batch<float>{d.obs, d.act, d.rew, d.next, d.term});
    EXPECT_STREQ(m[0].first, "actor_loss");
    if (k == 0) first_loss = m[0].second;
    last_loss = m[0].second;
  }
  // Data actions are uniform on [0.2, 0.6]: the fitted mode sits inside, near the middle.
  for (float s : {-0.8f, 0.0f, 0.7f}) EXPECT_NEAR(deterministic_action(bc.actor(), s), 0.4, 0.08) << "s = " << s;
  EXPECT_LT(last_loss, first_loss - 1.0);
  EXPECT_EQ(bc.step(), 1500);
}

TEST(Cql, PenaltyKeepsOutOfDataQBelowDataQAndTheActorFindsTheOptimum) {
  nn::init_kernel_thread();
  ThreadPool pool(2, nn::init_kernel_thread);
  algo::CqlConfig c;
  c.obs_dim = 1;
  c.act_dim = 1;
  c.actor_hidden = {64, 64};
  c.critic_hidden = {64, 64};
  c.batch_size = 128;
  c.actor_learning_rate = 1e-3;
  c.critic_learning_rate = 1e-3;
  c.alpha_learning_rate = 1e-3;
  c.cql_alpha = 1.0;
  c.seed = 9;
  algo::Cql cql(c, pool);
  Rng rng(9, "data");
  algo::UpdateMetrics m;
  for (int k = 0; k < 2000; ++k) {
    const BanditData d = bandit_batch(rng, 128);
    m = cql.update(algo::Batch<float>{d.obs, d.act, d.rew, d.next, d.term});
  }
  EXPECT_NEAR(deterministic_action(cql.actor(), 0.1f), kOptimum, 0.1);
  // Q at the data's best action against far-away actions the data never shows.
  nn::CriticEnsemble<float>& q = cql.critics();
  auto q_value = [&](int member, float s, float a) {
    nn::LayerBuffers<float> hidden(q.shape, 1);
    const float x[2] = {s, a};
    float out = 0;
    nn::mlp_forward(q.shape, q.member(member), 1, x, 2, hidden.layers(), &out);
    return out;
  };
  for (int member = 0; member < 2; ++member)
    for (float s : {-0.5f, 0.5f}) {
      const float in_data = q_value(member, s, 0.4f);
      for (float ood : {-0.9f, -0.5f, 0.95f}) EXPECT_LT(q_value(member, s, ood), in_data - 0.3f) << "a = " << ood;
    }
  // The metrics a run logs.
  std::vector<std::string> names;
  for (const auto& [name, v] : m) names.push_back(name);
  for (const char* key : {"critic_loss", "cql_loss", "actor_loss", "alpha", "q_mean", "q_min"})
    EXPECT_NE(std::find(names.begin(), names.end(), key), names.end()) << key;
}

}  // namespace
}  // namespace edac
