// edac bench update / env / data / gemm: benchmarks that print numbers (one JSON object with --json).
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "bench/data_bench.h"
#include "bench/env_bench.h"
#include "bench/gemm_bench.h"
#include "bench/update_bench.h"
#include "cli/command.h"
#include "cli/common.h"

namespace edac::cli {
namespace {

struct UpdateArgs {
  bench::UpdateBenchOptions options;
  double eta = 1.0;
  CLI::Option* eta_option = nullptr;
  std::string hidden = "256,256,256";
  bool json = false;
};

int run_bench_update(const UpdateArgs& a) {
  bench::UpdateBenchOptions o = a.options;
  o.hidden = parse_int_list(a.hidden, "--hidden");
  if (a.eta_option->count() > 0) o.eta = a.eta;
  const auto r = bench::run_update_bench(o);
  if (a.json) {
    nlohmann::json j{{"updates_per_s", r.updates_per_s}, {"ms_per_update", r.ms_per_update},
                     {"gflop_per_update", r.gflop_per_update}, {"gflops_per_s", r.gflops_per_s},
                     {"peak_rss_mb", r.peak_rss_mb}, {"updates", r.updates}, {"seconds", r.seconds},
                     {"threads", r.threads}, {"num_critics", o.num_critics}, {"eta", r.eta},
                     {"algorithm", r.algorithm},
                     {"batch_size", o.batch_size}, {"hidden", o.hidden}, {"obs_dim", o.obs_dim},
                     {"act_dim", o.act_dim}, {"reduction", o.reduction}, {"order", o.order},
                     {"precision", o.precision}};
    std::cout << j.dump() << "\n";
  } else {
    std::printf("%s N=%d eta=%g batch=%d hidden=%s obs=%d act=%d threads=%d precision=%s\n", r.algorithm.c_str(),
                o.num_critics, r.eta, o.batch_size, a.hidden.c_str(), o.obs_dim, o.act_dim, r.threads,
                o.precision.c_str());
    std::printf("  %.2f updates/s  (%.2f ms/update, %lld updates in %.1f s)\n", r.updates_per_s, r.ms_per_update,
                r.updates, r.seconds);
    std::printf("  %.1f GFLOP/s achieved  (%.3f GFLOP/update, model count)\n", r.gflops_per_s, r.gflop_per_update);
    std::printf("  peak RSS %.1f MiB\n", r.peak_rss_mb);
  }
  return 0;
}

struct EnvArgs {
  bench::EnvBenchOptions options;
  bool json = false;
};

int run_bench_env(const EnvArgs& a) {
  const auto r = bench::run_env_bench(a.options);
  if (a.json) {
    nlohmann::json j{{"env", r.env},
                     {"env_steps_per_s", r.env_steps_per_s},
                     {"raw_steps_per_s", r.raw_steps_per_s},
                     {"parallel_steps_per_s", r.parallel_steps_per_s},
                     {"overhead_percent", r.overhead_percent},
                     {"num_envs", r.num_envs},
                     {"steps", r.steps}};
    std::cout << j.dump() << "\n";
    return 0;
  }
  std::printf("%s, %d steps per measurement\n", r.env.c_str(), r.steps);
  std::printf("  edac env step         %10.0f steps/s (one env)\n", r.env_steps_per_s);
  std::printf("  raw mj_step loop      %10.0f steps/s (frame_skip mj_steps per step)\n", r.raw_steps_per_s);
  std::printf("  overhead              %9.1f %%\n", r.overhead_percent);
  std::printf("  %d parallel envs      %10.0f steps/s in total\n", r.num_envs, r.parallel_steps_per_s);
  return 0;
}

struct DataArgs {
  bench::DataBenchOptions options;
  bool json = false;
};

int run_bench_data(const DataArgs& a) {
  const bench::DataBenchOptions& o = a.options;
  const auto r = bench::run_data_bench(o);
  if (a.json) {
    nlohmann::json j{{"rows", r.rows},         {"transitions", r.transitions}, {"file_mb", r.file_mb},
                     {"write_s", r.write_s},   {"load_s", r.load_s},           {"buffer_s", r.buffer_s},
                     {"load_and_buffer_s", r.load_s + r.buffer_s}, {"sample_us", r.sample_us},
                     {"batch_size", o.batch_size}};
    std::cout << j.dump() << "\n";
    return 0;
  }
  std::printf("%lld rows (%.1f MiB gzip): written in %.2f s\n", static_cast<long long>(r.rows), r.file_mb, r.write_s);
  std::printf("  read + validate        %.3f s\n", r.load_s);
  std::printf("  qlearning + buffer     %.3f s  (%lld transitions)\n", r.buffer_s, static_cast<long long>(r.transitions));
  std::printf("  load and buffer total  %.3f s\n", r.load_s + r.buffer_s);
  std::printf("  sample a batch of %d   %.1f us\n", o.batch_size, r.sample_us);
  return 0;
}

void add_bench_update(CLI::App& bench, Commands& out) {
  auto a = std::make_shared<UpdateArgs>();
  bench::UpdateBenchOptions& o = a->options;
  CLI::App* cmd = bench.add_subcommand("update", "Time full learner updates (EDAC, SAC-N, CQL, BC) on random data");
  cmd->add_option("--num-critics", o.num_critics, "Ensemble size N")->capture_default_str()->check(CLI::Range(1, 10000));
  cmd->add_option("--algorithm", o.algorithm, "Learner: edac, sac-n, cql or bc (default: edac, or sac-n with --eta 0)");
  a->eta_option = cmd->add_option("--eta", a->eta, "EDAC diversity weight (0 = SAC-N)")->capture_default_str()->check(non_negative());
  cmd->add_option("--batch", o.batch_size, "Batch size")->capture_default_str()->check(CLI::Range(1, 1 << 20));
  cmd->add_option("--hidden", a->hidden, "Hidden layer sizes of critics and actor, comma-separated")->capture_default_str();
  cmd->add_option("--obs-dim", o.obs_dim, "Observation dimension")->capture_default_str()->check(positive());
  cmd->add_option("--act-dim", o.act_dim, "Action dimension")->capture_default_str()->check(positive());
  cmd->add_option("--threads", o.threads, "Threads (0 = all cores)")->capture_default_str()->check(non_negative());
  cmd->add_option("--seconds", o.seconds, "Timed seconds after warm-up")->capture_default_str()->check(positive());
  cmd->add_option("--reduction", o.reduction, "Ensemble reduction: min, mean, mean-K, median, softmin-T")->capture_default_str();
  cmd->add_option("--order", o.order, "Update order: official or corl")->capture_default_str();
  cmd->add_option("--seed", o.seed, "Seed")->capture_default_str()->check(non_negative());
  cmd->add_option("--precision", o.precision, "GEMM inputs: fp32 or bf16")->capture_default_str()
      ->check(precision_choice());
  cmd->add_flag("--json", a->json, "Print one JSON object");
  cmd->footer(
      "GFLOP/s uses the learner's model FLOP count of one update: 2 x the multiply-adds of every\n"
      "dense-layer pass it makes (for SAC-N/EDAC: 3 critic-ensemble forwards, the TD backward with dQ/da,\n"
      "the EDAC tangent forward when eta > 0, the actor-loss backward through the members the reduction\n"
      "weights, the actor's forwards and backward). Each model is beside its learner's registry entry\n"
      "(src/algo/sac_n_learner.cpp, cql.cpp, bc.cpp).");
  out.push_back({cmd, [a] { return run_bench_update(*a); }});
}

void add_bench_env(CLI::App& bench, Commands& out) {
  auto a = std::make_shared<EnvArgs>();
  CLI::App* cmd = bench.add_subcommand("env", "Env steps/s: one env, K parallel envs, and a raw mj_step loop");
  cmd->add_option("name", a->options.env, "Environment (or a D4RL id)")->required();
  cmd->add_option("--steps", a->options.steps, "Env steps per measurement")->capture_default_str()->check(positive());
  cmd->add_option("--envs", a->options.num_envs, "Parallel envs (0 = all cores)")->capture_default_str()->check(non_negative());
  cmd->add_flag("--json", a->json, "Print one JSON object");
  out.push_back({cmd, [a] { return run_bench_env(*a); }});
}

void add_bench_data(CLI::App& bench, Commands& out) {
  auto a = std::make_shared<DataArgs>();
  CLI::App* cmd = bench.add_subcommand("data", "Load a D4RL file, build the replay buffer, time sampling");
  cmd->add_option("--rows", a->options.rows, "Rows of the file written first")->capture_default_str()->check(positive());
  cmd->add_option("--batch", a->options.batch_size, "Batch size for sampling")->capture_default_str()->check(positive());
  cmd->add_option("--dir", a->options.dir, "Directory for the temporary file");
  cmd->add_flag("--json", a->json, "Print one JSON object");
  out.push_back({cmd, [a] { return run_bench_data(*a); }});
}

}  // namespace

struct GemmArgs {
  bench::GemmBenchOptions options;
  bool json = false;
};

int run_bench_gemm(const GemmArgs& a) {
  const bench::GemmBenchOptions& o = a.options;
  const auto r = bench::run_gemm_bench(o);
  if (a.json) {
    nlohmann::json j{{"gflops_per_s", r.gflops_per_s}, {"per_thread_gflops_per_s", r.per_thread_gflops_per_s},
                     {"gemms", r.gemms}, {"threads", r.threads}, {"m", o.m}, {"n", o.n}, {"k", o.k},
                     {"trans_a", o.trans_a}, {"trans_b", o.trans_b}, {"precision", o.precision}};
    std::cout << j.dump() << "\n";
    return 0;
  }
  std::printf("%s GEMM %dx%dx%d%s%s on %d threads at once: %.1f GFLOP/s (%.1f per thread, %lld GEMMs)\n",
              o.precision.c_str(), o.m, o.n, o.k, o.trans_a ? " A^T" : "", o.trans_b ? " B^T" : "", r.threads,
              r.gflops_per_s, r.per_thread_gflops_per_s, r.gemms);
  return 0;
}

void add_bench_gemm(CLI::App& bench, Commands& out) {
  auto a = std::make_shared<GemmArgs>();
  bench::GemmBenchOptions& o = a->options;
  CLI::App* cmd = bench.add_subcommand("gemm", "GEMM rate of edac's kernels, one GEMM per thread on every thread");
  cmd->add_option("--m", o.m, "Rows of C")->capture_default_str()->check(positive());
  cmd->add_option("--n", o.n, "Columns of C")->capture_default_str()->check(positive());
  cmd->add_option("--k", o.k, "Inner dimension")->capture_default_str()->check(positive());
  cmd->add_flag("--trans-a", o.trans_a, "A stored transposed (the weight-gradient GEMM)");
  cmd->add_flag("--trans-b", o.trans_b, "B stored transposed (the delta chain)");
  cmd->add_option("--threads", o.threads, "Threads (0 = all cores)")->capture_default_str()->check(non_negative());
  cmd->add_option("--seconds", o.seconds, "Timed seconds")->capture_default_str()->check(positive());
  cmd->add_option("--precision", o.precision, "GEMM inputs: fp32 or bf16")->capture_default_str()
      ->check(precision_choice());
  cmd->add_flag("--json", a->json, "Print one JSON object");
  out.push_back({cmd, [a] { return run_bench_gemm(*a); }});
}

void add_bench_commands(CLI::App& root, Commands& out) {
  CLI::App* bench = root.add_subcommand("bench", "Benchmarks that print numbers");
  bench->require_subcommand(1);
  add_bench_update(*bench, out);
  add_bench_env(*bench, out);
  add_bench_data(*bench, out);
  add_bench_gemm(*bench, out);
}

}  // namespace edac::cli
