#include "ldvcal/ins/stop_detection.h"

#include <algorithm>
#include <cmath>

#include "ldvcal/core/error.h"
#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/geodesy/earth.h"
#include "ldvcal/sensors/janus_ldv.h"

namespace ldvcal {
namespace {

// Interval of IMU sample i (SPEC §3: the first row's interval is one nominal period long).
double SampleInterval_s(const std::vector<ImuSample>& imu, std::size_t i) {
  if (i > 0) return imu[i].time_s - imu[i - 1].time_s;
  return imu.size() > 1 ? imu[1].time_s - imu[0].time_s : 0.0;
}

// Speed the LDV sample shows, m/s: the faster beam's single-beam speed (paper eq. 3), so that one
// beam that lost the ground does not halve the evidence of motion.
double LdvSpeed_mps(const LdvSeries& ldv, const LdvSample& sample, const LdvConfig& config) {
  if (ldv.mode == LdvMode::kCombinedSpeed) return std::abs(static_cast<double>(sample.speed_mps));
  return SingleBeamSpeed_mps(static_cast<double>(std::max(sample.f1_hz, sample.f2_hz)), config.wavelength_m,
                             config.design_tilt_rad);
}

// An IMU interval longer than this many nominal periods is a gap in the data: no window spans it.
constexpr double kMaxGapPeriods = 2.0;
// The nominal IMU period is the median spacing of this many first samples (as the smoother's).
constexpr std::size_t kNominalPeriodSamples = 1001;
// Normal gravity on the ellipsoid lies between 9.780 (equator) and 9.832 m/s^2 (poles), within
// this of standard gravity (9.80665).
constexpr double kGravityRange_mps2 = 0.03;
// Sliding window sums are recomputed from scratch after this many slides (bounds rounding).
constexpr std::size_t kResumEvery = 1000;

// Sums over a window of the specific force and angular rate (about a reference) and their
// squares, per axis, and the gaps in it.
struct WindowSums {
  Eigen::Vector3d f1 = Eigen::Vector3d::Zero(), f2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d w1 = Eigen::Vector3d::Zero(), w2 = Eigen::Vector3d::Zero();
  int gaps = 0;
};

// sqrt(a^2 + b^2) of an optional second 1-sigma figure (bias wander beside the turn-on bias).
double WithOptional(double sigma, const std::optional<double>& extra) {
  return extra ? std::hypot(sigma, *extra) : sigma;
}

// Median of the horizontal positions (East, North, m) of fixes [first, last) relative to `origin`.
Eigen::Vector2d MedianHorizontal_m(const std::vector<GnssSample>& gnss, std::size_t first, std::size_t last,
                                   const geodesy::Geodetic& origin) {
  std::vector<double> east, north;
  for (std::size_t j = first; j < last; ++j) {
    const Eigen::Vector3d d_enu = geodesy::EnuFromGeodeticDelta(
        origin.lat_rad, origin.height_m,
        {gnss[j].lat_rad - origin.lat_rad, gnss[j].lon_rad - origin.lon_rad, gnss[j].height_m - origin.height_m});
    east.push_back(d_enu.x());
    north.push_back(d_enu.y());
  }
  auto median = [](std::vector<double>& v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  return {median(east), median(north)};
}

// True when the DGPS antenna moved during `stop`: the median horizontal position of the last
// third of its fixes lies further from that of the first third than gnss_motion_sigmas times
// sqrt(2) times the fixes' median horizontal 1-sigma. Medians, so that outliers (a wrong
// ambiguity fix) cannot fake motion; the full 1-sigma, not its mean over the fixes, so that a
// time-correlated DGPS error cannot either. Fewer than 3 fixes per third: no evidence either way.
bool DgpsShowsMotion(const std::vector<GnssSample>& gnss, const StopInterval& stop,
                     const StopDetectionOptions& options) {
  const auto by_time = [](const GnssSample& g, double t) { return g.time_s < t; };
  const std::size_t a = std::lower_bound(gnss.begin(), gnss.end(), stop.start_s, by_time) - gnss.begin();
  const std::size_t b = std::lower_bound(gnss.begin(), gnss.end(), stop.end_s, by_time) - gnss.begin();
  constexpr std::size_t kMinFixesPerThird = 3;
  if (b - a < 3 * kMinFixesPerThird) return false;
  const std::size_t third = (b - a) / 3;
  const geodesy::Geodetic origin{gnss[a].lat_rad, gnss[a].lon_rad, gnss[a].height_m};
  const Eigen::Vector2d moved = MedianHorizontal_m(gnss, b - third, b, origin) - MedianHorizontal_m(gnss, a, a + third, origin);
  std::vector<double> sigma;
  for (std::size_t j = a; j < b; ++j) sigma.push_back(gnss[j].sigma_enu_m.head<2>().norm() / std::sqrt(2.0));
  std::nth_element(sigma.begin(), sigma.begin() + sigma.size() / 2, sigma.end());
  return moved.norm() > options.gnss_motion_sigmas * std::sqrt(2.0) * sigma[sigma.size() / 2];
}

}  // namespace

bool StopDetectionOptions::IsValid(std::string* why) const {
  auto fail = [why](const char* message) {
    if (why) *why = message;
    return false;
  };
  if (!(window_s > 0.0) || !std::isfinite(window_s)) return fail("window_s must be > 0");
  if (!(noise_multiple > 0.0) || !std::isfinite(noise_multiple)) return fail("noise_multiple must be > 0");
  if (!(min_accel_noise_mps2 >= 0.0) || !(min_gyro_noise_radps >= 0.0)) {
    return fail("noise floors must be >= 0");
  }
  if (!(bias_multiple >= 0.0) || !std::isfinite(bias_multiple)) return fail("bias_multiple must be >= 0");
  if (!(ldv_max_speed_mps > 0.0)) return fail("ldv_max_speed_mps must be > 0");
  if (!(min_duration_s >= 0.0) || !std::isfinite(min_duration_s)) return fail("min_duration_s must be >= 0");
  if (!(edge_guard_s >= 0.0) || !std::isfinite(edge_guard_s)) return fail("edge_guard_s must be >= 0");
  if (!(gnss_motion_sigmas > 0.0)) return fail("gnss_motion_sigmas must be > 0");
  return true;
}

std::vector<StopInterval> DetectStops(const Dataset& dataset, const StopDetectionOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("stop detection options: " + why);
  const std::vector<ImuSample>& imu = dataset.imu;
  std::vector<StopInterval> stops;
  if (imu.size() < 2) return stops;

  const ImuConfig& imu_config = dataset.config.imu;
  // Nominal period: the median spacing of the first samples (gaps do not move it).
  std::vector<double> spacing;
  for (std::size_t i = 1; i < std::min<std::size_t>(imu.size(), kNominalPeriodSamples); ++i) {
    spacing.push_back(imu[i].time_s - imu[i - 1].time_s);
  }
  std::nth_element(spacing.begin(), spacing.begin() + spacing.size() / 2, spacing.end());
  const double nominal_dt_s = spacing[spacing.size() / 2];
  if (!(nominal_dt_s > 0.0)) return stops;
  const std::size_t window = std::max<std::size_t>(
      2, static_cast<std::size_t>(std::llround(options.window_s / nominal_dt_s)));
  if (imu.size() < window) return stops;
  // Windows start every `step` samples: a fiftieth of the window resolves the ends of a stop to
  // 0.02 s of a 1-s window.
  const std::size_t step = std::max<std::size_t>(1, window / 50);

  // Per-sample white-noise 1-sigma of a rate, from the random walks: N / sqrt(dt).
  const double accel_noise =
      std::max(options.min_accel_noise_mps2, imu_config.accel_vrw_mpspsqrts / std::sqrt(nominal_dt_s));
  const double gyro_noise =
      std::max(options.min_gyro_noise_radps, imu_config.gyro_arw_radpsqrts / std::sqrt(nominal_dt_s));
  const double k = options.noise_multiple;
  // The variance about the window mean, summed over the three axes, has expectation
  // 3 (n-1)/n sigma^2 at rest.
  const double accel_var_max = 3.0 * k * k * accel_noise * accel_noise;
  const double gyro_var_max = 3.0 * k * k * gyro_noise * gyro_noise;
  const double sqrt3 = std::sqrt(3.0);
  const double window_noise_factor = k / std::sqrt(static_cast<double>(window));
  const double gyro_bias =
      WithOptional(imu_config.gyro_bias_radps, imu_config.gyro_bias_instability_radps);
  const double accel_bias =
      WithOptional(imu_config.accel_bias_mps2, imu_config.accel_bias_instability_mps2);
  const double gyro_mean_max = geodesy::kEarthRate_radps + options.bias_multiple * sqrt3 * gyro_bias +
                               sqrt3 * window_noise_factor * gyro_noise;
  // Normal gravity at the drive's place (first DGPS fix), else standard gravity with the
  // difference between them added to the allowance.
  double gravity_mps2 = kStandardGravity_mps2;
  double gravity_allowance_mps2 = kGravityRange_mps2;
  if (!dataset.gnss.empty()) {
    gravity_mps2 = geodesy::Gravity_n(dataset.gnss.front().lat_rad, dataset.gnss.front().height_m).norm();
    gravity_allowance_mps2 = 0.0;
  }
  const double accel_scale = imu_config.accel_scale_factor.value_or(0.0);
  const double accel_mean_max = gravity_allowance_mps2 +
                                options.bias_multiple * (sqrt3 * accel_bias + accel_scale * gravity_mps2) +
                                sqrt3 * window_noise_factor * accel_noise;

  // LDV samples that show motion, as a prefix count over the LDV time order.
  const std::vector<LdvSample>& ldv = dataset.ldv.samples;
  std::vector<std::size_t> ldv_moving_before(ldv.size() + 1, 0);
  for (std::size_t j = 0; j < ldv.size(); ++j) {
    const bool moving = LdvSpeed_mps(dataset.ldv, ldv[j], dataset.config.ldv) > options.ldv_max_speed_mps;
    ldv_moving_before[j + 1] = ldv_moving_before[j] + (moving ? 1 : 0);
  }
  auto ldv_shows_motion = [&](double t0, double t1) {
    const auto by_time = [](const LdvSample& s, double t) { return s.time_s < t; };
    const std::size_t a = std::lower_bound(ldv.begin(), ldv.end(), t0, by_time) - ldv.begin();
    const std::size_t b = std::lower_bound(ldv.begin(), ldv.end(), t1, by_time) - ldv.begin();
    // Include the sample at t1 itself.
    const std::size_t b_incl = (b < ldv.size() && ldv[b].time_s <= t1) ? b + 1 : b;
    return ldv_moving_before[b_incl] > ldv_moving_before[a];
  };

  // Mark every sample covered by at least one quiet window. The window sums slide by `step`
  // samples and are recomputed from scratch every kResumEvery windows, so that rounding cannot
  // build up over a long drive; the values are taken about the first sample's (the variance
  // is then a difference of small numbers).
  const double dt0 = SampleInterval_s(imu, 0);
  const Eigen::Vector3d f_ref = dt0 > 0.0 ? Eigen::Vector3d(imu[0].dvel_b_mps.cast<double>() / dt0) : Eigen::Vector3d::Zero();
  const Eigen::Vector3d w_ref = dt0 > 0.0 ? Eigen::Vector3d(imu[0].dtheta_b_rad.cast<double>() / dt0) : Eigen::Vector3d::Zero();
  WindowSums sums;
  auto add = [&](std::size_t i, double sign) {
    const double dt = SampleInterval_s(imu, i);
    if (!(dt > 0.0) || dt > kMaxGapPeriods * nominal_dt_s) {  // a gap: no statement across it
      sums.gaps += sign > 0.0 ? 1 : -1;
      return;
    }
    const Eigen::Vector3d f = imu[i].dvel_b_mps.cast<double>() / dt - f_ref;
    const Eigen::Vector3d w = imu[i].dtheta_b_rad.cast<double>() / dt - w_ref;
    sums.f1 += sign * f;
    sums.f2 += sign * f.cwiseAbs2();
    sums.w1 += sign * w;
    sums.w2 += sign * w.cwiseAbs2();
  };
  const double n = static_cast<double>(window);
  std::vector<char> still(imu.size(), 0);
  std::size_t marked_until = 0;  // samples before this are marked already
  std::size_t windows_since_resum = 0;
  for (std::size_t start = 0; start + window <= imu.size(); start += step) {
    if (start == 0 || ++windows_since_resum == kResumEvery) {
      sums = WindowSums();
      for (std::size_t i = start; i < start + window; ++i) add(i, 1.0);
      windows_since_resum = 0;
    } else {
      for (std::size_t i = start - step; i < start; ++i) add(i, -1.0);
      for (std::size_t i = start + window - step; i < start + window; ++i) add(i, 1.0);
    }
    if (sums.gaps != 0) continue;
    const Eigen::Vector3d f_offset = sums.f1 / n, w_offset = sums.w1 / n;
    const double f_var = (sums.f2 / n - f_offset.cwiseAbs2()).sum();
    const double w_var = (sums.w2 / n - w_offset.cwiseAbs2()).sum();
    const Eigen::Vector3d f_mean = f_ref + f_offset, w_mean = w_ref + w_offset;
    const bool quiet = f_var <= accel_var_max && w_var <= gyro_var_max && w_mean.norm() <= gyro_mean_max &&
                       std::abs(f_mean.norm() - gravity_mps2) <= accel_mean_max;
    if (!quiet) continue;
    const double t0 = imu[start].time_s - SampleInterval_s(imu, start);
    const double t1 = imu[start + window - 1].time_s;
    if (!ldv.empty() && ldv_shows_motion(t0, t1)) continue;
    for (std::size_t i = std::max(start, marked_until); i < start + window; ++i) still[i] = 1;
    marked_until = start + window;
  }

  // Runs of still samples become stops, shortened by the guard at both ends.
  for (std::size_t i = 0; i < imu.size();) {
    if (!still[i]) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j + 1 < imu.size() && still[j + 1]) ++j;
    // The run covers the intervals of samples i..j: from the end of sample i-1 to sample j.
    StopInterval stop;
    stop.start_s = imu[i].time_s - SampleInterval_s(imu, i) + options.edge_guard_s;
    stop.end_s = imu[j].time_s - options.edge_guard_s;
    if (stop.end_s - stop.start_s >= options.min_duration_s && !DgpsShowsMotion(dataset.gnss, stop, options)) {
      stops.push_back(stop);
    }
    i = j + 1;
  }
  return stops;
}

}  // namespace ldvcal
