// The residual whiteness test (residual_whiteness.h): white Gaussian noise is white, an AR(1)
// series has autocorrelation phi^lag and effective sample size n (1 - phi) / (1 + phi), gaps
// give pairs from the present samples only, and short or bad input has its defined result.
#include "ldvcal/estimation/residual_whiteness.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "ldvcal/core/error.h"

namespace ldvcal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kFixes = 50000;  // a 14 h drive of 1 Hz DGPS fixes, the size the test must serve

// Unit-variance AR(1), x_k = phi x_{k-1} + sqrt(1 - phi^2) e_k, stationary from the start.
std::vector<double> Ar1(double phi, int n, unsigned seed) {
  std::mt19937_64 engine(seed);
  std::normal_distribution<double> normal;
  std::vector<double> x(static_cast<std::size_t>(n));
  x[0] = normal(engine);
  for (int k = 1; k < n; ++k) x[k] = phi * x[k - 1] + std::sqrt(1.0 - phi * phi) * normal(engine);
  return x;
}

std::vector<double> RegularTimes(int n, double dt_s, double t0_s = 100.0) {
  std::vector<double> t(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) t[k] = t0_s + dt_s * k;
  return t;
}

// Bartlett's large-sample standard error of the lag-m autocorrelation of an AR(1) series
// (Box & Jenkins 1976, eq. 2.1.13 with rho_k = phi^|k|).
double Ar1RhoStandardError(double phi, int m, int n) {
  const double p2 = phi * phi;
  const double p2m = std::pow(p2, m);
  return std::sqrt(((1.0 + p2) * (1.0 - p2m) / (1.0 - p2) - 2.0 * m * p2m) / n);
}

TEST(ResidualWhiteness, WhiteNoiseIsWhite) {
  const std::vector<double> e = Ar1(0.0, kFixes, 1);
  const ResidualWhiteness w = TestWhiteness("gnss_east", RegularTimes(kFixes, 1.0), e);
  EXPECT_EQ(w.series, "gnss_east");
  EXPECT_EQ(w.count, kFixes);
  EXPECT_DOUBLE_EQ(w.sample_interval_s, 1.0);
  EXPECT_THAT(w.lags_s, ::testing::ElementsAre(1.0, 10.0, 30.0, 60.0));
  ASSERT_EQ(w.autocorrelation.size(), 4u);
  // Each estimate has standard error 1/sqrt(n) = 0.0045; 4 of them.
  for (double rho : w.autocorrelation) EXPECT_LT(std::abs(rho), 4.0 / std::sqrt(kFixes));
  // tau - 1 = 2 sum of the rho up to the truncation (at most ~10 lags for white noise), standard
  // error 2 sqrt(10 / n) = 0.028; 4 of them: tau < 1.11, optimism = sqrt(tau) < 1.06. (Over 200
  // seeds: optimism 1.006 +- 0.009, at most 1.046.)
  EXPECT_GE(w.sigma_optimism_factor, 1.0);
  EXPECT_LT(w.sigma_optimism_factor, 1.06);
  EXPECT_GT(w.effective_sample_size, kFixes / 1.11);
  EXPECT_LE(w.effective_sample_size, kFixes);
  EXPECT_TRUE(w.white);
}

TEST(ResidualWhiteness, Ar1HasAutocorrelationPhiToTheLagAndTheKnownEffectiveSampleSize) {
  for (const double phi : {0.5, 0.9}) {
    SCOPED_TRACE(phi);
    const ResidualWhiteness w = TestWhiteness("ar1", RegularTimes(kFixes, 1.0), Ar1(phi, kFixes, 7));
    ASSERT_EQ(w.autocorrelation.size(), 4u);
    for (std::size_t i = 0; i < w.lags_s.size(); ++i) {
      const int m = static_cast<int>(w.lags_s[i]);
      EXPECT_NEAR(w.autocorrelation[i], std::pow(phi, m), 4.0 * Ar1RhoStandardError(phi, m, kFixes)) << "lag " << m;
    }
    // n_eff = n (1 - phi) / (1 + phi): 16 667 and 2632. Over 200 seeds the estimate's relative
    // standard deviation is 3.1 % (phi 0.5) and 6.5 % (phi 0.9), its mean 1.2 % and 1.6 % low
    // (the truncated sum of noisy rho); allowed: 4 standard deviations. The optimism factor
    // sqrt(n / n_eff) varies by half as much.
    const double expected = kFixes * (1.0 - phi) / (1.0 + phi);
    const double relative_sd = phi < 0.7 ? 0.031 : 0.065;
    EXPECT_NEAR(w.effective_sample_size / expected, 1.0, 4.0 * relative_sd);
    const double optimism = std::sqrt((1.0 + phi) / (1.0 - phi));  // 1.73 and 4.36
    EXPECT_NEAR(w.sigma_optimism_factor / optimism, 1.0, 2.0 * relative_sd);
    EXPECT_FALSE(w.white) << "optimism " << w.sigma_optimism_factor << " above the 1.2 threshold";
  }
}

