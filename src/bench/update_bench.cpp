#include "bench/update_bench.h"

#include <sys/resource.h>

#include <chrono>

#include "algo/reduction.h"
#include "algo/registry.h"
#include "core/error.h"
#include "core/rng.h"
#include "core/thread_pool.h"
#include "nn/gemm.h"

namespace edac::bench {

double peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

namespace {

// The settings `edac train` would give the learner, from the bench's options.
algo::LearnerSettings bench_settings(const UpdateBenchOptions& o) {
  algo::LearnerSettings s;
  s.num_critics = o.num_critics;
  s.eta = o.eta;
  s.batch_size = o.batch_size;
  require(!o.hidden.empty(), "--hidden needs at least one layer");
  for (int h : o.hidden)
    require(h == o.hidden.front(), "--hidden: the learners have equal hidden widths (hidden_dim × num_hidden_layers)");
  s.hidden_dim = o.hidden.front();
  s.num_hidden_layers = static_cast<int>(o.hidden.size());
  s.q_n_hidden_layers = s.num_hidden_layers;
  s.reduction = o.reduction;
  s.update_order = o.order;
  s.precision = o.precision;
  return s;
}

}  // namespace

UpdateBenchResult run_update_bench(const UpdateBenchOptions& o) {
  require(o.seconds > 0, "--seconds must be > 0");
  // Without --algorithm, --eta picks as it always has: EDAC for eta > 0, SAC-N for 0.
  const std::string algorithm = !o.algorithm.empty() ? o.algorithm : o.eta.value_or(1.0) > 0 ? "edac" : "sac-n";
  const algo::LearnerEntry& entry = algo::find_learner(algorithm);
  algo::LearnerSettings settings = bench_settings(o);
  if (entry.resolve_defaults) entry.resolve_defaults(settings);
  algo::check_learner_settings(settings, "bench update: ");
  if (entry.validate)
    if (const auto problem = entry.validate(settings)) throw Error("bench update: " + problem->key + " " + problem->what);

  const int threads = o.threads > 0 ? o.threads : available_cores();
  ThreadPool pool(threads, nn::init_kernel_thread);
  const algo::LearnerContext context{o.obs_dim, o.act_dim, o.seed};
  std::unique_ptr<algo::Learner> learner = entry.make(settings, context, pool);

  const double flops = entry.update_flops ? entry.update_flops(settings, context) : 0.0;

  // A random dataset to sample from, so the timing includes batch sampling as in training.
  const int rows = std::max(4 * o.batch_size, 50000);
  Rng data_rng(o.seed, "bench_data"), sample_rng(o.seed, "sampling");
  auto random_array = [&](std::size_t n, double lo, double hi) {
    std::vector<float> v(n);
    for (auto& x : v) x = static_cast<float>(data_rng.uniform(lo, hi));
    return v;
  };
  const std::vector<float> obs = random_array(std::size_t(rows) * o.obs_dim, -1, 1);
  const std::vector<float> act = random_array(std::size_t(rows) * o.act_dim, -1, 1);
  const std::vector<float> rew = random_array(rows, -1, 1);
  const std::vector<float> next = random_array(std::size_t(rows) * o.obs_dim, -1, 1);
  std::vector<float> term(rows, 0.f);
  for (int i = 0; i < rows; i += 100) term[i] = 1.f;

  const int B = o.batch_size;
  std::vector<float> b_obs(std::size_t(B) * o.obs_dim), b_act(std::size_t(B) * o.act_dim), b_rew(B),
      b_next(std::size_t(B) * o.obs_dim), b_term(B);
  algo::Batch<float> batch{b_obs, b_act, b_rew, b_next, b_term};
  auto sample = [&] {
    for (int b = 0; b < B; ++b) {
      const std::size_t k = sample_rng.below(rows);
      std::copy_n(&obs[k * o.obs_dim], o.obs_dim, &b_obs[std::size_t(b) * o.obs_dim]);
      std::copy_n(&act[k * o.act_dim], o.act_dim, &b_act[std::size_t(b) * o.act_dim]);
      std::copy_n(&next[k * o.obs_dim], o.obs_dim, &b_next[std::size_t(b) * o.obs_dim]);
      b_rew[b] = rew[k];
      b_term[b] = term[k];
    }
  };

  for (int i = 0; i < 3; ++i) {  // warm-up: first-touch pages, JIT kernels
    sample();
    learner->update(batch);
  }
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  long long n = 0;
  double elapsed = 0;
  do {
    sample();
    learner->update(batch);
    ++n;
    elapsed = std::chrono::duration<double>(clock::now() - start).count();
  } while (elapsed < o.seconds || n < 3);

  UpdateBenchResult result;
  result.algorithm = algorithm;
  result.eta = settings.eta.value_or(0.0);
  result.updates = n;
  result.seconds = elapsed;
  result.updates_per_s = n / elapsed;
  result.ms_per_update = 1000.0 * elapsed / n;
  result.gflop_per_update = flops / 1e9;
  result.gflops_per_s = result.gflop_per_update * result.updates_per_s;
  result.peak_rss_mb = peak_rss_mb();
  result.threads = threads;
  return result;
}

}  // namespace edac::bench
