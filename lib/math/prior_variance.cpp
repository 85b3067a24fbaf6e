#include "ldvcal/math/prior_variance.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

namespace ldvcal {
namespace {

/// The group's data information in its eigenbasis: lambda_i and u_i^2 / lambda_i.
struct GroupInformation {
  Eigen::VectorXd lambda, u2_over_lambda;

  /// f(sigma^2) of the header, without its constant.
  double NegativeLogLikelihood(double variance) const {
    double f = 0.0;
    for (Eigen::Index i = 0; i < lambda.size(); ++i) {
      if (lambda(i) <= 0.0) continue;
      const double a = 1.0 + lambda(i) * variance;
      f += std::log(a) + u2_over_lambda(i) / a;
    }
    return 0.5 * f;
  }
};

GroupInformation Information(const Eigen::VectorXd& m, const Eigen::MatrixXd& P, double loose_sigma) {
  const Eigen::Index k = m.size();
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(P);
  const Eigen::MatrixXd info = ldlt.solve(Eigen::MatrixXd::Identity(k, k));
  const Eigen::VectorXd u = ldlt.solve(m);
  const Eigen::MatrixXd L = 0.5 * (info + info.transpose()) -
                            Eigen::MatrixXd::Identity(k, k) / (loose_sigma * loose_sigma);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(L);
  GroupInformation g;
  g.lambda = eig.eigenvalues().cwiseMax(0.0);
  const Eigen::VectorXd u_eig = eig.eigenvectors().transpose() * u;
  // A direction the data do not see (lambda 0 to rounding: below 1e-12 of the loose prior's
  // information) carries no u either; it is dropped rather than divided by ~0.
  const double negligible = 1e-12 / (loose_sigma * loose_sigma);
  g.u2_over_lambda.resize(k);
  for (Eigen::Index i = 0; i < k; ++i) {
    if (g.lambda(i) <= negligible) {
      g.lambda(i) = 0.0;
      g.u2_over_lambda(i) = 0.0;
    } else {
      g.u2_over_lambda(i) = u_eig(i) * u_eig(i) / g.lambda(i);
    }
  }
  return g;
}

}  // namespace

PriorSigmaFit FitPriorSigma(const Eigen::VectorXd& group_mean, const Eigen::MatrixXd& group_covariance,
                            double loose_sigma) {
  const GroupInformation g = Information(group_mean, group_covariance, loose_sigma);
  auto f_of_log_sigma = [&g](double log_sigma) { return g.NegativeLogLikelihood(std::exp(2.0 * log_sigma)); };

  // Grid in log sigma over four decades below the loose prior, then golden section about the
  // best grid point: f may have a local minimum besides the one at sigma = 0.
  constexpr int kGridPoints = 81;
  constexpr double kDecadesBelow = 4.0;
  const double lo = std::log(loose_sigma) - kDecadesBelow * std::log(10.0), hi = std::log(loose_sigma);
  const double step = (hi - lo) / (kGridPoints - 1);
  int best = 0;
  double best_f = std::numeric_limits<double>::infinity();
  for (int i = 0; i < kGridPoints; ++i) {
    const double f = f_of_log_sigma(lo + step * i);
    if (f < best_f) best_f = f, best = i;
  }
  double a = lo + step * std::max(best - 1, 0), b = lo + step * std::min(best + 1, kGridPoints - 1);
  const double golden = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - golden * (b - a), d = a + golden * (b - a);
  double fc = f_of_log_sigma(c), fd = f_of_log_sigma(d);
  for (int it = 0; it < 60 && b - a > 1e-10; ++it) {
    if (fc < fd) {
      b = d, d = c, fd = fc;
      c = b - golden * (b - a), fc = f_of_log_sigma(c);
    } else {
      a = c, c = d, fc = fd;
      d = a + golden * (b - a), fd = f_of_log_sigma(d);
    }
  }
  double log_sigma = 0.5 * (a + b);
  double f_best = f_of_log_sigma(log_sigma);
  if (best_f < f_best) log_sigma = lo + step * best, f_best = best_f;

  PriorSigmaFit fit;
  const double s02 = loose_sigma * loose_sigma;
  for (Eigen::Index i = 0; i < g.lambda.size(); ++i) fit.determined_directions += g.lambda(i) * s02 / (1.0 + g.lambda(i) * s02);
  const double f_zero = g.NegativeLogLikelihood(0.0);
  // Within 1e-9 of the grid's ends the optimum is the end itself (f flat below ~1e-4 s0 where
  // the data cannot resolve sigma: then 0 is the value, as it is where f(0) is lowest).
  if (f_zero <= f_best || log_sigma <= lo + 1e-9) {
    fit.sigma = 0.0;
    fit.at_zero = true;
    fit.sigma_sigma = std::numeric_limits<double>::quiet_NaN();
    return fit;
  }
  if (log_sigma >= hi - 1e-9) {
    fit.sigma = loose_sigma;
    fit.at_loose_bound = true;
    fit.sigma_sigma = std::numeric_limits<double>::quiet_NaN();
    return fit;
  }
  fit.sigma = std::exp(log_sigma);
  // Observed information in sigma by central differences of f(sigma) (f in sigma^2 above).
  const double h = 1e-3 * fit.sigma;
  auto f_of_sigma = [&g](double s) { return g.NegativeLogLikelihood(s * s); };
  const double curvature = (f_of_sigma(fit.sigma + h) - 2.0 * f_of_sigma(fit.sigma) + f_of_sigma(fit.sigma - h)) / (h * h);
  fit.sigma_sigma = curvature > 0.0 ? 1.0 / std::sqrt(curvature) : std::numeric_limits<double>::quiet_NaN();
  return fit;
}

}  // namespace ldvcal