TEST(ResidualWhiteness, GapsGivePairsFromThePresentSamplesOnly) {
  // AR(1) at 1 Hz with 20 % of the fixes missing at random and 30 outages of 100 s: the
  // autocorrelation must stay phi^lag (dividing by n instead of by the pairs present would make
  // it 0.8 phi at lag 1), and the missing fixes must not count.
  const double phi = 0.9;
  const std::vector<double> all_values = Ar1(phi, kFixes, 3);
  const std::vector<double> all_times = RegularTimes(kFixes, 1.0);
  std::mt19937_64 engine(4);
  std::bernoulli_distribution drop(0.2);
  std::vector<double> times, values, values_with_nan;
  for (int k = 0; k < kFixes; ++k) {
    const bool outage = (k % 1600) >= 1500;
    const bool missing = outage || drop(engine);
    if (!missing) {
      times.push_back(all_times[k]);
      values.push_back(all_values[k]);
    }
    values_with_nan.push_back(missing ? kNaN : all_values[k]);
  }
  const ResidualWhiteness w = TestWhiteness("gappy", times, values);
  EXPECT_EQ(w.count, static_cast<int>(times.size()));
  EXPECT_DOUBLE_EQ(w.sample_interval_s, 1.0);
  for (std::size_t i = 0; i < w.lags_s.size(); ++i) {
    const int m = static_cast<int>(w.lags_s[i]);
    // About 0.64 of the pairs remain: standard errors larger by 1/sqrt(0.64).
    EXPECT_NEAR(w.autocorrelation[i], std::pow(phi, m), 5.0 * Ar1RhoStandardError(phi, m, kFixes)) << "lag " << m;
  }
  // n_eff of the present samples: about count (1 - phi) / (1 + phi) (missing samples of a
  // correlated series cost less than their share, so a little more; 20 % allowed).
  EXPECT_NEAR(w.effective_sample_size / (w.count * (1.0 - phi) / (1.0 + phi)), 1.0, 0.2);

  // A non-finite value is a missing sample: the same result as leaving the sample out.
  const ResidualWhiteness with_nan = TestWhiteness("gappy", all_times, values_with_nan);
  EXPECT_EQ(with_nan.count, w.count);
  for (std::size_t i = 0; i < w.lags_s.size(); ++i) {
    EXPECT_NEAR(with_nan.autocorrelation[i], w.autocorrelation[i], 1e-12);
  }
  EXPECT_NEAR(with_nan.effective_sample_size, w.effective_sample_size, 1e-9 * w.effective_sample_size);
}

TEST(ResidualWhiteness, NoPairsAcrossLongGaps) {
  // Bursts of 20 fixes at 1 Hz, 1000 s apart (a grid far longer than the samples: the sparse
  // walk). Lag 1 and 10 against the direct sum over the pairs; lag 30 and 60 have no pair.
  std::vector<double> times, values;
  const std::vector<double> noise = Ar1(0.6, 20000, 5);
  for (int burst = 0; burst < 1000; ++burst) {
    for (int k = 0; k < 20; ++k) {
      times.push_back(1020.0 * burst + k);
      values.push_back(noise[static_cast<std::size_t>(20 * burst + k)]);
    }
  }
  const ResidualWhiteness w = TestWhiteness("bursts", times, values);
  ASSERT_EQ(w.count, 20000);
  EXPECT_DOUBLE_EQ(w.sample_interval_s, 1.0);
  double mean = 0.0;
  for (double v : values) mean += v / values.size();
  double lag0 = 0.0;
  for (double v : values) lag0 += (v - mean) * (v - mean) / values.size();
  for (int i : {0, 1}) {
    const int m = static_cast<int>(w.lags_s[i]);
    double sum = 0.0;
    int pairs = 0;
    for (std::size_t j = 0; j + m < values.size(); ++j) {
      if (times[j + m] - times[j] == m) {
        sum += (values[j] - mean) * (values[j + m] - mean);
        ++pairs;
      }
    }
    // Equal up to the taper 1 - m / (grid length) (the grid is > 600 000 bins long).
    EXPECT_NEAR(w.autocorrelation[i], sum / pairs / lag0, 2e-5) << "lag " << m;
    EXPECT_NEAR(w.autocorrelation[i], std::pow(0.6, m), 4.0 * Ar1RhoStandardError(0.6, m, 20000 * (20 - m) / 20));
  }
  EXPECT_TRUE(std::isnan(w.autocorrelation[2]));
  EXPECT_TRUE(std::isnan(w.autocorrelation[3]));
  EXPECT_NEAR(w.sigma_optimism_factor, 2.0, 0.1);  // sqrt((1 + 0.6) / (1 - 0.6))
}

