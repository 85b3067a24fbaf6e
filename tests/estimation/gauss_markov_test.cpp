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

// The chain's M-step on exactly known states (no posterior variance: the moments are the states'
// products) is the maximum likelihood of the AR(1) at the node epochs: no bias beyond its spread
// on long chains at the realistic and the long tau, and the reported sigma of the fit near the
// spread over seeds.
TEST(GaussMarkovChainMoments, FitOfKnownStatesRecoversSigmaAndTau) {
  for (const double tau : {60.0, 300.0}) {
    constexpr int kSeeds = 8, kNodes = 20000;
    constexpr double dt = 2.0;
    const Eigen::Vector3d sigma(0.3, 0.3, 0.5);
    std::vector<double> tau_hat, sigma_hat, tau_sd;
    for (int seed = 1; seed <= kSeeds; ++seed) {
      std::mt19937_64 rng(2000 + seed);
      std::normal_distribution<double> normal;
      const GaussMarkovStep step = GaussMarkovStep::Over(dt, tau);
      GaussMarkovChainMoments m;
      Eigen::Vector3d e(sigma(0) * normal(rng), sigma(1) * normal(rng), sigma(2) * normal(rng));
      for (int k = 0; k < kNodes; ++k) {
        if (k > 0) {
          Eigen::Vector3d next;
          for (int a = 0; a < 3; ++a) next(a) = step.phi * e(a) + sigma(a) * step.noise_factor * normal(rng);
          for (int a = 0; a < 3; ++a) m.lag_one[a].push_back(e(a) * next(a));
          e = next;
        }
        m.time_s.push_back(k * dt);
        for (int a = 0; a < 3; ++a) m.second[a].push_back(e(a) * e(a));
      }
      const GaussMarkovFit fit = FitGaussMarkovChainMoments(m, 1.0, 3600.0);
      tau_hat.push_back(fit.tau_s);
      tau_sd.push_back(fit.tau_sigma_s);
      sigma_hat.push_back(fit.markov_sigma(2) / sigma(2));
      EXPECT_GT(fit.markov_sigma_sigma(0), 0.0);
    }
    double mt = 0.0, ms = 0.0, msd = 0.0, st = 0.0, ss = 0.0;
    for (int i = 0; i < kSeeds; ++i) {
      mt += tau_hat[i] / kSeeds;
      ms += sigma_hat[i] / kSeeds;
      msd += tau_sd[i] / kSeeds;
    }
    for (int i = 0; i < kSeeds; ++i) {
      st += (tau_hat[i] - mt) * (tau_hat[i] - mt) / (kSeeds - 1);
      ss += (sigma_hat[i] - ms) * (sigma_hat[i] - ms) / (kSeeds - 1);
    }
    st = std::sqrt(st);
    ss = std::sqrt(ss);
    std::printf("tau %.0f: tau %.1f (spread %.1f, fit sigma %.1f), sigma_u / truth %.4f (spread %.4f)\n", tau, mt, st,
                msd, ms, ss);
    EXPECT_LT(std::abs(mt - tau), 3.0 * st / std::sqrt(double(kSeeds)) + 0.01 * tau);
    EXPECT_LT(std::abs(ms - 1.0), 3.0 * ss / std::sqrt(double(kSeeds)) + 0.01);
    EXPECT_GT(msd, 0.5 * st);
    EXPECT_LT(msd, 2.0 * st);
  }
}

// The exact posterior (Rauch-Tung-Striebel) of one axis of a chain of Gauss-Markov states of
// variance q and correlation time tau observed through white noise of variance r:
// y_k = g_k + w_k. Smoothed means, variances and lag-one cross-covariances.
struct AxisPosterior {
  std::vector<double> mean, variance, lag_one;
};
AxisPosterior RtsSmoothAxis(const std::vector<double>& t, const std::vector<double>& y, double q, double r, double tau) {
  const size_t n = t.size();
  std::vector<double> mf(n), Pf(n), Pp(n), phi(n, 1.0);
  for (size_t k = 0; k < n; ++k) {
    double mp = 0.0, P = q;
    if (k > 0) {
      const GaussMarkovStep step = GaussMarkovStep::Over(t[k] - t[k - 1], tau);
      phi[k] = step.phi;
      mp = step.phi * mf[k - 1];
      P = step.phi * step.phi * Pf[k - 1] + q * step.noise_factor * step.noise_factor;
    }
    Pp[k] = P;
    const double K = P / (P + r);
    mf[k] = mp + K * (y[k] - mp);
    Pf[k] = (1.0 - K) * P;
  }
  AxisPosterior p{mf, Pf, std::vector<double>(n > 0 ? n - 1 : 0, 0.0)};
  for (size_t k = n - 1; k-- > 0;) {
    const double J = Pf[k] * phi[k + 1] / Pp[k + 1];
    p.mean[k] = mf[k] + J * (p.mean[k + 1] - phi[k + 1] * mf[k]);
    p.variance[k] = Pf[k] + J * J * (p.variance[k + 1] - Pp[k + 1]);
    p.lag_one[k] = J * p.variance[k + 1];
  }
  return p;
}

