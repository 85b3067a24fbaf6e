// The data of a dataset on the checks' common time grid (checks.h).

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <filesystem>

#include "checks.h"
#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/inspection/thresholds.h"
#include "ldvcal/sensors/janus_ldv.h"

namespace ldvcal::inspection {
namespace {

// DGPS velocity by central differences over +- this, s: averages the 10 Hz position noise
// (sigma_v ~ sigma_p / 0.7 s) while a car's speed changes little.
constexpr double kGnssVelocityHalfWindow_s = 0.5;
// Motion is told from standing by the DGPS displacement over +- this, s: the speed noise is
// then sqrt(2) sigma / 5 s (0.14 m/s for 0.5 m), far below kMovingSpeed_mps.
constexpr double kGnssMovingHalfWindow_s = 2.5;
// A window that holds motion is at rest up to this before its first LDV signal, s: the Doppler
// signal appears at ~5 cm/s, and the IMU sees the start of the motion a little earlier.
constexpr double kRestBeforeFirstSignal_s = 1.0;
// An IMU increment lies in the rest window to within this, s: far below any IMU period, so that
// a boundary on a sample time is inside however it was rounded.
constexpr double kRestWindowSlack_s = 1e-9;

template <typename Sample>
double MedianInterval(const std::vector<Sample>& samples) {
  if (samples.size() < 2) return kNaN;
  std::vector<double> d(samples.size() - 1);
  for (size_t i = 1; i < samples.size(); ++i) d[i - 1] = samples[i].time_s - samples[i - 1].time_s;
  return Median(std::move(d));
}

}  // namespace

std::string Format(const char* format, ...) {
  char buffer[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buffer, sizeof buffer, format, args);
  va_end(args);
  return buffer;
}

double Median(std::vector<double> values) {
  // nth_element needs a strict weak order: NaN (a value that could not be computed) is left out.
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); }), values.end());
  if (values.empty()) return kNaN;
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  return values[mid];
}

double RobustSigma(std::vector<double> values) {
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); }), values.end());
  const double m = Median(values);
  for (double& v : values) v = std::abs(v - m);
  return 1.4826 * Median(std::move(values));  // the MAD of a Gaussian is 0.6745 sigma
}

std::string LatitudeText(double lat_rad) {
  return Format("%.1f %s", std::abs(lat_rad) * kRadToDeg, lat_rad >= 0 ? "N" : "S");
}

CheckResult Make(const std::string& name, CheckStatus status, const std::string& file, const std::string& message,
                 std::vector<CheckValue> values) {
  CheckResult r;
  r.name = name;
  r.status = status;
  r.file = file;
  r.message = file + ": " + message;
  r.values = std::move(values);
  return r;
}

std::vector<double> MovingAverage(const std::vector<double>& x, int bins) {
  const int n = static_cast<int>(x.size());
  const int half = std::max(0, bins / 2);
  std::vector<double> sum(n + 1, 0.0);
  std::vector<int> count(n + 1, 0);
  for (int i = 0; i < n; ++i) {
    const bool ok = std::isfinite(x[i]);
    sum[i + 1] = sum[i] + (ok ? x[i] : 0.0);
    count[i + 1] = count[i] + (ok ? 1 : 0);
  }
  std::vector<double> out(n, kNaN);
  for (int i = 0; i < n; ++i) {
    const int a = std::max(0, i - half), b = std::min(n, i + half + 1);
    const int c = count[b] - count[a];
    if (c > 0 && std::isfinite(x[i])) out[i] = (sum[b] - sum[a]) / c;
  }
  return out;
}

std::string Times(double ratio) { return ratio >= 10.0 ? Format("%.0fx", ratio) : Format("%.4fx", ratio); }

int Context::GridIndex(double t) const { return static_cast<int>(std::floor((t - grid_t0_s) / grid_dt_s)); }

bool Context::Moving(int k) const {
  const double v = gnss_moving_speed_mps[k];
  return std::isfinite(v) && v > moving_threshold_mps;
}

