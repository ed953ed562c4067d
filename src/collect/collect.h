// Making D4RL-style datasets on our environments (docs/d4rl.md#how-d4rl-made-its-datasets).
//
// `collect_train`: online SAC (the SAC-N learner with N = 2 critics and eta = 0) with rlkit's
// settings as D4RL used them: 2 × 256 networks, batch 256, lr 3e-4, γ 0.99, τ 5e-3, learned
// temperature, 1000 uniform-random warm-up steps, one gradient step per env step. Every
// `checkpoint_every` steps it evaluates the deterministic policy and saves the actor, and it
// writes every transition in insertion order as a D4RL file (`buffer.hdf5`; the full-replay
// data are its newest buffer_size rows, the medium-replay data the buffer_size rows up to the
// medium checkpoint). Its state is saved at episode ends (`state.safetensors`), so a stopped or
// killed run resumes exactly. When training ends it runs `select_policies`.
//
// `select_policies`: chooses the medium and expert policies among a run's checkpoints by the
// return of the data each would make (actions sampled, as datasets are made): the checkpoint
// nearest the target return (default: the mean return of D4RL's own medium / expert file, the
// number papers are held against), within ±2 (medium) / ±4 (expert) normalised points when
// any is (docs/datasets.md#choosing-the-behaviour-policies).
//
// `collect_dataset`: random (uniform actions), medium / expert (actions sampled from the
// stochastic policy), medium-expert (medium up to its last complete episode, then expert,
// cut to 2 × size), medium-replay / full-replay (the replay buffer of a collect_train run
// when its medium checkpoint was taken / when it ended).
// Episodes as D4RL's collect_data.py: timeouts at step 1000 (even if the robot also fell),
// terminals otherwise; whole episodes appended, then the rows cut to `size`, so the last
// episode is usually partial. Results depend only on the seed, not on the number of envs.
#pragma once
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "nn/actor.h"
#include "nn/gemm.h"

namespace edac::collect {

struct CollectTrainOptions {
  std::string env;
  std::int64_t steps = 1000000;
  std::string out_dir;
  std::uint64_t seed = 0;
  int start_steps = 1000;
  int batch_size = 256;
  // rlkit's replay capacity: updates sample from the newest buffer_size transitions (all rows
  // are still kept for buffer.hdf5), and full-replay is those newest rows.
  std::int64_t buffer_size = 1000000;
  int checkpoint_every = 10000;
  // The full state (learner, replay buffer, random streams) is saved to state.safetensors at
  // the first episode end at or after every multiple of this, and when a stop is requested.
  int state_every = 50000;
  int eval_episodes = 5;
  std::int64_t select_dataset_rows = 1000000;  // SelectOptions::dataset_rows of the choice at the end
  std::vector<int> hidden = {256, 256};
  // Of the SAC updates' GEMM inputs (nn/gemm.h; docs/datasets.md#bf16): fixed for the run, as
  // it changes every result; evaluation, selection and the datasets run in fp32 either way.
  nn::Precision precision = nn::Precision::fp32;
  int threads = 0;
  bool overwrite = false;
};

// The returns select_policies aims at, in the dataset's own return (sampled actions). Unset:
// the mean return of D4RL's v2 medium / expert file of the env (data/d4rl-v2-datasets.json).
struct SelectTargets {
  std::optional<double> medium_return, expert_return;
};

struct SelectOptions {
  std::string run_dir;
  SelectTargets targets;
  int episodes = 20;        // per checkpoint, for every checkpoint
  int finalists = 5;        // the checkpoints nearest each target, estimated again
  std::uint64_t seed = 1;   // the first estimates' episodes (not those of a dataset made with --seed 0)
  // A finalist's data return is the mean return of the very dataset `collect dataset` makes
  // from it with these rows and seed (the defaults of a shipped dataset), so that the file
  // lands where the choice aimed, not only the policy's average episode.
  std::int64_t dataset_rows = 1000000;
  std::uint64_t dataset_seed = 0;
  int threads = 0;
};

// One checkpoint's data return: the mean return of `episodes` episodes with sampled actions.
struct DataReturn {
  std::int64_t step = 0;
  std::string file;
  double mean_return = 0, normalized_score = 0;
  int episodes = 0;  // the episodes behind the estimate (a finalist's: the dataset's complete ones)
};

struct PolicyChoice {
  DataReturn chosen;          // its dataset's return
  double target_return = 0, target_normalized = 0, tolerance_normalized = 0;
  bool within_tolerance = false;
};

struct Selection {
  PolicyChoice medium, expert;
  std::vector<DataReturn> checkpoints;  // every checkpoint, with `episodes` episodes
};

// Writes medium.safetensors, expert.safetensors and selection.json into the run directory and
// the chosen steps into its collect.json (medium_step decides the medium-replay rows).
Selection select_policies(const SelectOptions& options, const std::function<void(const std::string&)>& progress = {});

struct CheckpointRecord {
  std::int64_t step = 0;
  double eval_return = 0, normalized_score = 0;
  std::string file;
};

struct CollectTrainResult {
  std::vector<CheckpointRecord> checkpoints;
  Selection selection;           // when training finished
  double seconds = 0;            // training time, over all resumes
  std::int64_t steps_done = 0;
  bool interrupted = false;      // stopped on request; resume_collect_train continues it
};

// `progress` (may be empty) is called after every checkpoint. When `stop_requested` returns
// true, the run saves its state at the end of the current episode and returns (interrupted).
CollectTrainResult collect_train(const CollectTrainOptions& options, const SelectTargets& targets = {},
                                 const std::function<void(const CheckpointRecord&)>& progress = {},
                                 const std::function<bool()>& stop_requested = {});

// Continues a collect_train run from its last saved state, exactly as if it had never stopped
// (same buffer, policies and log, for the same binary). `steps` > 0 replaces the run's number
// of steps (to extend a finished run); `threads` > 0 the thread count (results do not depend
// on it). Later checkpoints than the state's are redone.
CollectTrainResult resume_collect_train(const std::string& run_dir, std::int64_t steps, int threads,
                                        const SelectTargets& targets = {},
                                        const std::function<void(const CheckpointRecord&)>& progress = {},
                                        const std::function<bool()>& stop_requested = {});

struct CollectDatasetOptions {
  std::string env;
  std::string kind;  // random, medium, expert, medium-expert, medium-replay, full-replay
  std::string out;
  std::int64_t size = 1000000;
  std::uint64_t seed = 0;
  std::string medium_policy, expert_policy;  // actor files (medium, expert, medium-expert)
  std::string run_dir;                       // a collect_train directory (medium-replay, full-replay)
  int num_envs = 0;                          // 0: every core
  bool overwrite = false;
};

struct CollectDatasetResult {
  std::int64_t rows = 0, episodes = 0;
  double mean_return = 0;  // complete episodes
};

CollectDatasetResult collect_dataset(const CollectDatasetOptions& options);

// The mean return of the complete episodes of the `size`-row medium or expert dataset that
// collect_dataset makes from `actor` with `seed`, without keeping its rows.
struct DatasetReturn {
  double mean_return = 0;
  int episodes = 0;
};
DatasetReturn dataset_return(const std::string& env_name, const nn::TanhGaussianActor<float>& actor,
                             std::int64_t size, std::uint64_t seed, int num_envs);

}  // namespace edac::collect
