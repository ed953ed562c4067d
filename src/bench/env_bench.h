// `edac bench env NAME`: env steps/s of one env and of K parallel envs, beside a raw
// mj_step loop on the same model (frame_skip mj_steps per env step, no observation, reward
// or checks), all driven by the same pre-drawn random actions.
#pragma once
#include <cstdint>
#include <string>

namespace edac::bench {

struct EnvBenchOptions {
  std::string env = "halfcheetah";
  int steps = 20000;  // env steps per measurement
  int num_envs = 0;   // 0: every available core
  std::uint64_t seed = 0;
};

struct EnvBenchResult {
  std::string env;
  double env_steps_per_s = 0;       // our Environment::step, one env, with resets at episode ends
  double raw_steps_per_s = 0;       // env-step equivalents of the raw loop
  double parallel_steps_per_s = 0;  // K envs on K threads, in total
  double overhead_percent = 0;      // (raw / env − 1) · 100
  int num_envs = 0;
  int steps = 0;
};

EnvBenchResult run_env_bench(const EnvBenchOptions& options);

}  // namespace edac::bench
