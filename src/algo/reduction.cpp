#include "algo/reduction.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.h"
#include "core/number_text.h"

namespace edac::algo {
namespace {

const char* kValidForms = "min, mean, mean-K (mean − K·std, K ≥ 0), median, softmin-T or exponential-T (T > 0)";

double parse_parameter(const std::string& name, const std::string& text) {
  double value = 0;
  if (!read_finite_number(text, value))
    throw Error("reduction '" + name + "': '" + text + "' is not a number; valid forms: " + kValidForms);
  return value;
}

}  // namespace

Reduction parse_reduction(const std::string& name) {
  Reduction r;
  r.name = name;
  if (name == "min") return r;
  if (name == "median") {
    r.kind = Reduction::Kind::median;
    return r;
  }
  if (name == "mean") {
    r.kind = Reduction::Kind::mean_minus_std;
    return r;
  }
  auto starts = [&](const std::string& prefix) { return name.rfind(prefix, 0) == 0; };
  if (starts("mean-")) {
    r.kind = Reduction::Kind::mean_minus_std;
    r.parameter = parse_parameter(name, name.substr(5));
    if (r.parameter < 0) throw Error("reduction '" + name + "': K must be ≥ 0; valid forms: " + kValidForms);
    return r;
  }
  for (const char* prefix : {"softmin-", "exponential-"}) {
    if (starts(prefix)) {
      r.kind = Reduction::Kind::softmin;
      r.parameter = parse_parameter(name, name.substr(std::string(prefix).size()));
      if (r.parameter <= 0)
        throw Error("reduction '" + name + "': the temperature T must be > 0; valid forms: " + kValidForms);
      return r;
    }
  }
  throw Error("unknown reduction '" + name + "'; valid forms: " + kValidForms);
}

template <class T>
T reduce_ensemble(const Reduction& reduction, int N, const T* q, long stride, T* weights, int* scratch) {
  auto at = [&](int i) { return q[static_cast<long>(i) * stride]; };
  if (weights) std::fill(weights, weights + N, T(0));
  switch (reduction.kind) {
    case Reduction::Kind::min: {
      int best = 0;
      for (int i = 1; i < N; ++i)
        if (at(i) < at(best)) best = i;
      if (weights) weights[best] = T(1);
      return at(best);
    }
    case Reduction::Kind::mean_minus_std: {
      T mean = 0;
      for (int i = 0; i < N; ++i) mean += at(i);
      mean /= T(N);
      const T k = T(reduction.parameter);
      if (N == 1 || k == T(0)) {
        if (weights) std::fill(weights, weights + N, T(1) / T(N));
        return mean;
      }
      T ss = 0;
      for (int i = 0; i < N; ++i) ss += (at(i) - mean) * (at(i) - mean);
      const T sd = std::sqrt(ss / T(N - 1));
      if (weights) {
        // ∂sd/∂q_i = (q_i − mean) / ((N − 1) sd); at sd = 0 take the subgradient 0.
        for (int i = 0; i < N; ++i) {
          const T dsd = sd > T(0) ? (at(i) - mean) / (T(N - 1) * sd) : T(0);
          weights[i] = T(1) / T(N) - k * dsd;
        }
      }
      return mean - k * sd;
    }
    case Reduction::Kind::median: {
      std::iota(scratch, scratch + N, 0);
      // Stable order by value, ties by index, so the chosen members are deterministic.
      std::sort(scratch, scratch + N, [&](int a, int b) { return at(a) < at(b) || (at(a) == at(b) && a < b); });
      if (N % 2 == 1) {
        const int m = scratch[N / 2];
        if (weights) weights[m] = T(1);
        return at(m);
      }
      const int lo = scratch[N / 2 - 1], hi = scratch[N / 2];
      if (weights) {
        weights[lo] += T(0.5);
        weights[hi] += T(0.5);
      }
      return T(0.5) * (at(lo) + at(hi));
    }
    case Reduction::Kind::softmin: {
      const T temperature = T(reduction.parameter);
      T lowest = at(0);
      for (int i = 1; i < N; ++i) lowest = std::min(lowest, at(i));
      T z = 0, value = 0;
      for (int i = 0; i < N; ++i) {
        const T w = std::exp(-(at(i) - lowest) / temperature);  // shifted for range safety
        z += w;
        value += w * at(i);
      }
      value /= z;
      if (weights) {
        // v = Σ w_i q_i with w = softmax(−q/T): ∂v/∂q_j = w_j (1 − (q_j − v)/T).
        for (int i = 0; i < N; ++i) {
          const T w = std::exp(-(at(i) - lowest) / temperature) / z;
          weights[i] = w * (T(1) - (at(i) - value) / temperature);
        }
      }
      return value;
    }
  }
  return at(0);
}

template float reduce_ensemble<float>(const Reduction&, int, const float*, long, float*, int*);
template double reduce_ensemble<double>(const Reduction&, int, const double*, long, double*, int*);

}  // namespace edac::algo
