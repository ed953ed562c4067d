#include "cli/train_commands.h"

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/stop_signals.h"
#include "core/error.h"
#include "nn/actor.h"
#include "nn/gemm.h"
#include "policy/actor_file.h"
#include "train/train.h"
#include "train/config.h"

namespace edac::cli {
namespace fs = std::filesystem;

namespace {

struct TrainArgs {
  std::string config_file, preset, resume;
  bool overwrite = false, list_presets = false, json = false, print_config = false;
};
TrainArgs train_args;

struct ActArgs {
  std::string policy;
  bool best = false;
} act_args;

struct ExportArgs {
  std::string policy, out;
  bool best = false, overwrite = false;
} export_args;

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

int run_train(CLI::App& cmd) {
  const TrainArgs& a = train_args;
  if (a.list_presets) {
    for (const auto& name : train::preset_names()) std::cout << name << "\n";
    return 0;
  }
  const auto overrides = train::parse_override_args(cmd.remaining());
  std::vector<std::string> notes;
  train::TrainHooks hooks;
  hooks.stop_requested = [] { return stop_signal() != 0; };
  hooks.message = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  take_stop_signals_on_own_thread();

  train::TrainResult result;
  if (!a.resume.empty()) {
    if (!a.config_file.empty() || !a.preset.empty() || a.overwrite)
      throw Error("--resume continues a run as it was configured; it cannot be combined with --config, --preset or "
                  "--overwrite");
    result = train::resume(a.resume, overrides, hooks);
  } else {
    train::TrainConfig config;
    train::ConfigOrigins origins;
    if (!a.preset.empty())
      train::apply_yaml(config, train::preset_text(a.preset), "preset " + a.preset, notes, &origins);
    if (!a.config_file.empty()) train::apply_yaml_file(config, a.config_file, notes, &origins);
    for (const auto& [key, value] : overrides) train::apply_override(config, key, value, notes, &origins);
    for (const auto& n : notes) std::fprintf(stderr, "edac: note: %s\n", n.c_str());
    // Here, where it is known which line or flag set each key, so an error can point at it.
    train::validate(config, origins);
    if (a.print_config) {
      train::resolve_defaults(config);
      std::cout << train::to_yaml(config);
      return 0;
    }
    result = train::train(config, a.overwrite, hooks);
  }
  if (a.json) {
    std::cout << nlohmann::json{{"run_dir", result.run_dir},
                                {"status", result.status},
                                {"updates", result.updates},
                                {"epochs", result.epochs},
                                {"last_normalized_score", number_or_null(result.last_score)},
                                {"last_return", number_or_null(result.last_return)},
                                {"best_normalized_score", number_or_null(result.best_score)},
                                {"best_return", number_or_null(result.best_return)},
                                {"best_epoch", result.best_epoch},
                                {"wall_s", result.wall_s},
                                {"dataset", result.dataset_path}}
                     .dump()
              << "\n";
  } else if (std::isfinite(result.last_score)) {
    std::printf("%s: %lld updates in %.0f s; last normalised score %.1f (return %.1f), best %.1f at epoch %d\n"
                "run directory: %s (metrics.csv, TensorBoard: tensorboard --logdir %s)\n",
                result.status.c_str(), result.updates, result.wall_s, result.last_score, result.last_return,
                result.best_score, result.best_epoch, result.run_dir.c_str(), result.run_dir.c_str());
  } else {
    std::printf("%s: %lld updates in %.0f s, not evaluated yet\nrun directory: %s\n", result.status.c_str(),
                result.updates, result.wall_s, result.run_dir.c_str());
  }
  if (result.status == "interrupted") return 128 + stop_signal();
  return 0;
}

int run_act() {
  const std::string path = resolve_policy_file(act_args.policy, act_args.best);
  const nn::TanhGaussianActor<float> actor = policy::load_actor(path);
  nn::init_kernel_thread();
  nn::ActorWorkspace<float> ws(actor, 1);
  std::vector<float> obs(actor.obs_dim), action(actor.act_dim);
  std::string line;
  long long line_number = 0;
  // One JSON array of obs_dim numbers (or {"observation": [...]}) per line in; one action
  // array per line out, flushed, or {"error": ...} for a bad line.
  while (std::getline(std::cin, line)) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    nlohmann::json out;
    try {
      nlohmann::json in = nlohmann::json::parse(line);
      if (in.is_object() && in.contains("observation")) in = in["observation"];
      if (!in.is_array() || static_cast<int>(in.size()) != actor.obs_dim)
        throw Error("expected an array of " + std::to_string(actor.obs_dim) + " numbers, got " +
                    (in.is_array() ? "an array of " + std::to_string(in.size()) : std::string("a ") + in.type_name()));
      for (int i = 0; i < actor.obs_dim; ++i) {
        if (!in[i].is_number()) throw Error("observation[" + std::to_string(i) + "] is not a number");
        const double v = in[i].get<double>();
        if (!std::isfinite(v)) throw Error("observation[" + std::to_string(i) + "] is not finite");
        obs[i] = static_cast<float>(v);
      }
      nn::actor_deterministic(actor, 1, obs.data(), ws, action.data());
      out = nlohmann::json(action);
    } catch (const nlohmann::json::exception& e) {
      out = {{"error", "line " + std::to_string(line_number) + ": not valid JSON: " + untagged_message(e)}};
    } catch (const std::exception& e) {
      out = {{"error", "line " + std::to_string(line_number) + ": " + e.what()}};
    }
    std::cout << out.dump() << "\n" << std::flush;
  }
  return 0;
}

int run_export() {
  const std::string path = resolve_policy_file(export_args.policy, export_args.best);
  std::error_code ec;
  if (fs::exists(export_args.out, ec) && !export_args.overwrite)
    throw Error(export_args.out + " already exists (use --overwrite to replace it)");
  std::map<std::string, std::string> meta;
  const nn::TanhGaussianActor<float> actor = policy::load_actor(path, &meta);
  // The actor file keeps what describes the policy, not the run's internals.
  std::map<std::string, std::string> kept;
  for (const char* key : {"env", "task", "algorithm", "normalized_score", "edac_version", "dataset"})
    if (meta.count(key)) kept[key] = meta[key];
  if (meta.count("run.updates")) kept["updates"] = meta["run.updates"];
  kept["exported_from"] = path;
  policy::save_actor(export_args.out, actor, kept);
  std::printf("wrote %s (actor %d -> %d, from %s)\n", export_args.out.c_str(), actor.obs_dim, actor.act_dim,
              path.c_str());
  return 0;
}

}  // namespace

