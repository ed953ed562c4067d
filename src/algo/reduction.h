// Pessimistic reductions of an ensemble's Q-values to one value per sample, used for the
// TD target and the actor loss alike, selected by name:
//   min            the minimum over all members (SAC-N / EDAC default)
//   mean           the mean
//   mean-K         mean − K · std (unbiased std, N − 1), e.g. mean-4.2
//   median         the median (mean of the two middle values when N is even)
//   softmin-T      Σ_i w_i Q_i with w = softmax(−Q / T): weights decay exponentially as the
//                  Q-value grows; T → 0 approaches min, T → ∞ the mean. Alias: exponential-T.
// Each returns the value and, on request, ∂value/∂Q_i for every member.
#pragma once
#include <string>
#include <vector>

namespace edac::algo {

struct Reduction {
  enum class Kind { min, mean_minus_std, median, softmin };
  Kind kind = Kind::min;
  double parameter = 0.0;  // K for mean-K, T for softmin-T
  std::string name = "min";
};

// Parses a reduction name; throws edac::Error listing the valid forms.
Reduction parse_reduction(const std::string& name);

// Reduces the N values q[i * stride] (i < N). If weights is not null it receives
// ∂value/∂q_i (length N). `scratch` must hold N ints (used by median).
template <class T>
T reduce_ensemble(const Reduction& reduction, int N, const T* q, long stride, T* weights, int* scratch);

}  // namespace edac::algo
