// The first-order Gauss-Markov process of the correlated DGPS error (gauss_markov.h): the prior
// factors against the exact process, the bridge against Gaussian conditioning, and the
// maximum-likelihood fit of sigma and tau against series with known values.
#include "ldvcal/estimation/gauss_markov.h"

#include "ldvcal/estimation/bias_factor.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>
#include <vector>

namespace ldvcal::smoother {
namespace {

// The information J^T J of the prior and step factors along a chain of N scalar states (one axis)
// is the inverse of the exact process's covariance at the node epochs: sigma^2 phi^|i-j| for a
// regular chain, exp(-|t_i - t_j| / tau) sigma^2 for an irregular one.
TEST(GaussMarkov, PriorFactorsGiveTheExactCovarianceAlongAChain) {
  const Eigen::Vector3d sigma(0.3, 0.4, 0.5);
  const double tau = 60.0;
  std::vector<double> t = {0.0};
  for (int k = 1; k < 80; ++k) t.push_back(t.back() + (k % 7 == 0 ? 5.0 : 2.0));  // some longer gaps
  const int n = static_cast<int>(t.size());
  for (int axis = 0; axis < 3; ++axis) {
    Eigen::MatrixXd info = Eigen::MatrixXd::Zero(n, n);
    double J[9], J1[9], r[3];
    Eigen::Vector3d e0 = Eigen::Vector3d::Zero(), e1 = Eigen::Vector3d::Zero();
    const GaussMarkovPriorFactor prior(sigma);
    double* jp[1] = {J};
    const double* xp[1] = {e0.data()};
    prior.Evaluate(xp, r, jp);
    info(0, 0) += J[4 * axis] * J[4 * axis];
    for (int k = 0; k + 1 < n; ++k) {
      const GaussMarkovStepFactor step(sigma, tau, t[k + 1] - t[k]);
      double* js[2] = {J, J1};
      const double* xs[2] = {e0.data(), e1.data()};
      step.Evaluate(xs, r, js);
      const double a = J[4 * axis], b = J1[4 * axis];  // diagonal entries of the two blocks
      info(k, k) += a * a;
      info(k, k + 1) += a * b;
      info(k + 1, k) += a * b;
      info(k + 1, k + 1) += b * b;
    }
    const Eigen::MatrixXd cov = info.inverse();
    double worst = 0.0;
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        const double exact = sigma(axis) * sigma(axis) * std::exp(-std::abs(t[i] - t[j]) / tau);
        worst = std::max(worst, std::abs(cov(i, j) - exact) / (sigma(axis) * sigma(axis)));
      }
    }
    EXPECT_LT(worst, 1e-9) << "axis " << axis;
  }
}

// The bridge is the Gaussian conditional of x(t) on x(0), x(T) from the 3x3 covariance.
TEST(GaussMarkov, BridgeIsTheGaussianConditional) {
  for (double tau : {5.0, 60.0, 600.0}) {
    for (double t : {0.0, 0.3, 1.0, 1.7, 2.0}) {
      const double T = 2.0;
      Eigen::Matrix3d C;  // order: x(t), x(0), x(T), unit sigma
      auto rho = [tau](double d) { return std::exp(-std::abs(d) / tau); };
      C << 1, rho(t), rho(T - t), rho(t), 1, rho(T), rho(T - t), rho(T), 1;
      const Eigen::RowVector2d w = C.block<1, 2>(0, 1) * C.block<2, 2>(1, 1).inverse();
      const double var = 1.0 - (w * C.block<2, 1>(1, 0))(0);
      const GaussMarkovBridge b = GaussMarkovBridge::At(t, T, tau);
      EXPECT_NEAR(b.w0, w(0), 1e-9) << "tau " << tau << " t " << t;
      EXPECT_NEAR(b.w1, w(1), 1e-9);
      EXPECT_NEAR(b.variance_fraction, std::max(0.0, var), 1e-9);
    }
  }
  // One state only (the last node): the state itself.
  const GaussMarkovBridge last = GaussMarkovBridge::At(0.5, 0.0, 60.0);
  EXPECT_EQ(last.w0, 1.0);
  EXPECT_EQ(last.w1, 0.0);
}

