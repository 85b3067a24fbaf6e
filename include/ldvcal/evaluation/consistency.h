#pragma once
/// \file
/// Statistics that say whether an estimator's reported 1-sigma describes its errors over
/// Monte Carlo runs (Bar-Shalom, Li & Kirubarajan 2001, "Estimation with Applications to
/// Tracking and Navigation", §5.4.2 and §11.2.2: the normalised estimation error squared, NEES,
/// and its chi-square acceptance region) (the chi-square distribution they need is math/chi_square.h).
/// Definitions of every statistic: docs/evaluation.md.

#include <string>
#include <vector>

#include "ldvcal/math/chi_square.h"

namespace ldvcal::evaluation {

// The chi-square distribution (math/chi_square.h), under the names this module has always used.
using ldvcal::ChiSquareCdf;
using ldvcal::ChiSquareQuantile;
using ldvcal::RegularizedLowerGamma;

/// A two-sided acceptance interval.
struct Interval {
  double lower = 0.0;
  double upper = 0.0;
};

/// The two-sided `probability` (e.g. 0.95) interval of the mean of `runs` independent NEES
/// values of a `dimension`-dimensional Gaussian error whose covariance is the reported one:
/// runs * mean NEES ~ chi-square(runs * dimension), so the bounds are
/// chi2_{(1-probability)/2}(runs d) / runs and chi2_{(1+probability)/2}(runs d) / runs
/// (Bar-Shalom et al. 2001, eq. 5.4.2-6). runs >= 1, dimension >= 1.
Interval MeanNeesInterval(int runs, int dimension, double probability = 0.95);

/// The two-sided `probability` interval of (reported sigma / sample standard deviation) when the
/// reported sigma is the true one: (runs - 1) s^2 / sigma^2 ~ chi-square(runs - 1), so
/// sigma / s lies in [sqrt((runs-1) / chi2_hi), sqrt((runs-1) / chi2_lo)]. runs >= 2.
Interval SigmaRatioInterval(int runs, double probability = 0.95);

/// Error statistics of one parameter of one method over Monte Carlo runs. Errors are
/// estimate - reference, where the reference is the value the method's model can represent
/// (monte_carlo.h); "truth" fields use the simulator's true value instead.
struct ErrorStatistics {
  int runs = 0;                  ///< runs that entered (finite estimate and sigma > 0)
  double mean_error = 0.0;       ///< mean of the errors (bias), unit of the parameter
  double rms_error = 0.0;        ///< sqrt(mean error^2), includes the bias
  double spread = 0.0;           ///< sample standard deviation of the errors (n - 1), NaN for 1 run
  double mean_sigma = 0.0;       ///< mean of the reported 1-sigma
  double rms_sigma = 0.0;        ///< sqrt(mean reported sigma^2): the sigma a run "claims" on average
  /// rms_sigma / spread: 1 when the reported sigma describes the scatter about the mean; the bias
  /// is not in it (see nees). NaN for fewer than 2 runs.
  double sigma_ratio = 0.0;
  Interval sigma_ratio_95;       ///< SigmaRatioInterval(runs): where a correct sigma lands 95 %
  double within_1sigma = 0.0;    ///< share of runs with |error| <= sigma (68.3 % if consistent)
  double within_2sigma = 0.0;    ///< share with |error| <= 2 sigma (95.4 % if consistent)
  /// Mean of (error / sigma)^2 (the NEES of a scalar): 1 when sigma describes the error about
  /// the reference, bias included.
  double nees = 0.0;
  Interval nees_95;              ///< MeanNeesInterval(runs, 1, 0.95)
  /// True when nees lies inside nees_95.
  bool NeesConsistent() const { return nees >= nees_95.lower && nees <= nees_95.upper; }
};

/// Statistics of errors[i] with reported sigmas[i] (same length; entries with a non-finite
/// error or a sigma that is not finite and > 0 are skipped). With no usable entry every field
/// is NaN and runs = 0.
ErrorStatistics ComputeErrorStatistics(const std::vector<double>& errors, const std::vector<double>& sigmas);

/// Mean and two-sided 95 % interval of multi-dimensional NEES values e^T P^-1 e, one per run.
struct NeesStatistics {
  int runs = 0;
  int dimension = 0;  ///< of each NEES value
  double mean = 0.0;  ///< mean NEES; its expectation is `dimension` when the covariance is right
  Interval bounds_95;
  bool Consistent() const { return mean >= bounds_95.lower && mean <= bounds_95.upper; }
};

/// Mean NEES of `values` (each of `dimension` degrees of freedom) and its 95 % interval.
NeesStatistics ComputeNeesStatistics(const std::vector<double>& values, int dimension);

}  // namespace ldvcal::evaluation
