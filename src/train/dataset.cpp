#include "train/dataset.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "core/error.h"
#include "core/number_text.h"
#include "core/text.h"
#include "data/d4rl.h"
#include "data/dataset.h"
#include "io/state_file.h"

namespace edac::train {
namespace fs = std::filesystem;

namespace {

std::string home_dir() {
  const char* home = std::getenv("HOME");
  return home && *home ? home : ".";
}

}  // namespace

CheckedDataset read_checked_dataset(const std::string& path, const std::string& env_name) {
  CheckedDataset c{data::read_dataset(path), std::nullopt};
  const std::string name = !env_name.empty() ? env_name : c.dataset.env;
  std::optional<data::ExpectedDims> expected;
  if (!name.empty()) {
    c.spec = env::env_spec(name);
    expected = data::ExpectedDims{c.spec->obs_dim, c.spec->act_dim, c.spec->nq, c.spec->nv};
  }
  data::validate(c.dataset, expected);
  return c;
}

// The dataset: read, validated against the env, converted to D4RL's transition set, with
// CORL's reward and observation normalisations.

PreparedData prepare_data(const TrainConfig& c, const env::EnvSpec& spec) {
  PreparedData p;
  p.path = resolve_dataset_path(c);
  const data::D4rlDataset ds = data::read_dataset(p.path);
  if (!ds.env.empty()) {
    std::string dataset_env;
    try {
      dataset_env = env::resolve_env_name(ds.env);
    } catch (const Error&) {
      dataset_env.clear();
    }
    if (!dataset_env.empty() && dataset_env != spec.name)
      throw Error(p.path + ": this is a " + dataset_env + " dataset, but env_name '" + c.env_name + "' evaluates " +
                  spec.name);
  }
  // The task env_name names is the one the run is reported as (its directory, its published
  // scores): a file of another D4RL kind would be filed, and compared, as that task.
  const auto& kinds = data::dataset_kinds();
  const std::string task_kind = data::parse_dataset_name(c.env_name).kind;
  auto is_kind = [&](const std::string& k) { return std::find(kinds.begin(), kinds.end(), k) != kinds.end(); };
  if (is_kind(ds.kind) && is_kind(task_kind) && ds.kind != task_kind)
    throw Error(p.path + ": this is a " + ds.kind + " dataset (by its " +
                (ds.metadata.count("kind") ? "metadata" : "file name") + "), but env_name '" + c.env_name +
                "' names the " + task_kind + " task, which the run would be reported and compared as; set env_name to " +
                spec.name + "-" + ds.kind + "-v2");
  try {
    data::validate(ds, data::ExpectedDims{spec.obs_dim, spec.act_dim, 0, 0}, c.max_action);
  } catch (const Error& e) {
    throw Error(std::string(e.what()) + " (env " + spec.name + ": " + std::to_string(spec.obs_dim) +
                "-d observations, " + std::to_string(spec.act_dim) + "-d actions)");
  }
  p.transitions = data::training_transitions(ds, spec.max_episode_steps);
  data::TransitionSet& t = p.transitions;
  if (t.size < c.batch_size)
    throw Error(p.path + ": " + std::to_string(t.size) + " transitions, fewer than batch_size " +
                std::to_string(c.batch_size));
  if (c.buffer_size > 0 && t.size > c.buffer_size)
    throw Error(p.path + ": " + std::to_string(t.size) + " transitions do not fit buffer_size " +
                std::to_string(c.buffer_size) + " (raise buffer_size or set it to 0)");

  if (c.normalize_reward) {
    // CORL's modify_reward for MuJoCo: r · 1000 / (max − min segment return), then
    // · reward_scale + reward_bias (which CORL applies only here, with normalize_reward); the
    // segments as CORL cuts the transition set, not the file's episodes (docs/algorithms.md).
    const data::ReturnStats stats = data::segment_return_stats(t, spec.max_episode_steps);
    const double range = stats.max - stats.min;
    if (stats.episodes < 1 || !(range > 0))
      throw Error(p.path + ": normalize_reward needs segments (CORL's: up to a terminal or " +
                  std::to_string(spec.max_episode_steps) + " rows) of different returns; this data has " +
                  std::to_string(stats.episodes) + (stats.episodes == 1 ? " segment" : " segments") +
                  (stats.episodes > 1 ? ", all of return " + format_number(stats.min) : std::string()));
    const double scale = spec.max_episode_steps / range;
    for (auto& r : t.rewards) r = static_cast<float>(r * scale * c.reward_scale + c.reward_bias);
  }

  if (c.normalize) {
    // CORL: mean and std of the dataset's observations, std + 1e-3.
    const int O = t.obs_dim;
    std::vector<double> sum(O, 0.0), sq(O, 0.0);
    for (std::int64_t i = 0; i < t.size; ++i)
      for (int k = 0; k < O; ++k) sum[k] += t.observations[static_cast<std::size_t>(i) * O + k];
    p.obs_mean.resize(O);
    p.obs_std.resize(O);
    for (int k = 0; k < O; ++k) p.obs_mean[k] = static_cast<float>(sum[k] / t.size);
    for (std::int64_t i = 0; i < t.size; ++i)
      for (int k = 0; k < O; ++k) {
        const double d = t.observations[static_cast<std::size_t>(i) * O + k] - p.obs_mean[k];
        sq[k] += d * d;
      }
    for (int k = 0; k < O; ++k) p.obs_std[k] = static_cast<float>(std::sqrt(sq[k] / t.size) + 1e-3);
    auto apply = [&](std::vector<float>& x) {
      for (std::size_t i = 0; i < x.size(); ++i) x[i] = (x[i] - p.obs_mean[i % O]) / p.obs_std[i % O];
    };
    apply(t.observations);
    apply(t.next_observations);
  }

  io::Hasher h;
  h.add(t.observations);
  h.add(t.actions);
  h.add(t.rewards);
  h.add(t.next_observations);
  h.add(t.terminals);
  p.fingerprint = io::hex64(h.value()) + "-" + std::to_string(t.size);
  return p;
}

std::string resolve_dataset_path(const TrainConfig& c) {
  std::error_code ec;
  if (!c.dataset.empty()) {
    if (!fs::exists(c.dataset, ec)) throw Error("dataset '" + c.dataset + "' does not exist");
    return c.dataset;
  }
  const data::DatasetName n = data::parse_dataset_name(c.env_name);
  if (n.env.empty() || n.kind.empty())
    throw Error("env_name '" + c.env_name + "' is not a D4RL task such as hopper-medium-v2; set dataset to a file");
  std::string kind_underscored = n.kind;
  std::replace(kind_underscored.begin(), kind_underscored.end(), '-', '_');
  const std::string version = n.version.empty() ? "v2" : n.version;
  // D4RL's file names (hopper_medium_replay-v2.hdf5), then ours (hopper-medium-replay.hdf5).
  const std::vector<std::string> names = {n.env + "_" + kind_underscored + "-" + version + ".hdf5",
                                          n.env + "-" + n.kind + "-" + version + ".hdf5",
                                          n.env + "-" + n.kind + ".hdf5"};
  std::vector<std::string> dirs;
  if (!c.data_dir.empty())
    dirs.push_back(c.data_dir);
  else
    dirs = {home_dir() + "/.d4rl/datasets", home_dir() + "/.edac/datasets"};
  std::string searched;
  for (const auto& d : dirs)
    for (const auto& name : names) {
      const fs::path p = fs::path(d) / name;
      if (fs::exists(p, ec)) return p.string();
      searched += "\n  " + p.string();
    }
  const auto& kinds = data::dataset_kinds();
  if (std::find(kinds.begin(), kinds.end(), n.kind) == kinds.end()) {
    // A typo: no collect command makes this kind, so say which kinds exist.
    const std::string near = nearest(n.kind, kinds);
    throw Error("no dataset for " + c.env_name + "; looked for:" + searched + "\n'" + n.kind +
                "' is not a D4RL dataset kind" + (near.empty() ? "" : "; did you mean '" + near + "'?") + " (kinds: " +
                join(kinds) + ")");
  }
  const std::string out_dir = c.data_dir.empty() ? "~/.edac/datasets" : c.data_dir;
  throw Error("no dataset for " + c.env_name + "; looked for:" + searched + "\nmake it with: edac collect dataset " +
              n.env + " " + n.kind + " --out " + out_dir + "/" + n.env + "-" + n.kind + ".hdf5" +
              (n.kind == "medium-replay" || n.kind == "full-replay"
                   ? "  (replay kinds need the training run: see edac collect dataset --help)"
                   : ""));
}

}  // namespace edac::train
