// Shared pieces of the tests: small configurations, random batches, finite differences.
#pragma once
#include <gtest/gtest.h>

#include <cmath>
#include <exception>
#include <functional>
#include <string>
#include <vector>

#include "algo/sac_n.h"
#include "core/error.h"
#include "core/rng.h"

namespace edac::testing {

// The message of the edac::Error `action` throws; "" when it succeeds. Any other exception
// type fails the test: every bad input is to be an edac::Error with its reason.
inline std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const Error& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "not an edac::Error: " << e.what();
    return e.what();
  }
  return "";
}

inline algo::SacNConfig small_config(int N = 4, double eta = 0.0, int B = 5) {
  algo::SacNConfig c;
  c.obs_dim = 3;
  c.act_dim = 2;
  c.num_critics = N;
  c.eta = eta;
  c.batch_size = B;
  c.critic_hidden = {7, 6, 5};
  c.actor_hidden = {6, 5, 4};
  c.seed = 1234;
  return c;
}

template <class T>
struct OwnedBatch {
  std::vector<T> obs, act, rew, next, term;
  algo::Batch<T> view() const { return {obs, act, rew, next, term}; }
};

template <class T>
OwnedBatch<T> random_batch(const algo::SacNConfig& c, std::uint64_t seed) {
  Rng rng(seed, "test_batch");
  OwnedBatch<T> b;
  const std::size_t B = c.batch_size;
  auto fill = [&](std::vector<T>& v, std::size_t n, double lo, double hi) {
    v.resize(n);
    for (auto& x : v) x = T(rng.uniform(lo, hi));
  };
  fill(b.obs, B * c.obs_dim, -1, 1);
  fill(b.act, B * c.act_dim, -0.95, 0.95);
  fill(b.rew, B, -1, 1);
  fill(b.next, B * c.obs_dim, -1, 1);
  b.term.assign(B, T(0));
  if (B > 1) b.term[1] = T(1);
  return b;
}

// Scales every parameter up so gradients through the networks are not vanishingly small
// (the official initialisation makes the critics' outputs nearly constant).
template <class Params>
void randomise(Params& params, Rng& rng, double bound) {
  using T = typename Params::value_type;
  for (auto& p : params) p = T(rng.uniform(-bound, bound));
}

struct GradientCheckResult {
  double max_error = 0;  // max over coordinates of |fd − analytic| / max(scale, |fd| + |analytic|)
  std::size_t worst = 0;
  double worst_fd = 0, worst_analytic = 0;
};

// Central differences of `loss` over the coordinates of `params` (every coordinate).
// `scale` floors the denominator: with h = 1e-6 on O(1) losses, double round-off in the
// difference is ~1e-10 absolute, so tiny gradients are compared in absolute terms.
template <class T, class Params>
GradientCheckResult check_gradient(Params& params, const std::vector<T>& analytic, const std::function<double()>& loss,
                                   double h = 1e-6, double scale = 1e-3) {
  GradientCheckResult r;
  for (std::size_t k = 0; k < analytic.size(); ++k) {
    const T saved = params[k];
    params[k] = saved + T(h);
    const double up = loss();
    params[k] = saved - T(h);
    const double down = loss();
    params[k] = saved;
    const double fd = (up - down) / (2 * h);
    const double a = analytic[k];
    const double err = std::abs(fd - a) / std::max(scale, std::abs(fd) + std::abs(a));
    if (err > r.max_error) {
      r.max_error = err;
      r.worst = k;
      r.worst_fd = fd;
      r.worst_analytic = a;
    }
  }
  return r;
}

}  // namespace edac::testing
