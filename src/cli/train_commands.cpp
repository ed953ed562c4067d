// edac train: one offline training run, new (config from --preset, --config and --key value
// overrides) or resumed (--resume RUN_DIR).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/command.h"
#include "cli/common.h"
#include "cli/stop_signals.h"
#include "core/error.h"
#include "train/config.h"
#include "train/resolve.h"
#include "train/train.h"
#include "io/json_number.h"

namespace edac::cli {
namespace {

struct TrainArgs {
  std::string config_file, preset, resume;
  bool overwrite = false, list_presets = false, json = false, print_config = false;
};

void print_result(const train::TrainResult& result, bool json) {
  if (json) {
    std::cout << nlohmann::json{{"run_dir", result.run_dir},
                                {"status", train::run_state_name(result.status)},
                                {"updates", result.updates},
                                {"epochs", result.epochs},
                                {"last_normalized_score", io::json_number(result.last_score)},
                                {"last_return", io::json_number(result.last_return)},
                                {"best_normalized_score", io::json_number(result.best_score)},
                                {"best_return", io::json_number(result.best_return)},
                                {"best_epoch", result.best_epoch},
                                {"wall_s", result.wall_s},
                                {"dataset", result.dataset_path}}
                     .dump()
              << "\n";
  } else if (std::isfinite(result.last_score)) {
    std::printf("%s: %lld updates in %.0f s; last normalised score %.1f (return %.1f), best %.1f at epoch %d\n"
                "run directory: %s (metrics.csv and metrics.jsonl per epoch; scripts/curves.py %s prints the curve; "
                "TensorBoard reads its events file, from pip install tensorboard)\n",
                train::run_state_name(result.status), result.updates, result.wall_s, result.last_score, result.last_return,
                result.best_score, result.best_epoch, result.run_dir.c_str(), result.run_dir.c_str());
  } else {
    std::printf("%s: %lld updates in %.0f s, not evaluated yet\nrun directory: %s\n", train::run_state_name(result.status),
                result.updates, result.wall_s, result.run_dir.c_str());
  }
}

// `cmd` holds the --key value overrides CLI11 left unparsed.
int run_train(const TrainArgs& a, const CLI::App& cmd) {
  if (a.list_presets) {
    for (const auto& name : train::preset_names()) std::cout << name << "\n";
    return 0;
  }
  const auto overrides = train::parse_override_args(cmd.remaining());
  train::TrainHooks hooks;
  hooks.stop_requested = [] { return stop_signal() != 0; };
  hooks.message = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  take_stop_signals_on_own_thread();

  train::TrainResult result;
  if (!a.resume.empty()) {
    if (!a.config_file.empty() || !a.preset.empty() || a.overwrite)
      throw Error("--resume continues a run as it was configured; it cannot be combined with --config, --preset or "
                  "--overwrite");
    if (a.print_config) {  // what the resume would train, and nothing else
      train::TrainConfig config = train::resolve_resume(a.resume, overrides).config;
      train::resolve_defaults(config);
      std::cout << train::to_yaml(config, /*only_keys_read=*/true);
      return 0;
    }
    result = train::resume(a.resume, overrides, hooks);
  } else {
    train::ResolvedConfig resolved = train::resolve_new_run(
        {a.preset, a.config_file, overrides},
        [](const std::string& note) { std::fprintf(stderr, "edac: note: %s\n", note.c_str()); });
    if (a.print_config) {
      train::resolve_defaults(resolved.config);
      std::cout << train::to_yaml(resolved.config, /*only_keys_read=*/true);
      return 0;
    }
    result = train::train(resolved.config, a.overwrite, hooks);
  }
  print_result(result, a.json);
  if (result.status == train::RunState::interrupted) return 128 + stop_signal();
  return 0;
}

}  // namespace

void add_train_commands(CLI::App& root, Commands& out) {
  auto a = std::make_shared<TrainArgs>();
  CLI::App* cmd = root.add_subcommand("train", "Offline training: SAC-N, EDAC, CQL or BC on a D4RL-format dataset");
  cmd->allow_extras();  // the --key value config overrides
  cmd->add_option("--config", a->config_file, "YAML config (CORL key names); applied after --preset");
  cmd->add_option("--preset", a->preset, "Built-in config, e.g. edac/hopper-medium (see --list-presets)");
  cmd->add_option("--resume", a->resume, "Continue the run in this directory from its newest checkpoint");
  cmd->add_flag("--overwrite", a->overwrite, "Replace an existing run directory's results");
  cmd->add_flag("--list-presets", a->list_presets, "List the built-in presets");
  cmd->add_flag("--json", a->json, "Print the result as one JSON object");
  cmd->add_flag("--print-config", a->print_config, "Print the resolved config as YAML and exit");
  cmd->footer(train::options_help() +
              "Sources apply in order: defaults, --preset, --config, then --key value overrides.\n"
              "SIGINT/SIGTERM checkpoint and stop (exit 130/143); edac train --resume RUN_DIR continues exactly.");
  out.push_back({cmd, [a, cmd] { return run_train(*a, *cmd); }});
}

}  // namespace edac::cli
