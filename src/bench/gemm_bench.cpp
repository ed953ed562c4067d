#include "bench/gemm_bench.h"

#include <atomic>
#include <chrono>
#include <vector>

#include "core/aligned.h"
#include "core/error.h"
#include "core/rng.h"
#include "core/thread_pool.h"
#include "nn/gemm.h"

namespace edac::bench {

GemmBenchResult run_gemm_bench(const GemmBenchOptions& o) {
  require(o.m >= 1 && o.n >= 1 && o.k >= 1, "bench gemm: --m, --n and --k must be at least 1");
  require(o.seconds > 0, "bench gemm: --seconds must be > 0");
  const nn::Precision precision = nn::parse_precision(o.precision);
  nn::require_precision_supported(precision);
  const int threads = o.threads > 0 ? o.threads : available_cores();
  ThreadPool pool(threads, nn::init_kernel_thread);
  struct Operands {
    AlignedVector<float> a, b, c;
  };
  std::vector<Operands> operands(threads);
  Rng rng(0, "bench_gemm");
  for (Operands& op : operands) {
    for (auto* v : {&op.a, &op.b}) {
      v->resize(static_cast<std::size_t>(v == &op.a ? o.m : o.n) * o.k);
      for (float& x : *v) x = static_cast<float>(rng.uniform(-1, 1));
    }
    op.c.assign(static_cast<std::size_t>(o.m) * o.n, 0.0f);
  }
  const int lda = o.trans_a ? o.m : o.k, ldb = o.trans_b ? o.k : o.n;
  std::vector<long long> done(threads, 0);
  std::atomic<bool> stop{false};
  using clock = std::chrono::steady_clock;
  clock::time_point start;
  // One task per thread, each running GEMMs until time is up (the first few are warm-up).
  auto work = [&](std::size_t task, int) {
    Operands& op = operands[task];
    const nn::PrecisionScope scope(precision, {std::max(o.m, o.k), std::max({o.m, o.n, o.k})});
    for (int w = 0; w < 3; ++w)
      nn::gemm(o.trans_a, o.trans_b, o.m, o.n, o.k, 1.0f, op.a.data(), lda, op.b.data(), ldb, 0.0f, op.c.data(), o.n);
    long long n = 0;
    while (!stop.load(std::memory_order_relaxed)) {
      nn::gemm(o.trans_a, o.trans_b, o.m, o.n, o.k, 1.0f, op.a.data(), lda, op.b.data(), ldb, 0.0f, op.c.data(), o.n);
      ++n;
      if (task == 0 && std::chrono::duration<double>(clock::now() - start).count() >= o.seconds) stop = true;
    }
    done[task] = n;
  };
  start = clock::now();
  pool.run(static_cast<std::size_t>(threads), work);
  const double elapsed = std::chrono::duration<double>(clock::now() - start).count();
  GemmBenchResult r;
  r.threads = threads;
  for (long long n : done) r.gemms += n;
  r.gflops_per_s = 2.0 * o.m * o.n * o.k * static_cast<double>(r.gemms) / elapsed / 1e9;
  r.per_thread_gflops_per_s = r.gflops_per_s / threads;
  return r;
}

}  // namespace edac::bench
