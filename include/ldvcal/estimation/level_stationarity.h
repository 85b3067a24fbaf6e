#pragma once
/// \file
/// The KPSS test of level stationarity (Kwiatkowski, Phillips, Schmidt & Shin 1992): whether a
/// series is a constant plus short-memory noise (the null) or carries a random-walk component.
/// It is the Lagrange-multiplier (score) test of a zero random-walk variance (Nyblom &
/// Makelainen 1983), made robust to short-range correlation under the null by a Newey-West
/// long-run variance. With e_t = y_t - mean, S_t = e_1 + ... + e_t (n samples),
///   eta = sum_t S_t^2 / (n^2 s^2(l)),
///   s^2(l) = (1/n) sum_t e_t^2 + (2/n) sum_{j=1..l} (1 - j/(l+1)) sum_{t>j} e_t e_{t-j},
/// Bartlett weights (Newey & West 1987). Under the null eta tends to the integral of a squared
/// Brownian bridge (mean 1/6); a random walk, or a first-order Gauss-Markov process whose
/// correlation time is not short against the series, makes it grow with n. The smoother tests
/// the per-node bias scores of its constant-bias solution with it (docs/smoother.md §3.3).

#include <vector>

namespace ldvcal {

/// The result of TestLevelStationarity.
struct LevelStationarity {
  int count = 0;             ///< samples
  int bandwidth = 0;         ///< l, lags in the long-run variance
  double statistic = 0.0;    ///< eta
  double long_run_variance = 0.0;  ///< s^2(l), the series' unit squared
};

/// The KPSS bandwidth of n samples, floor(12 (n / 100)^(1/4)) ("l12" of KPSS 1992; Schwert 1989):
/// long enough for the short-range correlation of the null, short against the series.
int KpssBandwidth(int n);

/// The test of `series` with `bandwidth` lags (-1: KpssBandwidth). Fewer than 3 samples, or a
/// constant series (no variance), give statistic 0 (stationary).
LevelStationarity TestLevelStationarity(const std::vector<double>& series, int bandwidth = -1);

/// The asymptotic critical value of eta at `level` (KPSS 1992 Table 1, level stationarity:
/// 0.347 at 10 %, 0.463 at 5 %, 0.574 at 2.5 %, 0.739 at 1 %), linear in log(level) between the
/// tabulated levels; level within [0.01, 0.10] (clamped).
double KpssCriticalValue(double level);

}  // namespace ldvcal
