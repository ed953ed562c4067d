// edac report's cells from run directories written by hand: which runs make a cell (the default
// columns keep methods apart), seeds cut to the shortest as CORL cuts them, population std, no
// ± for one seed, and the score-against-N data in numeric order, one series per other setting.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "sweep/report.h"
#include "train/config.h"

namespace edac {
namespace {
namespace fs = std::filesystem;

const std::string kRoot = ::testing::TempDir() + "/edac_report_runs";

// A finished run: `scores` evaluated every 1000 updates.
void write_run(const std::string& name, train::TrainConfig c, const std::vector<double>& scores) {
  const fs::path dir = fs::path(kRoot) / name;
  fs::create_directories(dir);
  c.num_epochs = static_cast<int>(scores.size());
  c.num_updates_on_epoch = 1000;
  train::resolve_defaults(c);
  std::ofstream(dir / "config.yaml") << train::to_yaml(c);
  std::ofstream metrics(dir / "metrics.jsonl");
  for (std::size_t e = 0; e < scores.size(); ++e)
    metrics << nlohmann::json{{"epoch", e + 1}, {"updates", 1000 * (e + 1)}, {"normalized_score", scores[e]}}.dump()
            << "\n";
  std::ofstream(dir / "summary.json") << nlohmann::json{{"status", "finished"}, {"updates", 1000 * scores.size()}}.dump();
}

nlohmann::json read_json(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

std::vector<std::string> run_dirs(const std::vector<std::string>& names) {
  std::vector<std::string> dirs;
  for (const auto& n : names) dirs.push_back(kRoot + "/" + n);
  return dirs;
}

sweep::ReportOptions options(const std::string& out) {
  sweep::ReportOptions o;
  o.out_dir = kRoot + "/" + out;
  o.formats = "md,csv";
  o.last_k = 2;
  return o;
}

class Report : public ::testing::Test {
 protected:
  void SetUp() override { fs::remove_all(kRoot); }
  void TearDown() override { fs::remove_all(kRoot); }
};

TEST_F(Report, SeedsAreCutToTheShortestWithPopulationStdAndOneSeedHasNoSpread) {
  train::TrainConfig c;
  c.algorithm = "edac";
  c.env_name = "halfcheetah-medium-v2";
  c.train_seed = 0;
  write_run("s0", c, {10, 30, 20});
  c.train_seed = 1;
  write_run("s1", c, {20, 40, 50, 90, 70});  // longer: cut at 3000 updates, where it scored 50
  c.algorithm = "sac-n";
  c.eta = 0;
  c.train_seed = 0;
  write_run("n0", c, {5});
  const auto result = sweep::write_report(run_dirs({"s0", "s1", "n0"}), options("out"));
  const nlohmann::json report = read_json(kRoot + "/out/report.json");
  EXPECT_EQ(report["group_by"], "algorithm");
  ASSERT_EQ(report["cells"].size(), 2u);
  const nlohmann::json& edac = report["cells"][0];
  EXPECT_EQ(edac["group"], "edac");
  EXPECT_EQ(edac["at_updates"], 3000);
  EXPECT_EQ(edac["max_updates"], 5000);
  EXPECT_DOUBLE_EQ(edac["last"]["mean"].get<double>(), 35.0);  // 20 and 50, not 20 and 70
  EXPECT_DOUBLE_EQ(edac["last"]["std"].get<double>(), 15.0);   // population std
  EXPECT_DOUBLE_EQ(edac["best"]["mean"].get<double>(), 40.0);  // 30 and 50, not 30 and 90
  EXPECT_DOUBLE_EQ(edac["last_k"]["mean"].get<double>(), 35.0);  // (30 + 20) / 2 and (40 + 50) / 2
  EXPECT_TRUE(report["cells"][1]["last"]["std"].is_null());     // one seed
  EXPECT_NE(result.markdown.find("| halfcheetah-medium | 35.0 ± 15.0 (2 seeds, 3k) |"), std::string::npos)
      << result.markdown;
  EXPECT_NE(result.markdown.find("| 5.0 (1 seed, 1k) |"), std::string::npos) << result.markdown;
  EXPECT_NE(result.markdown.find("taken up to 3k, the shortest"), std::string::npos) << result.markdown;
}

TEST_F(Report, DefaultColumnsKeepMethodsApartAndScoreAgainstNIsInNumericOrder) {
  // An N ablation at two etas, one algorithm: neither eta nor num_critics alone is a method.
  train::TrainConfig c;
  c.algorithm = "edac";
  c.env_name = "hopper-medium-v2";
  std::vector<std::string> names;
  for (int n : {10, 2}) {
    for (double eta : {1.0, 5.0}) {
      c.num_critics = n;
      c.eta = eta;
      const std::string name = "n" + std::to_string(n) + "-eta" + std::to_string(static_cast<int>(eta));
      write_run(name, c, {static_cast<double>(n) + eta});
      names.push_back(name);
    }
  }
  sweep::write_report(run_dirs(names), options("ablation"));
  const nlohmann::json report = read_json(kRoot + "/ablation/report.json");
  EXPECT_EQ(report["group_by"], "eta,num_critics");
  std::vector<std::string> groups;
  for (const auto& cell : report["cells"]) groups.push_back(cell["group"]);
  EXPECT_EQ(groups, (std::vector<std::string>{"eta=1.0 num_critics=2", "eta=1.0 num_critics=10",
                                              "eta=5.0 num_critics=2", "eta=5.0 num_critics=10"}));
  const nlohmann::json versus = read_json(kRoot + "/ablation/final_vs.json");
  std::vector<std::string> series;
  for (const auto& s : versus["series"]) {
    if (s["x_key"] != "num_critics") continue;
    series.push_back(s["series"]);
    ASSERT_EQ(s["points"].size(), 2u);
    EXPECT_EQ(s["points"][0]["x"], 2);  // a number, before 10
    EXPECT_EQ(s["points"][1]["x"], 10);
  }
  EXPECT_EQ(series, (std::vector<std::string>{"edac eta=1.0", "edac eta=5.0"}));
  // A key that does not describe one method is named, with the keys that would.
  auto o = options("by_eta");
  o.group_by = "eta";
  const auto merged = sweep::write_report(run_dirs(names), o);
  EXPECT_NE(merged.markdown.find("its runs differ in num_critics, not only in the seed (--group-by more keys to "
                                 "separate them: --group-by eta,num_critics)"),
            std::string::npos)
      << merged.markdown;
}

}  // namespace
}  // namespace edac
