// Adam with PyTorch's semantics (torch.optim.Adam, weight_decay = 0, amsgrad off):
//   m ← β1 m + (1 − β1) g;  v ← β2 v + (1 − β2) g²
//   p ← p − (lr / (1 − β1^t)) · m / (√v / √(1 − β2^t) + eps)
// and the Polyak target update φ' ← (1 − τ) φ' + τ φ, fused into the same pass.
#pragma once
#include <cstddef>

#include "core/aligned.h"

namespace edac::nn {

struct AdamConfig {
  double learning_rate = 3e-4;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
};

// Optimiser state of one parameter block.
template <class T>
struct AdamState {
  AlignedVector<T> m, v;
  long long step = 0;
  AdamState() = default;
  explicit AdamState(std::size_t n) : m(n, T(0)), v(n, T(0)) {}
};

// The per-step scalars, computed once per step and shared by every slice of the block.
struct AdamStepScalars {
  double step_size;       // lr / (1 − β1^t)
  double bias2_sqrt;      // √(1 − β2^t)
};
AdamStepScalars adam_step_scalars(const AdamConfig& config, long long step);

// One Adam step on n parameters (a slice of a block whose counter is already advanced).
template <class T>
void adam_update(const AdamConfig& config, const AdamStepScalars& scalars, std::size_t n, T* params,
                 const T* grads, T* m, T* v);

// Adam step, then target ← (1 − tau)·target + tau·params with the new parameters.
template <class T>
void adam_update_with_polyak(const AdamConfig& config, const AdamStepScalars& scalars, std::size_t n, T* params,
                             const T* grads, T* m, T* v, T* target, T tau);

// Starts one step of a block: advances its counter and returns the scalars every slice of the
// block shares (a block stepped in slices on several threads, such as an ensemble's members).
template <class T>
AdamStepScalars begin_adam_step(AdamState<T>& state, const AdamConfig& config) {
  ++state.step;
  return adam_step_scalars(config, state.step);
}

// One whole-block step: the counter, then all n parameters (the idiom of every learner's
// actor and temperature).
template <class T>
void adam_step(AdamState<T>& state, double learning_rate, std::size_t n, T* params, const T* grads) {
  const AdamConfig config{learning_rate};
  adam_update(config, begin_adam_step(state, config), n, params, grads, state.m.data(), state.v.data());
}

// Whether all n values are finite.
template <class T>
bool all_finite(std::size_t n, const T* values);

}  // namespace edac::nn
