#include "data/transitions.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace edac::data {

namespace {

// Uniform sampling with replacement of B rows; terminals may be stored as floats or flags.
template <class Flag>
void sample_rows(Rng& rng, int B, std::int64_t size, int O, int A, const float* obs, const float* next,
                 const float* act, const float* rew, const Flag* term, SampledBatch& batch) {
  require(B >= 1, "batch size must be at least 1");
  batch.size = B;
  batch.observations.resize(std::size_t(B) * O);
  batch.next_observations.resize(std::size_t(B) * O);
  batch.actions.resize(std::size_t(B) * A);
  batch.rewards.resize(B);
  batch.terminals.resize(B);
  for (int b = 0; b < B; ++b) {
    const std::size_t k = rng.below(static_cast<std::uint64_t>(size));
    std::copy_n(obs + k * O, O, batch.observations.data() + std::size_t(b) * O);
    std::copy_n(next + k * O, O, batch.next_observations.data() + std::size_t(b) * O);
    std::copy_n(act + k * A, A, batch.actions.data() + std::size_t(b) * A);
    batch.rewards[b] = rew[k];
    batch.terminals[b] = static_cast<float>(term[k]);
  }
}

}  // namespace

TransitionSet qlearning_dataset(const D4rlDataset& d, bool terminate_on_end, int max_episode_steps) {
  TransitionSet t;
  t.obs_dim = d.obs_dim;
  t.act_dim = d.act_dim;
  const std::size_t N = static_cast<std::size_t>(d.rows);
  const std::size_t reserve = N > 0 ? N - 1 : 0;
  t.observations.reserve(reserve * d.obs_dim);
  t.next_observations.reserve(reserve * d.obs_dim);
  t.actions.reserve(reserve * d.act_dim);
  t.rewards.reserve(reserve);
  t.terminals.reserve(reserve);
  int episode_step = 0;
  for (std::size_t i = 0; i + 1 < N; ++i) {
    const bool done = d.terminals[i] != 0;
    const bool final_timestep = d.has_timeouts ? d.timeouts[i] != 0 : episode_step == max_episode_steps - 1;
    if (!terminate_on_end && final_timestep) {
      // D4RL skips the last transition of a timed-out episode.
      episode_step = 0;
      continue;
    }
    if (done || final_timestep) episode_step = 0;
    const float* obs = d.observations.data() + i * d.obs_dim;
    t.observations.insert(t.observations.end(), obs, obs + d.obs_dim);
    t.next_observations.insert(t.next_observations.end(), obs + d.obs_dim, obs + 2 * d.obs_dim);  // row i + 1
    const float* act = d.actions.data() + i * d.act_dim;
    t.actions.insert(t.actions.end(), act, act + d.act_dim);
    t.rewards.push_back(d.rewards[i]);
    t.terminals.push_back(done ? 1.0f : 0.0f);
    ++episode_step;  // D4RL counts after the reset above too
  }
  t.size = static_cast<std::int64_t>(t.rewards.size());
  return t;
}

std::vector<Episode> split_episodes(const D4rlDataset& d) {
  std::vector<Episode> episodes;
  Episode current;
  for (std::int64_t i = 0; i < d.rows; ++i) {
    current.episode_return += d.rewards[i];
    const bool term = d.terminals[i] != 0;
    const bool timeout = d.has_timeouts && d.timeouts[i] != 0;
    if (term || timeout) {
      current.end = i + 1;
      current.terminated = term;
      current.timed_out = timeout && !term;
      episodes.push_back(current);
      current = Episode{};
      current.begin = i + 1;
    }
  }
  if (current.begin < d.rows) {
    current.end = d.rows;
    current.partial = true;
    episodes.push_back(current);
  }
  return episodes;
}

ReturnStats return_stats(const std::vector<Episode>& episodes) {
  ReturnStats s;
  double sum = 0, sq = 0;
  bool first = true;
  for (const auto& e : episodes) {
    if (e.partial) continue;
    ++s.episodes;
    sum += e.episode_return;
    sq += e.episode_return * e.episode_return;
    s.min = first ? e.episode_return : std::min(s.min, e.episode_return);
    s.max = first ? e.episode_return : std::max(s.max, e.episode_return);
    first = false;
  }
  if (s.episodes > 0) {
    s.mean = sum / s.episodes;
    s.std = std::sqrt(std::max(0.0, sq / s.episodes - s.mean * s.mean));
  }
  return s;
}

ReturnStats segment_return_stats(const TransitionSet& t, int max_episode_steps) {
  std::vector<Episode> segments;
  Episode current;
  for (std::int64_t i = 0; i < t.size; ++i) {
    current.episode_return += t.rewards[static_cast<std::size_t>(i)];
    const bool terminal = t.terminals[static_cast<std::size_t>(i)] != 0.0f;
    if (terminal || i + 1 - current.begin == max_episode_steps) {
      current.end = i + 1;
      current.terminated = terminal;
      segments.push_back(current);
      current = Episode{};
      current.begin = i + 1;
    }
  }
  return return_stats(segments);
}

ReplayBuffer::ReplayBuffer(TransitionSet transitions) : t_(std::move(transitions)) {
  require(t_.size >= 1, "the replay buffer needs at least one transition");
}

