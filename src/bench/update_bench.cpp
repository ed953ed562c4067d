#include "bench/update_bench.h"

#include <sys/resource.h>

#include <chrono>

#include "algo/reduction.h"
#include "core/error.h"
#include "core/rng.h"
#include "core/thread_pool.h"
#include "nn/gemm.h"

namespace edac::bench {

double update_flops(const algo::SacNConfig& c) {
  const nn::MlpShape critic([&] {
    std::vector<int> s{c.obs_dim + c.act_dim};
    s.insert(s.end(), c.critic_hidden.begin(), c.critic_hidden.end());
    s.push_back(1);
    return s;
  }());
  const nn::MlpShape actor([&] {
    std::vector<int> s{c.obs_dim};
    s.insert(s.end(), c.actor_hidden.begin(), c.actor_hidden.end());
    s.push_back(2 * c.act_dim);
    return s;
  }());
  const double N = c.num_critics, B = c.batch_size, A = c.act_dim;
  const double Mc = critic.macs_per_row(), Ma = actor.macs_per_row();
  const double h1 = critic.width(0), hL = critic.width(critic.num_hidden() - 1);
  const double chain = Mc - critic.in() * h1 - hL;  // delta chain below the output layer
  double tangent_hidden = 0;
  for (int l = 1; l < critic.num_hidden(); ++l) tangent_hidden += double(critic.width(l - 1)) * critic.width(l);

  const algo::Reduction r = algo::parse_reduction(c.reduction);
  double R = N * B;
  if (r.kind == algo::Reduction::Kind::min) R = B;
  if (r.kind == algo::Reduction::Kind::median) R = c.num_critics % 2 == 1 ? B : 2 * B;

  double macs = 3 * N * B * Mc;                          // forwards
  macs += N * B * chain + N * B * A * h1 + N * B * Mc;   // TD backward
  if (c.eta > 0) macs += N * B * (A * h1 + tangent_hidden);
  macs += R * (chain + A * h1);                          // actor loss through the critics
  macs += 2 * B * Ma + B * (Ma - actor.in() * actor.width(0)) + B * Ma;
  return 2 * macs;
}

double peak_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

UpdateBenchResult run_update_bench(const UpdateBenchOptions& o) {
  require(o.seconds > 0, "--seconds must be > 0");
  algo::SacNConfig config;
  config.obs_dim = o.obs_dim;
  config.act_dim = o.act_dim;
  config.num_critics = o.num_critics;
  config.eta = o.eta;
  config.batch_size = o.batch_size;
  config.critic_hidden = o.hidden;
  config.actor_hidden = o.hidden;
  config.reduction = o.reduction;
  config.order = algo::parse_update_order(o.order);
  config.precision = nn::parse_precision(o.precision);
  config.seed = o.seed;
  config.validate();
  nn::require_precision_supported(config.precision);

  const int threads = o.threads > 0 ? o.threads : available_cores();
  ThreadPool pool(threads, nn::init_kernel_thread);
  algo::SacN<float> learner(config, pool);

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
    learner.update(batch);
  }
  using clock = std::chrono::steady_clock;
  const auto start = clock::now();
  long long n = 0;
  double elapsed = 0;
  do {
    sample();
    learner.update(batch);
    ++n;
    elapsed = std::chrono::duration<double>(clock::now() - start).count();
  } while (elapsed < o.seconds || n < 3);

  UpdateBenchResult result;
  result.updates = n;
  result.seconds = elapsed;
  result.updates_per_s = n / elapsed;
  result.ms_per_update = 1000.0 * elapsed / n;
  result.gflop_per_update = update_flops(config) / 1e9;
  result.gflops_per_s = result.gflop_per_update * result.updates_per_s;
  result.peak_rss_mb = peak_rss_mb();
  result.threads = threads;
  return result;
}

}  // namespace edac::bench