// Series of white + Gauss-Markov noise at 10 Hz (the exact discrete process, with a gap), 8
// seeds: the fit's mean error within 3 standard errors of zero (no bias beyond that) and the
// spread of the estimates near the fit's own sigma (between 0.5x and 2x).
TEST(GaussMarkov, FitRecoversKnownSigmaAndTauWithoutBias) {
  struct Case {
    double markov, white, tau;
  };
  for (const Case& c : {Case{0.3, 0.3, 60.0}, Case{0.3, 0.3, 10.0}, Case{0.02, 0.01, 60.0}}) {
    constexpr int kSeeds = 8;
    std::vector<double> tau_hat, sigma_hat, white_hat, tau_sd, sigma_sd;
    for (int seed = 1; seed <= kSeeds; ++seed) {
      std::mt19937_64 rng(1000 + seed);
      std::normal_distribution<double> normal;
      std::vector<double> t;
      std::vector<double> y[3];
      const double dt = 0.1;
      const GaussMarkovStep step = GaussMarkovStep::Over(dt, c.tau);
      double g[3] = {c.markov * normal(rng), c.markov * normal(rng), c.markov * normal(rng)};
      for (int i = 0; i < 48000; ++i) {
        const double time = i * dt;
        for (int a = 0; a < 3; ++a) g[a] = step.phi * g[a] + c.markov * step.noise_factor * normal(rng);
        if (time > 1000.0 && time < 1300.0) continue;  // an outage: the process runs on unseen
        t.push_back(time);
        for (int a = 0; a < 3; ++a) y[a].push_back(g[a] + c.white * normal(rng));
      }
      const GaussMarkovFit fit = FitGaussMarkovPlusWhite(t, y, 1.0, 3600.0);
      tau_hat.push_back(fit.tau_s);
      tau_sd.push_back(fit.tau_sigma_s);
      sigma_hat.push_back(fit.markov_sigma(0));
      sigma_sd.push_back(fit.markov_sigma_sigma(0));
      white_hat.push_back(fit.white_sigma(0));
    }
    auto mean = [](const std::vector<double>& v) {
      double s = 0.0;
      for (double x : v) s += x;
      return s / double(v.size());
    };
    auto spread = [&](const std::vector<double>& v) {
      const double m = mean(v);
      double s = 0.0;
      for (double x : v) s += (x - m) * (x - m);
      return std::sqrt(s / double(v.size() - 1));
    };
    const double se_tau = spread(tau_hat) / std::sqrt(double(kSeeds));
    const double se_sigma = spread(sigma_hat) / std::sqrt(double(kSeeds));
    std::printf("markov %.3f white %.3f tau %.0f: tau %.2f (spread %.2f, fit sigma %.2f), sigma %.4f (spread %.4f, fit %.4f), white %.4f\n",
                c.markov, c.white, c.tau, mean(tau_hat), spread(tau_hat), mean(tau_sd), mean(sigma_hat),
                spread(sigma_hat), mean(sigma_sd), mean(white_hat));
    EXPECT_LT(std::abs(mean(tau_hat) - c.tau), 3.0 * se_tau + 0.02 * c.tau);
    EXPECT_LT(std::abs(mean(sigma_hat) - c.markov), 3.0 * se_sigma + 0.02 * c.markov);
    EXPECT_NEAR(mean(white_hat), c.white, 0.02 * c.white);
    EXPECT_GT(mean(tau_sd), 0.5 * spread(tau_hat));
    EXPECT_LT(mean(tau_sd), 2.0 * spread(tau_hat));
    EXPECT_GT(mean(sigma_sd), 0.5 * spread(sigma_hat));
    EXPECT_LT(mean(sigma_sd), 2.0 * spread(sigma_hat));
  }
}

