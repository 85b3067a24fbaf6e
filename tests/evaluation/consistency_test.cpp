// The consistency statistics on errors drawn with a known sigma (fixed seeds) and on
// hand-computed cases (the chi-square distribution itself: tests/math/chi_square_test.cpp).
#include "ldvcal/evaluation/consistency.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace ldvcal::evaluation {
namespace {

TEST(ChiSquare, MeanNeesIntervalOf20RunsIsTheTextbookBand) {
  // 20 scalar runs: [9.591, 34.170] / 20 (the [0.48, 1.71] used in docs/results.md).
  const Interval i = MeanNeesInterval(20, 1);
  EXPECT_NEAR(i.lower, 9.591 / 20, 1e-4);
  EXPECT_NEAR(i.upper, 34.170 / 20, 1e-4);
  // 50 runs of a 2-D NEES: chi2(100)/50.
  const Interval j = MeanNeesInterval(50, 2);
  EXPECT_NEAR(j.lower, 74.222 / 50, 1e-4);
  EXPECT_NEAR(j.upper, 129.561 / 50, 1e-4);
  // Large N: the band narrows like 1 +- 1.96 sqrt(2/N).
  const Interval k = MeanNeesInterval(10000, 1);
  EXPECT_NEAR(k.upper - 1.0, 1.96 * std::sqrt(2.0 / 10000), 2e-3);
}

TEST(ErrorStatistics, HandComputedCase) {
  // errors 1, -1, 3 with sigmas 1, 2, 1.
  const ErrorStatistics s = ComputeErrorStatistics({1.0, -1.0, 3.0}, {1.0, 2.0, 1.0});
  EXPECT_EQ(s.runs, 3);
  EXPECT_DOUBLE_EQ(s.mean_error, 1.0);
  EXPECT_DOUBLE_EQ(s.rms_error, std::sqrt(11.0 / 3.0));
  EXPECT_DOUBLE_EQ(s.spread, 2.0);  // deviations 0, -2, 2: sqrt(8 / 2)
  EXPECT_DOUBLE_EQ(s.mean_sigma, 4.0 / 3.0);
  EXPECT_DOUBLE_EQ(s.rms_sigma, std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(s.sigma_ratio, std::sqrt(2.0) / 2.0);
  EXPECT_DOUBLE_EQ(s.within_1sigma, 2.0 / 3.0);  // |1| <= 1 and |-1| <= 2; 3 > 2
  EXPECT_DOUBLE_EQ(s.within_2sigma, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(s.nees, (1.0 + 0.25 + 9.0) / 3.0);
  // Unusable entries are skipped, not counted.
  const ErrorStatistics t = ComputeErrorStatistics({1.0, NAN, 2.0}, {1.0, 1.0, 0.0});
  EXPECT_EQ(t.runs, 1);
  EXPECT_TRUE(std::isnan(t.spread));
  EXPECT_TRUE(std::isnan(ComputeErrorStatistics({}, {}).rms_error));
}

// Errors drawn N(0, sigma) with a correct reported sigma: every statistic lands where it should;
// with sigma reported twice too small the NEES leaves its band and the ratio its interval.
TEST(ErrorStatistics, ConsistentAndOverconfidentGaussianErrors) {
  std::mt19937_64 rng(2026);
  std::normal_distribution<double> n01;
  constexpr int kRuns = 2000;
  std::vector<double> errors, sigmas, small_sigmas;
  for (int i = 0; i < kRuns; ++i) {
    const double sigma = 0.5 + 0.001 * i;  // varying sigma, as across runs of a real method
    errors.push_back(sigma * n01(rng));
    sigmas.push_back(sigma);
    small_sigmas.push_back(0.5 * sigma);
  }
  const ErrorStatistics good = ComputeErrorStatistics(errors, sigmas);
  EXPECT_TRUE(good.NeesConsistent()) << good.nees;
  EXPECT_NEAR(good.within_1sigma, 0.6827, 3 * std::sqrt(0.68 * 0.32 / kRuns));
  EXPECT_NEAR(good.within_2sigma, 0.9545, 3 * std::sqrt(0.95 * 0.05 / kRuns));
  EXPECT_GT(good.sigma_ratio, good.sigma_ratio_95.lower);
  EXPECT_LT(good.sigma_ratio, good.sigma_ratio_95.upper);
  const ErrorStatistics bad = ComputeErrorStatistics(errors, small_sigmas);
  EXPECT_FALSE(bad.NeesConsistent());
  EXPECT_NEAR(bad.nees, 4.0 * good.nees, 1e-9);
  EXPECT_LT(bad.sigma_ratio, bad.sigma_ratio_95.lower);
}

TEST(NeesStatistics, MultiDimensionalMeanAndBand) {
  const NeesStatistics s = ComputeNeesStatistics({1.0, 3.0, NAN, 2.0}, 2);
  EXPECT_EQ(s.runs, 3);
  EXPECT_DOUBLE_EQ(s.mean, 2.0);
  EXPECT_TRUE(s.Consistent());
  const Interval i = MeanNeesInterval(3, 2);
  EXPECT_DOUBLE_EQ(s.bounds_95.lower, i.lower);
  EXPECT_DOUBLE_EQ(s.bounds_95.upper, i.upper);
}

}  // namespace
}  // namespace ldvcal::evaluation
