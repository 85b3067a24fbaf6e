#pragma once
/// \file
/// Whiteness of a sensor's normalised residuals at the solution: their autocorrelation at
/// several lags, the effective sample size and the factor by which a sigma computed as if they
/// were white is likely optimistic. An estimator's covariance assumes white measurement errors
/// (after the modelled correlated states); residuals that stay correlated say the model misses a
/// process, and the sigma of a parameter fed by N correlated residuals is too small by about
/// sqrt(N / N_eff) (the variance of a mean of an autocorrelated series, Priestley 1981 §5.3;
/// the effective sample size of MCMC practice, Geyer 1992). docs/smoother.md §9.

#include <string>
#include <vector>

namespace ldvcal {

/// The whiteness test of one residual series (one axis of one sensor).
struct ResidualWhiteness {
  std::string series;             ///< e.g. "gnss_east", "gnss_north", "gnss_up", "ldv_beam1"
  int count = 0;                  ///< samples tested
  double sample_interval_s = 0.0; ///< the series' nominal spacing (median), s
  std::vector<double> lags_s;     ///< lags at which the autocorrelation is given, s
  std::vector<double> autocorrelation;  ///< at lags_s, in [-1, 1]
  double effective_sample_size = 0.0;   ///< count / (1 + 2 sum of the autocorrelations)
  /// sqrt(count / effective_sample_size): by about this factor a sigma that treats the series
  /// as white is optimistic (1 for a white series).
  double sigma_optimism_factor = 1.0;
  bool white = true;  ///< false when the optimism factor exceeds the test's threshold
};

/// Settings of TestWhiteness.
struct WhitenessOptions {
  /// Lags at which the autocorrelation is reported, s (each rounded to a whole number of
  /// sample intervals, at least one).
  std::vector<double> lags_s = {1.0, 10.0, 30.0, 60.0};
  /// The autocorrelation sum for the effective sample size stops here at the latest, s (so that
  /// the noise of the estimates at large lags does not add up).
  double max_lag_s = 600.0;
  /// white = false above this sigma_optimism_factor (>= 1).
  double optimism_threshold = 1.2;

  /// True when every lag and max_lag_s are finite and > 0 and the threshold is finite and >= 1;
  /// otherwise says why in *why (may be null).
  bool IsValid(std::string* why) const;
};

/// Fewest samples for which TestWhiteness estimates anything; below, the series counts as white.
inline constexpr int kMinWhitenessSamples = 10;

/// The whiteness test of one residual series.
///
/// `time_s` (s) strictly increasing, nearly regular with possible gaps; `values` the normalised
/// residuals of one axis at those times (a non-finite value counts as a missing sample, e.g. a
/// rejected outlier). The samples are binned on a grid of the median spacing dt, each
/// round(spacing / dt) bins after the one before (two in one bin are averaged; `count` is the
/// number of occupied bins, the number of finite values unless times nearly coincide), and the
/// lags rounded to whole bins (`lags_s` gives the lags used, m dt); the
/// autocorrelation at lag m bins comes from the pairs of present samples m bins apart only (mean
/// removed, normalised by lag 0; without gaps exactly the usual biased estimator
/// \f$\hat\rho_m = \sum_{k} x_k x_{k+m} / \sum_k x_k^2\f$, see residual_whiteness.cpp for
/// gaps). The effective sample size is
/// \f$n_{eff} = n / (1 + 2 \sum_{m \ge 1} \hat\rho_m)\f$, the sum by Geyer's (1992) initial
/// positive sequence (pairs \f$\Gamma_k = \rho_{2k} + \rho_{2k+1}\f$ while positive) up to
/// max_lag_s, and at most n (a negatively correlated series makes a sigma pessimistic, not
/// optimistic); sigma_optimism_factor = sqrt(n / n_eff) >= 1.
///
/// Defined behaviour for short series: with fewer than kMinWhitenessSamples present samples (or
/// all of them equal) the result has their count, effective_sample_size = count, every
/// autocorrelation NaN, sigma_optimism_factor 1 and white = true. A reported lag with no pair
/// of samples has autocorrelation NaN.
/// Cost O(n L) time and O(n) memory, L the number of lags up to max_lag_s (well under 50 ms for
/// 50 000 DGPS fixes, benchmarks/estimation/residual_whiteness_benchmark.cpp).
///
/// Throws InputError (core/error.h) for input no caller should pass: time_s and values of
/// different sizes, times not finite or not strictly increasing, times spanning more than 1e15
/// median spacings, invalid options.
ResidualWhiteness TestWhiteness(const std::string& series, const std::vector<double>& time_s,
                                const std::vector<double>& values, const WhitenessOptions& options = {});

}  // namespace ldvcal
