// The Q statistics every learner logs (q_mean, q_std, q_min), defined once: at each batch row
// the mean, the *sample* standard deviation (divisor N − 1, as torch.std; 0 for N = 1) and the
// minimum across the N critics, each then averaged over the batch.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstddef>

namespace edac::algo {

struct EnsembleQStats {
  double mean = 0, std = 0, min = 0;
};

// Critic i's value at row b is q[i * member_stride + b].
template <class T>
EnsembleQStats ensemble_q_stats(const T* q, int members, std::size_t member_stride, int rows) {
  EnsembleQStats s;
  for (int b = 0; b < rows; ++b) {
    double mean = 0, lowest = q[b];
    for (int i = 0; i < members; ++i) {
      const double v = q[static_cast<std::size_t>(i) * member_stride + b];
      mean += v;
      lowest = std::min(lowest, v);
    }
    mean /= members;
    double ss = 0;
    for (int i = 0; i < members; ++i) {
      const double d = q[static_cast<std::size_t>(i) * member_stride + b] - mean;
      ss += d * d;
    }
    s.mean += mean;
    s.std += members > 1 ? std::sqrt(ss / (members - 1)) : 0.0;
    s.min += lowest;
  }
  s.mean /= rows;
  s.std /= rows;
  s.min /= rows;
  return s;
}

}  // namespace edac::algo
