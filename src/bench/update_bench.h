// `edac bench update`: full SAC-N / EDAC updates on random data, timed.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "algo/sac_n.h"

namespace edac::bench {

struct UpdateBenchOptions {
  int num_critics = 10;
  double eta = 1.0;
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
  double updates_per_s = 0;
  double ms_per_update = 0;
  double gflop_per_update = 0;
  double gflops_per_s = 0;
  double peak_rss_mb = 0;
  long long updates = 0;
  double seconds = 0;
  int threads = 0;
};

// The model FLOP count of one update (2 × the multiply-adds of every dense layer pass the
// update performs; elementwise work not counted):
//   critic ensemble forwards: target (s', a'), (s, a), (s, ã)            3 · N·B·M_c
//   TD backward at (s, a): delta chain + ∂Q/∂a + weight gradients        N·B·(M_c − in·h1 − h_L) + N·B·A·h1 + N·B·M_c
//   EDAC tangent forward from [0; r]                                     N·B·(A·h1 + Σ_{l≥2} h_{l−1}·h_l)   (eta > 0)
//   actor-loss backward through the members the reduction weights        R·(M_c − in·h1 − h_L + A·h1),
//                                                                        R = B for min, B or 2B for median, N·B otherwise
//   actor: forwards at s and s', backward at s                           2·B·M_a + B·(M_a − obs·h1) + B·M_a
// where M_c, M_a are the multiply-adds per row of one critic member and of the actor.
double update_flops(const algo::SacNConfig& config);

UpdateBenchResult run_update_bench(const UpdateBenchOptions& options);

// Peak resident memory of this process so far, in MiB.
double peak_rss_mb();

}  // namespace edac::bench
