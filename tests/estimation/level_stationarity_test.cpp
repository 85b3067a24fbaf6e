// The KPSS test of level stationarity (level_stationarity.h): its size on white and on
// short-memory noise, its power against a random walk and a slow Gauss-Markov process, the
// statistic's null mean, the critical values.
#include "ldvcal/estimation/level_stationarity.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace ldvcal {
namespace {

constexpr int kSamples = 1000;
constexpr int kSeeds = 300;

// An AR(1) series x_t = phi x_{t-1} + w_t (phi = 0: white), unit innovations, plus `walk` times a
// unit random walk.
std::vector<double> Series(std::mt19937_64* rng, double phi, double walk) {
  std::normal_distribution<double> normal;
  std::vector<double> y(kSamples);
  double x = 0.0, rw = 0.0;
  for (double& v : y) {
    x = phi * x + normal(*rng);
    rw += normal(*rng);
    v = x + walk * rw;
  }
  return y;
}

double RejectionRate(double phi, double walk, double level, double* mean_statistic = nullptr) {
  std::mt19937_64 rng(20261221);
  int rejected = 0;
  double sum = 0.0;
  for (int s = 0; s < kSeeds; ++s) {
    const LevelStationarity t = TestLevelStationarity(Series(&rng, phi, walk));
    rejected += t.statistic > KpssCriticalValue(level);
    sum += t.statistic;
  }
  if (mean_statistic != nullptr) *mean_statistic = sum / kSeeds;
  return static_cast<double>(rejected) / kSeeds;
}

// Under the null the rejection rate is the level (300 series: binomial sigma 1.3 % at 5 %), and
// eta's mean is that of the integral of a squared Brownian bridge, 1/6 (its sigma over 300
// series ~0.006; the Bartlett bandwidth biases it low by a few per cent at n = 1000).
TEST(LevelStationarity, SizeOnWhiteNoiseIsTheLevel) {
  double mean = 0.0;
  const double rate = RejectionRate(0.0, 0.0, 0.05, &mean);
  EXPECT_GT(rate, 0.02);
  EXPECT_LT(rate, 0.08);
  EXPECT_NEAR(mean, 1.0 / 6.0, 0.02);
}

// Short-range correlation (phi = 0.5: correlation time 1.4 samples) is what the long-run
// variance absorbs: the size stays near the level (KPSS 1992 Table 3 reports 4-8 % at l12).
TEST(LevelStationarity, SizeOnShortMemoryNoiseStaysNearTheLevel) {
  const double rate = RejectionRate(0.5, 0.0, 0.05);
  EXPECT_LT(rate, 0.10);
}

// A random walk of 1/15 of the noise per sample (over 1000 samples it wanders by ~2 sigma of the
// noise) is found nearly always; one of 1/30 mostly, the more often at the looser level. (The
// long-run variance takes in part of the walk: the price of the robustness above.)
TEST(LevelStationarity, FindsARandomWalk) {
  EXPECT_GT(RejectionRate(0.0, 1.0 / 15.0, 0.05), 0.9);   // measured 0.94
  EXPECT_GT(RejectionRate(0.0, 1.0 / 30.0, 0.05), 0.8);   // 0.87
  EXPECT_GT(RejectionRate(0.0, 1.0 / 30.0, 0.10), RejectionRate(0.0, 1.0 / 30.0, 0.01));  // 0.93, 0.74
}

// A first-order Gauss-Markov process of the noise's sigma with a correlation time of half the
// series (a bias instability over a drive shorter than its tau) is found as a random walk is.
TEST(LevelStationarity, FindsASlowGaussMarkovProcess) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal;
  int found = 0;
  const double phi = std::exp(-1.0 / (0.5 * kSamples));
  for (int s = 0; s < 50; ++s) {
    std::vector<double> y(kSamples);
    double g = normal(rng);  // stationary start, unit sigma
    for (double& v : y) {
      g = phi * g + std::sqrt(1.0 - phi * phi) * normal(rng);
      v = normal(rng) + g;
    }
    found += TestLevelStationarity(y).statistic > KpssCriticalValue(0.05);
  }
  EXPECT_GE(found, 35);  // measured 40 of 50, against ~5 % of white series
}

TEST(LevelStationarity, CriticalValuesAndEdgeCases) {
  EXPECT_DOUBLE_EQ(KpssCriticalValue(0.05), 0.463);
  EXPECT_DOUBLE_EQ(KpssCriticalValue(0.01), 0.739);
  EXPECT_DOUBLE_EQ(KpssCriticalValue(0.5), 0.347);  // clamped to 10 %
  const double third = KpssCriticalValue(0.05 / 3.0);
  EXPECT_GT(third, 0.574);
  EXPECT_LT(third, 0.739);
  EXPECT_EQ(KpssBandwidth(100), 12);
  EXPECT_EQ(KpssBandwidth(2434), 26);
  EXPECT_EQ(TestLevelStationarity(std::vector<double>(50, 3.0)).statistic, 0.0);
  EXPECT_EQ(TestLevelStationarity({1.0, 2.0}).statistic, 0.0);
  // Scale-free: the statistic of a * y + b is that of y.
  std::mt19937_64 rng(3);
  const std::vector<double> y = Series(&rng, 0.3, 0.05);
  std::vector<double> z(y.size());
  for (size_t i = 0; i < y.size(); ++i) z[i] = 7.0 * y[i] - 2.0;
  EXPECT_NEAR(TestLevelStationarity(z).statistic, TestLevelStationarity(y).statistic, 1e-9);
}

}  // namespace
}  // namespace ldvcal