TEST(ResidualWhiteness, JitteredTimesAreBinnedOnTheMedianSpacing) {
  std::vector<double> times = RegularTimes(kFixes, 0.2);
  std::mt19937_64 engine(9);
  std::uniform_real_distribution<double> jitter(-0.02, 0.02);
  for (double& t : times) t += jitter(engine);
  const ResidualWhiteness w = TestWhiteness("ldv_beam1", times, Ar1(0.0, kFixes, 10));
  EXPECT_EQ(w.count, kFixes);
  EXPECT_NEAR(w.sample_interval_s, 0.2, 1e-3);
  // The lags are whole numbers of sample intervals: 5, 50, 150, 300.
  ASSERT_EQ(w.lags_s.size(), 4u);
  EXPECT_NEAR(w.lags_s[0], 1.0, 1e-2);
  EXPECT_NEAR(w.lags_s[3], 60.0, 0.5);
  EXPECT_TRUE(w.white);
}

TEST(ResidualWhiteness, ShortOrConstantSeriesCountAsWhite) {
  for (int n : {0, 1, 2, kMinWhitenessSamples - 1}) {
    SCOPED_TRACE(n);
    const std::vector<double> values = n > 0 ? Ar1(0.9, n, 2) : std::vector<double>{};
    const ResidualWhiteness w = TestWhiteness("short", RegularTimes(n, 1.0), values);
    EXPECT_EQ(w.count, n);
    EXPECT_EQ(w.effective_sample_size, n);
    EXPECT_EQ(w.sigma_optimism_factor, 1.0);
    EXPECT_TRUE(w.white);
    ASSERT_EQ(w.autocorrelation.size(), 4u);
    for (double rho : w.autocorrelation) EXPECT_TRUE(std::isnan(rho));
  }
  const ResidualWhiteness constant = TestWhiteness("constant", RegularTimes(100, 1.0), std::vector<double>(100, 0.5));
  EXPECT_EQ(constant.count, 100);
  EXPECT_EQ(constant.sigma_optimism_factor, 1.0);
  EXPECT_TRUE(constant.white);
  // Enough samples, but lags beyond the series: NaN there, the rest estimated.
  const ResidualWhiteness brief = TestWhiteness("brief", RegularTimes(20, 1.0), Ar1(0.0, 20, 3));
  EXPECT_FALSE(std::isnan(brief.autocorrelation[0]));
  EXPECT_FALSE(std::isnan(brief.autocorrelation[1]));
  EXPECT_TRUE(std::isnan(brief.autocorrelation[2]));
  EXPECT_TRUE(std::isnan(brief.autocorrelation[3]));
}

TEST(ResidualWhiteness, BadInputIsAnInputError) {
  const std::vector<double> t = RegularTimes(20, 1.0);
  const std::vector<double> v = Ar1(0.0, 20, 1);
  EXPECT_THROW(TestWhiteness("x", t, std::vector<double>(19, 0.0)), InputError);
  std::vector<double> repeated = t;
  repeated[5] = repeated[4];
  EXPECT_THROW(TestWhiteness("x", repeated, v), InputError);
  std::vector<double> nan_time = t;
  nan_time[3] = kNaN;
  EXPECT_THROW(TestWhiteness("x", nan_time, v), InputError);
  try {
    WhitenessOptions options;
    options.lags_s = {1.0, -10.0};
    TestWhiteness("gnss_up", t, v, options);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "TestWhiteness(gnss_up): lags_s must be finite and > 0");
  }
}

TEST(ResidualWhiteness, OptionsAreChecked) {
  std::string why;
  EXPECT_TRUE(WhitenessOptions{}.IsValid(&why)) << why;
  WhitenessOptions options;
  options.max_lag_s = 0.0;
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_EQ(why, "max_lag_s must be finite and > 0");
  options = {};
  options.optimism_threshold = 0.9;
  EXPECT_FALSE(options.IsValid(nullptr));
  // A sum over nothing (max_lag_s below one interval) is white by assumption.
  options = {};
  options.max_lag_s = 0.5;
  const ResidualWhiteness w = TestWhiteness("x", RegularTimes(1000, 1.0), Ar1(0.9, 1000, 1), options);
  EXPECT_EQ(w.sigma_optimism_factor, 1.0);
  EXPECT_NEAR(w.autocorrelation[0], 0.9, 0.05);
}

}  // namespace
}  // namespace ldvcal
