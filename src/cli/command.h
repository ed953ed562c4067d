// The shape of every command group: a function that adds its subcommands to the root app and,
// for each, appends the subcommand and what runs it. Each group owns its option values (held
// by the run functions), so no command state lives at file scope.
#pragma once
#include <CLI/CLI.hpp>
#include <functional>
#include <vector>

namespace edac::cli {

// One runnable subcommand: when `app` is the one parsed, `run` gives the exit code.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};
using Commands = std::vector<Command>;

// The groups, one file each; main.cpp lists them once.
void add_bench_commands(CLI::App& root, Commands& out);    // bench update / env / data
void add_collect_commands(CLI::App& root, Commands& out);  // collect train / dataset
void add_train_commands(CLI::App& root, Commands& out);    // train
void add_policy_commands(CLI::App& root, Commands& out);   // act, export, eval
void add_dataset_commands(CLI::App& root, Commands& out);  // dataset info / validate
void add_env_commands(CLI::App& root, Commands& out);      // env list / info / run
void add_dashboard_commands(CLI::App& root, Commands& out);  // dashboard, plot, render
void add_sweep_commands(CLI::App& root, Commands& out);    // sweep (status / cancel), report

}  // namespace edac::cli