// EM over error states observed through white noise, y_k = e_k + w_k (one axis per ENU axis, one
// observation per node): the E-step is the exact Rauch-Tung-Striebel smoother of the chain, the
// M-step FitGaussMarkovChainMoments with sigma_w^2 = mean((y - mean)^2 + variance). EM's fixed
// point is a stationary point of the marginal likelihood, so it must agree with the direct maximum
// likelihood of y (FitGaussMarkovPlusWhite, the prediction-error decomposition). The same
// iteration without the posterior covariances (an AR(1) fitted to the smoothed means) is what
// docs/smoother.md §5.3 found diverging: tau grows and sigma_w collapses.
struct ChainEmResult {
  double tau = 0.0;
  Eigen::Vector3d markov, white;
};
ChainEmResult ChainEm(const std::vector<double>& t, const std::vector<double> y[3], bool with_covariance, int rounds) {
  const size_t n = t.size();
  ChainEmResult theta{60.0, Eigen::Vector3d::Constant(0.3), Eigen::Vector3d::Constant(0.3)};
  for (int round = 0; round < rounds; ++round) {
    GaussMarkovChainMoments m;
    m.time_s = t;
    Eigen::Vector3d white2 = Eigen::Vector3d::Zero();
    for (int a = 0; a < 3; ++a) {
      const double q = theta.markov(a) * theta.markov(a), r = theta.white(a) * theta.white(a);
      const AxisPosterior post = RtsSmoothAxis(t, y[a], q, r, theta.tau);
      const std::vector<double>&ms = post.mean, &Ps = post.variance, &lag = post.lag_one;
      m.second[a].resize(n);
      m.lag_one[a].resize(n - 1);
      for (size_t k = 0; k < n; ++k) {
        m.second[a][k] = ms[k] * ms[k] + (with_covariance ? Ps[k] : 0.0);
        if (k + 1 < n) m.lag_one[a][k] = ms[k] * ms[k + 1] + (with_covariance ? lag[k] : 0.0);
        const double res = y[a][k] - ms[k];
        white2(a) += (res * res + (with_covariance ? Ps[k] : 0.0)) / double(n);
      }
    }
    const GaussMarkovFit fit = FitGaussMarkovChainMoments(m, 1.0, 3600.0);
    theta.tau = fit.tau_s;
    theta.markov = fit.markov_sigma;
    theta.white = white2.cwiseSqrt();
  }
  return theta;
}

