// Ensemble reductions: values recomputed independently, weights against finite differences.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "algo/reduction.h"
#include "core/error.h"

namespace edac {
namespace {

using algo::parse_reduction;
using algo::reduce_ensemble;

const std::vector<double> kValues = {0.7, -0.3, 1.9, 0.2, -0.1, 0.45};

double reduce(const std::string& name, const std::vector<double>& q, std::vector<double>* w = nullptr) {
  std::vector<int> scratch(q.size());
  std::vector<double> weights(q.size());
  const double v = reduce_ensemble(parse_reduction(name), int(q.size()), q.data(), 1, weights.data(), scratch.data());
  if (w) *w = weights;
  return v;
}

void expect_weights_match_finite_differences(const std::string& name, std::vector<double> q) {
  std::vector<double> w;
  reduce(name, q, &w);
  for (std::size_t i = 0; i < q.size(); ++i) {
    const double h = 1e-6, saved = q[i];
    q[i] = saved + h;
    const double up = reduce(name, q);
    q[i] = saved - h;
    const double down = reduce(name, q);
    q[i] = saved;
    EXPECT_NEAR((up - down) / (2 * h), w[i], 1e-8) << name << " member " << i;
  }
}

TEST(Reduction, MinIsTheSmallestWithOneHotWeight) {
  std::vector<double> w;
  EXPECT_EQ(reduce("min", kValues, &w), -0.3);
  EXPECT_EQ(w, (std::vector<double>{0, 1, 0, 0, 0, 0}));
}

TEST(Reduction, MeanMinusKStd) {
  const double mean = std::accumulate(kValues.begin(), kValues.end(), 0.0) / kValues.size();
  double ss = 0;
  for (double v : kValues) ss += (v - mean) * (v - mean);
  const double sd = std::sqrt(ss / (kValues.size() - 1));  // unbiased, as torch.std
  EXPECT_NEAR(reduce("mean", kValues), mean, 1e-15);
  EXPECT_NEAR(reduce("mean-4.2", kValues), mean - 4.2 * sd, 1e-14);
  expect_weights_match_finite_differences("mean-4.2", kValues);
  expect_weights_match_finite_differences("mean", kValues);
}

TEST(Reduction, MedianOddAndEven) {
  std::vector<double> sorted = kValues;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_NEAR(reduce("median", kValues), 0.5 * (sorted[2] + sorted[3]), 1e-15);
  std::vector<double> odd(kValues.begin(), kValues.end() - 1);
  std::vector<double> odd_sorted = odd;
  std::sort(odd_sorted.begin(), odd_sorted.end());
  EXPECT_EQ(reduce("median", odd), odd_sorted[2]);
  expect_weights_match_finite_differences("median", kValues);
  expect_weights_match_finite_differences("median", odd);
}

TEST(Reduction, SoftminWeightsDecayWithQAndInterpolatesMinAndMean) {
  const double T = 0.5;
  double z = 0, v = 0;
  for (double q : kValues) z += std::exp(-q / T);
  for (double q : kValues) v += std::exp(-q / T) / z * q;
  EXPECT_NEAR(reduce("softmin-0.5", kValues), v, 1e-14);
  EXPECT_NEAR(reduce("exponential-0.5", kValues), v, 1e-14);
  EXPECT_NEAR(reduce("softmin-0.001", kValues), -0.3, 1e-6);  // T → 0: the minimum
  const double mean = std::accumulate(kValues.begin(), kValues.end(), 0.0) / kValues.size();
  EXPECT_NEAR(reduce("softmin-1e6", kValues), mean, 1e-5);  // T → ∞: the mean
  expect_weights_match_finite_differences("softmin-0.5", kValues);
  expect_weights_match_finite_differences("softmin-3", kValues);
}

TEST(Reduction, SingleMember) {
  for (const char* name : {"min", "mean-2", "median", "softmin-1"}) {
    std::vector<double> w;
    EXPECT_EQ(reduce(name, {0.25}, &w), 0.25) << name;
    EXPECT_EQ(w[0], 1.0) << name;
  }
}

TEST(Reduction, BadNamesAreClearErrors) {
  for (const char* bad : {"minimum", "mean-", "mean-x", "mean--1", "softmin-0", "softmin-abc", "median-3", ""}) {
    try {
      parse_reduction(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("valid forms"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace edac
