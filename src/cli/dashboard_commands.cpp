// edac dashboard, edac plot and edac render: seeing runs, in a browser, as a figure file, or as
// a video of the policy.
#include <atomic>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>
#include <set>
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
#include "render/episode_video.h"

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
// its runs), with ids that are their paths as given. A run named twice (`runs/a runs/a`, a sweep
// and one of its runs, `./a` and `a`) is drawn once: twice would count one seed as two.
std::vector<dashboard::IndexedRun> plotted_runs(const std::vector<std::string>& dirs) {
  std::vector<dashboard::IndexedRun> runs;
  std::set<std::filesystem::path> seen;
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
      std::error_code ec;
      const std::filesystem::path real = std::filesystem::canonical(run.dir, ec);
      if (!seen.insert(ec ? std::filesystem::path(run.dir) : real).second) {
        std::cerr << "edac plot: " << run.id << " is named twice, drawn once\n";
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

struct RenderArgs {
  render::VideoOptions video;
  std::string policy;
  bool best = false;
};

int run_render(RenderArgs a) {
  a.video.policy_file = resolve_policy_file(a.policy, a.best);
  const render::VideoResult r = render::write_episode_video(a.video);
  std::cout << "edac render: wrote " << a.video.out << ": " << r.env << ", " << r.episodes.size()
            << (r.episodes.size() == 1 ? " episode" : " episodes") << ", " << r.frames << " frames at " << r.fps
            << " fps, " << a.video.width << "x" << a.video.height << " (from " << a.video.policy_file << ")\n";
  for (std::size_t i = 0; i < r.episodes.size(); ++i)
    std::cout << "  episode " << i + 1 << ": return " << r.episodes[i].episode_return << ", normalised score "
              << r.episodes[i].normalized_score << ", " << r.episodes[i].length << " steps\n";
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

  auto render_args = std::make_shared<RenderArgs>();
  CLI::App* render_cmd = root.add_subcommand("render", "Write a video of a policy's episodes (MuJoCo's renderer, headless; ffmpeg)");
  render_cmd->add_option("policy", render_args->policy, "Run directory (newest checkpoint), checkpoint or actor file")->required();
  render_cmd->add_flag("--best", render_args->best, "With a run directory: its best checkpoint");
  render_cmd->add_option("--env", render_args->video.env, "Environment (default: the file's metadata)");
  render_cmd->add_option("--out", render_args->video.out, "Video file, .mp4 or .gif")->required();
  render_cmd->add_option("--episodes", render_args->video.episodes, "Episodes, one after another")->capture_default_str()->check(positive());
  render_cmd->add_option("--width", render_args->video.width, "Width in pixels (even)")->capture_default_str()->check(CLI::Range(16, 4096));
  render_cmd->add_option("--height", render_args->video.height, "Height in pixels (even)")->capture_default_str()->check(CLI::Range(16, 4096));
  render_cmd->add_option("--seed", render_args->video.seed, "Seed (episode j is reset from it, as edac eval)")->capture_default_str()->check(non_negative());
  out.push_back({render_cmd, [render_args] { return run_render(*render_args); }});
}

}  // namespace edac::cli
