// `edac bench gemm`: the GEMM rate edac's kernels get, one GEMM per thread on every thread at
// once (as the member-parallel update runs them), for the peak an update's GFLOP/s is held
// against (docs/performance.md#measured-numbers).
#pragma once
#include <string>

namespace edac::bench {

struct GemmBenchOptions {
  int m = 256, n = 256, k = 256;
  bool trans_a = false, trans_b = false;
  int threads = 0;        // 0: every available core
  double seconds = 3.0;   // timed part, after warm-up
  std::string precision = "fp32";
};

struct GemmBenchResult {
  double gflops_per_s = 0;  // all threads together
  double per_thread_gflops_per_s = 0;
  long long gemms = 0;
  int threads = 0;
};

GemmBenchResult run_gemm_bench(const GemmBenchOptions& options);

}  // namespace edac::bench
