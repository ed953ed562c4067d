#include "bench/env_bench.h"

#include <mujoco/mujoco.h>

#include <chrono>
#include <vector>

#include "core/error.h"
#include "core/rng.h"
#include "core/thread_pool.h"
#include "env/environment.h"

namespace edac::bench {
namespace {

using clock_type = std::chrono::steady_clock;
double seconds_since(clock_type::time_point start) {
  return std::chrono::duration<double>(clock_type::now() - start).count();
}

// Runs `steps` env steps on `env` with the given actions; returns seconds.
double run_env(env::Environment& env, const std::vector<double>& actions, int steps, std::uint64_t seed) {
  const int A = env.spec().act_dim;
  const int n_actions = static_cast<int>(actions.size()) / A;
  env.reset(seed);
  int episode = 0;
  const auto start = clock_type::now();
  for (int t = 0; t < steps; ++t) {
    const auto r = env.step(std::span<const double>(actions.data() + std::size_t(t % n_actions) * A, A));
    if (r.done()) env.reset(seed + ++episode);
  }
  return seconds_since(start);
}

}  // namespace

EnvBenchResult run_env_bench(const EnvBenchOptions& o) {
  require(o.steps >= 1, "--steps must be at least 1");
  auto env = env::make_env(o.env);
  const env::EnvSpec spec = env->spec();
  Rng rng(o.seed, "bench_actions");
  std::vector<double> actions(std::size_t(4096) * spec.act_dim);
  for (auto& a : actions) a = rng.uniform(-1, 1);

  EnvBenchResult r;
  r.env = spec.name;
  r.steps = o.steps;
  run_env(*env, actions, std::min(o.steps, 1000), o.seed);  // warm-up
  r.env_steps_per_s = o.steps / run_env(*env, actions, o.steps, o.seed);

  // The raw loop: the same model, its own mjData, ctrl and frame_skip × mj_step.
  const mjModel* m = env->model();
  mjData* d = mj_makeData(m);
  const int n_actions = static_cast<int>(actions.size()) / spec.act_dim;
  const auto start = clock_type::now();
  for (int t = 0; t < o.steps; ++t) {
    const double* a = actions.data() + std::size_t(t % n_actions) * spec.act_dim;
    for (int k = 0; k < spec.act_dim; ++k) d->ctrl[k] = a[k];
    for (int i = 0; i < spec.frame_skip; ++i) mj_step(m, d);
  }
  r.raw_steps_per_s = o.steps / seconds_since(start);
  mj_deleteData(d);
  r.overhead_percent = 100.0 * (r.raw_steps_per_s / r.env_steps_per_s - 1.0);

  r.num_envs = o.num_envs > 0 ? o.num_envs : available_cores();
  std::vector<std::unique_ptr<env::Environment>> envs;
  for (int k = 0; k < r.num_envs; ++k) envs.push_back(env::make_env(o.env));
  ThreadPool pool(r.num_envs);
  const auto par_start = clock_type::now();
  pool.run(r.num_envs, [&](std::size_t k, int) { run_env(*envs[k], actions, o.steps, o.seed + 1000 * k); });
  r.parallel_steps_per_s = double(o.steps) * r.num_envs / seconds_since(par_start);
  return r;
}

}  // namespace edac::bench
