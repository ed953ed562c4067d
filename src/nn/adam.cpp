#include "nn/adam.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace edac::nn {

AdamStepScalars adam_step_scalars(const AdamConfig& config, long long step) {
  const double bias1 = 1.0 - std::pow(config.beta1, static_cast<double>(step));
  const double bias2 = 1.0 - std::pow(config.beta2, static_cast<double>(step));
  return {config.learning_rate / bias1, std::sqrt(bias2)};
}

namespace {

template <class T>
struct AdamCoefficients {
  T beta1, one_minus_beta1, beta2, one_minus_beta2, bias2_sqrt, eps, step_size;
  AdamCoefficients(const AdamConfig& c, const AdamStepScalars& s)
      : beta1(T(c.beta1)),
        one_minus_beta1(T(1.0 - c.beta1)),
        beta2(T(c.beta2)),
        one_minus_beta2(T(1.0 - c.beta2)),
        bias2_sqrt(T(s.bias2_sqrt)),
        eps(T(c.eps)),
        step_size(T(s.step_size)) {}
  T step(T& p, T g, T& m, T& v) const {
    m = beta1 * m + one_minus_beta1 * g;
    v = beta2 * v + one_minus_beta2 * g * g;
    const T denom = std::sqrt(v) / bias2_sqrt + eps;
    p += -step_size * (m / denom);
    return p;
  }
};

}  // namespace

template <class T>
void adam_update(const AdamConfig& config, const AdamStepScalars& scalars, std::size_t n, T* params,
                 const T* grads, T* m, T* v) {
  const AdamCoefficients<T> c(config, scalars);
  for (std::size_t i = 0; i < n; ++i) c.step(params[i], grads[i], m[i], v[i]);
}

template <class T>
void adam_update_with_polyak(const AdamConfig& config, const AdamStepScalars& scalars, std::size_t n, T* params,
                             const T* grads, T* m, T* v, T* target, T tau) {
  const AdamCoefficients<T> c(config, scalars);
  const T keep = T(1) - tau;
  for (std::size_t i = 0; i < n; ++i) target[i] = keep * target[i] + tau * c.step(params[i], grads[i], m[i], v[i]);
}

template <class T>
bool all_finite(std::size_t n, const T* values) {
  // A value is NaN or ±inf exactly when its exponent bits are all ones; an OR over integer
  // tests vectorises (a floating-point sum would not, without reassociation).
  using Bits = std::conditional_t<sizeof(T) == 4, std::uint32_t, std::uint64_t>;
  constexpr Bits exponent = sizeof(T) == 4 ? Bits(0x7f800000u) : Bits(0x7ff0000000000000ull);
  Bits bad = 0;
  for (std::size_t i = 0; i < n; ++i) {
    Bits bits;
    std::memcpy(&bits, values + i, sizeof(T));
    bad |= Bits((bits & exponent) == exponent);
  }
  return bad == 0;
}

template void adam_update<float>(const AdamConfig&, const AdamStepScalars&, std::size_t, float*, const float*,
                                 float*, float*);
template void adam_update<double>(const AdamConfig&, const AdamStepScalars&, std::size_t, double*, const double*,
                                  double*, double*);
template void adam_update_with_polyak<float>(const AdamConfig&, const AdamStepScalars&, std::size_t, float*,
                                             const float*, float*, float*, float*, float);
template void adam_update_with_polyak<double>(const AdamConfig&, const AdamStepScalars&, std::size_t, double*,
                                              const double*, double*, double*, double*, double);
template bool all_finite<float>(std::size_t, const float*);
template bool all_finite<double>(std::size_t, const double*);

}  // namespace edac::nn
