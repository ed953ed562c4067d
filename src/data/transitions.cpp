#include "data/transitions.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace edac::data {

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

ReplayBuffer::ReplayBuffer(TransitionSet transitions) : t_(std::move(transitions)) {
  require(t_.size >= 1, "the replay buffer needs at least one transition");
}

void ReplayBuffer::sample(Rng& rng, int B, SampledBatch& batch) const {
  require(B >= 1, "batch size must be at least 1");
  const int O = t_.obs_dim, A = t_.act_dim;
  batch.size = B;
  batch.observations.resize(std::size_t(B) * O);
  batch.next_observations.resize(std::size_t(B) * O);
  batch.actions.resize(std::size_t(B) * A);
  batch.rewards.resize(B);
  batch.terminals.resize(B);
  for (int b = 0; b < B; ++b) {
    const std::size_t k = rng.below(static_cast<std::uint64_t>(t_.size));
    std::copy_n(t_.observations.data() + k * O, O, batch.observations.data() + std::size_t(b) * O);
    std::copy_n(t_.next_observations.data() + k * O, O, batch.next_observations.data() + std::size_t(b) * O);
    std::copy_n(t_.actions.data() + k * A, A, batch.actions.data() + std::size_t(b) * A);
    batch.rewards[b] = t_.rewards[k];
    batch.terminals[b] = t_.terminals[k];
  }
}

}  // namespace edac::data
