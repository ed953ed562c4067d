// A training run's checkpoint: the learner's state under "learner.*", the evaluation actor
// (observation normalisation folded in) under the actor file's names, so a checkpoint is also
// a policy file, and the run's counters, streams and file offsets in the metadata, with a
// checksum over all tensor data.
#pragma once
#include "core/error.h"
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "algo/learner.h"
#include "core/rng.h"
#include "core/state_visitor.h"
#include "nn/actor.h"
#include "train/config.h"
#include "train/dataset.h"

namespace edac::train {

// The files a run writes beside config.yaml and checkpoints/, by name in one place: the four it
// appends to (each one's length is part of the run's state, and a resume cuts it back to that)
// and its summary. --overwrite removes exactly these (and the checkpoints).
constexpr const char* kMetricsJsonlFile = "metrics.jsonl";
constexpr const char* kMetricsCsvFile = "metrics.csv";
constexpr const char* kTimingFile = "timing.jsonl";
constexpr const char* kEventsFile = "events.out.tfevents.edac";  // TensorBoard's
constexpr const char* kSummaryFile = "summary.json";
constexpr const char* kRunOutputFiles[] = {kMetricsJsonlFile, kMetricsCsvFile, kTimingFile, kEventsFile, kSummaryFile};

// Where a run is, beyond the learner's own state.
struct RunProgress {
  int epoch = 0;             // completed epochs
  int update_in_epoch = 0;   // updates done in the current epoch
  std::vector<std::string> metric_names;
  std::vector<double> metric_sums;  // over the current epoch
  Rng sampling_rng;
  bool has_eval = false;
  double last_score = NAN, last_return = NAN;
  double best_score = -INFINITY, best_return = NAN;
  int best_epoch = 0;
  long long metrics_jsonl_bytes = 0, metrics_csv_bytes = 0, timing_bytes = 0, events_bytes = 0;
  double wall_s = 0;
  // Every field by name: the checkpoint stores them as "run.<name>" (io/state_file.h).
  void visit(StateVisitor& visitor);
};

// The actor as evaluated and exported: with the dataset's observation normalisation folded in.
nn::TanhGaussianActor<float> evaluation_actor(const algo::Learner& learner, const PreparedData& data);

void save_checkpoint(const std::string& path, algo::Learner& learner, const RunProgress& state, const TrainConfig& config,
                     const PreparedData& data);
// A resume asking for fewer epochs than the checkpoint has done: not damage, so no older
// checkpoint is offered instead.
struct FewerEpochsThanDone : Error {
  using Error::Error;
};

// Reads and checks a checkpoint (format, checksum, config and dataset fingerprints), then
// fills the learner and the state. Returns a note for the user, or empty. Throws
// FewerEpochsThanDone when config.num_epochs is below the epochs it has done.
std::string load_checkpoint(const std::string& path, algo::Learner& learner, RunProgress& state,
                            const TrainConfig& config, const PreparedData& data);

// The step checkpoints of a run directory, oldest first, by update count.
std::vector<std::pair<long long, std::string>> step_checkpoints(const std::string& run_dir);

}  // namespace edac::train
