// Running a trained edac policy from C++: load an actor file (safetensors, as written by
// `edac collect train` or `edac export`) and map observations to actions.
//
//   #include <edac/policy.h>
//   edac::Policy policy = edac::Policy::load("policies/hopper/expert.safetensors");
//   std::vector<float> action = policy.act(observation);   // deterministic: max_action · tanh(μ(s))
//
// Errors (a missing or malformed file, metadata that does not describe exactly the tensors
// the file holds, a non-finite weight, an observation of the wrong length or with non-finite
// values) throw std::runtime_error with the reason. A moved-from Policy may only be assigned
// to or destroyed; anything else throws.
//
// Threads: act() may be called from several threads at once on one Policy; the calls take
// turns on its one workspace (a mutex, uncontended from one thread). For actions computed in
// parallel, give each thread its own copy: copies share nothing. act() with an action buffer
// allocates nothing after the first call. Each act() computes on the calling thread alone:
// edac runs oneDNN's products on one OpenMP thread and gives the application its own OpenMP
// setting back after each call, so the actions equal edac's own evaluation (and `edac act`)
// bit for bit whatever the application's threading.
//
// Building against it: find_package(edac) and link edac::policy (docs/install.md); inside the
// edac build tree, the target edac_policy.
#pragma once
#include <edac/version.h>

#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace edac {

class Policy {
 public:
  static Policy load(const std::string& path);
  Policy(const Policy& other);
  Policy& operator=(const Policy& other);
  Policy(Policy&&) noexcept;
  Policy& operator=(Policy&&) noexcept;
  ~Policy();

  int observation_dim() const;
  int action_dim() const;
  // The file's metadata (env, training steps, evaluation return, ...).
  const std::map<std::string, std::string>& metadata() const;

  // The deterministic action for one observation.
  std::vector<float> act(std::span<const float> observation) const;
  void act(std::span<const float> observation, std::span<float> action) const;

 private:
  struct Impl;
  explicit Policy(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace edac
