#pragma once
/// \file
/// The first-order Gauss-Markov process (Ornstein-Uhlenbeck; Maybeck 1979 §4.9, Groves 2013
/// §3.2.3) that models the time-correlated part of an error, and what the smoother needs of it:
/// the exact discrete transition between two epochs, its prior factors on a chain of error
/// states, the exact conditional of the process between two states (the "bridge": where a DGPS
/// fix falls between two nodes), and the fit of sigma and the correlation time tau to a chain of
/// estimated states. Per axis x' = -x / tau + w, stationary variance sigma^2, so
///   x(t + dt) = phi x(t) + w_d,  phi = exp(-dt / tau),  Var(w_d) = sigma^2 (1 - phi^2),
/// and Corr(x(t), x(t + dt)) = phi exactly at any dt. docs/smoother.md §5.3.

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <vector>

namespace ldvcal::smoother {

/// The exact discrete step of a first-order Gauss-Markov process over dt.
struct GaussMarkovStep {
  double phi = 1.0;          ///< exp(-dt / tau)
  double noise_factor = 0.0; ///< sqrt(1 - phi^2): the step's noise sigma is sigma * noise_factor
  static GaussMarkovStep Over(double dt_s, double tau_s);
};

/// Stationary prior on the first error state of a chain, per axis N(0, sigma^2):
/// r = diag(1 / sigma) e_0. Block: e_0 [3].
class GaussMarkovPriorFactor final : public ceres::SizedCostFunction<3, 3> {
 public:
  explicit GaussMarkovPriorFactor(const Eigen::Vector3d& sigma) : inv_sigma_(sigma.cwiseInverse()) {}
  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override;

 private:
  Eigen::Vector3d inv_sigma_;
};

/// The transition between consecutive error states dt apart, per axis:
/// r = diag(1 / (sigma sqrt(1 - phi^2))) (e_{k+1} - phi e_k). Blocks: e_k [3], e_{k+1} [3].
class GaussMarkovStepFactor final : public ceres::SizedCostFunction<3, 3, 3> {
 public:
  GaussMarkovStepFactor(const Eigen::Vector3d& sigma, double tau_s, double dt_s);
  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override;

