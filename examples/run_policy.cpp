// Example: embed a trained policy in a C++ program with the public headers only
// (<edac/policy.h>, <edac/env.h>) and drive the environment with it for one episode.
//   build/run_policy policies/hopper/expert.safetensors hopper
#include <edac/env.h>
#include <edac/policy.h>

#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s POLICY.safetensors ENV\n", argv[0]);
    return 2;
  }
  try {
    const edac::Policy policy = edac::Policy::load(argv[1]);
    edac::Env env = edac::Env::make(argv[2]);
    const edac::EpisodeResult r = edac::run_episode(env, policy, /*seed=*/0);
    std::printf("%s on %s: return %.2f over %d steps (normalised %.2f)\n", argv[1], env.name().c_str(),
                r.episode_return, r.length, r.normalized_score);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