namespace {

/// The start of the IMU data: one median interval before the first sample, whose increment
/// integrates over that interval (SPEC §3).
double ImuBegin_s(const Dataset& d, double imu_period_s) {
  return d.imu.front().time_s - (std::isfinite(imu_period_s) ? imu_period_s : 0.0);
}

/// The DGPS fixes in the local ENU frame at the first fix, m (none without fixes).
std::vector<Eigen::Vector3d> GnssEnu_m(const std::vector<GnssSample>& gnss) {
  std::vector<Eigen::Vector3d> enu_m;
  if (gnss.empty()) return enu_m;
  const geodesy::LocalEnu enu({gnss.front().lat_rad, gnss.front().lon_rad, gnss.front().height_m});
  enu_m.reserve(gnss.size());
  for (const GnssSample& g : gnss) enu_m.push_back(enu.Forward({g.lat_rad, g.lon_rad, g.height_m}));
  return enu_m;
}

/// The rest window: the alignment window clipped to the IMU data, and the LDV signal within it;
/// of a window that holds motion only the still part, up to kRestBeforeFirstSignal_s before the
/// first signal.
void FindRestWindow(const Dataset& d, double imu_begin_s, Context* c) {
  const AlignmentConfig& a = d.config.alignment;
  const double start = std::max(a.static_start_s, imu_begin_s);
  double end = std::min(a.static_end_s, d.imu.back().time_s);
  int window_rows = 0, window_signal = 0;
  for (const LdvSample& s : d.ldv.samples) {
    if (s.time_s < start || s.time_s > end) continue;
    ++window_rows;
    const bool signal = d.ldv.mode == LdvMode::kFrequencies ? (s.f1_hz > 0.0 || s.f2_hz > 0.0) : s.speed_mps > 0.0;
    if (signal) {
      ++window_signal;
      if (!std::isfinite(c->first_ldv_signal_in_window_s)) c->first_ldv_signal_in_window_s = s.time_s;
    }
  }
  c->window_ldv_signal_fraction = window_rows > 0 ? static_cast<double>(window_signal) / window_rows : 0.0;
  if (std::isfinite(c->first_ldv_signal_in_window_s) && c->window_ldv_signal_fraction > kMaxStaticLdvSignalFraction) {
    end = std::min(end, c->first_ldv_signal_in_window_s - kRestBeforeFirstSignal_s);
  }
  c->rest_start_s = start;
  c->rest_end_s = end;
}

/// The mean rotation rate and specific force over the rest window (the increments whose interval
/// lies in it), and whether it is long enough (kMinRestDuration_s) for the at-rest checks.
void RestMeans(const Dataset& d, double imu_begin_s, Context* c) {
  const double start = c->rest_start_s, end = c->rest_end_s;
  Eigen::Vector3d sum_theta = Eigen::Vector3d::Zero(), sum_v = Eigen::Vector3d::Zero();
  double sum_dt = 0.0, previous = imu_begin_s;
  for (const ImuSample& s : d.imu) {
    const double dt = s.time_s - previous;
    previous = s.time_s;
    if (s.time_s - dt < start - kRestWindowSlack_s || s.time_s > end + kRestWindowSlack_s) continue;
    sum_theta += s.dtheta_b_rad.cast<double>();
    sum_v += s.dvel_b_mps.cast<double>();
    sum_dt += dt;
  }
  c->has_rest = sum_dt >= kMinRestDuration_s;
  if (sum_dt > 0.0) {
    c->rest_omega_b_radps = sum_theta / sum_dt;
    c->rest_f_b_mps2 = sum_v / sum_dt;
  }
}

/// Latitude and height for the Earth model: the medians of the fixes in the rest window, else of
/// all fixes (unchanged without any).
void EarthModelPosition(const Dataset& d, Context* c) {
  if (d.gnss.empty()) return;
  std::vector<double> lat, h;
  for (const GnssSample& g : d.gnss) {
    if (g.time_s >= c->rest_start_s && g.time_s <= c->rest_end_s) lat.push_back(g.lat_rad), h.push_back(g.height_m);
  }
  if (lat.empty()) {
    for (const GnssSample& g : d.gnss) lat.push_back(g.lat_rad), h.push_back(g.height_m);
  }
  c->lat_rad = Median(lat);
  c->height_m = Median(h);
}

/// The grid over the IMU data: bins of kGridStep_s, wider on a drive that would need more than
/// kMaxGridBins.
void SetGrid(const Dataset& d, double imu_begin_s, Context* c) {
  c->grid_dt_s = std::max(kGridStep_s, (d.imu.back().time_s - imu_begin_s) / kMaxGridBins);
  c->grid_t0_s = imu_begin_s;
  c->grid_size = std::max(1, static_cast<int>(std::ceil((d.imu.back().time_s - imu_begin_s) / c->grid_dt_s)) + 1);
}

/// The mean rotation rate and specific force in each bin (NaN in a bin without IMU data), each
/// increment in the bin of its interval's middle.
void GridImu(const Dataset& d, double imu_begin_s, Context* c) {
  const int n = c->grid_size;
  const Eigen::Vector3d nan3 = Eigen::Vector3d::Constant(kNaN);
  std::vector<Eigen::Vector3d> theta(n, Eigen::Vector3d::Zero()), dv(n, Eigen::Vector3d::Zero());
  std::vector<double> weight(n, 0.0);
  double previous = imu_begin_s;
  for (const ImuSample& s : d.imu) {
    const double dt = s.time_s - previous;
    const int k = c->GridIndex(s.time_s - 0.5 * dt);  // the bin of the interval's middle
    previous = s.time_s;
    if (k < 0 || k >= n) continue;
    theta[k] += s.dtheta_b_rad.cast<double>();
    dv[k] += s.dvel_b_mps.cast<double>();
    weight[k] += dt;
  }
  c->omega_b_radps.assign(n, nan3);
  c->f_b_mps2.assign(n, nan3);
  for (int k = 0; k < n; ++k) {
    if (weight[k] > 0.0) c->omega_b_radps[k] = theta[k] / weight[k], c->f_b_mps2[k] = dv[k] / weight[k];
  }
}

/// The LDV rows and usable samples in each bin, their mean speed (eq. 11 at the design tilt from
/// frequencies) and mean Janus pitch term (eq. 10; frequencies only), NaN in a bin without any.
void GridLdv(const Dataset& d, Context* c) {
  const int n = c->grid_size;
  c->ldv_rows.assign(n, 0);
  c->ldv_usable.assign(n, 0);
  std::vector<double> speed_sum(n, 0.0), pitch_sum(n, 0.0);
  const double lambda = d.config.ldv.wavelength_m, tilt = d.config.ldv.design_tilt_rad;
  for (const LdvSample& s : d.ldv.samples) {
    const int k = c->GridIndex(s.time_s);
    if (k < 0 || k >= n) continue;
    ++c->ldv_rows[k];
    if (d.ldv.mode == LdvMode::kFrequencies) {
      if (s.f1_hz <= 0.0 || s.f2_hz <= 0.0) continue;
      ++c->ldv_usable[k];
      const double f1_hz = static_cast<double>(s.f1_hz), f2_hz = static_cast<double>(s.f2_hz);
      speed_sum[k] += JanusSpeed_mps(f1_hz, f2_hz, lambda, tilt);
      pitch_sum[k] += JanusPitchChange_rad(f1_hz, f2_hz, tilt);
    } else {
      if (s.speed_mps <= 0.0) continue;
      ++c->ldv_usable[k];
      speed_sum[k] += static_cast<double>(s.speed_mps);
    }
  }
  c->ldv_speed_mps.assign(n, kNaN);
  c->ldv_pitch_rad.assign(n, kNaN);
  for (int k = 0; k < n; ++k) {
    if (c->ldv_usable[k] == 0) continue;
    c->ldv_speed_mps[k] = speed_sum[k] / c->ldv_usable[k];
    if (d.ldv.mode == LdvMode::kFrequencies) c->ldv_pitch_rad[k] = pitch_sum[k] / c->ldv_usable[k];
  }
}

/// The DGPS velocity at each fix by central differences over +- half_fixes fixes, m/s (NaN at the
/// ends and across a gap).
std::vector<Eigen::Vector3d> GnssVelocityAtFixes_mps(const Dataset& d, const Context& c, int half_fixes) {
  const size_t m = d.gnss.size();
  std::vector<Eigen::Vector3d> v(m, Eigen::Vector3d::Constant(kNaN));
  for (size_t j = half_fixes; j + half_fixes < m; ++j) {
    const double span = d.gnss[j + half_fixes].time_s - d.gnss[j - half_fixes].time_s;
    if (span > 2 * half_fixes * c.gnss_period_s * kGapFactor) continue;  // across a gap
    v[j] = (c.gnss_enu_m[j + half_fixes] - c.gnss_enu_m[j - half_fixes]) / span;
  }
  return v;
}

/// The DGPS horizontal speed at each fix over +- wide_fixes fixes, m/s (NaN at the ends and across
/// a gap): the longer window that tells motion from standing.
std::vector<double> GnssWideSpeedAtFixes_mps(const Dataset& d, const Context& c, int wide_fixes) {
  const size_t m = d.gnss.size();
  std::vector<double> wide_speed(m, kNaN);
  for (size_t j = wide_fixes; j + wide_fixes < m; ++j) {
    const double span = d.gnss[j + wide_fixes].time_s - d.gnss[j - wide_fixes].time_s;
    if (span > 2 * wide_fixes * c.gnss_period_s * kGapFactor) continue;
    wide_speed[j] = (c.gnss_enu_m[j + wide_fixes] - c.gnss_enu_m[j - wide_fixes]).head<2>().norm() / span;
  }
  return wide_speed;
}

/// Moving: above kMovingSpeed_mps and above kSigmaMultiple times the wide window's speed noise,
/// sqrt(2) sigma_h / (2 wide_fixes T) for the median horizontal DGPS sigma per axis.
double MovingThreshold_mps(const Dataset& d, const Context& c, int wide_fixes) {
  std::vector<double> sigma_h;
  for (const GnssSample& g : d.gnss) sigma_h.push_back(g.sigma_enu_m.head<2>().norm() / std::sqrt(2.0));
  const double noise_multiple_mps =
      kSigmaMultiple * std::sqrt(2.0) * Median(sigma_h) / (2 * wide_fixes * c.gnss_period_s);
  return std::max(kMovingSpeed_mps, noise_multiple_mps);
}

/// The DGPS velocity and the long-window speed at the fixes, linearly onto the grid (NaN in a bin
/// between two fixes across a gap, or without at least three fixes).
void GridGnss(const Dataset& d, Context* c) {
  const int n = c->grid_size;
  c->gnss_v_enu_mps.assign(n, Eigen::Vector3d::Constant(kNaN));
  const size_t m = d.gnss.size();
  if (m >= 3 && std::isfinite(c->gnss_period_s) && c->gnss_period_s > 0.0) {
    const int half = std::max(1, static_cast<int>(std::lround(kGnssVelocityHalfWindow_s / c->gnss_period_s)));
    const std::vector<Eigen::Vector3d> v = GnssVelocityAtFixes_mps(d, *c, half);
    const int wide = std::max(1, static_cast<int>(std::lround(kGnssMovingHalfWindow_s / c->gnss_period_s)));
    const std::vector<double> wide_speed = GnssWideSpeedAtFixes_mps(d, *c, wide);
    c->moving_threshold_mps = MovingThreshold_mps(d, *c, wide);
    c->gnss_moving_speed_mps.assign(n, kNaN);
    for (size_t j = 0; j + 1 < m; ++j) {
      const double t0 = d.gnss[j].time_s, t1 = d.gnss[j + 1].time_s;
      if (t1 - t0 > c->gnss_period_s * kGapFactor) continue;
      const int k0 = std::max(0, c->GridIndex(t0)), k1 = std::min(n - 1, c->GridIndex(t1));
      for (int k = k0; k <= k1; ++k) {
        const double u = std::clamp((c->GridTime(k) - t0) / (t1 - t0), 0.0, 1.0);
        if (std::isfinite(v[j].x()) && std::isfinite(v[j + 1].x())) {
          c->gnss_v_enu_mps[k] = (1.0 - u) * v[j] + u * v[j + 1];
        }
        if (std::isfinite(wide_speed[j]) && std::isfinite(wide_speed[j + 1])) {
          c->gnss_moving_speed_mps[k] = (1.0 - u) * wide_speed[j] + u * wide_speed[j + 1];
        }
      }
    }
  }
  if (c->gnss_moving_speed_mps.empty()) c->gnss_moving_speed_mps.assign(n, kNaN);
}

}  // namespace

