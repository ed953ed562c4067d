// Choosing the shipped medium and expert policies (docs/datasets.md#choosing-the-behaviour-policies).
// What papers compare against is D4RL's files, whose data returns do not follow D4RL's own
// description ("one third of expert"), so the policies are chosen by the return of the data
// they make: actions sampled, as `collect dataset` makes them.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "collect/collect.h"
#include "collect/rows.h"
#include "core/error.h"
#include "core/thread_pool.h"
#include "data/published.h"
#include "env/environment.h"
#include "eval/actor_policy.h"
#include "io/safetensors.h"
#include "io/state_file.h"
#include "policy/actor_file.h"

namespace edac::collect {
namespace fs = std::filesystem;

namespace {

// How close a dataset must come to D4RL's file, in normalised points: medium ±2, expert ±4
// (an expert's data return varies more from seed to seed).
constexpr double kMediumTolerance = 2.0;
constexpr double kExpertTolerance = 4.0;

DataReturn data_return(const std::string& env, const std::string& file, std::int64_t step, int episodes,
                       std::uint64_t seed, int threads) {
  const auto actor = policy::load_actor(file);
  const auto r = eval::evaluate_actor(actor, env, episodes, seed, std::min(threads, episodes), /*stochastic=*/true);
  return {step, file, r.mean_return, r.mean_normalized_score, episodes};
}

// A finalist's return: that of the dataset collect_dataset would make from it.
DataReturn dataset_estimate(const env::EnvSpec& spec, const DataReturn& first, const SelectOptions& o, int threads) {
  const DatasetReturn r = dataset_return(spec.name, policy::load_actor(first.file), o.dataset_rows, o.dataset_seed, threads);
  const double normalized = 100.0 * (r.mean_return - spec.ref_min_score) / (spec.ref_max_score - spec.ref_min_score);
  return {first.step, first.file, r.mean_return, normalized, r.episodes};
}

// The default target of `kind`: the mean return of D4RL's v2 file.
double published_mean_return(const std::string& env, const std::string& kind) {
  const std::string name = env + "-" + kind + "-v2";
  const data::PublishedDataset* d = data::published_d4rl(name);
  const auto mean = d ? d->value("mean_return") : std::nullopt;
  if (!mean) throw Error("no published mean return for " + name + " in data/d4rl-v2-datasets.json; pass --" + kind + "-return");
  return *mean;
}

// Among the checkpoints nearest `target` by their first estimate, the one nearest by a longer
// one. With `prefer_step` > 0, of the finalists within tolerance the one whose step is nearest
// it (D4RL's medium-replay size: the medium policy's step decides those rows).
// `final_estimates` keeps the longer estimates by step: a checkpoint among both targets'
// finalists is evaluated once (the same episodes would give the same number).
PolicyChoice choose(const std::vector<DataReturn>& all, double target, double tolerance, const env::EnvSpec& spec,
                    const SelectOptions& o, int threads, double prefer_step,
                    std::map<std::int64_t, DataReturn>& final_estimates,
                    const std::function<void(const std::string&)>& progress) {
  const double points = (spec.ref_max_score - spec.ref_min_score) / 100.0;  // return per normalised point
  std::vector<DataReturn> order = all;
  std::stable_sort(order.begin(), order.end(), [&](const DataReturn& a, const DataReturn& b) {
    return std::abs(a.mean_return - target) < std::abs(b.mean_return - target);
  });
  order.resize(std::min<std::size_t>(order.size(), static_cast<std::size_t>(o.finalists)));
  std::vector<DataReturn> finals;
  for (const DataReturn& d : order) {
    auto known = final_estimates.find(d.step);
    if (known == final_estimates.end())
      known = final_estimates.emplace(d.step, dataset_estimate(spec, d, o, threads)).first;
    finals.push_back(known->second);
    if (progress) {
      char line[200];
      std::snprintf(line, sizeof line,
                    "  step %9lld: data return %9.1f (normalised %6.1f), its %lld-row dataset's %d complete episodes",
                    static_cast<long long>(d.step), finals.back().mean_return, finals.back().normalized_score,
                    static_cast<long long>(o.dataset_rows), finals.back().episodes);
      progress(line);
    }
  }
  auto distance = [&](const DataReturn& d) { return std::abs(d.mean_return - target) / points; };
  const DataReturn* best = &finals.front();
  for (const DataReturn& d : finals)
    if (distance(d) < distance(*best)) best = &d;
  if (prefer_step > 0 && distance(*best) <= tolerance)
    for (const DataReturn& d : finals)
      if (distance(d) <= tolerance && std::abs(d.step - prefer_step) < std::abs(best->step - prefer_step)) best = &d;
  PolicyChoice c;
  c.chosen = *best;
  c.target_return = target;
  c.target_normalized = 100.0 * (target - spec.ref_min_score) / (spec.ref_max_score - spec.ref_min_score);
  c.tolerance_normalized = tolerance;
  c.within_tolerance = distance(*best) <= tolerance;
  return c;
}

nlohmann::json to_json(const DataReturn& d) {
  return {{"step", d.step}, {"data_return", d.mean_return}, {"normalized_score", d.normalized_score}, {"episodes", d.episodes}};
}

nlohmann::json to_json(const PolicyChoice& c) {
  nlohmann::json j = to_json(c.chosen);
  j["target_return"] = c.target_return;
  j["target_normalized_score"] = c.target_normalized;
  j["tolerance_normalized"] = c.tolerance_normalized;
  j["within_tolerance"] = c.within_tolerance;
  return j;
}

// The chosen checkpoint as <kind>.safetensors, its metadata saying why.
void write_choice(const fs::path& dir, const std::string& kind, const PolicyChoice& c) {
  std::map<std::string, std::string> meta;
  const auto actor = policy::load_actor(c.chosen.file, &meta);
  meta["selected_as"] = kind;
  meta["data_return"] = std::to_string(c.chosen.mean_return);
  meta["data_normalized_score"] = std::to_string(c.chosen.normalized_score);
  meta["data_return_episodes"] = std::to_string(c.chosen.episodes);
  meta["target_return"] = std::to_string(c.target_return);
  policy::save_actor((dir / (kind + ".safetensors")).string(), actor, meta);
}

}  // namespace

Selection select_policies(const SelectOptions& o, const std::function<void(const std::string&)>& progress) {
  require(fs::is_directory(o.run_dir), o.run_dir + ": no such directory (an edac collect train run's --out)");
  // First: a collect train still writing the run (collect.json not there yet, or removed by a
  // --resume) is named as such, and another select of the run is refused.
  const io::RunDirectoryLock lock(o.run_dir);
  return select_and_summarize(o, read_summary(o.run_dir), lock, progress);
}

Selection select_and_summarize(const SelectOptions& o, nlohmann::json summary, const io::RunDirectoryLock& lock,
                               const std::function<void(const std::string&)>& progress) {
  require(o.episodes >= 1 && o.finalists >= 1 && o.dataset_rows >= 2,
          "--episodes and --finalists must be at least 1, --dataset-rows at least 2");
  const fs::path dir(o.run_dir);
  std::string env;
  try {
    env = summary.at("env").get<std::string>();
  } catch (const nlohmann::json::exception&) {
    throw Error((dir / "collect.json").string() + ": no 'env'");
  }
  const env::EnvSpec spec = env::env_spec(env);
  const int threads = o.threads > 0 ? o.threads : available_cores();

  std::vector<DataReturn> all;
  for (const auto& entry : fs::directory_iterator(dir / "policies")) {
    long long step = 0;
    char rest = 0;
    if (std::sscanf(entry.path().filename().c_str(), "step_%lld.safetensor%c", &step, &rest) == 2 && rest == 's' &&
        entry.path().filename() == io::step_file_name(step))
      all.push_back({step, entry.path().string(), 0, 0, 0});
  }
  if (all.empty()) throw Error(o.run_dir + ": no checkpoint policies in policies/");
  std::sort(all.begin(), all.end(), [](const DataReturn& a, const DataReturn& b) { return a.step < b.step; });
  if (progress)
    progress("estimating the data return of " + std::to_string(all.size()) + " checkpoints (" +
             std::to_string(o.episodes) + " episodes each, sampled actions)");
  for (DataReturn& d : all) {
    d = data_return(env, d.file, d.step, o.episodes, o.seed, threads);
    if (progress) {
      char line[120];
      std::snprintf(line, sizeof line, "  step %9lld: data return %9.1f (normalised %6.1f)", static_cast<long long>(d.step),
                    d.mean_return, d.normalized_score);
      progress(line);
    }
  }

  const double medium_target = o.targets.medium_return ? *o.targets.medium_return : published_mean_return(env, "medium");
  const double expert_target = o.targets.expert_return ? *o.targets.expert_return : published_mean_return(env, "expert");
  const data::PublishedDataset* replay = data::published_d4rl(env + "-medium-replay-v2");
  const double replay_rows = replay && replay->value("rows") ? *replay->value("rows") : 0;

  Selection s;
  s.checkpoints = all;
  auto announce = [&](const char* kind, double target) {
    if (!progress) return;
    char line[96];
    std::snprintf(line, sizeof line, "%s: target data return %.1f; the finalists:", kind, target);
    progress(line);
  };
  announce("medium", medium_target);
  std::map<std::int64_t, DataReturn> final_estimates;
  s.medium = choose(all, medium_target, kMediumTolerance, spec, o, threads, replay_rows, final_estimates, progress);
  announce("expert", expert_target);
  s.expert = choose(all, expert_target, kExpertTolerance, spec, o, threads, 0, final_estimates, progress);

  lock.require_guards_its_path();
  write_choice(dir, "medium", s.medium);
  write_choice(dir, "expert", s.expert);
  nlohmann::json table = nlohmann::json::array();
  for (const DataReturn& d : all) table.push_back(to_json(d));
  nlohmann::json selection{{"env", env},
                           {"episodes", o.episodes},
                           {"dataset_rows", o.dataset_rows},
                           {"dataset_seed", o.dataset_seed},
                           {"finalists", o.finalists},
                           {"seed", o.seed},
                           {"medium", to_json(s.medium)},
                           {"expert", to_json(s.expert)},
                           {"checkpoints", table}};
  io::write_file_atomically((dir / "selection.json").string(), selection.dump(2) + "\n");
  // (Keys of runs finished before this choice existed, by the old rule: gone, not misleading.)
  for (const char* old_key : {"medium_return_threshold", "medium_eval_return", "expert_eval_return"}) summary.erase(old_key);
  summary["medium_step"] = s.medium.chosen.step;
  summary["medium_data_return"] = s.medium.chosen.mean_return;
  summary["expert_step"] = s.expert.chosen.step;
  summary["expert_data_return"] = s.expert.chosen.mean_return;
  io::write_file_atomically((dir / "collect.json").string(), summary.dump(2) + "\n");
  return s;
}

}  // namespace edac::collect