TEST(GaussMarkovChainMoments, EmWithThePosteriorCovarianceReachesTheMaximumLikelihood) {
  std::mt19937_64 rng(31);
  std::normal_distribution<double> normal;
  const double dt = 2.0, tau = 300.0;
  const Eigen::Vector3d markov(0.3, 0.3, 0.5), white(0.3, 0.3, 0.5);
  const GaussMarkovStep step = GaussMarkovStep::Over(dt, tau);
  std::vector<double> t, y[3];
  Eigen::Vector3d e(markov(0) * normal(rng), markov(1) * normal(rng), markov(2) * normal(rng));
  for (int k = 0; k < 6000; ++k) {
    if (k > 0) {
      for (int a = 0; a < 3; ++a) e(a) = step.phi * e(a) + markov(a) * step.noise_factor * normal(rng);
    }
    t.push_back(k * dt);
    for (int a = 0; a < 3; ++a) y[a].push_back(e(a) + white(a) * normal(rng));
  }
  const GaussMarkovFit ml = FitGaussMarkovPlusWhite(t, y, 1.0, 3600.0);
  const ChainEmResult em = ChainEm(t, y, /*with_covariance=*/true, 300);
  auto nll = [&](double tau_s, const Eigen::Vector3d& m, const Eigen::Vector3d& w) {
    double f = 0.0;
    for (int a = 0; a < 3; ++a) f += GaussMarkovPlusWhiteNll(t, y[a], m(a), w(a), tau_s);
    return f;
  };
  const double nll_em = nll(em.tau, em.markov, em.white);
  std::printf("ML tau %.1f +- %.1f sigma_m %.3f %.3f %.3f (NLL %.3f); EM tau %.1f sigma_m %.3f %.3f %.3f white %.3f %.3f "
              "%.3f (NLL %.3f)\n",
              ml.tau_s, ml.tau_sigma_s, ml.markov_sigma(0), ml.markov_sigma(1), ml.markov_sigma(2),
              nll(ml.tau_s, ml.markov_sigma, ml.white_sigma), em.tau, em.markov(0), em.markov(1), em.markov(2),
              em.white(0), em.white(1), em.white(2), nll_em);
  // A maximum of the marginal likelihood: at least as high as the direct fit's (whose coordinate
  // descent stops ~0.7 short on this series), and no 1 % step of any parameter raises it.
  EXPECT_LE(nll_em, nll(ml.tau_s, ml.markov_sigma, ml.white_sigma) + 1e-3);
  // At a maximum a 1 % step raises the NLL by ~0.5 (0.01 / relative sigma)^2 (0.003 for tau, up to
  // 0.05 for sigma_w here); off it, by the direct fit's 0.7, some step lowers it by more than kFlat.
  constexpr double kStep = 0.01, kFlat = 2e-3;
  for (double f : {1.0 - kStep, 1.0 + kStep}) {
    EXPECT_GT(nll(em.tau * f, em.markov, em.white), nll_em - kFlat) << f;
    for (int a = 0; a < 3; ++a) {
      Eigen::Vector3d m = em.markov, w = em.white;
      m(a) *= f;
      EXPECT_GT(nll(em.tau, m, em.white), nll_em - kFlat) << a << " " << f;
      w(a) *= f;
      EXPECT_GT(nll(em.tau, em.markov, w), nll_em - kFlat) << a << " " << f;
    }
  }
  // The same values as the direct fit, within its 1-sigma.
  EXPECT_NEAR(em.tau, ml.tau_s, ml.tau_sigma_s);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(em.markov(a), ml.markov_sigma(a), ml.markov_sigma_sigma(a)) << a;
    EXPECT_NEAR(em.white(a), ml.white_sigma(a), ml.white_sigma_sigma(a)) << a;
  }
  // Without the covariances the iteration runs away from it.
  const ChainEmResult means_only = ChainEm(t, y, /*with_covariance=*/false, 30);
  EXPECT_GT(means_only.tau, ml.tau_s + 3.0 * ml.tau_sigma_s);
}

// The exact posterior (Rauch-Tung-Striebel) of a chain of Gauss-Markov states observed through
// white noise, y_k = g_k + w_k per axis, at sigma, tau, sigma_w given.
GaussMarkovChainPosterior ChainPosterior(const std::vector<double>& t, const std::vector<double> y[3], double sigma,
                                         double tau, double white) {
  const size_t n = t.size();
  GaussMarkovChainPosterior p;
  p.time_s = t;
  p.mean.assign(n, Eigen::Vector3d::Zero());
  p.variance.assign(n, Eigen::Vector3d::Zero());
  p.lag_one.assign(n - 1, Eigen::Vector3d::Zero());
  const double q = sigma * sigma, r = white * white;
  for (int a = 0; a < 3; ++a) {
    const AxisPosterior post = RtsSmoothAxis(t, y[a], q, r, tau);
    const std::vector<double>&ms = post.mean, &Ps = post.variance;
    for (size_t k = 0; k + 1 < n; ++k) p.lag_one[k](a) = post.lag_one[k];
    for (size_t k = 0; k < n; ++k) {
      p.mean[k](a) = ms[k];
      p.variance[k](a) = Ps[k];
    }
  }
  return p;
}