Context BuildContext(const Dataset& d, const InspectionFiles& files) {
  Context c;
  c.dataset = &d;
  c.files = files;
  if (!d.gnss_path.empty()) c.files.gnss = d.gnss_path;
  c.imu_period_s = MedianInterval(d.imu);
  c.ldv_period_s = MedianInterval(d.ldv.samples);
  c.gnss_period_s = MedianInterval(d.gnss);
  c.gnss_enu_m = GnssEnu_m(d.gnss);

  const double imu_begin_s = ImuBegin_s(d, c.imu_period_s);
  FindRestWindow(d, imu_begin_s, &c);
  RestMeans(d, imu_begin_s, &c);
  EarthModelPosition(d, &c);

  SetGrid(d, imu_begin_s, &c);
  GridImu(d, imu_begin_s, &c);
  GridLdv(d, &c);
  GridGnss(d, &c);
  return c;
}

}  // namespace ldvcal::inspection

namespace ldvcal {

InspectionFiles FilesOf(const std::string& directory) {
  namespace fs = std::filesystem;
  const fs::path dir(directory);
  InspectionFiles f;
  f.imu = (dir / "imu.csv").string();
  if (!fs::exists(f.imu) && fs::exists(dir / "imu.txt")) f.imu = (dir / "imu.txt").string();
  f.ldv = (dir / "ldv.csv").string();
  f.gnss = (dir / "gnss.csv").string();
  f.dataset_yaml = (dir / "dataset.yaml").string();
  return f;
}

}  // namespace ldvcal