// The likelihood prefers the true split: all-white and all-correlated models of the same
// total fit a correlated series worse.
TEST(GaussMarkov, LikelihoodIsBestNearTheTruth) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal;
  std::vector<double> t, y;
  const GaussMarkovStep step = GaussMarkovStep::Over(0.1, 60.0);
  double g = 0.3 * normal(rng);
  for (int i = 0; i < 20000; ++i) {
    g = step.phi * g + 0.3 * step.noise_factor * normal(rng);
    t.push_back(0.1 * i);
    y.push_back(g + 0.3 * normal(rng));
  }
  const double truth = GaussMarkovPlusWhiteNll(t, y, 0.3, 0.3, 60.0);
  EXPECT_LT(truth, GaussMarkovPlusWhiteNll(t, y, 0.01, 0.424, 60.0));
  EXPECT_LT(truth, GaussMarkovPlusWhiteNll(t, y, 0.42, 0.01, 60.0));
  EXPECT_LT(truth, GaussMarkovPlusWhiteNll(t, y, 0.3, 0.3, 600.0));
}

// The likelihood's steady-state shortcut (P, F, K frozen once the Riccati recursion has
// converged over equal gaps) gives the full recursion's value: against that recursion written
// out here, on a series with gaps, rounding-level jitter and a stretch of irregular sampling.
TEST(GaussMarkov, LikelihoodShortcutEqualsTheFullRecursion) {
  auto full = [](const std::vector<double>& t, const std::vector<double>& y, double sm, double sw, double tau) {
    const double q = sm * sm, r = sw * sw;
    double g = 0.0, P = q, nll = 0.0;
    for (size_t i = 0; i < y.size(); ++i) {
      if (i > 0) {
        const double phi = std::exp(-(t[i] - t[i - 1]) / tau);
        g *= phi;
        P = phi * phi * P + q * (1.0 - phi * phi);
      }
      const double F = P + r, nu = y[i] - g;
      nll += 0.5 * (std::log(F) + nu * nu / F);
      const double K = P / F;
      g += K * nu;
      P *= (1.0 - K);
    }
    return nll;
  };
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal;
  std::uniform_real_distribution<double> uniform(0.05, 0.5);
  std::vector<double> t, y;
  double time = 100.0;
  for (int i = 0; i < 20000; ++i) {
    time += (i > 8000 && i < 8500) ? uniform(rng) : 0.1;  // irregular for a while
    if (i == 12000) time += 250.0;                         // an outage
    t.push_back(time);
    y.push_back(0.3 * normal(rng));
  }
  for (const double tau : {2.0, 60.0, 3000.0}) {
    for (const double ratio : {0.05, 1.0, 20.0}) {
      const double reference = full(t, y, 0.3, 0.3 / ratio, tau);
      EXPECT_NEAR(GaussMarkovPlusWhiteNll(t, y, 0.3, 0.3 / ratio, tau), reference, 1e-9 * std::abs(reference))
          << "tau " << tau << " ratio " << ratio;
    }
  }
}

// Central differences of a cost function with Euclidean blocks of 3 against its Jacobians.
void ExpectEuclideanJacobians(const ceres::CostFunction& f, std::vector<Eigen::Vector3d> x) {
  const int rows = f.num_residuals();
  const size_t nb = x.size();
  std::vector<const double*> ptr(nb);
  for (size_t b = 0; b < nb; ++b) ptr[b] = x[b].data();
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> J(nb, Eigen::MatrixXd::Zero(rows, 3));
  std::vector<double*> jp(nb);
  for (size_t b = 0; b < nb; ++b) jp[b] = J[b].data();
  Eigen::VectorXd r0(rows);
  ASSERT_TRUE(f.Evaluate(ptr.data(), r0.data(), jp.data()));
  EXPECT_GT(r0.norm(), 1e-3);
  constexpr double h = 1e-6;
  for (size_t b = 0; b < nb; ++b) {
    for (int i = 0; i < 3; ++i) {
      Eigen::VectorXd rp(rows), rm(rows);
      x[b](i) += h;
      f.Evaluate(ptr.data(), rp.data(), nullptr);
      x[b](i) -= 2 * h;
      f.Evaluate(ptr.data(), rm.data(), nullptr);
      x[b](i) += h;
      const Eigen::VectorXd numeric = (rp - rm) / (2 * h);
      EXPECT_LT((J[b].col(i) - numeric).cwiseAbs().maxCoeff(), 1e-6 * (1.0 + numeric.cwiseAbs().maxCoeff()))
          << "block " << b << " coordinate " << i;
    }
  }
}

