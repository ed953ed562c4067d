// The C++ side of the Python trajectory test: runs an env from the seed and actions given, as
// edac.Env(name).reset(seed=SEED) and step() would, and writes every observation, reward and
// flag as float64, so the test compares them bit for bit.
//   env_trajectory NAME SEED ACTIONS.f64 OUT.f64
// ACTIONS: T × act_dim float64 values. OUT: the reset observation, then per step the
// observation, reward, terminated and truncated (1/0); it stops when the episode ends.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "core/error.h"
#include "env/environment.h"
#include "env/rollout.h"

int main(int argc, char** argv) {
  if (argc != 5) {
    std::cerr << "usage: env_trajectory NAME SEED ACTIONS.f64 OUT.f64\n";
    return 2;
  }
  try {
    auto env = edac::env::make_env(argv[1]);
    const int A = env->spec().act_dim;
    std::ifstream in(argv[3], std::ios::binary);
    std::vector<double> actions;
    for (double v; in.read(reinterpret_cast<char*>(&v), sizeof v);) actions.push_back(v);
    std::vector<double> out = env->reset(edac::env::episode_seed(std::stoull(argv[2]), 0));
    for (std::size_t t = 0; (t + 1) * A <= actions.size(); ++t) {
      const edac::env::StepResult r = env->step({actions.data() + t * A, static_cast<std::size_t>(A)});
      out.insert(out.end(), r.observation.begin(), r.observation.end());
      out.push_back(r.reward);
      out.push_back(r.terminated ? 1.0 : 0.0);
      out.push_back(r.truncated || r.unstable ? 1.0 : 0.0);
      if (r.done()) break;
    }
    std::ofstream(argv[4], std::ios::binary).write(reinterpret_cast<const char*>(out.data()),
                                                   static_cast<std::streamsize>(out.size() * sizeof(double)));
  } catch (const std::exception& e) {
    std::cerr << "env_trajectory: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
