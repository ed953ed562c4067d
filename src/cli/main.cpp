// edac: the command line. Each command group (cli/*_commands.cpp) parses its flags, calls one
// function of a lower layer and prints. Errors: "edac: error: ..." and exit 1; usage errors
// exit 2.
#include <cstring>
#include <cstdio>
#include <cerrno>
#include <CLI/CLI.hpp>
#include <iostream>
#include <new>
#include <string>

#include "cli/command.h"
#include "core/error.h"
#include "core/temporary_files.h"
#include "core/text.h"

namespace {

// Every command group, in the order `edac --help` lists them: a new group is one line here.
using AddCommandGroup = void (*)(CLI::App& root, edac::cli::Commands& out);
constexpr AddCommandGroup command_groups[] = {
    edac::cli::add_bench_commands,  edac::cli::add_collect_commands, edac::cli::add_train_commands,
    edac::cli::add_policy_commands, edac::cli::add_dataset_commands, edac::cli::add_env_commands,
    edac::cli::add_dashboard_commands,
    edac::cli::add_sweep_commands,
};

// A misspelt command ("edac trian", "edac collect dataest") is named with the nearest command,
// before CLI11 would report only that a subcommand is required.
std::string unknown_command(CLI::App& root, int argc, char** argv) {
  CLI::App* app = &root;
  std::string path = "edac";
  for (int i = 1; i < argc; ++i) {
    const std::string word = argv[i];
    if (word.empty() || word[0] == '-') break;
    const auto subcommands = app->get_subcommands([](CLI::App*) { return true; });
    if (subcommands.empty()) break;
    CLI::App* next = nullptr;
    std::vector<std::string> names;
    for (CLI::App* sub : subcommands) {
      names.push_back(sub->get_name());
      if (sub->get_name() == word) next = sub;
    }
    if (!next) {
      if (app->get_require_subcommand_min() == 0) break;  // a positional of this command
      const std::string near = edac::nearest(word, names);
      std::string message = "unknown command '" + path + " " + edac::printable(word) + "'";
      if (!near.empty()) message += "; did you mean '" + path + " " + near + "'?";
      message += " (commands: " + edac::join(names) + ")";
      return message;
    }
    app = next;
    path += " " + word;
  }
  return {};
}

}  // namespace

int main(int argc, char** argv) {
  // Ctrl-C in a command that does not take it itself (a video, a dataset being written) leaves no
  // half-written file behind.
  edac::remove_temporary_files_on_stop_signals();
  CLI::App app{"edac: offline reinforcement learning with uncertainty-aware Q-ensembles (SAC-N, EDAC)"};
  app.set_version_flag("--version", std::string("edac ") + EDAC_VERSION);
  app.require_subcommand(1);
  edac::cli::Commands commands;
  for (const AddCommandGroup add : command_groups) add(app, commands);

  if (const std::string unknown = unknown_command(app, argc, argv); !unknown.empty()) {
    std::cerr << "edac: error: " << unknown << "\n(run with --help for usage)\n";
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "edac: error: " << e.what() << "\n(run with --help for usage)\n";
    return 2;
  }
  // What a command printed must have reached its reader: a full disk or a closed pipe behind
  // stdout (edac act > out.jsonl, edac eval --json | ...) is an error, not exit 0.
  auto output_written = [](int code) {
    std::cout.flush();
    if (!std::cout.good() || std::fflush(stdout) != 0 || std::ferror(stdout)) {
      const int error = errno;
      std::cerr << "edac: error: writing the output failed" << (error != 0 ? std::string(": ") + std::strerror(error) : "")
                << "\n";
      return code == 0 ? 1 : code;
    }
    return code;
  };
  try {
    for (const edac::cli::Command& command : commands)
      if (command.app->parsed()) return output_written(command.run());
  } catch (const edac::Error& e) {
    std::cerr << "edac: error: " << e.what() << "\n";
    return 1;
  } catch (const std::bad_alloc&) {
    std::cerr << "edac: error: out of memory (a smaller ensemble, network, batch or dataset needs less)\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "edac: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
