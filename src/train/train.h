// `edac train`: one offline training run. Resolves and validates the dataset, builds the
// learner, and runs epochs of updates with evaluation, metrics (JSON lines, CSV, TensorBoard),
// checkpoints and a summary in the run directory. A run stopped at any moment resumes from its
// newest checkpoint with bit-identical weights and metrics.
//
// Run directory:
//   config.yaml          the resolved config (edac train --config config.yaml runs it again)
//   metrics.jsonl/.csv   one row per epoch: update means, evaluation when there was one
//   timing.jsonl         wall time and updates/s per epoch (the only non-deterministic output)
//   events.out.tfevents.edac   TensorBoard scalars
//   checkpoints/step_<updates>.safetensors   the newest keep_checkpoints, plus best.safetensors
//   summary.json         status, last and best normalised score (CORL's "last" and "best")
#pragma once
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "data/transitions.h"
#include "train/config.h"
#include "train/run_state.h"

namespace edac::train {

struct TrainResult {
  std::string run_dir;
  RunState status = RunState::finished;  // finished or interrupted (running: a sweep task found it running elsewhere)
  long long updates = 0;
  int epochs = 0;
  double last_score = 0, last_return = 0;  // the final evaluation (NaN if none yet)
  double best_score = 0, best_return = 0;
  int best_epoch = 0;
  double wall_s = 0;
  std::string dataset_path;
};

struct TrainHooks {
  std::function<bool()> stop_requested;  // polled after every update (SIGINT/SIGTERM)
  std::function<void(const std::string&)> message;  // a line for the user (stderr)
  // After each epoch, once its row is in metrics.jsonl and its checkpoints are written: that
  // row as JSON text (the Python module's per-epoch callback).
  std::function<void(const std::string&)> epoch_done;
};

// A new run. Refuses an existing run directory unless `overwrite`.
TrainResult train(const TrainConfig& config, bool overwrite, const TrainHooks& hooks);

// Continues the run in `run_dir` from its newest checkpoint. `overrides` may change only
// threads, eval_envs, progress and num_epochs (to extend a finished run).
TrainResult resume(const std::string& run_dir, const std::vector<std::pair<std::string, std::string>>& overrides,
                   const TrainHooks& hooks);

// The memory the learner of `config` needs, as train() checks it against the machine before
// starting (bytes, an estimate): for sweeps to check each run against its resources first.
double estimated_memory_bytes(const TrainConfig& config);

// The newest step checkpoint of a run directory (empty if none).
std::string newest_checkpoint(const std::string& run_dir);

}  // namespace edac::train
