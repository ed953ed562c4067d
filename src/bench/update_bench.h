// `edac bench update`: full updates of any learner on random data, timed. The learner is built
// through the registry from the same settings `edac train` uses.
#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <vector>


namespace edac::bench {

struct UpdateBenchOptions {
  std::string algorithm;  // a registered learner; empty: edac when eta > 0, else sac-n
  int num_critics = 10;
  std::optional<double> eta;  // empty: the learner's default
  int batch_size = 256;
  std::vector<int> hidden = {256, 256, 256};  // critic and actor
  int obs_dim = 17;
  int act_dim = 6;
  int threads = 0;        // 0: every available core
  double seconds = 10.0;  // timed part, after warm-up
  std::string reduction = "min";
  std::string order = "official";
  std::string precision = "fp32";  // fp32 or bf16 (nn/gemm.h)
  std::uint64_t seed = 0;
};

struct UpdateBenchResult {
  std::string algorithm;  // the learner timed
  double eta = 0;         // as resolved (edac: 1 unless given)
  double updates_per_s = 0;
  double ms_per_update = 0;
  double gflop_per_update = 0;
  double gflops_per_s = 0;
  double peak_rss_mb = 0;
  long long updates = 0;
  double seconds = 0;
  int threads = 0;
};

UpdateBenchResult run_update_bench(const UpdateBenchOptions& options);

// Peak resident memory of this process so far, in MiB.
double peak_rss_mb();

}  // namespace edac::bench
