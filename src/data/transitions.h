// From a D4RL file to what training uses: D4RL's qlearning_dataset transition set, episodes,
// and an in-memory replay buffer.
#pragma once
#include <cstdint>
#include <vector>

#include "core/rng.h"
#include "data/d4rl.h"

namespace edac::data {

// Contiguous float32 arrays, row-major. terminals is 0/1 (D4RL's `terminals` only).
struct TransitionSet {
  std::int64_t size = 0;
  int obs_dim = 0, act_dim = 0;
  std::vector<float> observations, actions, rewards, next_observations, terminals;
};

// Exactly d4rl.qlearning_dataset(env, dataset, terminate_on_end): for i in [0, N−1), the
// transition (obs[i], act[i], obs[i+1], r[i], terminals[i]); a row whose final_timestep holds
// (timeouts[i], or without timeouts the step counter reaching max_episode_steps − 1) is skipped
// unless terminate_on_end. The last row is always dropped; stored next_observations are not used.
TransitionSet qlearning_dataset(const D4rlDataset& dataset, bool terminate_on_end = false, int max_episode_steps = 1000);

struct Episode {
  std::int64_t begin = 0, end = 0;  // rows [begin, end)
  double episode_return = 0;
  bool terminated = false;  // ended by terminals
  bool timed_out = false;   // ended by timeouts
  bool partial = false;     // the trailing rows after the last terminal/timeout
  std::int64_t length() const { return end - begin; }
};

// Episodes split at terminals or timeouts; rows after the last boundary form a partial episode.
std::vector<Episode> split_episodes(const D4rlDataset& dataset);

struct ReturnStats {
  std::int64_t episodes = 0;  // complete episodes (partial ones are not counted)
  double mean = 0, std = 0, min = 0, max = 0;
};
ReturnStats return_stats(const std::vector<Episode>& episodes);

// The returns of a transition set's segments as CORL's return_reward_range cuts them (its
// normalize_reward scale): a segment ends at a terminal or after max_episode_steps rows, and
// the unfinished rows at the end are not one. On qlearning_dataset's rows, which lack each
// timed-out episode's last row, segments do not line up with episodes (docs/algorithms.md).
ReturnStats segment_return_stats(const TransitionSet& transitions, int max_episode_steps);

// A batch of sampled transitions (owned arrays the learner reads through spans).
struct SampledBatch {
  int size = 0;
  std::vector<float> observations, actions, rewards, next_observations, terminals;
};

// Uniform sampling with replacement from a transition set, with the caller's seeded stream.
class ReplayBuffer {
 public:
  explicit ReplayBuffer(TransitionSet transitions);
  std::int64_t size() const { return t_.size; }
  const TransitionSet& transitions() const { return t_; }
  // Fills `batch` with `batch_size` rows drawn uniformly (reusing its storage).
  void sample(Rng& rng, int batch_size, SampledBatch& batch) const;

 private:
  TransitionSet t_;
};

// Builds a dataset row by row in insertion order (online training buffers, collected
// datasets), and samples uniformly from the rows so far.
class DatasetBuilder {
 public:
  DatasetBuilder(int obs_dim, int act_dim, int nq, int nv, std::int64_t reserve_rows = 0);
  // Continues from the rows of `rows` (all arrays present, as a builder makes them).
  DatasetBuilder(D4rlDataset rows, std::int64_t reserve_rows);
  void append(const double* observation, const double* action, double reward, const double* next_observation,
              bool terminal, bool timeout, const double* qpos, const double* qvel, double action_log_prob);
  // Appends row i of another dataset with the same dimensions.
  void append_row(const D4rlDataset& from, std::int64_t i);
  std::int64_t rows() const { return d_.rows; }
  // Uniform over the rows appended so far, or over the newest `newest` of them when > 0 (a
  // first-in-first-out replay buffer of that capacity); next observation = the stored
  // next_observations.
  void sample(Rng& rng, int batch_size, SampledBatch& batch, std::int64_t newest = 0) const;
  const D4rlDataset& dataset() const { return d_; }
  // Keeps the first `rows` rows.
  void truncate(std::int64_t rows);

 private:
  // Calls f(array, values per row) for each of the builder's arrays.
  template <class F>
  void for_each_array(F f);
  void reserve(std::int64_t rows);
  D4rlDataset d_;
};

}  // namespace edac::data
