// `edac bench data`: load a D4RL file of `rows` rows (written here first, hopper shapes, gzip),
// convert it as qlearning_dataset, build the replay buffer, and time batch sampling.
#pragma once
#include <cstdint>
#include <string>

namespace edac::bench {

struct DataBenchOptions {
  std::int64_t rows = 1000000;
  int batch_size = 256;
  std::string dir;  // where the file is written; default: the system's temp directory
};

struct DataBenchResult {
  std::int64_t rows = 0, transitions = 0;
  double write_s = 0;
  double load_s = 0;            // read + validate
  double buffer_s = 0;          // qlearning_dataset + replay buffer
  double sample_us = 0;         // one batch
  double file_mb = 0;
};

DataBenchResult run_data_bench(const DataBenchOptions& options);

}  // namespace edac::bench
