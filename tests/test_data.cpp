// The D4RL format: reading as D4RL does, writing what h5py reads, and clean errors on bad files.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>

#include "core/error.h"
#include "core/rng.h"
#include "data/d4rl.h"
#include "data/transitions.h"
#include "helpers.h"

namespace edac {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir() {
  const fs::path dir = fs::temp_directory_path() / ("edac_test_data_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}

// 8 rows, obs 2, act 1: a terminal at row 2, a timeout at row 5, rows 6-7 a partial episode.
data::D4rlDataset tiny() {
  data::D4rlDataset d;
  d.rows = 8;
  d.obs_dim = 2;
  d.act_dim = 1;
  for (int i = 0; i < 8; ++i) {
    d.observations.push_back(float(i));
    d.observations.push_back(float(10 * i));
    d.next_observations.push_back(float(i) + 0.5f);
    d.next_observations.push_back(float(10 * i) + 0.5f);
    d.actions.push_back(0.1f * i);
    d.rewards.push_back(float(i + 1));
  }
  d.terminals = {0, 0, 1, 0, 0, 0, 0, 0};
  d.timeouts = {0, 0, 0, 0, 0, 1, 0, 0};
  d.has_timeouts = d.has_next_observations = true;
  return d;
}

data::D4rlDataset random_dataset(int rows, std::uint64_t seed) {
  Rng rng(seed, "test_dataset");
  data::D4rlDataset d;
  d.rows = rows;
  d.obs_dim = 11;
  d.act_dim = 3;
  d.nq = 6;
  d.nv = 6;
  auto fill = [&](std::vector<float>& v, std::size_t n, double lo, double hi) {
    v.resize(n);
    for (auto& x : v) x = float(rng.uniform(lo, hi));
  };
  fill(d.observations, std::size_t(rows) * 11, -3, 3);
  fill(d.next_observations, std::size_t(rows) * 11, -3, 3);
  fill(d.actions, std::size_t(rows) * 3, -1, 1);
  fill(d.rewards, rows, -1, 4);
  fill(d.qpos, std::size_t(rows) * 6, -1, 1);
  fill(d.qvel, std::size_t(rows) * 6, -1, 1);
  fill(d.action_log_probs, rows, -5, 0);
  d.terminals.assign(rows, 0);
  d.timeouts.assign(rows, 0);
  for (int i = 37; i < rows; i += 101) d.terminals[i] = 1;
  for (int i = 999; i < rows; i += 1000) d.timeouts[i] = 1;
  d.has_timeouts = d.has_next_observations = true;
  d.metadata = {{"env", "hopper"}, {"kind", "medium"}, {"seed", "3"}};
  return d;
}

TEST(D4rl, WriteThenReadRoundTrips) {
  const auto path = (temp_dir() / "hopper_medium-v2.hdf5").string();
  const auto d = random_dataset(2500, 1);
  data::write_d4rl(path, d);
  const auto r = data::read_d4rl(path);
  EXPECT_EQ(r.rows, 2500);
  EXPECT_EQ(r.obs_dim, 11);
  EXPECT_EQ(r.act_dim, 3);
  EXPECT_EQ(r.observations, d.observations);
  EXPECT_EQ(r.next_observations, d.next_observations);
  EXPECT_EQ(r.actions, d.actions);
  EXPECT_EQ(r.rewards, d.rewards);
  EXPECT_EQ(r.terminals, d.terminals);
  EXPECT_EQ(r.timeouts, d.timeouts);
  EXPECT_EQ(r.qpos, d.qpos);
  EXPECT_EQ(r.qvel, d.qvel);
  EXPECT_EQ(r.action_log_probs, d.action_log_probs);
  EXPECT_EQ(r.metadata.at("kind"), "medium");
  EXPECT_EQ(r.env, "hopper");
  EXPECT_EQ(r.kind, "medium");
  bool saw_bool = false;
  for (const auto& a : r.arrays)
    if (a.key == "terminals") saw_bool = a.dtype == "bool";
  EXPECT_TRUE(saw_bool) << "terminals must be stored as h5py bools";
  EXPECT_NO_THROW(data::validate(r, data::ExpectedDims{11, 3, 6, 6}));
  EXPECT_FALSE(fs::exists(path + ".tmp-" + std::to_string(::getpid())));
}

TEST(D4rl, QlearningDatasetIsD4rlsConversion) {
  const auto d = tiny();
  // Rows 0..6 are candidates (the last row is dropped); row 5 timed out and is skipped.
  const auto t = data::qlearning_dataset(d);
  ASSERT_EQ(t.size, 6);
  const std::vector<int> rows = {0, 1, 2, 3, 4, 6};
  for (int k = 0; k < 6; ++k) {
    const int i = rows[k];
    EXPECT_EQ(t.observations[2 * k], float(i));
    EXPECT_EQ(t.next_observations[2 * k], float(i + 1)) << "next obs is observations[i + 1], not the stored one";
    EXPECT_EQ(t.next_observations[2 * k + 1], float(10 * (i + 1)));
    EXPECT_EQ(t.actions[k], 0.1f * i);
    EXPECT_EQ(t.rewards[k], float(i + 1));
    EXPECT_EQ(t.terminals[k], i == 2 ? 1.0f : 0.0f);
  }
  // terminate_on_end keeps the timed-out row (still not a terminal).
  const auto kept = data::qlearning_dataset(d, true);
  ASSERT_EQ(kept.size, 7);
  EXPECT_EQ(kept.terminals[5], 0.0f);
}

TEST(D4rl, QlearningWithoutTimeoutsCountsEpisodeSteps) {
  // D4RL without `timeouts`: final_timestep when the step counter reaches max_episode_steps − 1,
  // with its counter reset (and then incremented) after a terminal too. Traced by hand for
  // max_episode_steps = 3: rows 2 and 5 are final and skipped.
  auto d = tiny();
  d.has_timeouts = false;
  d.timeouts.clear();
  const auto t = data::qlearning_dataset(d, false, 3);
  ASSERT_EQ(t.size, 5);
  const std::vector<int> rows = {0, 1, 3, 4, 6};
  for (int k = 0; k < 5; ++k) EXPECT_EQ(t.observations[2 * k], float(rows[k]));
}

TEST(D4rl, EpisodesSplitAtTerminalsAndTimeoutsWithPartialTail) {
  const auto e = data::split_episodes(tiny());
  ASSERT_EQ(e.size(), 3u);
  EXPECT_EQ(e[0].begin, 0);
  EXPECT_EQ(e[0].end, 3);
  EXPECT_TRUE(e[0].terminated);
  EXPECT_EQ(e[0].episode_return, 1 + 2 + 3);
  EXPECT_EQ(e[1].begin, 3);
  EXPECT_EQ(e[1].end, 6);
  EXPECT_TRUE(e[1].timed_out);
  EXPECT_EQ(e[1].episode_return, 4 + 5 + 6);
  EXPECT_TRUE(e[2].partial);
  EXPECT_EQ(e[2].length(), 2);
  const auto s = data::return_stats(e);
  EXPECT_EQ(s.episodes, 2);  // the partial tail is not a complete episode
  EXPECT_DOUBLE_EQ(s.mean, 10.5);
}

TEST(D4rl, SegmentReturnsAreCorlsReturnRangeOverQlearningRows) {
  // CORL's normalize_reward range: qlearning_dataset(tiny) keeps rows 0, 1, 2, 3, 4, 6
  // (row 5, a timeout, and the last row are dropped); cut at the terminal (row 2) and every 3
  // rows, that is [1 2 3] = 6 and [4 5 7] = 16, which straddles the timeout. The file's
  // episodes return 6 and 15.
  const auto t = data::qlearning_dataset(tiny(), false, 3);
  const auto s = data::segment_return_stats(t, 3);
  EXPECT_EQ(s.episodes, 2);
  EXPECT_DOUBLE_EQ(s.min, 6);
  EXPECT_DOUBLE_EQ(s.max, 16);
  // A segment shorter than max_episode_steps at the end is not counted; a terminal ends one early.
  const auto long_segments = data::segment_return_stats(t, 4);
  EXPECT_EQ(long_segments.episodes, 1);  // [1 2 3] at the terminal; [4 5 7] unfinished
  EXPECT_DOUBLE_EQ(long_segments.max, 6);
}

TEST(D4rl, FileNamesGiveEnvKindAndVersion) {
  auto n = data::parse_dataset_name("/x/hopper_medium_replay-v2.hdf5");
  EXPECT_EQ(n.env, "hopper");
  EXPECT_EQ(n.kind, "medium-replay");
  EXPECT_EQ(n.version, "v2");
  n = data::parse_dataset_name("walker_mixed.hdf5");
  EXPECT_EQ(n.env, "walker2d");
  EXPECT_EQ(n.kind, "medium-replay");
  EXPECT_EQ(n.version, "v0");
  n = data::parse_dataset_name("halfcheetah-medium-expert-v2");
  EXPECT_EQ(n.env, "halfcheetah");
  EXPECT_EQ(n.kind, "medium-expert");
  EXPECT_TRUE(data::parse_dataset_name("mystery.hdf5").env.empty());
}

// Files written the way D4RL's scripts and h5py write them, with the raw HDF5 API.
struct RawFile {
  hid_t file;
  explicit RawFile(const std::string& path) { file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT); }
  ~RawFile() { H5Fclose(file); }
  void write(const std::string& key, hid_t type, const void* data, std::vector<hsize_t> dims) {
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    hid_t space = dims.empty() ? H5Screate(H5S_SCALAR) : H5Screate_simple(int(dims.size()), dims.data(), nullptr);
    hid_t d = H5Dcreate2(file, key.c_str(), type, space, lcpl, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
    H5Dclose(d);
    H5Sclose(space);
    H5Pclose(lcpl);
  }
};

TEST(D4rl, ReadsFloat64ColumnRewardsIntegerFlagsAndNoTimeouts) {
  const auto path = (temp_dir() / "walker2d_medium_replay-v0.hdf5").string();
  const hsize_t N = 5;
  {
    RawFile f(path);
    std::vector<double> obs(N * 17), act(N * 6), rew(N);
    for (std::size_t i = 0; i < obs.size(); ++i) obs[i] = 0.25 * double(i);
    for (std::size_t i = 0; i < act.size(); ++i) act[i] = -0.5;
    for (std::size_t i = 0; i < N; ++i) rew[i] = 1.5 * double(i);
    std::vector<std::uint8_t> term = {0, 0, 1, 0, 0};
    f.write("observations", H5T_NATIVE_DOUBLE, obs.data(), {N, 17});
    f.write("actions", H5T_NATIVE_DOUBLE, act.data(), {N, 6});
    f.write("rewards", H5T_NATIVE_DOUBLE, rew.data(), {N, 1});  // (N, 1), as some replay files
    f.write("terminals", H5T_NATIVE_UINT8, term.data(), {N});
    const char* algo = "SAC";
    hid_t str = H5Tcopy(H5T_C_S1);
    H5Tset_size(str, H5T_VARIABLE);
    f.write("metadata/algorithm", str, &algo, {});
    H5Tclose(str);
    const int iteration = 42;
    f.write("metadata/iteration", H5T_NATIVE_INT, &iteration, {});
    // Metadata arrays of other writers' kinds, which training never reads: a policy layer (kept),
    // a float64 sentinel past float32's range, a dataset created but never written, an enum.
    const double weights[4] = {0.5, -1, 2, 0.25};
    f.write("metadata/policy/fc0/weight", H5T_NATIVE_DOUBLE, weights, {2, 2});
    const double sentinel[2] = {1e300, 0};
    f.write("metadata/sentinel", H5T_NATIVE_DOUBLE, sentinel, {2});
    const hsize_t three = 3;
    hid_t space = H5Screate_simple(1, &three, nullptr);
    H5Dclose(H5Dcreate2(f.file, "metadata/unwritten", H5T_NATIVE_FLOAT, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT));
    H5Sclose(space);
    hid_t choice = H5Tenum_create(H5T_NATIVE_INT8);
    for (std::int8_t v = 0; v < 3; ++v) H5Tenum_insert(choice, ("CHOICE" + std::to_string(v)).c_str(), &v);
    const std::int8_t chosen[2] = {2, 1};
    f.write("metadata/choice", choice, chosen, {2});
    H5Tclose(choice);
  }
  const auto r = data::read_d4rl(path);
  EXPECT_EQ(r.metadata_arrays.at("policy/fc0/weight").values, (std::vector<double>{0.5, -1, 2, 0.25}));
  for (const char* skipped : {"sentinel", "unwritten", "choice"}) {
    EXPECT_EQ(r.metadata_arrays.count(skipped), 0u) << skipped;
    EXPECT_TRUE(std::any_of(r.arrays.begin(), r.arrays.end(),
                            [&](const data::ArrayInfo& a) { return a.key == std::string("metadata/") + skipped; }))
        << skipped << " is still listed";
  }
  EXPECT_EQ(r.rows, 5);
  EXPECT_EQ(r.obs_dim, 17);
  EXPECT_FALSE(r.has_timeouts);
  EXPECT_FALSE(r.has_next_observations);
  EXPECT_EQ(r.observations[3], 0.75f);
  EXPECT_EQ(r.rewards[4], 6.0f);
  EXPECT_EQ(r.terminals[2], 1);
  EXPECT_EQ(r.metadata.at("algorithm"), "SAC");
  EXPECT_EQ(r.metadata.at("iteration"), "42");
  EXPECT_EQ(r.env, "walker2d");
  EXPECT_EQ(r.kind, "medium-replay");
  EXPECT_EQ(data::qlearning_dataset(r).size, 4);
}

std::string read_error(const std::string& path) {
  try {
    const auto d = data::read_d4rl(path);
    data::validate(d, data::ExpectedDims{11, 3, 6, 6});
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

void expect_error(const std::string& path, const std::string& needle) {
  const std::string msg = read_error(path);
  EXPECT_NE(msg.find(needle), std::string::npos) << "expected '" << needle << "' in: '" << msg << "'";
  EXPECT_NE(msg.find(path), std::string::npos) << "the error names the file: " << msg;
}

TEST(D4rl, BadFilesGiveCleanErrorsNamingKeyAndRow) {
  const auto dir = temp_dir();
  const auto good = random_dataset(300, 2);
  auto write_with = [&](const std::string& name, auto mutate) {
    auto d = good;
    mutate(d);
    const auto path = (dir / name).string();
    data::write_d4rl(path, d);
    return path;
  };
  expect_error(write_with("nan.hdf5", [](auto& d) { d.observations[5 * 11 + 4] = std::nanf(""); }),
               "observations: non-finite value nan at row 5, column 4");
  expect_error(write_with("act.hdf5", [](auto& d) { d.actions[7 * 3 + 2] = 1.5f; }), "actions: value 1.500000 at row 7, column 2 is outside");
  expect_error(write_with("inf.hdf5", [](auto& d) { d.rewards[9] = std::numeric_limits<float>::infinity(); }),
               "rewards: non-finite value inf at row 9");
  expect_error(write_with("dims.hdf5",
                          [](auto& d) {
                            d.obs_dim = 10;
                            d.observations.resize(300 * 10);
                            d.has_next_observations = false;
                          }),
               "observations: has width 10, but the environment's observation has 11 dimensions");

  // Written with the raw API: missing keys, mismatched lengths, wrong dtypes, empty arrays, non-boolean flags.
  auto raw = [&](const std::string& name, auto body) {
    const auto path = (dir / name).string();
    {
      RawFile f(path);
      body(f);
    }
    return path;
  };
  std::vector<float> obs(10 * 11, 0.f), act(10 * 3, 0.f), rew(10, 0.f);
  std::vector<std::uint8_t> flags(10, 0);
  expect_error(raw("missing.hdf5",
                   [&](RawFile& f) {
                     f.write("observations", H5T_NATIVE_FLOAT, obs.data(), {10, 11});
                     f.write("actions", H5T_NATIVE_FLOAT, act.data(), {10, 3});
                     f.write("rewards", H5T_NATIVE_FLOAT, rew.data(), {10});
                   }),
               "terminals: is missing");
  expect_error(raw("length.hdf5",
                   [&](RawFile& f) {
                     f.write("observations", H5T_NATIVE_FLOAT, obs.data(), {10, 11});
                     f.write("actions", H5T_NATIVE_FLOAT, act.data(), {9, 3});
                     f.write("rewards", H5T_NATIVE_FLOAT, rew.data(), {10});
                     f.write("terminals", H5T_NATIVE_UINT8, flags.data(), {10});
                   }),
               "actions: has 9 rows, but observations has 10");
  expect_error(raw("dtype.hdf5",
                   [&](RawFile& f) {
                     hid_t str = H5Tcopy(H5T_C_S1);
                     H5Tset_size(str, 4);
                     std::vector<char> text(10 * 11 * 4, 'a');
                     f.write("observations", str, text.data(), {10, 11});
                     H5Tclose(str);
                     f.write("actions", H5T_NATIVE_FLOAT, act.data(), {10, 3});
                     f.write("rewards", H5T_NATIVE_FLOAT, rew.data(), {10});
                     f.write("terminals", H5T_NATIVE_UINT8, flags.data(), {10});
                   }),
               "observations: has dtype string, expected float32 or float64");
  expect_error(raw("empty.hdf5",
                   [&](RawFile& f) {
                     f.write("observations", H5T_NATIVE_FLOAT, obs.data(), {0, 11});
                     f.write("actions", H5T_NATIVE_FLOAT, act.data(), {0, 3});
                     f.write("rewards", H5T_NATIVE_FLOAT, rew.data(), {0});
                     f.write("terminals", H5T_NATIVE_UINT8, flags.data(), {0});
                   }),
               "observations: is empty");
  expect_error(raw("flags.hdf5",
                   [&](RawFile& f) {
                     auto bad = flags;
                     bad[6] = 2;
                     f.write("observations", H5T_NATIVE_FLOAT, obs.data(), {10, 11});
                     f.write("actions", H5T_NATIVE_FLOAT, act.data(), {10, 3});
                     f.write("rewards", H5T_NATIVE_FLOAT, rew.data(), {10, 1});
                     f.write("terminals", H5T_NATIVE_UINT8, bad.data(), {10});
                   }),
               "terminals: row 6 holds 2");
  expect_error(raw("shape.hdf5",
                   [&](RawFile& f) {
                     f.write("observations", H5T_NATIVE_FLOAT, obs.data(), {10, 11});
                     f.write("actions", H5T_NATIVE_FLOAT, act.data(), {10, 3});
                     f.write("rewards", H5T_NATIVE_FLOAT, rew.data(), {5, 2});
                     f.write("terminals", H5T_NATIVE_UINT8, flags.data(), {10});
                   }),
               "rewards: has shape (5, 2), expected (N,) or (N, 1)");
  expect_error((dir / "does_not_exist.hdf5").string(), "no such file");
  {
    std::ofstream(dir / "text.hdf5") << "not an hdf5 file";
  }
  expect_error((dir / "text.hdf5").string(), "not an HDF5 file");
}

TEST(D4rl, TruncatedAndBitFlippedFilesNeverCrashOrReturnGarbage) {
  const auto dir = temp_dir();
  const auto path = (dir / "good.hdf5").string();
  const auto good = random_dataset(5000, 3);
  data::write_d4rl(path, good);
  std::vector<char> bytes(fs::file_size(path));
  std::ifstream(path, std::ios::binary).read(bytes.data(), std::streamsize(bytes.size()));

  // Truncations at many lengths: always a clean error.
  for (double fraction : {0.0, 0.001, 0.1, 0.5, 0.9, 0.999}) {
    const auto cut = (dir / "cut.hdf5").string();
    std::ofstream(cut, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size() * fraction));
    EXPECT_NE(read_error(cut), "") << "truncated at " << fraction;
  }
  // Flipped bytes anywhere: a clean error, or (where the byte was unused) the same data.
  Rng rng(5, "flip");
  int errors = 0;
  for (int trial = 0; trial < 40; ++trial) {
    auto flipped = bytes;
    const std::size_t at = rng.below(flipped.size());
    flipped[at] = char(flipped[at] ^ 0x5a);
    const auto bad = (dir / "flip.hdf5").string();
    std::ofstream(bad, std::ios::binary).write(flipped.data(), std::streamsize(flipped.size()));
    try {
      const auto d = data::read_d4rl(bad);
      data::validate(d);
      EXPECT_EQ(d.observations, good.observations) << "byte " << at;
      EXPECT_EQ(d.actions, good.actions) << "byte " << at;
      EXPECT_EQ(d.rewards, good.rewards) << "byte " << at;
      EXPECT_EQ(d.terminals, good.terminals) << "byte " << at;
    } catch (const Error&) {
      ++errors;
    }
  }
  EXPECT_GT(errors, 20) << "most flips land in checksummed data chunks";
}

// D4RL's medium and expert files keep their behaviour policy as numeric datasets under
// metadata/ (metadata/policy/fc0/weight, …, and metadata/iteration as an int32).
void add_policy_group(data::D4rlDataset& d) {
  using Type = data::MetadataArray::Type;
  d.metadata["policy/nonlinearity"] = "relu";
  d.metadata_arrays["iteration"] = {Type::int32, {}, {200}};
  d.metadata_arrays["policy/fc0/weight"] = {Type::float32, {2, 3}, {1, 2, 3, 4, 5, 6.5}};
  d.metadata_arrays["policy/fc0/bias"] = {Type::float32, {2}, {-0.25, 0.125}};
}

TEST(D4rl, MetadataArraysAreWrittenAsD4rlsPolicyGroupAndReadBack) {
  const auto path = (temp_dir() / "policy_group.hdf5").string();
  auto d = random_dataset(300, 2);
  add_policy_group(d);
  data::write_d4rl(path, d);
  const auto r = data::read_d4rl(path);
  EXPECT_EQ(r.metadata.at("policy/nonlinearity"), "relu");
  EXPECT_EQ(r.metadata.at("iteration"), "200");  // a scalar: text, as every metadata scalar
  const auto& w = r.metadata_arrays.at("policy/fc0/weight");
  EXPECT_EQ(w.shape, (std::vector<std::uint64_t>{2, 3}));
  EXPECT_EQ(w.values, (std::vector<double>{1, 2, 3, 4, 5, 6.5}));
  EXPECT_EQ(r.metadata_arrays.at("policy/fc0/bias").values, (std::vector<double>{-0.25, 0.125}));
  std::map<std::string, std::string> dtypes;
  for (const auto& a : r.arrays) dtypes[a.key] = a.dtype;
  EXPECT_EQ(dtypes.at("metadata/iteration"), "int32");
  EXPECT_EQ(dtypes.at("metadata/policy/fc0/weight"), "float32");

  // What cannot be written is refused before anything is, and the file there stays as it was.
  const auto before = fs::last_write_time(path);
  auto refused = [&](data::D4rlDataset bad) { return testing::error_of([&] { data::write_d4rl(path, bad); }); };
  auto inside = d;
  inside.metadata["policy"] = "medium.safetensors";
  EXPECT_NE(refused(inside).find("metadata/policy is a dataset, so metadata/policy/fc0/bias cannot be written inside it"),
            std::string::npos)
      << refused(inside);
  auto twice = d;
  twice.metadata["iteration"] = "200";
  EXPECT_NE(refused(twice).find("metadata/iteration is given twice"), std::string::npos);
  auto short_values = d;
  short_values.metadata_arrays["policy/fc0/weight"].values.pop_back();
  EXPECT_NE(refused(short_values).find("metadata/policy/fc0/weight holds 5 values; its shape (2, 3) needs 6"),
            std::string::npos);
  auto not_finite = d;
  not_finite.metadata_arrays["policy/fc0/bias"].values[1] = std::nan("");
  EXPECT_NE(refused(not_finite).find("metadata/policy/fc0/bias holds nan, which is not a finite float32"),
            std::string::npos);
  auto empty = d;
  empty.metadata_arrays["policy/fc0/bias"] = {data::MetadataArray::Type::float32, {0}, {}};
  EXPECT_NE(refused(empty).find("metadata/policy/fc0/bias has an empty dimension"), std::string::npos);
  auto fraction = d;
  fraction.metadata_arrays["iteration"].values[0] = 2.5;
  EXPECT_NE(refused(fraction).find("metadata/iteration holds 2.5"), std::string::npos) << refused(fraction);
  EXPECT_EQ(fs::last_write_time(path), before);
  EXPECT_EQ(data::read_d4rl(path).metadata_arrays.at("policy/fc0/weight").values, w.values);
}

TEST(D4rl, H5pyReadsOurFiles) {
  if (std::system("/usr/bin/python3 -c 'import h5py' 2>/dev/null") != 0) GTEST_SKIP() << "python3-h5py not installed";
  const auto path = (temp_dir() / "check.hdf5").string();
  auto d = random_dataset(1200, 4);
  add_policy_group(d);
  data::write_d4rl(path, d);
  const std::string script =
      "import h5py, numpy as np, sys\n"
      "f = h5py.File(sys.argv[1], 'r')\n"
      "assert f['observations'].shape == (1200, 11) and f['observations'].dtype == np.float32\n"
      "assert f['actions'].shape == (1200, 3)\n"
      "assert f['rewards'].shape == (1200,)\n"
      "assert f['terminals'].dtype == np.bool_ and f['timeouts'].dtype == np.bool_\n"
      "assert int(f['terminals'][:].sum()) == " + std::to_string([&] { int s = 0; for (auto t : d.terminals) s += t; return s; }()) + "\n"
      "assert f['infos/qpos'].shape == (1200, 6) and f['infos/action_log_probs'].shape == (1200,)\n"
      "assert f['metadata/kind'][()] == b'medium'\n"
      "assert f['metadata/iteration'][()] == 200 and f['metadata/iteration'].dtype == np.int32\n"
      "assert f['metadata/policy/fc0/weight'].dtype == np.float32\n"
      "assert (f['metadata/policy/fc0/weight'][:] == np.array([[1, 2, 3], [4, 5, 6.5]])).all()\n"
      "assert f['metadata/policy/nonlinearity'][()] == b'relu'\n"
      "assert abs(float(f['rewards'][7]) - " + std::to_string(d.rewards[7]) + ") < 1e-5\n";
  const auto script_path = (temp_dir() / "check.py").string();
  std::ofstream(script_path) << script;
  EXPECT_EQ(std::system(("/usr/bin/python3 " + script_path + " " + path).c_str()), 0);
}

TEST(ReplayBuffer, SamplesRowsUniformlyAndDeterministically) {
  const auto t = data::qlearning_dataset(random_dataset(3000, 6));
  data::ReplayBuffer buffer(t);
  Rng a(1, "sampling"), b(1, "sampling");
  data::SampledBatch x, y;
  buffer.sample(a, 64, x);
  buffer.sample(b, 64, y);
  EXPECT_EQ(x.observations, y.observations);
  // Every sampled row is a row of the set, with its own next observation and reward.
  for (int k = 0; k < 64; ++k) {
    bool found = false;
    for (std::int64_t i = 0; i < t.size && !found; ++i)
      found = t.rewards[i] == x.rewards[k] && t.observations[i * 11] == x.observations[k * 11] &&
              t.next_observations[i * 11 + 3] == x.next_observations[k * 11 + 3];
    EXPECT_TRUE(found) << k;
  }
  // Uniform: the mean sampled index tracks the middle (standard error ~ 0.29 N / √n).
  Rng c(2, "sampling");
  std::vector<int> counts(10, 0);
  for (int k = 0; k < 20000; ++k) ++counts[c.below(t.size) * 10 / t.size];
  for (int n : counts) EXPECT_NEAR(n, 2000, 250);
}

TEST(DatasetBuilder, SamplesOnlyTheNewestRowsOfAFifoCapacityAndContinuesFromRows) {
  // Row i holds reward i, so a sample says which rows it came from.
  data::DatasetBuilder builder(2, 1, 1, 1);
  const double obs[2] = {0, 0}, act[1] = {0}, q[1] = {0};
  for (int i = 0; i < 1000; ++i) builder.append(obs, act, i, obs, false, false, q, q, 0);
  Rng rng(3, "sampling");
  data::SampledBatch batch;
  float low = 1e9f, high = -1e9f;
  for (int k = 0; k < 50; ++k) {
    builder.sample(rng, 64, batch, 300);
    for (float r : batch.rewards) low = std::min(low, r), high = std::max(high, r);
  }
  EXPECT_GE(low, 700.0f);  // only the newest 300 rows
  EXPECT_LE(low, 705.0f);  // and all of them
  EXPECT_EQ(high, 999.0f);
  // A capacity above the rows, or none, samples every row, with the same draws.
  Rng r1(4, "sampling"), r2(4, "sampling");
  data::SampledBatch all, capped;
  builder.sample(r1, 64, all);
  builder.sample(r2, 64, capped, 5000);
  EXPECT_EQ(all.rewards, capped.rewards);
  // A builder continued from a dataset holds its rows and appends after them.
  data::DatasetBuilder continued(builder.dataset(), 2000);
  continued.append(obs, act, 1000, obs, true, false, q, q, 0);
  EXPECT_EQ(continued.rows(), 1001);
  EXPECT_EQ(continued.dataset().rewards[999], 999.0f);
  EXPECT_EQ(continued.dataset().terminals[1000], 1);
  data::D4rlDataset broken = builder.dataset();
  broken.rewards.pop_back();
  EXPECT_THROW(data::DatasetBuilder(broken, 0), Error);
}

}  // namespace
}  // namespace edac