TEST(BiasWanderFactors, JacobiansMatchNumericDifferences) {
  const double sigma = 1e-4, tau = 3600.0;  // accelerometer wander, m/s^2 and s
  const BiasWanderPriorFactor prior(sigma);
  const BiasWanderStepFactor step(sigma, tau, 2.0);
  const Eigen::Vector3d b0(3e-4, -2e-4, 5e-4), b1(3.1e-4, -2.2e-4, 4.9e-4), c(4e-4, 1e-4, -1e-4);
  ExpectEuclideanJacobians(prior, {b0, c});
  ExpectEuclideanJacobians(step, {b0, b1, c});
}

// The wander factors along a chain, with the turn-on bias c held: Cov(b_i, b_j | c) is the
// stationary Gauss-Markov covariance sigma^2 exp(-|t_i - t_j| / tau), and c moves every b_k
// one for one (the residuals depend on b - c only).
TEST(BiasWanderFactors, GiveTheExactWanderAboutTheTurnOnBias) {
  const double sigma = 2.0, tau = 50.0;
  std::vector<double> t = {0.0};
  for (int k = 1; k < 60; ++k) t.push_back(t.back() + (k % 5 == 0 ? 7.0 : 2.0));
  const int n = static_cast<int>(t.size());
  Eigen::MatrixXd info = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd with_c = Eigen::VectorXd::Zero(n);  // information's column of c (x axis)
  const Eigen::Vector3d z = Eigen::Vector3d::Zero();
  double J0[9], J1[9], J2[9], r[3];
  {
    const BiasWanderPriorFactor prior(sigma);
    const double* x[2] = {z.data(), z.data()};
    double* j[2] = {J0, J1};
    prior.Evaluate(x, r, j);
    info(0, 0) += J0[0] * J0[0];
    with_c(0) += J0[0] * J1[0];
  }
  for (int k = 0; k + 1 < n; ++k) {
    const BiasWanderStepFactor step(sigma, tau, t[k + 1] - t[k]);
    const double* x[3] = {z.data(), z.data(), z.data()};
    double* j[3] = {J0, J1, J2};
    step.Evaluate(x, r, j);
    info(k, k) += J0[0] * J0[0];
    info(k, k + 1) += J0[0] * J1[0];
    info(k + 1, k) += J0[0] * J1[0];
    info(k + 1, k + 1) += J1[0] * J1[0];
    with_c(k) += J0[0] * J2[0];
    with_c(k + 1) += J1[0] * J2[0];
  }
  const Eigen::MatrixXd cov = info.inverse();
  double worst = 0.0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      worst = std::max(worst, std::abs(cov(i, j) - sigma * sigma * std::exp(-std::abs(t[i] - t[j]) / tau)));
    }
  }
  EXPECT_LT(worst, 1e-9 * sigma * sigma);
  // Shift invariance: the information couples c to the b_k exactly as -sum of the rows.
  EXPECT_LT((with_c + info.rowwise().sum()).cwiseAbs().maxCoeff(), 1e-9 * info.cwiseAbs().maxCoeff());
}

}  // namespace
}  // namespace ldvcal::smoother
