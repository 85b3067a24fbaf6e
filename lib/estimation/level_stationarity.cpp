// The KPSS test of level stationarity (level_stationarity.h).
#include "ldvcal/estimation/level_stationarity.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace ldvcal {

int KpssBandwidth(int n) {
  if (n <= 1) return 0;
  return static_cast<int>(std::floor(12.0 * std::pow(static_cast<double>(n) / 100.0, 0.25)));
}

LevelStationarity TestLevelStationarity(const std::vector<double>& series, int bandwidth) {
  LevelStationarity out;
  const int n = static_cast<int>(series.size());
  out.count = n;
  if (n < 3) return out;
  out.bandwidth = std::clamp(bandwidth < 0 ? KpssBandwidth(n) : bandwidth, 0, n - 1);
  double mean = 0.0;
  for (double v : series) mean += v;
  mean /= n;
  std::vector<double> e(series.size());
  for (int t = 0; t < n; ++t) e[t] = series[t] - mean;
  double lrv = 0.0;
  for (double v : e) lrv += v * v;
  for (int j = 1; j <= out.bandwidth; ++j) {
    double lagged = 0.0;
    for (int t = j; t < n; ++t) lagged += e[t] * e[t - j];
    lrv += 2.0 * (1.0 - static_cast<double>(j) / (out.bandwidth + 1)) * lagged;
  }
  lrv /= n;
  out.long_run_variance = lrv;
  if (!(lrv > 0.0)) return out;
  double partial = 0.0, sum_squares = 0.0;
  for (double v : e) {
    partial += v;
    sum_squares += partial * partial;
  }
  out.statistic = sum_squares / (static_cast<double>(n) * n * lrv);
  return out;
}

double KpssCriticalValue(double level) {
  // KPSS 1992, Table 1, eta_mu (level stationarity), asymptotic.
  constexpr std::array<double, 4> kLevel = {0.10, 0.05, 0.025, 0.01};
  constexpr std::array<double, 4> kValue = {0.347, 0.463, 0.574, 0.739};
  const double l = std::clamp(level, kLevel.back(), kLevel.front());
  for (size_t i = 0; i + 1 < kLevel.size(); ++i) {
    if (l >= kLevel[i + 1]) {
      const double f = std::log(kLevel[i] / l) / std::log(kLevel[i] / kLevel[i + 1]);
      return kValue[i] + f * (kValue[i + 1] - kValue[i]);
    }
  }
  return kValue.back();
}

}  // namespace ldvcal
