#include "bench/data_bench.h"

#include <unistd.h>

#include <chrono>
#include <filesystem>

#include "core/error.h"
#include "core/rng.h"
#include "data/d4rl.h"
#include "data/transitions.h"

namespace edac::bench {

DataBenchResult run_data_bench(const DataBenchOptions& o) {
  require(o.rows >= 2, "--rows must be at least 2");
  namespace fs = std::filesystem;
  const fs::path dir = o.dir.empty() ? fs::temp_directory_path() : fs::path(o.dir);
  const std::string path = (dir / ("edac_bench_data_" + std::to_string(::getpid()) + ".hdf5")).string();
  using clock = std::chrono::steady_clock;
  auto since = [](clock::time_point t) { return std::chrono::duration<double>(clock::now() - t).count(); };

  data::D4rlDataset d;
  d.rows = o.rows;
  d.obs_dim = 11;
  d.act_dim = 3;
  Rng rng(0, "bench_data");
  auto fill = [&](std::vector<float>& v, std::size_t n) {
    v.resize(n);
    for (auto& x : v) x = static_cast<float>(rng.uniform(-1, 1));
  };
  fill(d.observations, std::size_t(o.rows) * 11);
  fill(d.next_observations, std::size_t(o.rows) * 11);
  fill(d.actions, std::size_t(o.rows) * 3);
  fill(d.rewards, o.rows);
  d.terminals.assign(o.rows, 0);
  d.timeouts.assign(o.rows, 0);
  for (std::int64_t i = 999; i < o.rows; i += 1000) d.timeouts[i] = 1;
  d.has_timeouts = d.has_next_observations = true;

  DataBenchResult r;
  r.rows = o.rows;
  auto t = clock::now();
  data::write_d4rl(path, d);
  r.write_s = since(t);
  r.file_mb = static_cast<double>(fs::file_size(path)) / (1024.0 * 1024.0);
  d = data::D4rlDataset{};

  t = clock::now();
  data::D4rlDataset loaded = data::read_d4rl(path);
  data::validate(loaded);
  r.load_s = since(t);
  t = clock::now();
  data::ReplayBuffer buffer(data::qlearning_dataset(loaded));
  r.buffer_s = since(t);
  r.transitions = buffer.size();
  fs::remove(path);

  Rng sampler(0, "sampling");
  data::SampledBatch batch;
  buffer.sample(sampler, o.batch_size, batch);
  const int reps = 2000;
  t = clock::now();
  for (int i = 0; i < reps; ++i) buffer.sample(sampler, o.batch_size, batch);
  r.sample_us = 1e6 * since(t) / reps;
  return r;
}

}  // namespace edac::bench