// A slow wander (tau 1 h, 2-s nodes) seen through noise five times its sigma: the data determine
// only its slow part (gamma ~26 of the 9000 states). From 3.7 times the maximum-likelihood sigma
// (the direct maximum of the marginal likelihood of y at that tau and noise, by the
// prediction-error decomposition) the evidence update roughly halves the distance in log sigma
// per round (2.12, 1.56, 1.22, 1.02, 0.92, ... 0.818 for 0.8176) and is within 1 % after 10;
// EM from the same start has moved 3 % of the way; both keep the maximum-likelihood value where
// it is (the same fixed point). The update's sigma_sigma is the likelihood's curvature to a
// factor of 1.5.
TEST(GaussMarkovChainPosterior, EvidenceUpdateReachesTheMaximumLikelihoodSigmaInFewRounds) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal;
  const double dt = 2.0, tau = 3600.0, sigma = 1.0, white = 5.0;
  const GaussMarkovStep step = GaussMarkovStep::Over(dt, tau);
  std::vector<double> t, y[3];
  Eigen::Vector3d g(normal(rng), normal(rng), normal(rng));
  for (int k = 0; k < 3000; ++k) {
    if (k > 0) {
      for (int a = 0; a < 3; ++a) g(a) = step.phi * g(a) + sigma * step.noise_factor * normal(rng);
    }
    t.push_back(k * dt);
    for (int a = 0; a < 3; ++a) y[a].push_back(g(a) + white * normal(rng));
  }
  auto nll = [&](double log_sigma) {
    double f = 0.0;
    for (int a = 0; a < 3; ++a) f += GaussMarkovPlusWhiteNll(t, y[a], std::exp(log_sigma), white, tau);
    return f;
  };
  double lo = std::log(0.05), hi = std::log(20.0);  // golden sections on the profile
  const double golden = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int i = 0; i < 60; ++i) {
    const double a = hi - golden * (hi - lo), b = lo + golden * (hi - lo);
    (nll(a) < nll(b) ? hi : lo) = nll(a) < nll(b) ? b : a;
  }
  const double ml = std::exp(0.5 * (lo + hi));
  auto evidence = [&](double s) { return UpdateGaussMarkovSigma(ChainPosterior(t, y, s, tau, white), s, tau); };
  auto em = [&](double s) {
    const GaussMarkovChainPosterior p = ChainPosterior(t, y, s, tau, white);
    const GaussMarkovSigmaUpdate u = UpdateGaussMarkovSigma(p, s, tau);
    // EM's value from the same sums: (F + T) / N = (gamma sigma_new^2 + (N - gamma) s^2) / N.
    const double total = 3.0 * static_cast<double>(t.size());
    return std::sqrt((u.well_determined * u.sigma * u.sigma + (total - u.well_determined) * s * s) / total);
  };
  constexpr int kRounds = 10;
  double s_evidence = 3.0, s_em = 3.0;
  GaussMarkovSigmaUpdate last;
  for (int r = 0; r < kRounds; ++r) {
    last = evidence(s_evidence);
    s_evidence = last.sigma;
    s_em = em(s_em);
  }
  std::printf("ML sigma %.4f; after %d rounds from 3: evidence %.4f (gamma %.1f of %zu), EM %.4f\n", ml, kRounds,
              s_evidence, last.well_determined, 3 * t.size(), s_em);
  EXPECT_NEAR(s_evidence, ml, 0.01 * ml);
  EXPECT_GT(std::abs(s_em - ml), 0.5 * std::abs(3.0 - ml));  // EM: not half the way
  EXPECT_NEAR(evidence(ml).sigma, ml, 1e-3 * ml);
  EXPECT_NEAR(em(ml), ml, 1e-3 * ml);
  EXPECT_LT(last.well_determined, 0.05 * 3.0 * static_cast<double>(t.size()));
  // The likelihood's curvature in log sigma against the update's relative sigma.
  constexpr double h = 0.01;
  const double curvature = (nll(std::log(ml) + h) - 2.0 * nll(std::log(ml)) + nll(std::log(ml) - h)) / (h * h);
  const double relative_sigma = 1.0 / std::sqrt(curvature);
  EXPECT_GT(last.sigma_sigma / last.sigma, relative_sigma / 1.5);
  EXPECT_LT(last.sigma_sigma / last.sigma, relative_sigma * 1.5);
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
