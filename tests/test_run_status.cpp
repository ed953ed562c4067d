// train::read_run_status, the one reader of a run directory's state: the states a sweep's status,
// the dashboard and reports show, from the files a run writes, and what a run still writing its
// files looks like.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "io/run_lock.h"
#include "train/config.h"
#include "train/run_status.h"

namespace edac {
namespace {
namespace fs = std::filesystem;

struct RunDir {
  std::string dir;
  explicit RunDir(const std::string& name) : dir(::testing::TempDir() + "/edac_run_status_" + name) {
    fs::remove_all(dir);
    fs::create_directories(dir);
    train::TrainConfig c;
    c.num_epochs = 4;
    c.num_updates_on_epoch = 100;
    c.num_critics = 7;
    write("config.yaml", train::to_yaml(c));
  }
  ~RunDir() { fs::remove_all(dir); }
  void write(const std::string& name, const std::string& text, bool append = false) const {
    std::ofstream out(dir + "/" + name, append ? std::ios::app : std::ios::trunc);
    out << text;
  }
  void epochs(int n, double first_score) const {
    for (int e = 1; e <= n; ++e) {
      write("metrics.jsonl",
            "{\"epoch\":" + std::to_string(e) + ",\"updates\":" + std::to_string(100 * e) +
                ",\"normalized_score\":" + std::to_string(first_score + (e == 2 ? 10 : e)) + "}\n",
            true);
      write("timing.jsonl",
            "{\"epoch\":" + std::to_string(e) + ",\"updates\":" + std::to_string(100 * e) +
                ",\"updates_per_s\":50.0,\"wall_s\":" + std::to_string(2 * e) + "}\n",
            true);
    }
  }
  void summary(const std::string& status, long long updates) const {
    write("summary.json", "{\"status\":\"" + status + "\",\"updates\":" + std::to_string(updates) + "}\n");
  }
};

TEST(RunStatus, ADirectoryWithoutConfigIsNotStarted) {
  EXPECT_EQ(train::read_run_status(::testing::TempDir() + "/edac_no_such_run").state, train::RunState::not_started);
}

TEST(RunStatus, FinishedRunHasItsProgressScoresAndConfig) {
  const RunDir run("finished");
  run.epochs(4, 20.0);
  run.summary("finished", 400);
  const train::RunStatus s = train::read_run_status(run.dir);
  EXPECT_EQ(s.state, train::RunState::finished) << s.reason;
  EXPECT_EQ(s.updates_done, 400);
  EXPECT_EQ(s.updates_planned, 400);
  EXPECT_EQ(s.epochs_done, 4);
  EXPECT_EQ(s.evaluations, 4);
  EXPECT_DOUBLE_EQ(s.last_score, 24.0);
  EXPECT_DOUBLE_EQ(s.best_score, 30.0);  // epoch 2
  EXPECT_EQ(s.best_epoch, 2);
  EXPECT_DOUBLE_EQ(s.updates_per_s, 50.0);
  EXPECT_EQ(s.config.num_critics, 7);
  EXPECT_EQ(s.config_values.at("num_critics"), "7");
  EXPECT_TRUE(std::isnan(s.eta_s()));
}

TEST(RunStatus, RunHoldingItsLockIsRunningWithItsPidAndEtaAndAHalfWrittenLineIsSkipped) {
  const RunDir run("running");
  run.epochs(2, 0.0);
  run.write("metrics.jsonl", "{\"epoch\":3,\"upda", true);  // being written now
  run.summary("interrupted", 200);                           // from an earlier stop, then resumed
  const io::RunDirectoryLock lock(run.dir);
  const train::RunStatus s = train::read_run_status(run.dir);
  EXPECT_EQ(s.state, train::RunState::running) << s.reason;
  EXPECT_EQ(s.pid, ::getpid());
  EXPECT_EQ(s.updates_done, 200);
  EXPECT_DOUBLE_EQ(s.eta_s(), 200 / 50.0);
}

TEST(RunStatus, StoppedKilledAndFailedRunsAreToldApart) {
  {
    const RunDir run("interrupted");
    run.epochs(2, 0.0);
    run.summary("interrupted", 250);
    const train::RunStatus s = train::read_run_status(run.dir);
    EXPECT_EQ(s.state, train::RunState::interrupted);
    EXPECT_EQ(s.updates_done, 250);  // the summary counts the updates past the last epoch
    EXPECT_EQ(s.reason, "");
  }
  {
    const RunDir run("killed");
    run.epochs(2, 0.0);
    const train::RunStatus s = train::read_run_status(run.dir);
    EXPECT_EQ(s.state, train::RunState::interrupted);
    EXPECT_EQ(s.reason, "killed: no summary.json");
  }
  {
    const RunDir run("killed_after_resume");
    run.epochs(3, 0.0);
    run.summary("interrupted", 150);  // the first stop; the resumed process was killed later
    EXPECT_EQ(train::read_run_status(run.dir).reason, "killed: metrics past summary.json");
  }
  {
    // Killed hard between two evaluations: the summary of the last evaluation says "running".
    const RunDir run("killed_while_running");
    run.epochs(3, 0.0);
    run.summary("running", 200);
    const train::RunStatus s = train::read_run_status(run.dir);
    EXPECT_EQ(s.state, train::RunState::interrupted);
    EXPECT_EQ(s.reason, "killed while running");
    EXPECT_EQ(s.updates_done, 300);
  }
  {
    const RunDir run("failed");
    run.epochs(1, 0.0);
    run.summary("failed", 130);
    EXPECT_EQ(train::read_run_status(run.dir).state, train::RunState::failed);
  }
}

TEST(RunStatus, DamagedFilesMakeTheRunUnreadableWithTheReason) {
  {
    const RunDir run("bad_config");
    run.write("config.yaml", "num_critics: [1, 2\n");
    const train::RunStatus s = train::read_run_status(run.dir);
    EXPECT_EQ(s.state, train::RunState::unreadable);
    EXPECT_NE(s.reason.find("config.yaml"), std::string::npos) << s.reason;
  }
  {
    const RunDir run("bad_summary");
    run.epochs(4, 0.0);
    run.write("summary.json", "{\"stat");
    const train::RunStatus s = train::read_run_status(run.dir);
    EXPECT_EQ(s.state, train::RunState::unreadable);
    EXPECT_NE(s.reason.find("summary.json"), std::string::npos) << s.reason;
  }
  {
    // A status no edac writes (a reader's own states among them) is not taken for one.
    for (const std::string status : {"paused", "not started", "unreadable", "Finished"}) {
      const RunDir run("odd_status");
      run.epochs(4, 0.0);
      run.summary(status, 400);
      const train::RunStatus s = train::read_run_status(run.dir);
      EXPECT_EQ(s.state, train::RunState::unreadable) << status;
      EXPECT_NE(s.reason.find("unknown status '" + status + "'"), std::string::npos) << s.reason;
    }
  }
}

TEST(RunStatus, JsonlRowsAreReadAgainOnlyWhereTheFileChanged) {
  const RunDir run("rows");
  const std::string path = run.dir + "/m.jsonl";
  auto values = [&] {
    std::vector<int> out;
    for (const auto& row : *train::read_complete_jsonl_rows(path)) out.push_back(row.at("v").get<int>());
    return out;
  };
  EXPECT_TRUE(values().empty());  // no file yet
  run.write("m.jsonl", "{\"v\":1}\n{\"v\":2}\n");
  EXPECT_EQ(values(), (std::vector<int>{1, 2}));
  const auto kept = train::read_complete_jsonl_rows(path);
  EXPECT_EQ(train::read_complete_jsonl_rows(path), kept);  // unchanged: the same rows, not parsed again
  run.write("m.jsonl", "{\"v\":3", true);                  // a line being written
  EXPECT_EQ(values(), (std::vector<int>{1, 2}));
  run.write("m.jsonl", "}\n{\"v\":4}\n", true);           // ... and finished, with one more
  EXPECT_EQ(values(), (std::vector<int>{1, 2, 3, 4}));
  // Rewritten in place, longer, with other rows (not a resume's same rows): read whole again.
  run.write("m.jsonl", "{\"v\":7}\n{\"v\":8}\n{\"v\":9}\n{\"v\":10}\n{\"v\":11}\n");
  EXPECT_EQ(values(), (std::vector<int>{7, 8, 9, 10, 11}));
  // Cut back (a resume to its checkpoint), then replaced by another file.
  fs::resize_file(path, 16);
  EXPECT_EQ(values(), (std::vector<int>{7, 8}));
  fs::remove(path);
  run.write("m.jsonl", "{\"v\":5}\n");
  EXPECT_EQ(values(), (std::vector<int>{5}));
  fs::remove(path);
  EXPECT_TRUE(values().empty());
}

}  // namespace
}  // namespace edac