void ReplayBuffer::sample(Rng& rng, int B, SampledBatch& batch) const {
  sample_rows(rng, B, t_.size, t_.obs_dim, t_.act_dim, t_.observations.data(), t_.next_observations.data(),
              t_.actions.data(), t_.rewards.data(), t_.terminals.data(), batch);
}

DatasetBuilder::DatasetBuilder(int obs_dim, int act_dim, int nq, int nv, std::int64_t reserve_rows) {
  d_.obs_dim = obs_dim;
  d_.act_dim = act_dim;
  d_.nq = nq;
  d_.nv = nv;
  d_.has_next_observations = d_.has_timeouts = true;
  reserve(reserve_rows);
}

DatasetBuilder::DatasetBuilder(D4rlDataset rows, std::int64_t reserve_rows) : d_(std::move(rows)) {
  const std::size_t n = static_cast<std::size_t>(d_.rows);
  require(d_.observations.size() == n * d_.obs_dim && d_.next_observations.size() == n * d_.obs_dim &&
              d_.actions.size() == n * d_.act_dim && d_.qpos.size() == n * d_.nq && d_.qvel.size() == n * d_.nv &&
              d_.rewards.size() == n && d_.terminals.size() == n && d_.timeouts.size() == n &&
              d_.action_log_probs.size() == n,
          "DatasetBuilder: the arrays do not have the given number of rows");
  d_.has_next_observations = d_.has_timeouts = true;
  reserve(std::max<std::int64_t>(reserve_rows, d_.rows));
}

template <class F>
void DatasetBuilder::for_each_array(F f) {
  f(d_.observations, d_.obs_dim);
  f(d_.next_observations, d_.obs_dim);
  f(d_.actions, d_.act_dim);
  f(d_.qpos, d_.nq);
  f(d_.qvel, d_.nv);
  f(d_.rewards, 1);
  f(d_.terminals, 1);
  f(d_.timeouts, 1);
  f(d_.action_log_probs, 1);
}

void DatasetBuilder::reserve(std::int64_t rows) {
  for_each_array([&](auto& v, int width) { v.reserve(static_cast<std::size_t>(rows) * width); });
}

void DatasetBuilder::append(const double* obs, const double* act, double reward, const double* next_obs, bool terminal,
                            bool timeout, const double* qpos, const double* qvel, double log_prob) {
  auto push = [](std::vector<float>& v, const double* x, int n) {
    for (int i = 0; i < n; ++i) v.push_back(static_cast<float>(x[i]));
  };
  push(d_.observations, obs, d_.obs_dim);
  push(d_.next_observations, next_obs, d_.obs_dim);
  push(d_.actions, act, d_.act_dim);
  push(d_.qpos, qpos, d_.nq);
  push(d_.qvel, qvel, d_.nv);
  d_.rewards.push_back(static_cast<float>(reward));
  d_.terminals.push_back(terminal ? 1 : 0);
  d_.timeouts.push_back(timeout ? 1 : 0);
  d_.action_log_probs.push_back(static_cast<float>(log_prob));
  ++d_.rows;
}

void DatasetBuilder::append_row(const D4rlDataset& f, std::int64_t i) {
  const std::size_t k = static_cast<std::size_t>(i);
  auto push = [](std::vector<float>& to, const std::vector<float>& from, std::size_t row, int width) {
    if (width > 0 && !from.empty()) to.insert(to.end(), from.begin() + row * width, from.begin() + (row + 1) * width);
  };
  push(d_.observations, f.observations, k, d_.obs_dim);
  push(d_.next_observations, f.next_observations, k, d_.obs_dim);
  push(d_.actions, f.actions, k, d_.act_dim);
  push(d_.qpos, f.qpos, k, d_.nq);
  push(d_.qvel, f.qvel, k, d_.nv);
  d_.rewards.push_back(f.rewards[k]);
  d_.terminals.push_back(f.terminals[k]);
  d_.timeouts.push_back(f.has_timeouts ? f.timeouts[k] : 0);
  if (!f.action_log_probs.empty()) d_.action_log_probs.push_back(f.action_log_probs[k]);
  ++d_.rows;
}

void DatasetBuilder::sample(Rng& rng, int B, SampledBatch& batch, std::int64_t newest) const {
  require(d_.rows >= 1, "cannot sample from an empty buffer");
  const std::int64_t window = newest > 0 ? std::min(newest, d_.rows) : d_.rows;
  const std::size_t first = static_cast<std::size_t>(d_.rows - window);
  sample_rows(rng, B, window, d_.obs_dim, d_.act_dim, d_.observations.data() + first * d_.obs_dim,
              d_.next_observations.data() + first * d_.obs_dim, d_.actions.data() + first * d_.act_dim,
              d_.rewards.data() + first, d_.terminals.data() + first, batch);
}

void DatasetBuilder::truncate(std::int64_t rows) {
  if (rows >= d_.rows) return;
  for_each_array([&](auto& v, int width) { v.resize(static_cast<std::size_t>(rows) * width); });
  d_.rows = rows;
}

}  // namespace edac::data
