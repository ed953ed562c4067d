// edac dataset info / validate: D4RL-format (and Minari) datasets.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "cli/command.h"
#include "collect/d4rl_policy.h"
#include "collect/rows.h"
#include "core/error.h"
#include "data/d4rl.h"
#include "data/dataset.h"
#include "data/published.h"
#include "data/transitions.h"
#include "env/environment.h"
#include "nn/actor.h"
#include "policy/actor_file.h"
#include "train/dataset.h"

namespace edac::cli {
namespace {

struct DatasetArgs {
  std::string file;
  std::string env;
  bool json = false, compare_d4rl = false;
};

// The statistics `dataset info --compare-d4rl` sets beside D4RL's published ones
// (data::published_fields()), by the same conventions: episodes as split at every terminal or
// timeout, a partial last episode counted, as TFDS counts D4RL's files.
std::map<std::string, double> comparable_stats(const data::D4rlDataset& ds, const data::ReturnStats& stats,
                                               bool partial, long long terminals, long long timeouts,
                                               const std::optional<env::EnvSpec>& spec) {
  const double episodes = static_cast<double>(stats.episodes + (partial ? 1 : 0));
  std::map<std::string, double> v{{"rows", static_cast<double>(ds.rows)},
                                  {"episodes", episodes},
                                  {"mean_episode_length", episodes > 0 ? static_cast<double>(ds.rows) / episodes : 0.0},
                                  {"terminals", static_cast<double>(terminals)},
                                  {"terminal_share", ds.rows > 0 ? static_cast<double>(terminals) / static_cast<double>(ds.rows) : 0.0},
                                  {"timeouts", static_cast<double>(timeouts)},
                                  {"mean_return", stats.mean},
                                  {"std_return", stats.std},
                                  {"min_return", stats.min},
                                  {"max_return", stats.max}};
  if (spec) v["normalized_score"] = env::normalized_score(*spec, stats.mean);
  return v;
}

// "hopper-medium-v2" for a file that says what it is, else empty.
std::string d4rl_name(const data::D4rlDataset& ds, const std::optional<env::EnvSpec>& spec) {
  if (!spec || ds.kind.empty()) return {};
  return spec->name + "-" + ds.kind + "-v2";
}

int run_dataset_validate(const DatasetArgs& o) {
  const auto [ds, spec] = train::read_checked_dataset(o.file, o.env);
  std::printf("%s: valid D4RL dataset, %lld rows, obs %d, act %d%s\n", o.file.c_str(),
              static_cast<long long>(ds.rows), ds.obs_dim, ds.act_dim,
              spec ? (", checked against " + spec->name).c_str() : " (no env known: dimensions not checked)");
  return 0;
}

int run_dataset_info(const DatasetArgs& o) {
  const auto [ds, spec] = train::read_checked_dataset(o.file, o.env);
  const bool minari = data::from_minari(ds);
  const auto transitions = data::training_transitions(ds);
  const auto episodes = data::split_episodes(ds);
  const auto stats = data::return_stats(episodes);
  long long terminals = 0, timeouts = 0;
  for (auto t : ds.terminals) terminals += t;
  for (auto t : ds.timeouts) timeouts += t;
  const bool partial = !episodes.empty() && episodes.back().partial;
  const double normalized = spec ? env::normalized_score(*spec, stats.mean) : 0.0;
  nlohmann::json arrays = nlohmann::json::object();
  for (const auto& a : ds.arrays) arrays[a.key] = {{"shape", a.shape}, {"dtype", a.dtype}};
  // D4RL's medium and expert files (and ours) hold the policy that made them: dataset policy reads it.
  const bool has_behaviour_policy = ds.metadata_arrays.count("policy/fc0/weight") > 0;
  const std::string name = d4rl_name(ds, spec);
  const data::PublishedDataset* published = name.empty() ? nullptr : data::published_d4rl(name);
  if (o.compare_d4rl && !published)
    throw Error(o.file + ": no D4RL dataset to compare with (" +
                (name.empty() ? std::string("the file names no env and kind; pass --env") : name + " is not in data/d4rl-v2-datasets.json") + ")");
  const auto ours = comparable_stats(ds, stats, partial, terminals, timeouts, spec);
  const auto published_rows = published ? published->value("rows") : std::nullopt;
  const bool reduced = published_rows && static_cast<double>(ds.rows) < *published_rows;
  if (o.json) {
    nlohmann::json j{{"file", o.file},
                     {"env", spec ? spec->name : ds.env},
                     {"kind", ds.kind},
                     {"version", ds.version},
                     {"format", minari ? "minari" : "d4rl"},
                     {"rows", ds.rows},
                     {"transitions", transitions.size},
                     {"episodes", stats.episodes},
                     {"partial_episode", partial},
                     {"terminals", terminals},
                     {"timeouts", timeouts},
                     {"has_timeouts", ds.has_timeouts},
                     {"has_next_observations", ds.has_next_observations},
                     {"obs_dim", ds.obs_dim},
                     {"act_dim", ds.act_dim},
                     {"mean_return", stats.mean},
                     {"std_return", stats.std},
                     {"min_return", stats.min},
                     {"max_return", stats.max},
                     {"arrays", arrays},
                     {"metadata", ds.metadata},
                     {"has_behaviour_policy", has_behaviour_policy}};
    if (spec) {
      j["normalized_score"] = normalized;
      j["min_normalized_score"] = env::normalized_score(*spec, stats.min);
      j["max_normalized_score"] = env::normalized_score(*spec, stats.max);
    } else {
      j["normalized_score"] = nullptr;
    }
    if (published) {
      nlohmann::json d4rl{{"name", name}, {"reduced_size", reduced}};
      for (const auto& [field, value] : published->values) d4rl["published"][field] = value;
      for (const auto& [field, source] : published->sources) d4rl["sources"][field] = source;
      for (const auto& [field, value] : ours) d4rl["this_file"][field] = value;
      j["d4rl"] = d4rl;
    }
    std::cout << j.dump() << "\n";
    return 0;
  }
  if (o.compare_d4rl) {
    std::printf("%s beside D4RL's %s (as published; sources below)\n", o.file.c_str(), name.c_str());
    std::printf("  %-20s %14s %14s %10s\n", "", "this file", "D4RL's file", "difference");
    std::map<std::string, int> source_numbers;
    std::vector<std::string> source_texts;
    for (const std::string& field : data::published_fields()) {
      const auto it = ours.find(field);
      const auto theirs = published->value(field);
      std::string marker;
      if (theirs) {
        const std::string& source = published->sources.at(field);
        if (!source_numbers.count(source)) {
          source_numbers[source] = static_cast<int>(source_texts.size()) + 1;
          source_texts.push_back(source);
        }
        marker = " [" + std::to_string(source_numbers[source]) + "]";
      }
      auto shown = [](double v, bool sign) {
        char text[40];
        const char* format = v == std::floor(v) && std::abs(v) < 1e15 ? (sign ? "%+.0f" : "%.0f")
                             : std::abs(v) >= 1 ? (sign ? "%+.2f" : "%.2f")
                                                : (sign ? "%+.4f" : "%.4f");
        std::snprintf(text, sizeof text, format, v);
        return std::string(text);
      };
      const std::string ours_text = it != ours.end() ? shown(it->second, false) : "-";
      const std::string theirs_text = theirs ? shown(*theirs, false) : "(not published)";
      const std::string diff_text = theirs && it != ours.end() ? shown(it->second - *theirs, true) : "";
      std::printf("  %-20s %14s %15s %10s%s\n", field.c_str(), ours_text.c_str(), theirs_text.c_str(), diff_text.c_str(),
                  marker.c_str());
    }
    for (std::size_t i = 0; i < source_texts.size(); ++i) std::printf("  [%zu] %s\n", i + 1, source_texts[i].c_str());
    if (!published->notes.empty()) std::printf("  notes: %s\n", published->notes.c_str());
    return 0;
  }
  std::printf("%s\n", o.file.c_str());
  std::printf("  env %s, kind %s, version %s\n", spec ? spec->name.c_str() : "(unknown)",
              ds.kind.empty() ? "(unknown)" : ds.kind.c_str(), ds.version.empty() ? "?" : ds.version.c_str());
  std::printf("  rows %lld, transitions %lld (qlearning_dataset), obs %d, act %d\n", static_cast<long long>(ds.rows),
              static_cast<long long>(transitions.size), ds.obs_dim, ds.act_dim);
  if (reduced)
    std::printf("  a reduced size: D4RL's %s has %.0f rows (--compare-d4rl sets all its statistics beside these)\n",
                name.c_str(), *published_rows);
  std::printf("  episodes %lld complete%s, terminals %lld, timeouts %s\n", static_cast<long long>(stats.episodes),
              partial ? " + 1 partial at the end" : "", terminals,
              ds.has_timeouts ? std::to_string(timeouts).c_str() : "(no timeouts key)");
  std::printf("  return mean %.2f, std %.2f, min %.2f, max %.2f", stats.mean, stats.std, stats.min, stats.max);
  if (spec)
    std::printf("  (normalised %.2f, min %.2f, max %.2f)", normalized, env::normalized_score(*spec, stats.min),
                env::normalized_score(*spec, stats.max));
  std::printf("\n  arrays:\n");
  int key_width = 28;  // the widest key sets the column (D4RL's metadata/policy/… keys are long)
  for (const auto& a : ds.arrays) key_width = std::max(key_width, static_cast<int>(a.key.size()));
  for (const auto& a : ds.arrays) {
    std::string shape;
    for (auto d : a.shape) shape += (shape.empty() ? "" : ", ") + std::to_string(d);
    std::printf("    %-*s %-8s (%s)\n", key_width, a.key.c_str(), a.dtype.c_str(), shape.c_str());
  }
  if (has_behaviour_policy)
    std::printf("  its behaviour policy is in metadata/policy/: edac dataset policy %s --out ACTOR.safetensors\n",
                o.file.c_str());
  return 0;
}

// info and validate take the same file and --env.
std::shared_ptr<DatasetArgs> add_file_and_env(CLI::App& cmd) {
  auto a = std::make_shared<DatasetArgs>();
  cmd.add_option("file", a->file, "A D4RL HDF5 file")->required();
  cmd.add_option("--env", a->env, "Check against this env (default: from the file)");
  return a;
}

struct PolicyArgs {
  std::string file, out;
  bool overwrite = false;
};

// `dataset policy`: a D4RL medium or expert file's behaviour policy as an edac actor file, for
// edac eval, act, collect dataset --medium-policy and edac.Policy.
int run_dataset_policy(const PolicyArgs& o) {
  const data::D4rlDataset ds = data::read_d4rl(o.file);
  const collect::DatasetPolicy p = collect::policy_of_dataset(ds);
  collect::prepare_output(o.out, false, o.overwrite);
  policy::save_actor(o.out, p.actor, p.metadata);
  std::string hidden;
  for (std::size_t l = 1; l + 1 < p.actor.shape.sizes.size(); ++l)
    hidden += (hidden.empty() ? "" : ",") + std::to_string(p.actor.shape.sizes[l]);
  std::printf("%s: its behaviour policy (obs %d, hidden %s, act %d%s) -> %s\n", o.file.c_str(), p.actor.obs_dim,
              hidden.c_str(), p.actor.act_dim,
              p.metadata.count("d4rl_iteration") ? (", iteration " + p.metadata.at("d4rl_iteration")).c_str() : "",
              o.out.c_str());
  if (p.log_std_min != nn::kLogStdMin || p.log_std_max != nn::kLogStdMax)
    std::printf("  its log sigma is clamped to [%g, %g], edac's actors' to [%g, %g]: deterministic actions "
                "(edac eval) are the same; sampled ones (edac collect dataset) differ at %lld of the file's first "
                "%lld states (%.1f %%)\n",
                p.log_std_min, p.log_std_max, nn::kLogStdMin, nn::kLogStdMax, static_cast<long long>(p.rows_outside_bounds),
                static_cast<long long>(p.checked_rows),
                p.checked_rows > 0 ? 100.0 * static_cast<double>(p.rows_outside_bounds) / static_cast<double>(p.checked_rows) : 0.0);
  return 0;
}

}  // namespace

void add_dataset_commands(CLI::App& root, Commands& out) {
  CLI::App* dataset_cmd = root.add_subcommand("dataset", "D4RL-format datasets");
  dataset_cmd->require_subcommand(1);

  CLI::App* info = dataset_cmd->add_subcommand("info", "Rows, transitions, episodes, returns, keys and dtypes");
  auto info_args = add_file_and_env(*info);
  info->add_flag("--json", info_args->json, "Print one JSON object");
  info->add_flag("--compare-d4rl", info_args->compare_d4rl,
                 "Set its statistics beside those published for D4RL's file of the same env and kind, with sources");
  out.push_back({info, [info_args] { return run_dataset_info(*info_args); }});

  CLI::App* validate = dataset_cmd->add_subcommand("validate", "Check keys, lengths, dims and values");
  auto validate_args = add_file_and_env(*validate);
  out.push_back({validate, [validate_args] { return run_dataset_validate(*validate_args); }});

  CLI::App* policy_cmd = dataset_cmd->add_subcommand(
      "policy", "Write a medium or expert file's behaviour policy (metadata/policy/, D4RL's layout) as an edac actor file");
  auto policy_args = std::make_shared<PolicyArgs>();
  policy_cmd->add_option("file", policy_args->file, "A D4RL-format medium or expert file")->required();
  policy_cmd->add_option("--out", policy_args->out, "The actor file to write (.safetensors)")->required();
  policy_cmd->add_flag("--overwrite", policy_args->overwrite, "Replace an existing --out");
  out.push_back({policy_cmd, [policy_args] { return run_dataset_policy(*policy_args); }});
}

}  // namespace edac::cli
