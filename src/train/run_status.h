// What a run directory says about its run, read without writing anything into it: the one
// reader behind `edac sweep status`, the dashboard's runs table and `edac report`, so that
// "running", "finished" or "best score" means the same thing everywhere.
#pragma once
#include <cmath>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "train/config.h"
#include "train/run_state.h"

namespace edac::train {

// One evaluation of a run (a metrics.jsonl row with a normalised score).
struct Evaluation {
  int epoch = 0;
  long long updates = 0;
  double score = NAN;
};

struct RunStatus {
  std::string dir;
  RunState state = RunState::not_started;
  std::string reason;  // why unreadable, or how it was interrupted ("killed: no summary.json")
  int pid = 0;         // the lock holder while running
  TrainConfig config;  // as config.yaml says (valid only once started)
  std::map<std::string, std::string> config_values;  // every key of config.yaml, as its text
  int epochs_done = 0;
  long long updates_done = 0, updates_planned = 0;
  int evaluations = 0;
  double last_score = NAN, best_score = NAN;
  int best_epoch = 0;
  std::vector<Evaluation> curve;  // every evaluation so far, in order (reports, figures)
  double updates_per_s = NAN;  // of the newest epoch
  double wall_s = NAN;         // training time so far
  // Seconds left at the newest epoch's rate, for a run still going; NAN otherwise.
  double eta_s() const;
};

// Reads `dir` (never writes it, never takes its lock). A half-written last line of a JSONL file
// (a run writing it now) is skipped. Never throws for a damaged run: it is `unreadable`.
RunStatus read_run_status(const std::string& dir);

// Each complete line of a JSONL file (metrics.jsonl, timing.jsonl) that is a JSON object, in
// order: a last line without its newline (being written now) and a line that does not parse
// are skipped. A missing file has no rows. The dashboard's curves read metrics this way.
// The rows are kept between calls and only what was appended since is parsed, since the
// dashboard reads every run's files on each poll (a 144-run sweep of 3M updates holds about
// 170 MB of them); a file replaced (another inode), shortened or changed before its end is
// read again whole. Safe to call from several threads.
std::shared_ptr<const std::vector<nlohmann::json>> read_complete_jsonl_rows(const std::string& path);

}  // namespace edac::train
