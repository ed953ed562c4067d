// Sweep files: expansion order and labels, the run id (the same config gives the same id from
// any directory or machine; what changes results changes it), Slurm's time and memory forms,
// and the report's use of run curves.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "sweep/cell_filter.h"
#include "sweep/slurm.h"
#include "sweep/spec.h"
#include "train/config.h"

namespace edac {
namespace {
namespace fs = std::filesystem;

std::string write_sweep(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/edac_sweep_" + name + ".yaml";
  std::ofstream(path) << text;
  return path;
}

TEST(Sweep, GridIsACartesianProductCrossedWithRunsLastKeyFastest) {
  const auto spec = sweep::load_sweep(write_sweep("product",
                                                  "preset: edac/halfcheetah-medium\n"
                                                  "runs: [{temperature: learned}, {temperature: fixed, alpha: 0.1}]\n"
                                                  "grid: {num_critics: [2, 5], train_seed: [0, 1, 2]}\n"));
  ASSERT_EQ(spec.cells.size(), 12u);
  EXPECT_EQ(spec.name, "edac_sweep_product");
  EXPECT_EQ(spec.cells[0].label, "temperature=learned num_critics=2 train_seed=0");
  EXPECT_EQ(spec.cells[1].label, "temperature=learned num_critics=2 train_seed=1");
  EXPECT_EQ(spec.cells[3].label, "temperature=learned num_critics=5 train_seed=0");
  EXPECT_EQ(spec.cells[6].label, "temperature=fixed alpha=0.1 num_critics=2 train_seed=0");
  // The preset applies below the cell's keys; cpus_per_run sets threads.
  EXPECT_EQ(spec.cells[6].config.num_critics, 2);
  EXPECT_EQ(spec.cells[6].config.temperature, "fixed");
  EXPECT_DOUBLE_EQ(spec.cells[6].config.alpha, 0.1);
  EXPECT_EQ(spec.cells[6].config.env_name, "halfcheetah-medium-v2");
  EXPECT_EQ(spec.cells[6].config.threads, 1);
}

TEST(Sweep, OnlySelectsCellsByTheirResolvedConfigOrTheirOwnKeys) {
  const auto spec = sweep::load_sweep(write_sweep("only",
                                                  "preset: edac/halfcheetah-medium\n"
                                                  "runs: [{eta: 1}, {preset: sac-n/halfcheetah-medium}]\n"
                                                  "grid: {train_seed: [0, 1, 2]}\n"));
  auto labels = [&](const std::vector<std::string>& filters) {
    std::vector<std::string> out;
    for (const sweep::Cell& c : sweep::select_cells(spec, filters)) out.push_back(c.label);
    return out;
  };
  EXPECT_EQ(labels({}).size(), 6u);
  // A resolved key the cells do not set (algorithm comes from the presets), numbers as numbers.
  EXPECT_EQ(labels({"algorithm=sac-n", "train_seed=2.0"}),
            std::vector<std::string>{"preset=sac-n/halfcheetah-medium train_seed=2"});
  // Values of one key are alternatives; different keys must all hold.
  EXPECT_EQ(labels({"train_seed=0", "train_seed=1", "eta=1.0"}),
            (std::vector<std::string>{"eta=1 train_seed=0", "eta=1 train_seed=1"}));
  // The preset a cell was resolved from, its own or the sweep's.
  EXPECT_EQ(labels({"preset=sac-n/halfcheetah-medium"}).size(), 3u);
  EXPECT_EQ(labels({"preset=edac/halfcheetah-medium"}),
            (std::vector<std::string>{"eta=1 train_seed=0", "eta=1 train_seed=1", "eta=1 train_seed=2"}));
  // Booleans by value; a key no cell sets, as config.yaml has it.
  EXPECT_EQ(labels({"normalize=no"}).size(), 6u);
  auto error = [&](const std::vector<std::string>& filters) {
    try {
      sweep::select_cells(spec, filters);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error({"num_critics=7"}).find("--only num_critics=7 matches no cell of " + spec.path +
                                          "; its cells have num_critics = 10"),
            std::string::npos)
      << error({"num_critics=7"});
  EXPECT_NE(error({"algorithm=sac-n", "eta=1"}).find("no cell of " + spec.path + " has all of these"), std::string::npos);
  // A mistyped alternative beside a right one is refused, not dropped.
  EXPECT_NE(error({"train_seed=0", "train_seed=11"}).find("--only train_seed=11 matches no cell"), std::string::npos)
      << error({"train_seed=0", "train_seed=11"});
  EXPECT_NE(error({"num_critic=10"}).find("did you mean 'num_critics'?"), std::string::npos);
  EXPECT_NE(error({"=1"}).find("expected KEY=VALUE"), std::string::npos);
  // A learner key its cells' learners do not read selects nothing by its default: config.yaml
  // keeps cql_alpha's default for EDAC, but EDAC does not use it.
  EXPECT_NE(error({"cql_alpha=5"}).find("'cql_alpha' is a key no learner of its cells reads (edac, sac-n)"),
            std::string::npos)
      << error({"cql_alpha=5"});
  const auto mixed = sweep::load_sweep(write_sweep("only_learner_keys",
                                                   "runs: [{preset: edac/halfcheetah-medium}, "
                                                   "{preset: cql/hopper-medium}]\n"));
  const std::vector<sweep::Cell> cql = sweep::select_cells(mixed, {"cql_alpha=10"});
  ASSERT_EQ(cql.size(), 1u);
  EXPECT_EQ(cql[0].preset, "cql/hopper-medium");
}

TEST(Sweep, RunIdComesFromTheConfigOnly) {
  train::TrainConfig a;
  a.algorithm = "sac-n";
  a.env_name = "hopper-medium-replay-v2";
  a.train_seed = 3;
  train::resolve_defaults(a);
  const std::string id = sweep::run_id(a);
  EXPECT_EQ(id.rfind("sac-n-hopper-medium-replay-seed3-", 0), 0u) << id;
  EXPECT_EQ(id.size(), std::string("sac-n-hopper-medium-replay-seed3-").size() + 8);
  train::TrainConfig b = a;  // where and how fast do not change results, nor the id
  b.threads = 7;
  b.dataset = "/somewhere/else.hdf5";
  b.run_dir = "elsewhere";
  EXPECT_EQ(sweep::run_id(b), id);
  train::TrainConfig c = a;  // what changes results changes the id
  c.num_critics = a.num_critics + 1;
  EXPECT_NE(sweep::run_id(c), id);
  c = a;
  c.train_seed = 4;
  EXPECT_NE(sweep::run_id(c), id);
  // The same file from another working directory gives the same ids.
  const std::string path = write_sweep("cwd", "grid: {train_seed: [0, 1]}\n");
  const auto here = sweep::load_sweep(path);
  const fs::path before = fs::current_path();
  fs::current_path(fs::temp_directory_path());
  const auto there = sweep::load_sweep(path);
  fs::current_path(before);
  ASSERT_EQ(here.cells.size(), 2u);
  EXPECT_EQ(here.cells[0].id, there.cells[0].id);
  EXPECT_EQ(here.cells[1].id, there.cells[1].id);
  EXPECT_NE(here.cells[0].id, here.cells[1].id);
}

TEST(Sweep, RunIdsOfExistingSweepsStayTheSameAcrossEdacVersions) {
  // sweeps/first-real-sweep.yaml's runs, as its sweep directory has named them since
  // 2026-12-21: a newer edac (a config key added since, left at its default) must find them.
  const auto spec = sweep::load_sweep(write_sweep("golden",
                                                  "name: first-real-sweep\n"
                                                  "base: {precision: bf16, num_critics: 10, num_epochs: 500, "
                                                  "num_updates_on_epoch: 1000, eval_every: 5, eval_episodes: 10}\n"
                                                  "runs:\n  - {preset: edac/halfcheetah-medium, eta: 1}\n"
                                                  "  - {preset: sac-n/halfcheetah-medium}\n"
                                                  "grid: {train_seed: [0, 1]}\n"
                                                  "resources: {cpus_per_run: 1, mem: 4G}\n"));
  std::vector<std::string> ids;
  for (const auto& cell : spec.cells) ids.push_back(cell.id);
  EXPECT_EQ(ids, (std::vector<std::string>{
                     "edac-halfcheetah-medium-seed0-43cdffff", "edac-halfcheetah-medium-seed1-7b4e1e5c",
                     "sac-n-halfcheetah-medium-seed0-58fa21bf", "sac-n-halfcheetah-medium-seed1-c0a33e21"}));
  EXPECT_EQ(spec.cells[0].fingerprint, "43cdfffff2cb4b12");
}

TEST(Sweep, AKeyGivenTwiceIsRefusedWithBothLines) {
  auto error_of = [](const std::string& name, const std::string& text) {
    try {
      sweep::load_sweep(write_sweep(name, text));
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string top = error_of("twice_top", "preset: edac/halfcheetah-medium\npreset: sac-n/hopper-medium\n"
                                                "grid: {train_seed: [0]}\n");
  EXPECT_NE(top.find(":2:1: key 'preset' is given twice (first at "), std::string::npos) << top;
  const std::string cell = error_of("twice_run", "runs:\n  - {eta: 1, eta: 2}\n");
  EXPECT_NE(cell.find("runs entry 1 key 'eta' is given twice"), std::string::npos) << cell;
  const std::string grid = error_of("twice_grid", "grid:\n  train_seed: [0]\n  train_seed: [1]\n");
  EXPECT_NE(grid.find("grid key 'train_seed' is given twice"), std::string::npos) << grid;
}

TEST(Sweep, ADatasetAConfigFileGivesIsMadeAbsoluteAsTheCellsOwn) {
  const std::string config = ::testing::TempDir() + "/edac_sweep_with_dataset.yaml";
  std::ofstream(config) << "env_name: halfcheetah-medium-v2\ndataset: data/hc.hdf5\n";
  const auto spec = sweep::load_sweep(write_sweep("config_dataset", "config: " + config + "\ngrid: {train_seed: [0]}\n"));
  ASSERT_EQ(spec.cells.size(), 1u);
  EXPECT_EQ(spec.cells[0].config.dataset, (fs::current_path() / "data/hc.hdf5").lexically_normal().string());
}

TEST(Sweep, StepCountsResolveWithEachCellsUpdatesPerEpoch) {
  // max_timesteps in the base, num_updates_on_epoch in the grid: every cell trains 1500 updates.
  const auto spec = sweep::load_sweep(write_sweep("steps",
                                                  "preset: cql/halfcheetah-medium\n"
                                                  "base: {max_timesteps: 1500, eval_freq: 1500}\n"
                                                  "grid: {num_updates_on_epoch: [500, 1500]}\n"));
  ASSERT_EQ(spec.cells.size(), 2u);
  EXPECT_EQ(spec.cells[0].config.num_epochs, 3);
  EXPECT_EQ(spec.cells[0].config.eval_every, 3);
  EXPECT_EQ(spec.cells[1].config.num_epochs, 1);
  EXPECT_EQ(spec.cells[1].config.eval_every, 1);
}

TEST(Sweep, SlurmTimeAndMemoryForms) {
  EXPECT_EQ(sweep::parse_time_minutes("90", "t"), 90);
  EXPECT_EQ(sweep::parse_time_minutes("30:00", "t"), 30);
  EXPECT_EQ(sweep::parse_time_minutes("30:01", "t"), 31);  // rounded up: never less than asked
  EXPECT_EQ(sweep::parse_time_minutes("1:30:00", "t"), 90);
  EXPECT_EQ(sweep::parse_time_minutes("2-00:00:00", "t"), 2 * 24 * 60);
  EXPECT_EQ(sweep::parse_time_minutes("1-12", "t"), 36 * 60);
  EXPECT_EQ(sweep::parse_time_minutes("1-00:30", "t"), 24 * 60 + 30);
  for (const char* bad : {"", "2h", "1:2:3:4", "-5", "0", "1-", "1-2:3:4:5", "::", "1:", "99999999999"})
    EXPECT_THROW(sweep::parse_time_minutes(bad, "t"), Error) << bad;
  EXPECT_EQ(sweep::parse_memory_mb("4G", "m"), 4096);
  EXPECT_EQ(sweep::parse_memory_mb("500", "m"), 500);
  EXPECT_EQ(sweep::parse_memory_mb("1.5G", "m"), 1536);
  EXPECT_EQ(sweep::parse_memory_mb("2048K", "m"), 2);
  EXPECT_EQ(sweep::parse_memory_mb("1T", "m"), 1024 * 1024);
  for (const char* bad : {"", "4Q", "G", "-1G", "0", "nanG", "1e30G"})
    EXPECT_THROW(sweep::parse_memory_mb(bad, "m"), Error) << bad;
}

// The task names squeue and sacct print: one task, or an array's tasks not yet started (sacct
// always prints those as one line), whose runs status must each get their state.
TEST(Sweep, SlurmArrayTaskNames) {
  using V = std::vector<std::size_t>;
  EXPECT_EQ(sweep::parse_array_tasks("12_3").job_id, "12");
  EXPECT_EQ(sweep::parse_array_tasks("12_3").tasks, V({3}));
  EXPECT_EQ(sweep::parse_array_tasks("12_[1-3]").tasks, V({1, 2, 3}));
  EXPECT_EQ(sweep::parse_array_tasks("12_[0,2-3,7]").tasks, V({0, 2, 3, 7}));
  EXPECT_EQ(sweep::parse_array_tasks("4_[1-3%1]").tasks, V({1, 2, 3}));
  EXPECT_EQ(sweep::parse_array_tasks("4_[5]").job_id, "4");
  for (const char* other : {"12", "12.batch", "_3", "12_", "12_x", "12_[]", "12_[3-1]", "12_[1-", "12_[1-3%]",
                            "12_[1-3]x", "a_1", "12_[1,,2]", "12_[0-99999999]", "12_[0-3000000,0-3000000]", "12_3.extern"})
    EXPECT_TRUE(sweep::parse_array_tasks(other).tasks.empty()) << other;
}

TEST(Sweep, PresetInTheGridReplacesTheBasePreset) {
  const auto spec = sweep::load_sweep(write_sweep(
      "presets", "preset: edac/halfcheetah-medium\ngrid: {preset: [edac/hopper-medium, sac-n/walker2d-medium]}\n"));
  ASSERT_EQ(spec.cells.size(), 2u);
  EXPECT_EQ(spec.cells[0].config.env_name, "hopper-medium-v2");
  EXPECT_EQ(spec.cells[0].config.num_critics, 50);  // the paper's N for EDAC on hopper-medium
  EXPECT_EQ(spec.cells[1].config.algorithm, "sac-n");
  EXPECT_EQ(spec.cells[1].config.env_name, "walker2d-medium-v2");
}

}  // namespace
}  // namespace edac