std::string resolve_policy_file(const std::string& path, bool best) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw Error("'" + path + "' does not exist");
  if (!fs::is_directory(path, ec)) {
    if (best) throw Error("--best needs a run directory, not a file");
    return path;
  }
  if (best) {
    const fs::path p = fs::path(path) / "checkpoints" / "best.safetensors";
    if (!fs::exists(p, ec)) throw Error(path + ": no best checkpoint yet (nothing evaluated?)");
    return p.string();
  }
  const std::string newest = train::newest_checkpoint(path);
  if (newest.empty()) throw Error(path + ": no checkpoint in " + (fs::path(path) / "checkpoints").string());
  return newest;
}

TrainCommands add_train_commands(CLI::App& app) {
  TrainCommands c;
  c.train = app.add_subcommand("train", "Offline training: SAC-N, EDAC, CQL or BC on a D4RL-format dataset");
  c.train->allow_extras();
  c.train->add_option("--config", train_args.config_file, "YAML config (CORL key names); applied after --preset");
  c.train->add_option("--preset", train_args.preset, "Built-in config, e.g. edac/hopper-medium (see --list-presets)");
  c.train->add_option("--resume", train_args.resume, "Continue the run in this directory from its newest checkpoint");
  c.train->add_flag("--overwrite", train_args.overwrite, "Replace an existing run directory's results");
  c.train->add_flag("--list-presets", train_args.list_presets, "List the built-in presets");
  c.train->add_flag("--json", train_args.json, "Print the result as one JSON object");
  c.train->add_flag("--print-config", train_args.print_config, "Print the resolved config as YAML and exit");
  c.train->footer(train::options_help() +
                  "Sources apply in order: defaults, --preset, --config, then --key value overrides.\n"
                  "SIGINT/SIGTERM checkpoint and stop (exit 130/143); edac train --resume RUN_DIR continues exactly.");

  c.act = app.add_subcommand("act", "Actions for observations: JSON lines on stdin, JSON lines on stdout");
  c.act->add_option("policy", act_args.policy, "Actor file, checkpoint or run directory")->required();
  c.act->add_flag("--best", act_args.best, "With a run directory: its best checkpoint");

  c.export_cmd = app.add_subcommand("export", "Write a checkpoint's actor alone as a policy file");
  c.export_cmd->add_option("policy", export_args.policy, "Checkpoint or run directory")->required();
  c.export_cmd->add_option("--out", export_args.out, "Output .safetensors file")->required();
  c.export_cmd->add_flag("--best", export_args.best, "With a run directory: its best checkpoint");
  c.export_cmd->add_flag("--overwrite", export_args.overwrite, "Replace an existing file");
  return c;
}

int run_train_commands(const TrainCommands& c) {
  if (c.train->parsed()) return run_train(*c.train);
  if (c.act->parsed()) return run_act();
  if (c.export_cmd->parsed()) return run_export();
  return -1;
}

}  // namespace edac::cli
