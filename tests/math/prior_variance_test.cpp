#include "ldvcal/math/prior_variance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace ldvcal {
namespace {

TEST(PriorSigma, OneParameterHasTheClosedFormOfTypeTwoMaximumLikelihood) {
  // One parameter seen with information lambda at the data-only value z: s_L ~ N(0, sigma^2 +
  // 1/lambda), so sigma^2 = z^2 - 1/lambda where that is positive.
  const double lambda = 4.0, loose = 100.0;
  for (const double z : {2.0, 0.8, 0.3}) {
    const double p = 1.0 / (lambda + 1.0 / (loose * loose));
    const Eigen::VectorXd m = Eigen::VectorXd::Constant(1, p * lambda * z);
    const PriorSigmaFit fit = FitPriorSigma(m, Eigen::MatrixXd::Constant(1, 1, p), loose);
    const double expected2 = z * z - 1.0 / lambda;
    if (expected2 > 0.0) {
      EXPECT_NEAR(fit.sigma, std::sqrt(expected2), 1e-6 * std::sqrt(expected2)) << z;
      EXPECT_FALSE(fit.at_zero);
      // The curvature of f(sigma) at the optimum, analytically: with a = 1 + lambda sigma^2 = lambda z^2,
      // f = (log a + lambda z^2 / a) / 2, df/dsigma = lambda sigma (a - lambda z^2) / a^2, so
      // d2f/dsigma2 = 2 lambda^2 sigma^2 / a^2 there.
      const double a = lambda * z * z, s = std::sqrt(expected2);
      const double expected_sigma_sigma = a / (std::sqrt(2.0) * lambda * s);
      EXPECT_NEAR(fit.sigma_sigma, expected_sigma_sigma, 1e-4 * expected_sigma_sigma) << z;
    } else {
      EXPECT_TRUE(fit.at_zero) << z;
      EXPECT_EQ(fit.sigma, 0.0);
    }
    EXPECT_NEAR(fit.determined_directions, 1.0, 1e-3);
  }
}

/// Draws a group of k parameters from N(0, sigma^2 I), observes each with information lambda
/// (y_i = sqrt(lambda) x_i + N(0, 1)), and fits sigma from the loose-prior posterior.
PriorSigmaFit DrawAndFit(std::mt19937* rng, int k, double sigma_true, double lambda, double loose) {
  std::normal_distribution<double> n01;
  Eigen::VectorXd m(k);
  const double p = 1.0 / (lambda + 1.0 / (loose * loose));
  for (int i = 0; i < k; ++i) {
    const double x = sigma_true * n01(*rng);
    const double y = std::sqrt(lambda) * x + n01(*rng);
    m(i) = p * std::sqrt(lambda) * y;
  }
  return FitPriorSigma(m, p * Eigen::MatrixXd::Identity(k, k), loose);
}

TEST(PriorSigma, WithoutTheProcessTheFitIsZeroAsOftenAsTheChiSquareSays) {
  // Truth 0, three directions alike: u_i^2 / lambda_i ~ chi^2_1 and, for equal lambda, the fit
  // is 0 exactly when their mean is <= 1: P(chi^2_3 <= 3) = 0.6084.
  std::mt19937 rng(11);
  const int draws = 1000;
  int zeros = 0;
  for (int d = 0; d < draws; ++d) zeros += DrawAndFit(&rng, 3, 0.0, 9.0, 1000.0).at_zero ? 1 : 0;
  const double fraction = static_cast<double>(zeros) / draws;
  // Binomial 1-sigma sqrt(0.61 * 0.39 / 1000) = 0.015: 4 sigma.
  EXPECT_NEAR(fraction, 0.6084, 0.06);
}

TEST(PriorSigma, WithManyParametersTheFitIsNearlyUnbiased) {
  // 60 directions with lambda sigma^2 = 4: the interior estimate (mean chi^2 (1 + lambda
  // sigma^2) - 1) / lambda is unbiased for sigma^2; its relative spread per draw is
  // sqrt(2 / 60) * 5 / 4 = 0.23 in sigma^2, so 200 draws give the mean of sigma^2 to 1.6 %.
  std::mt19937 rng(5);
  const double sigma_true = 2.0, lambda = 1.0;
  double sum2 = 0.0;
  const int draws = 200;
  for (int d = 0; d < draws; ++d) {
    const PriorSigmaFit fit = DrawAndFit(&rng, 60, sigma_true, lambda, 1000.0);
    sum2 += fit.sigma * fit.sigma;
  }
  EXPECT_NEAR(sum2 / draws, sigma_true * sigma_true, 0.07 * sigma_true * sigma_true);
}

TEST(PriorSigma, ADirectionTheDataDoNotSeeChangesNothing) {
  std::mt19937 rng(3);
  const double loose = 100.0;
  const PriorSigmaFit seen = DrawAndFit(&rng, 2, 1.5, 4.0, loose);
  std::mt19937 rng2(3);
  std::normal_distribution<double> n01;
  // The same two observed parameters plus a third at its prior (no information): mean 0,
  // variance loose^2, uncorrelated.
  const double p = 1.0 / (4.0 + 1.0 / (loose * loose));
  Eigen::VectorXd m(3);
  for (int i = 0; i < 2; ++i) {
    const double x = 1.5 * n01(rng2);
    m(i) = p * 2.0 * (2.0 * x + n01(rng2));
  }
  m(2) = 0.0;
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(3, 3);
  P(0, 0) = P(1, 1) = p;
  P(2, 2) = loose * loose;
  const PriorSigmaFit with_unseen = FitPriorSigma(m, P, loose);
  EXPECT_NEAR(with_unseen.sigma, seen.sigma, 1e-6 * (1.0 + seen.sigma));
  EXPECT_NEAR(with_unseen.determined_directions, seen.determined_directions, 1e-6);
}

TEST(PriorSigma, AFitThatWantsMoreThanTheLoosePriorKeepsIt) {
  const double loose = 1.0, lambda = 100.0, z = 30.0;
  const double p = 1.0 / (lambda + 1.0);
  const PriorSigmaFit fit = FitPriorSigma(Eigen::VectorXd::Constant(1, p * lambda * z), Eigen::MatrixXd::Constant(1, 1, p), loose);
  EXPECT_TRUE(fit.at_loose_bound);
  EXPECT_EQ(fit.sigma, loose);
}

}  // namespace
}  // namespace ldvcal
