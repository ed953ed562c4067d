// Example: embed a trained policy in a C++ program with <edac/policy.h> and drive the
// environment with it for one episode.
//   build/run_policy policies/hopper/expert.safetensors hopper
#include <edac/policy.h>

#include <cstdio>
#include <exception>
#include <vector>

#include "env/environment.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s POLICY.safetensors ENV\n", argv[0]);
    return 2;
  }
  try {
    const edac::Policy policy = edac::Policy::load(argv[1]);
    auto env = edac::env::make_env(argv[2]);
    std::vector<double> obs = env->reset(0);
    std::vector<float> obs_f(obs.size());
    double episode_return = 0;
    int steps = 0;
    for (;;) {
      for (std::size_t i = 0; i < obs.size(); ++i) obs_f[i] = static_cast<float>(obs[i]);
      const std::vector<float> action = policy.act(obs_f);
      const auto r = env->step(std::vector<double>(action.begin(), action.end()));
      episode_return += r.reward;
      ++steps;
      if (r.done()) break;
      obs = r.observation;
    }
    std::printf("%s on %s: return %.2f over %d steps (normalised %.2f)\n", argv[1], env->spec().name.c_str(),
                episode_return, steps, edac::env::normalized_score(env->spec(), episode_return));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
