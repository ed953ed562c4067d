// edac dashboard and edac plot: seeing runs, in a browser or as a figure file.
#include <atomic>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "cli/command.h"
#include "cli/common.h"
#include "cli/stop_signals.h"
#include "core/error.h"
#include "dashboard/curves.h"
#include "dashboard/figure.h"
#include "dashboard/run_index.h"
#include "dashboard/server.h"

namespace edac::cli {
namespace {
namespace fs = std::filesystem;

int run_dashboard(const dashboard::ServerOptions& options) {
  std::error_code ec;
  require(fs::is_directory(options.runs_root, ec),
          "no runs folder '" + options.runs_root + "' (edac train writes runs/ by default; name another with --runs)");
  take_stop_signals_on_own_thread();
  stop_signal();  // from here a first Ctrl-C stops the server cleanly
  dashboard::Server server(options);
  const std::size_t runs = dashboard::find_runs(options.runs_root).size();
  std::cout << "edac dashboard: http://" << options.host << ":" << server.port() << "/  (" << runs
            << (runs == 1 ? " run" : " runs") << " under " << options.runs_root << " now; Ctrl-C stops)" << std::endl;
  std::atomic<bool> done{false};
  std::thread watcher([&] {
    while (!done && stop_signal() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    server.stop();
  });
  server.run();
  done = true;
  watcher.join();
  return 0;
}

struct PlotArgs {
  std::vector<std::string> run_dirs;
  std::string metric = "normalized_score";
  std::string group_by;
  std::string out = "learning_curves.svg";
};

// The runs named on the command line, each found recursively (a sweep's folder names all of
// its runs), with ids that are their paths as given.
std::vector<dashboard::IndexedRun> plotted_runs(const std::vector<std::string>& dirs) {
  std::vector<dashboard::IndexedRun> runs;
  for (std::string dir : dirs) {
    while (dir.size() > 1 && dir.back() == '/') dir.pop_back();
    const auto found = dashboard::find_runs(dir);
    require(!found.empty(), "no run under '" + dir + "' (a run folder holds config.yaml and metrics.jsonl)");
    for (dashboard::IndexedRun run : found) {
      run.id = run.id == "." ? dir : dir + "/" + run.id;
      if (run.status.state == train::RunState::unreadable) {
        std::cerr << "edac plot: leaving out " << run.id << ": unreadable: " << run.status.reason << "\n";
        continue;
      }
      runs.push_back(std::move(run));
    }
  }
  require(!runs.empty(), "no readable run to plot");
  return runs;
}

int run_plot(const PlotArgs& a) {
  const auto runs = plotted_runs(a.run_dirs);
  const nlohmann::json data = dashboard::curve_data(runs, a.metric, a.group_by);
  dashboard::write_curve_figure(data, a.out);
  std::cout << "edac plot: wrote " << a.out << ": " << a.metric << " of " << runs.size()
            << (runs.size() == 1 ? " run" : " runs") << ", " << data["groups"].size()
            << (data["groups"].size() == 1 ? " line" : " lines") << (a.group_by.empty() ? "" : " (grouped by " + a.group_by + ")")
            << "\n";
  return 0;
}

}  // namespace

void add_dashboard_commands(CLI::App& root, Commands& out) {
  auto options = std::make_shared<dashboard::ServerOptions>();
  CLI::App* dash = root.add_subcommand("dashboard", "Serve a live web dashboard of the runs under a folder (read-only)");
  dash->add_option("--runs", options->runs_root, "Folder searched recursively for run folders")->capture_default_str();
  dash->add_option("--host", options->host, "Address to listen on (0.0.0.0 for every interface)")->capture_default_str();
  dash->add_option("--port", options->port, "Port (0: any free port, printed)")->capture_default_str()->check(CLI::Range(0, 65535));
  out.push_back({dash, [options] { return run_dashboard(*options); }});

  auto plot_args = std::make_shared<PlotArgs>();
  CLI::App* plot = root.add_subcommand("plot", "Draw runs' learning curves (mean ± std per group) to an SVG or PNG file");
  plot->add_option("run_dirs", plot_args->run_dirs, "Run folders, or folders holding runs")->required();
  plot->add_option("--metric", plot_args->metric, "Logged metric (a key of metrics.jsonl)")->capture_default_str();
  plot->add_option("--group-by", plot_args->group_by, "Config key whose runs share a line (mean ± std across them)");
  plot->add_option("--out", plot_args->out, "Figure file, .svg or .png")->capture_default_str();
  out.push_back({plot, [plot_args] { return run_plot(*plot_args); }});
}

}  // namespace edac::cli
