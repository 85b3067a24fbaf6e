#pragma once
/// \file
/// Empirical Bayes for a group of parameters with a zero-mean isotropic Gaussian prior
/// N(0, sigma^2 I) whose sigma is unknown: its maximum-marginal-likelihood value from a
/// Gaussian posterior computed under a loose prior (type-II maximum likelihood; Berger 1985
/// §4.5, MacKay 1992 "Bayesian interpolation"). The smoother reports it for the IMU scale
/// factors a dataset leaves unknown: what the drive says of their size, for the user to
/// declare (docs/smoother.md §3.4).
///
/// Everything is linear-Gaussian: posterior ∝ likelihood × prior, the likelihood's marginal
/// for the group Gaussian with information L_g (k×k) about a data-only estimate s_L. Given the
/// group's posterior mean m_g and covariance P_g under the loose prior N(0, s0^2 I):
///   L_g = P_g^{-1} - I / s0^2,   u = P_g^{-1} m_g = L_g s_L,
/// and marginally s_L ~ N(0, sigma^2 I + L_g^{-1}). In the eigenbasis of L_g (eigenvalues
/// lambda_i, u_i the components of u) the negative log marginal likelihood is, up to a constant,
///   f(sigma^2) = 1/2 sum_i [ log(1 + lambda_i sigma^2) + (u_i^2 / lambda_i) / (1 + lambda_i sigma^2) ],
/// a direction with lambda_i = 0 (the drive does not see it) adding nothing.

#include <Eigen/Core>

namespace ldvcal {

/// The maximum-marginal-likelihood prior sigma of one group.
struct PriorSigmaFit {
  /// In [0, loose_sigma]: the loose prior is the largest value considered (a fit that wants
  /// more keeps it; then at_loose_bound). 0: the data are explained without the group.
  double sigma = 0.0;
  /// Its 1-sigma from the curvature of f in sigma at an interior maximum (the observed
  /// information); NaN at either bound, where the curvature says nothing of a one-sided spread.
  double sigma_sigma = 0.0;
  bool at_zero = false;
  bool at_loose_bound = false;
  /// sum_i lambda_i s0^2 / (1 + lambda_i s0^2): how many of the group's directions the data
  /// determine better than the loose prior (0 to the group's size; MacKay's gamma).
  double determined_directions = 0.0;
};

/// The fit from the group's posterior mean (k) and covariance (k×k, symmetric positive
/// definite) under the loose prior N(0, loose_sigma^2 I), loose_sigma > 0. The search is over
/// log sigma on a grid from 1e-4 loose_sigma to loose_sigma refined by golden section, against
/// sigma = 0 (f is not convex in general). Data information that comes out slightly negative
/// from rounding (eigenvalues of L_g below 0) is taken as 0.
PriorSigmaFit FitPriorSigma(const Eigen::VectorXd& group_mean, const Eigen::MatrixXd& group_covariance,
                            double loose_sigma);

}  // namespace ldvcal
