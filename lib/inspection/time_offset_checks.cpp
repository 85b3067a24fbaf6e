// Time offsets between the sensors. LDV against IMU by cross-correlation: the along-track
// acceleration of the LDV speed against the one the IMU senses (body +Y specific force), both
// smoothed alike and high-passed (the gravity component of a grade is slow); the lag of the
// normalised cross-correlation's peak is the offset. DGPS against LDV by least squares: the
// DGPS speed against the (far less noisy) LDV speed shifted by each lag, with a scale and an
// offset fitted; the lag of the least residual is the offset, its 1-sigma from the residual's
// curvature. Offsets > 0 mean a sample stamped t was measured at t - offset (the sign of
// estimate.ldv_time_offset, docs/configuration.md).

#include <algorithm>
#include <cmath>

#include "checks.h"
#include "ldvcal/inspection/thresholds.h"

namespace ldvcal::inspection {
namespace {

// The slow part removed from every acceleration (the gravity component of the mount pitch and
// of grades), s: long enough to keep a 20-s acceleration from rest, the paper's only one.
constexpr double kAccelHighPass_s = 60.0;
// The DGPS velocity (central differences over 1 s) is correlated over this time, s: one
// independent residual per second for the lag's sigma.
constexpr double kGnssVelocityCorrelation_s = 1.0;

struct Lag {
  bool determinable = false;
  double offset_s = 0.0;
  double sigma_s = 0.0;      // 1-sigma where known (DGPS), else 0
  double correlation = 0.0;  // the peak's (LDV), or of the fit at the best lag (DGPS)
  double energy = 0.0;
};

std::vector<double> HighPass(const std::vector<double>& x, int bins) {
  const std::vector<double> low = MovingAverage(x, bins);
  std::vector<double> y(x.size(), kNaN);
  for (size_t k = 0; k < x.size(); ++k) {
    if (std::isfinite(x[k]) && std::isfinite(low[k])) y[k] = x[k] - low[k];
  }
  return y;
}

// Gaps (LDV dropouts) of up to this long are bridged linearly before the lag search, s: with
// the gaps left open, each lag compares another subset of the bins, and the residual's noise
// from that alone makes a false minimum.
constexpr double kMaxBridgedGap_s = 1.0;

std::vector<double> BridgeShortGaps(std::vector<double> x, int max_bins) {
  const int n = static_cast<int>(x.size());
  int last = -1;
  for (int k = 0; k < n; ++k) {
    if (!std::isfinite(x[k])) continue;
    if (last >= 0 && k - last > 1 && k - last <= max_bins + 1) {
      for (int i = last + 1; i < k; ++i) x[i] = x[last] + (x[k] - x[last]) * (i - last) / (k - last);
    }
    last = k;
  }
  return x;
}

// The acceleration of a speed signal: its moving average of width w differentiated over +-w/2.
std::vector<double> Derivative(const std::vector<double>& speed, int w, double dt) {
  const std::vector<double> s = MovingAverage(speed, w);
  const int h = std::max(1, w / 2);
  std::vector<double> a(speed.size(), kNaN);
  for (size_t k = h; k + h < speed.size(); ++k) a[k] = (s[k + h] - s[k - h]) / (2 * h * dt);
  return a;
}

// The lag l maximising the correlation of x[k] with y[k + l], refined by a parabola.
Lag PeakLag(const std::vector<double>& x, const std::vector<double>& y, double dt) {
  Lag lag;
  const int n = static_cast<int>(x.size());
  const int max_lag = static_cast<int>(std::lround(kMaxSearchLag_s / dt));
  double sxx = 0.0;
  int count = 0;
  for (int k = 0; k < n; ++k) {
    if (std::isfinite(x[k]) && std::isfinite(y[k])) sxx += x[k] * x[k], ++count;
  }
  lag.energy = sxx * dt;
  if (lag.energy < kMinAccelEnergy_m2ps3 || count < 100) return lag;
  std::vector<double> rho(2 * max_lag + 1, -2.0);
  for (int l = -max_lag; l <= max_lag; ++l) {
    double sxy = 0, sx2 = 0, sy2 = 0;
    const int from = std::max(0, -l), to = std::min(n, n - l);
    for (int k = from; k < to; ++k) {
      const double a = x[k], b = y[k + l];
      if (!std::isfinite(a) || !std::isfinite(b)) continue;
      sxy += a * b, sx2 += a * a, sy2 += b * b;
    }
    if (sx2 > 0 && sy2 > 0) rho[l + max_lag] = sxy / std::sqrt(sx2 * sy2);
  }
  const int best = static_cast<int>(std::max_element(rho.begin(), rho.end()) - rho.begin());
  double refined = best;
  if (best > 0 && best + 1 < static_cast<int>(rho.size())) {
    const double a = rho[best - 1], b = rho[best], c = rho[best + 1];
    const double denominator = a - 2 * b + c;
    if (denominator < 0) refined = best + 0.5 * (a - c) / denominator;
  }
  lag.correlation = rho[best];
  lag.offset_s = (refined - max_lag) * dt;
  lag.determinable = lag.correlation >= kMinLagCorrelation && best > 0 && best + 1 < static_cast<int>(rho.size());
  return lag;
}

// The lag l minimising the residual of y[k] = s x[k - l] + b over the bins where both are
// finite; its 1-sigma from the curvature of the residual sum (var = sigma^2 / (s^2 sum xdot^2)).
Lag LeastSquaresLag(const std::vector<double>& x, const std::vector<double>& y, double dt) {
  Lag lag;
  const int n = static_cast<int>(x.size());
  const int max_lag = static_cast<int>(std::lround(kMaxSearchLag_s / dt));
  std::vector<double> rss(2 * max_lag + 1, kNaN), rho(2 * max_lag + 1, 0.0);
  std::vector<double> count(2 * max_lag + 1, 0.0);
  for (int l = -max_lag; l <= max_lag; ++l) {
    double m = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
    const int from = std::max(0, l), to = std::min(n, n + l);
    for (int k = from; k < to; ++k) {
      const double a = x[k - l], b = y[k];
      if (!std::isfinite(a) || !std::isfinite(b)) continue;
      m += 1, sx += a, sy += b, sxx += a * a, sxy += a * b, syy += b * b;
    }
    if (m < 100) continue;
    const double cxx = sxx - sx * sx / m, cxy = sxy - sx * sy / m, cyy = syy - sy * sy / m;
    if (cxx <= 0 || cyy <= 0) continue;
    rss[l + max_lag] = cyy - cxy * cxy / cxx;
    rho[l + max_lag] = cxy / std::sqrt(cxx * cyy);
    count[l + max_lag] = m;
    if (l == 0) lag.energy = cxx;
  }
  int best = -1;
  for (int i = 0; i < static_cast<int>(rss.size()); ++i) {
    if (std::isfinite(rss[i]) && (best < 0 || rss[i] < rss[best])) best = i;
  }
  if (best <= 0 || best + 1 >= static_cast<int>(rss.size()) || !std::isfinite(rss[best - 1]) ||
      !std::isfinite(rss[best + 1])) {
    return lag;
  }
  const double a = rss[best - 1], b = rss[best], c = rss[best + 1];
  const double curvature = a - 2 * b + c;  // = 2 B dt^2 of RSS = A + B (tau - tau0)^2
  if (curvature <= 0) return lag;
  const double refined = best + 0.5 * (a - c) / curvature;
  const double variance = b / std::max(1.0, count[best] - 2) * (kGnssVelocityCorrelation_s / dt);
  lag.offset_s = (refined - max_lag) * dt;
  lag.sigma_s = std::sqrt(variance / (0.5 * curvature / (dt * dt)));
  lag.correlation = rho[best];
  lag.determinable = lag.correlation >= kMinLagCorrelation;
  return lag;
}

void Report(const std::string& name, const std::string& file, const std::string& what, const Lag& lag,
            const std::string& remedy, std::vector<CheckResult>* out) {
  std::vector<CheckValue> values = {{"time_offset", lag.offset_s, "s"},
                                    {"time_offset_sigma", lag.sigma_s, "s"},
                                    {"correlation", lag.correlation, "-"},
                                    {"accel_energy", lag.energy, "m^2/s^3"}};
  if (!lag.determinable) {
    out->push_back(Make(name, CheckStatus::kOk, file,
                        what + Format(": not determinable (speed changes %.2g m^2/s^3, correlation %.2f)",
                                      lag.energy, lag.correlation),
                        values));
    return;
  }
  const std::string finding =
      lag.sigma_s > 0 ? Format("%s by %+.3f +- %.3f s (least squares of the speeds, correlation %.3f)", what.c_str(),
                               lag.offset_s, lag.sigma_s, lag.correlation)
                      : Format("%s by %+.3f s (cross-correlation of the accelerations, peak %.3f)", what.c_str(),
                               lag.offset_s, lag.correlation);
  // An offset within kSigmaMultiple sigma of zero is not one the data show.
  const double size = std::abs(lag.offset_s), noise = kSigmaMultiple * lag.sigma_s;
  if (size <= std::max(kTimeOffsetWarning_s, noise)) {
    out->push_back(Make(name, CheckStatus::kOk, file, finding, values));
  } else if (size <= std::max(kTimeOffsetError_s, noise)) {
    out->push_back(Make(name, CheckStatus::kWarning, file, finding + ": " + remedy, values));
  } else {
    out->push_back(Make(name, CheckStatus::kError, file, finding + ": the time bases are not aligned (time_s of " +
                                                             file + " shifted?)",
                        values));
  }
}

}  // namespace

void CheckTimeOffsets(const Context& c, std::vector<CheckResult>* out) {
  const int n = c.grid_size;
  const double dt = c.grid_dt_s;
  const int high = static_cast<int>(std::lround(kAccelHighPass_s / dt));
  std::vector<double> f_y(n), ldv_speed(n, kNaN), gnss_speed(n);
  for (int k = 0; k < n; ++k) {
    f_y[k] = c.f_b_mps2[k].y();
    gnss_speed[k] = c.GnssSpeed(k);
    // The LDV speed, 0 where it has rows without signal and the DGPS is still (a start).
    if (std::isfinite(c.ldv_speed_mps[k])) ldv_speed[k] = c.ldv_speed_mps[k];
    else if (c.ldv_rows[k] > 0 && std::isfinite(gnss_speed[k]) && !c.Moving(k)) ldv_speed[k] = 0.0;
  }
  ldv_speed = BridgeShortGaps(std::move(ldv_speed), static_cast<int>(std::lround(kMaxBridgedGap_s / dt)));
  {
    const int w = std::max(1, static_cast<int>(std::lround(kAccelSmoothing_s / dt)));
    const std::vector<double> imu = HighPass(MovingAverage(MovingAverage(f_y, w), 2 * std::max(1, w / 2)), high);
    const std::vector<double> ldv = HighPass(Derivative(ldv_speed, w, dt), high);
    Report("ldv_imu_time_offset", c.files.ldv, "the LDV lags the IMU", PeakLag(imu, ldv, dt),
           "set estimate.ldv_time_offset: true (docs/configuration.md)", out);
  }
  {
    // The DGPS speed against the LDV speed, both while moving (the DGPS speed's noise norm is
    // biased at rest).
    std::vector<double> ldv_moving(n, kNaN), gnss_moving(n, kNaN);
    for (int k = 0; k < n; ++k) {
      if (ldv_speed[k] > kMinRatioSpeed_mps) ldv_moving[k] = ldv_speed[k];
      if (gnss_speed[k] > kMinRatioSpeed_mps) gnss_moving[k] = gnss_speed[k];
    }
    Report("gnss_ldv_time_offset", c.files.gnss, "the DGPS lags the LDV", LeastSquaresLag(ldv_moving, gnss_moving, dt),
           "a receiver latency the calibration does not model (shift gnss.csv's time_s)", out);
  }
}

}  // namespace ldvcal::inspection
