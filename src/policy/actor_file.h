// A trained actor as a safetensors file, readable without edac. Layout (y = x · W + b):
//   actor.hidden.{l}.weight  [in, out]   actor.hidden.{l}.bias  [out]     (ReLU after each)
//   actor.mean.weight        [h, A]      actor.mean.bias        [A]
//   actor.log_std.weight     [h, A]      actor.log_std.bias     [A]       (clamped to [−5, 2])
//   action = max_action · tanh(mean)  (deterministic); metadata: format, obs_dim, act_dim,
//   hidden, max_action, and whatever the caller adds (env, steps, evaluation return, command).
#pragma once
#include <map>
#include <string>

#include "nn/actor.h"
#include "io/safetensors.h"

namespace edac::policy {

io::TensorFile actor_tensors(const nn::TanhGaussianActor<float>& actor, std::map<std::string, std::string> metadata = {});
void save_actor(const std::string& path, const nn::TanhGaussianActor<float>& actor,
                std::map<std::string, std::string> metadata = {});

// Rebuilds the actor from its tensors; throws edac::Error naming the file and the tensor for
// a missing tensor or a shape that does not match the metadata.
nn::TanhGaussianActor<float> actor_from_tensors(const io::TensorFile& file, const std::string& path);
nn::TanhGaussianActor<float> load_actor(const std::string& path, std::map<std::string, std::string>* metadata = nullptr);

}  // namespace edac::policy
