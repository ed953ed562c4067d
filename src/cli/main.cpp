// edac: the command line. Parses flags, calls one function of a lower layer, prints.
// Errors: "edac: error: ..." and exit 1; usage errors exit 2.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bench/update_bench.h"
#include "core/error.h"

namespace {

std::vector<int> parse_int_list(const std::string& text, const std::string& flag) {
  std::vector<int> values;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    int v = 0;
    try {
      v = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() || v < 1)
      throw edac::Error(flag + ": '" + text + "' is not a comma-separated list of positive integers");
    values.push_back(v);
  }
  if (values.empty()) throw edac::Error(flag + ": empty list");
  return values;
}

void add_bench_update(CLI::App& bench, edac::bench::UpdateBenchOptions& o, std::string& hidden, bool& json) {
  CLI::App* cmd = bench.add_subcommand("update", "Time full SAC-N / EDAC updates on random data");
  cmd->add_option("--num-critics", o.num_critics, "Ensemble size N")->capture_default_str()->check(CLI::Range(1, 10000));
  cmd->add_option("--eta", o.eta, "EDAC diversity weight (0 = SAC-N)")->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--batch", o.batch_size, "Batch size")->capture_default_str()->check(CLI::Range(1, 1 << 20));
  cmd->add_option("--hidden", hidden, "Hidden layer sizes of critics and actor, comma-separated")->capture_default_str();
  cmd->add_option("--obs-dim", o.obs_dim, "Observation dimension")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--act-dim", o.act_dim, "Action dimension")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--threads", o.threads, "Threads (0 = all cores)")->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--seconds", o.seconds, "Timed seconds after warm-up")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--reduction", o.reduction, "Ensemble reduction: min, mean, mean-K, median, softmin-T")->capture_default_str();
  cmd->add_option("--order", o.order, "Update order: official or corl")->capture_default_str();
  cmd->add_option("--seed", o.seed, "Seed")->capture_default_str();
  cmd->add_flag("--json", json, "Print one JSON object");
  cmd->footer(
      "GFLOP/s uses the model FLOP count of one update: 2 x the multiply-adds of every dense-layer pass\n"
      "(3 critic-ensemble forwards, the TD backward with dQ/da, the EDAC tangent forward when eta > 0,\n"
      "the actor-loss backward through the members the reduction weights, actor forwards at s and s'\n"
      "and its backward). See src/bench/update_bench.h.");
}

int run_bench_update(edac::bench::UpdateBenchOptions o, const std::string& hidden, bool json) {
  o.hidden = parse_int_list(hidden, "--hidden");
  const auto r = edac::bench::run_update_bench(o);
  if (json) {
    nlohmann::json j{{"updates_per_s", r.updates_per_s}, {"ms_per_update", r.ms_per_update},
                     {"gflop_per_update", r.gflop_per_update}, {"gflops_per_s", r.gflops_per_s},
                     {"peak_rss_mb", r.peak_rss_mb}, {"updates", r.updates}, {"seconds", r.seconds},
                     {"threads", r.threads}, {"num_critics", o.num_critics}, {"eta", o.eta},
                     {"batch_size", o.batch_size}, {"hidden", o.hidden}, {"obs_dim", o.obs_dim},
                     {"act_dim", o.act_dim}, {"reduction", o.reduction}, {"order", o.order}};
    std::cout << j.dump() << "\n";
  } else {
    std::printf("%s N=%d eta=%g batch=%d hidden=%s obs=%d act=%d threads=%d\n", o.eta > 0 ? "EDAC" : "SAC-N",
                o.num_critics, o.eta, o.batch_size, hidden.c_str(), o.obs_dim, o.act_dim, r.threads);
    std::printf("  %.2f updates/s  (%.2f ms/update, %lld updates in %.1f s)\n", r.updates_per_s, r.ms_per_update,
                r.updates, r.seconds);
    std::printf("  %.1f GFLOP/s achieved  (%.3f GFLOP/update, model count)\n", r.gflops_per_s, r.gflop_per_update);
    std::printf("  peak RSS %.1f MiB\n", r.peak_rss_mb);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"edac: offline reinforcement learning with uncertainty-aware Q-ensembles (SAC-N, EDAC)"};
  app.set_version_flag("--version", std::string("edac ") + EDAC_VERSION);
  app.require_subcommand(1);
  CLI::App* bench = app.add_subcommand("bench", "Benchmarks that print numbers");
  bench->require_subcommand(1);
  edac::bench::UpdateBenchOptions update_options;
  std::string hidden = "256,256,256";
  bool json = false;
  add_bench_update(*bench, update_options, hidden, json);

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
  try {
    if (bench->got_subcommand("update")) return run_bench_update(update_options, hidden, json);
  } catch (const edac::Error& e) {
    std::cerr << "edac: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "edac: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