 private:
  double phi_;
  Eigen::Vector3d inv_step_sigma_;
};

/// The process at t in [0, T] given its values x0 at 0 and x1 at T (Gaussian conditioning of
/// the stationary process): mean w0 x0 + w1 x1 and variance variance_fraction * sigma^2, with
/// r(s) = exp(-s / tau), a = r(t), b = r(T - t), c = r(T):
///   w0 = (a - b c) / (1 - c^2),  w1 = (b - a c) / (1 - c^2),
///   variance_fraction = 1 - (a^2 + b^2 - 2 a b c) / (1 - c^2).
/// At t = 0: w0 = 1, w1 = 0, variance 0. T = 0 (one state): w0 = 1, w1 = 0.
struct GaussMarkovBridge {
  double w0 = 1.0, w1 = 0.0, variance_fraction = 0.0;
  static GaussMarkovBridge At(double t_s, double interval_s, double tau_s);
};

/// A series per axis y(t) = g(t) + w(t): g a first-order Gauss-Markov process (sigma_m per
/// axis, one tau for all) and w white (sigma_w per axis), fitted by exact maximum likelihood
/// (the prediction-error decomposition of a scalar Kalman filter per axis, Harvey 1989 §3.4,
/// with phi = exp(-dt / tau) over each sample's own gap, so outages and rejected samples are
/// handled). Their 1-sigma from the inverse Hessian of the negative log-likelihood in the
/// logarithms of the parameters (numeric, central differences).
struct GaussMarkovFit {
  Eigen::Vector3d markov_sigma = Eigen::Vector3d::Zero();        ///< per axis, the series' unit
  Eigen::Vector3d markov_sigma_sigma = Eigen::Vector3d::Zero();  ///< 1-sigma of each
  Eigen::Vector3d white_sigma = Eigen::Vector3d::Zero();
  Eigen::Vector3d white_sigma_sigma = Eigen::Vector3d::Zero();
  double tau_s = 0.0;
  double tau_sigma_s = 0.0;
  int samples = 0;
};
/// `series[a]` at `time_s` (increasing); tau is kept within [min_tau_s, max_tau_s] (a series
/// cannot tell a much shorter tau from white noise nor a much longer one from a constant).
GaussMarkovFit FitGaussMarkovPlusWhite(const std::vector<double>& time_s, const std::vector<double> series[3],
                                       double min_tau_s, double max_tau_s);
/// The negative log-likelihood of one axis (without the constant n log 2 pi / 2).
double GaussMarkovPlusWhiteNll(const std::vector<double>& time_s, const std::vector<double>& y, double markov_sigma,
                               double white_sigma, double tau_s);

/// The posterior second moments of a chain of error states e_k at node epochs t_k (per axis),
/// E[e_k^2] = mean^2 + variance and E[e_k e_{k+1}] = mean_k mean_{k+1} + lag-one covariance: all
/// the expected complete-data log-likelihood of the chain needs (EM; Shumway & Stoffer 1982,
/// Dempster, Laird & Rubin 1977). The covariances make the difference: the posterior means alone
/// are smoother than the process (their lag-one product is too large against their square), and
/// an AR(1) fitted to them reads tau long and sigma short.
struct GaussMarkovChainMoments {
  std::vector<double> time_s;         ///< node epochs, increasing (n)
  std::vector<double> second[3];      ///< E[e_k^2] per axis (n), m^2
  std::vector<double> lag_one[3];     ///< E[e_k e_{k+1}] per axis (n - 1), m^2
};
/// The M-step of EM for the chain's sigma (per axis) and tau (one for all): the maximum of the
/// expected complete-data log-likelihood of the stationary prior and the exact steps
/// (GaussMarkovPriorFactor, GaussMarkovStepFactor) over the moments: per axis, for a given tau,
///   sigma^2 = [E e_0^2 + sum_k (E e_{k+1}^2 - 2 phi_k E e_k e_{k+1} + phi_k^2 E e_k^2) / (1 - phi_k^2)] / n,
/// and tau by golden sections in log tau on the profile, within [min_tau_s, max_tau_s]. Fills
/// markov_sigma, tau_s and their 1-sigma (from the Hessian of the expected log-likelihood: the
/// complete-data information, so a lower bound on their spread), samples = n; the white fields
/// stay zero.
GaussMarkovFit FitGaussMarkovChainMoments(const GaussMarkovChainMoments& moments, double min_tau_s, double max_tau_s);

/// The posterior of a chain of Gauss-Markov states g_k at node epochs t_k, per axis: the
/// means, the variances and the lag-one covariances Cov(g_k, g_{k+1}).
struct GaussMarkovChainPosterior {
  std::vector<double> time_s;               ///< node epochs, increasing (n)
  std::vector<Eigen::Vector3d> mean;        ///< (n)
  std::vector<Eigen::Vector3d> variance;    ///< (n)
  std::vector<Eigen::Vector3d> lag_one;     ///< (n - 1)
};
/// One update of the chain's sigma (one for the three axes) at a fixed tau.
struct GaussMarkovSigmaUpdate {
  double sigma = 0.0;
  /// Its 1-sigma, sigma / sqrt(2 gamma) (the error bar of log sigma^2 from the gamma
  /// well-determined degrees of freedom; MacKay 1992 §4.3): unbounded as gamma -> 0.
  double sigma_sigma = 0.0;
  /// gamma = N - tr(Lambda P) / sigma_used^2: the degrees of freedom of the chain (N = 3n) that
  /// the data determine rather than the prior.
  double well_determined = 0.0;
};
/// The type-II maximum-likelihood (evidence) update of sigma at a fixed tau from the posterior
/// under `sigma_used` (Gull 1989; MacKay 1992, the fixed point alpha = gamma / 2E_W). With Lambda
/// the sigma-free precision of the chain's prior (the stationary start and the exact steps, as
/// GaussMarkovPriorFactor and GaussMarkovStepFactor), F = sum over axes of mean^T Lambda mean and
/// T = sum of tr(Lambda P) (Lambda is tridiagonal: the variances and lag-one covariances are all
/// it needs):
///   sigma^2 <- F / gamma,   gamma = N - T / sigma_used^2.
/// Its fixed point is EM's, sigma^2 <- (F + T) / N (FitGaussMarkovChainMoments at that tau):
/// the stationary point of the marginal likelihood in sigma. Where the data determine few of
/// the chain's degrees of freedom (gamma << N, a bias wander seen only over tens of minutes) EM
/// moves sigma^2 by ~gamma / N of the way to it per round; this update goes most of the way
/// (tests/estimation/gauss_markov_test.cpp). gamma below 1e-9 N (nothing determined) gives
/// EM's value.
GaussMarkovSigmaUpdate UpdateGaussMarkovSigma(const GaussMarkovChainPosterior& posterior, double sigma_used,
                                              double tau_s);

/// The wander sigma at which the static covariance is evaluated where the drive estimated it
/// (SmootherOptions::wander_sigma_uncertainty, the smoother's bias wander; docs/smoother.md
/// §3.3 item 4). The evidence update gives the mode of the wander's variance and its error bar:
/// log sigma^2 within sqrt(2 / gamma) (MacKay 1992 §4.3; GaussMarkovSigmaUpdate::sigma_sigma).
/// The covariance the calibration should carry averages over that uncertainty, E[P(sigma^2)],
/// and P is about linear in sigma^2 where the wander dominates a parameter's error (the turn-on
/// bias, which the drive tells from the wander only through the wander's prior); so it is taken
/// at the posterior mean of the variance, log-normal: E[sigma^2] = sigma^2 exp(1 / gamma), that
/// is sigma exp(1 / (2 gamma)). Why: realistic's 0.002 deg/h gyro wander is barely seen (gamma
/// 1e-4 to 8 over 50 seeds), its estimate spread over 0.00001-0.0045 deg/h, and the
/// calibration's sigma at the estimate was optimistic where it came out low (gyro bias NEES
/// 2.5-3.2 in the lowest third of the seeds). Never below `estimated`; at most `cap` (the
/// sensor's turn-on sigma, where the rounds start the wander: an in-run instability above the
/// run-to-run bias is outside any IMU's datasheet), which is also what gamma -> 0 (nothing
/// seen) gives.
double WanderSigmaForCovariance(const GaussMarkovSigmaUpdate& fit, double estimated, double cap);

}  // namespace ldvcal::smoother
