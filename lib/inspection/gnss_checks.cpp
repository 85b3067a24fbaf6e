// The DGPS: its declared sigma against its scatter at rest and against the noise of the track
// (each fix against the cubic through its four neighbours), outliers, heights in feet (the
// vertical speed against the one the IMU's pitch and the LDV speed give, and the vertical
// noise against the horizontal), and the lever arms as far as the data show them.

#include <algorithm>
#include <cmath>
#include <numeric>

#include "checks.h"
#include "ldvcal/geodesy/earth.h"
#include "ldvcal/inspection/thresholds.h"

namespace ldvcal::inspection {
namespace {

const char* const kAxis[] = {"E", "N", "U"};
bool Near(double ratio, double factor) { return std::abs(ratio / factor - 1.0) < kUnitFactorTolerance; }

// The prediction of the middle of five equally spaced points from the cubic through the other
// four: (-p0 + 4 p1 + 4 p3 - p4) / 6; its error variance for white noise is (1 + 34/36) sigma^2.
constexpr double kCubicResidualScale = 1.3944333775567925;  // sqrt(1 + 34/36)

struct TrackNoise {
  Eigen::Vector3d ratio = Eigen::Vector3d::Constant(kNaN);  // robust sigma of z per axis
  int outliers = 0;
  int tested = 0;
};

TrackNoise TrackNoiseOf(const Context& c) {
  const std::vector<GnssSample>& g = c.dataset->gnss;
  TrackNoise t;
  if (g.size() < 5 || !std::isfinite(c.gnss_period_s)) return t;
  const size_t n = g.size();
  std::vector<Eigen::Vector3d> z(n, Eigen::Vector3d::Constant(kNaN));
  std::vector<double> axis_z[3];
  for (size_t k = 2; k + 2 < n; ++k) {
    bool regular = true;
    for (size_t i = k - 2; i < k + 2; ++i) {
      const double dt = g[i + 1].time_s - g[i].time_s;
      regular = regular && std::abs(dt / c.gnss_period_s - 1.0) < 0.1;
    }
    if (!regular) continue;
    const Eigen::Vector3d predicted =
        (-c.gnss_enu_m[k - 2] + 4.0 * c.gnss_enu_m[k - 1] + 4.0 * c.gnss_enu_m[k + 1] - c.gnss_enu_m[k + 2]) / 6.0;
    z[k] = (c.gnss_enu_m[k] - predicted).cwiseQuotient(g[k].sigma_enu_m) / kCubicResidualScale;
    for (int a = 0; a < 3; ++a) axis_z[a].push_back(z[k][a]);
  }
  t.tested = static_cast<int>(axis_z[0].size());
  if (t.tested < 20) return t;
  for (int a = 0; a < 3; ++a) t.ratio[a] = RobustSigma(axis_z[a]);
  // An outlier is a local maximum of |z| beyond the threshold (its neighbours see 2/3 of it).
  for (size_t k = 2; k + 2 < n; ++k) {
    const double m = z[k].cwiseAbs().maxCoeff();
    if (!(m > kOutlierSigma)) continue;
    const double before = std::isfinite(z[k - 1].x()) ? z[k - 1].cwiseAbs().maxCoeff() : 0.0;
    const double after = std::isfinite(z[k + 1].x()) ? z[k + 1].cwiseAbs().maxCoeff() : 0.0;
    if (m >= before && m >= after) ++t.outliers;
  }
  return t;
}

void CheckScatterAtRest(const Context& c, std::vector<CheckResult>* out, Eigen::Vector3d* rest_ratio) {
  const std::vector<GnssSample>& g = c.dataset->gnss;
  std::vector<double> axis[3], sigma[3];
  for (size_t j = 0; j < g.size(); ++j) {
    if (g[j].time_s < c.rest_start_s || g[j].time_s > c.rest_end_s) continue;
    for (int a = 0; a < 3; ++a) axis[a].push_back(c.gnss_enu_m[j][a]), sigma[a].push_back(g[j].sigma_enu_m[a]);
  }
  const std::string name = "gnss_sigma_at_rest";
  if (static_cast<int>(axis[0].size()) < kMinRestFixes) {
    out->push_back(Make(name, CheckStatus::kOk, c.files.gnss,
                        Format("DGPS scatter at rest not determinable: %zu fixes in the rest window", axis[0].size())));
    return;
  }
  Eigen::Vector3d scatter, declared;
  std::vector<CheckValue> values;
  for (int a = 0; a < 3; ++a) {
    scatter[a] = RobustSigma(axis[a]);
    declared[a] = Median(sigma[a]);
    (*rest_ratio)[a] = scatter[a] / declared[a];
    values.push_back({std::string("scatter_") + kAxis[a], scatter[a], "m"});
    values.push_back({std::string("sigma_") + kAxis[a], declared[a], "m"});
  }
  const std::string finding = Format("DGPS scatter at rest E/N/U %.3g/%.3g/%.3g m against its sigma %.3g/%.3g/%.3g m "
                                     "(ratios %.2f/%.2f/%.2f, %zu fixes)",
                                     scatter.x(), scatter.y(), scatter.z(), declared.x(), declared.y(), declared.z(),
                                     rest_ratio->x(), rest_ratio->y(), rest_ratio->z(), axis[0].size());
  const double worst = rest_ratio->maxCoeff(), best = rest_ratio->minCoeff();
  if (worst > kMaxSigmaRatio) {
    out->push_back(Make(name, CheckStatus::kWarning, c.files.gnss,
                        finding + ": sigma optimistic (noise.gnss_sigma_scale, noise.gnss_sigma_floor_enu_m)?", values));
  } else if (best < 1.0 / kMaxSigmaRatio) {
    out->push_back(Make(name, CheckStatus::kWarning, c.files.gnss,
                        finding + ": sigma pessimistic, or the error mostly slow (time-correlated)?", values));
  } else {
    out->push_back(Make(name, CheckStatus::kOk, c.files.gnss, finding, values));
  }
}

void CheckTrack(const Context& c, const TrackNoise& t, std::vector<CheckResult>* out) {
  const std::string name = "gnss_track_noise";
  if (t.tested < 20) {
    out->push_back(Make(name, CheckStatus::kOk, c.files.gnss, "DGPS track noise not determinable: too few regular fixes"));
    return;
  }
  const double share = static_cast<double>(t.outliers) / t.tested;
  std::vector<CheckValue> values = {{"ratio_E", t.ratio.x(), "-"}, {"ratio_N", t.ratio.y(), "-"},
                                    {"ratio_U", t.ratio.z(), "-"}, {"outliers", static_cast<double>(t.outliers), "-"},
                                    {"outlier_fraction", share, "-"}};
  const std::string finding =
      Format("DGPS fixes scatter about the track by %.2f/%.2f/%.2f times their sigma (E/N/U), %d of %d beyond %.0f sigma",
             t.ratio.x(), t.ratio.y(), t.ratio.z(), t.outliers, t.tested, kOutlierSigma);
  if (t.ratio.maxCoeff() > kMaxSigmaRatio) {
    out->push_back(Make(name, CheckStatus::kWarning, c.files.gnss,
                        finding + ": sigma optimistic (noise.gnss_sigma_scale, noise.gnss_sigma_floor_enu_m)?", values));
  } else if (share > kMaxOutlierFraction) {
    out->push_back(Make(name, CheckStatus::kWarning, c.files.gnss,
                        finding + ": outliers (the smoother's robust loss rejects them; check the receiver's fix type)",
                        values));
  } else {
    out->push_back(Make(name, CheckStatus::kOk, c.files.gnss, finding, values));
  }
}

void CheckHeights(const Context& c, const TrackNoise& t, const Eigen::Vector3d& rest_ratio,
                  std::vector<CheckResult>* out) {
  const std::string name = "gnss_height_units";
  // The vertical speed the IMU's pitch and the LDV speed give: v sin(pitch), with the pitch of
  // body +Y from the specific force less the along-track acceleration, sin(pitch) =
  // (f_y - dv/dt) / g. Regressed with v (the constant mount pitch) against the DGPS's dh/dt.
  const int n = c.grid_size;
  const double dt = c.grid_dt_s;
  const int w = static_cast<int>(std::lround(1.0 / dt));
  std::vector<double> speed(n, kNaN), f_y(n), v_up(n);
  for (int k = 0; k < n; ++k) {
    speed[k] = c.ldv_speed_mps[k];
    f_y[k] = c.f_b_mps2[k].y();
    v_up[k] = c.gnss_v_enu_mps[k].z();
  }
  const std::vector<double> smooth_speed = MovingAverage(speed, w);
  const std::vector<double> smooth_f = MovingAverage(MovingAverage(f_y, w), w);
  const std::vector<double> smooth_up = MovingAverage(v_up, 2 * w);
  const double g = geodesy::Gravity_n(c.lat_rad, c.height_m).norm();
  const int h = w / 2;
  double s11 = 0, s12 = 0, s22 = 0, s1y = 0, s2y = 0, syy = 0;
  int bins = 0;
  for (int k = h; k + h < n; ++k) {
    const double v = smooth_speed[k];
    if (!(v > kMinRatioSpeed_mps) || !(c.GnssSpeed(k) > kMinRatioSpeed_mps)) continue;
    const double accel = (smooth_speed[k + h] - smooth_speed[k - h]) / (2 * h * dt);
    const double x1 = v * (smooth_f[k] - accel) / g, x2 = v, y = smooth_up[k];
    if (!std::isfinite(x1) || !std::isfinite(y) || !std::isfinite(accel)) continue;
    s11 += x1 * x1, s12 += x1 * x2, s22 += x2 * x2, s1y += x1 * y, s2y += x2 * y, syy += y * y, ++bins;
  }
  const double det = s11 * s22 - s12 * s12;
  double gain = kNaN, gain_sigma = kNaN;
  // The part of the pitch signal that the mount-pitch term (v) does not explain, RMS.
  const double signal_rms = bins > 0 && s22 > 0 ? std::sqrt(std::max(0.0, s11 - s12 * s12 / s22) / bins) : 0.0;
  if (bins > 200 && det > 0) {
    gain = (s22 * s1y - s12 * s2y) / det;
    const double b = (s11 * s2y - s12 * s1y) / det;
    const double residual = syy - 2 * gain * s1y - 2 * b * s2y + gain * gain * s11 + 2 * gain * b * s12 + b * b * s22;
    // The bins are correlated over the 2-s smoothing: count one independent value per 2 s.
    const double independent = bins * dt / 2.0;
    const double variance = std::max(residual, 0.0) / std::max(1.0, bins - 2.0);
    gain_sigma = std::sqrt(variance * s22 / det * bins / std::max(1.0, independent));
  }
  const double horizontal = 0.5 * (t.ratio.x() + t.ratio.y());
  const double vertical_excess = t.ratio.z() / horizontal;
  std::vector<CheckValue> values = {{"height_gain", gain, "-"}, {"height_gain_sigma", gain_sigma, "-"},
                                    {"pitch_speed_rms", signal_rms, "m/s"},
                                    {"vertical_noise_excess", vertical_excess, "-"},
                                    {"rest_ratio_U", rest_ratio.z(), "-"}};
  const double median_height = c.height_m;
  if (median_height < kMinHeight_m || median_height > kMaxHeight_m) {
    out->push_back(Make(name, CheckStatus::kWarning, c.files.gnss,
                        Format("height %.0f m is no road's: height_m in feet, or not ellipsoidal?", median_height), values));
    return;
  }
  if (std::isfinite(gain_sigma) && gain_sigma < kMaxHeightGainSigma && signal_rms >= kMinPitchSpeedRms_mps) {
    const std::string finding =
        Format("DGPS heights change %.2f +- %.2f times the vertical speed the IMU pitch and the LDV speed give", gain,
               gain_sigma);
    if (std::abs(gain - 1.0) <= std::max(kSigmaMultiple * gain_sigma, 0.3)) {
      out->push_back(Make(name, CheckStatus::kOk, c.files.gnss, finding, values));
    } else if (Near(gain, kFeetPerMetre)) {
      out->push_back(Make(name, CheckStatus::kError, c.files.gnss, finding + ": height_m in feet, not metres?", values));
    } else {
      out->push_back(Make(name, CheckStatus::kWarning, c.files.gnss,
                          finding + ": height_m scaled (not metres?) or the IMU's Y axis not forward?", values));
    }
    return;
  }
  // No grade to see: the vertical noise against the horizontal (feet make it 3.28 times).
  if (std::isfinite(vertical_excess) && Near(vertical_excess, kFeetPerMetre) && t.ratio.z() > 2.0) {
    out->push_back(Make(name, CheckStatus::kWarning, c.files.gnss,
                        Format("DGPS heights scatter %.2fx more, against their sigma, than the horizontal: height_m in "
                               "feet, or sigma_u optimistic?",
                               vertical_excess),
                        values));
    return;
  }
  out->push_back(Make(name, CheckStatus::kOk, c.files.gnss,
                      Format("height units: vertical noise %.2fx the horizontal's (against sigma); the drive's grades "
                             "do not determine the height scale",
                             vertical_excess),
                      values));
}

void CheckLeverArms(const Context& c, std::vector<CheckResult>* out) {
  const SensorConfig& s = c.dataset->config;
  const std::string name = "gnss_lever_arm";
  for (const auto& [what, arm] : {std::pair<std::string, Eigen::Vector3d>{"ldv", s.ldv.lever_arm_b_m},
                                  std::pair<std::string, Eigen::Vector3d>{"gnss", s.gnss.lever_arm_b_m}}) {
    if (arm.norm() > kMaxLeverArm_m) {
      out->push_back(Make(what + "_lever_arm_size", CheckStatus::kWarning, c.files.dataset_yaml,
                          Format("%s.lever_arm_b_m [%.3g, %.3g, %.3g] is %.3g m long, no car's: millimetres entered as "
                                 "metres?",
                                 what.c_str(), arm.x(), arm.y(), arm.z(), arm.norm()),
                          {{"length", arm.norm(), "m"}}));
    }
  }
  // The antenna's forward lever arm l_y turns the DGPS course off the body heading by
  // atan(r l_y / v) in a turn at yaw rate r (v_antenna = v + omega x l): per moving segment,
  // course - integrated gyro yaw = constant + l_y r / v.
  const double earth_up = geodesy::kEarthRate_radps * std::sin(c.lat_rad);
  double sxx = 0, sxy = 0, syy = 0, turned = 0;
  int bins = 0;
  int k = 0;
  while (k < c.grid_size) {
    std::vector<double> x, y;
    double yaw = 0.0, unwrapped = 0.0, last = kNaN, low = 0.0, high = 0.0;
    for (; k < c.grid_size; ++k) {
      const Eigen::Vector3d& v = c.gnss_v_enu_mps[k];
      const double speed = v.head<2>().norm();
      if (!(speed > 2 * kMinRatioSpeed_mps) || !std::isfinite(c.omega_b_radps[k].z())) break;
      // The yaw at the bin's middle, where the DGPS course is taken: half a bin (25 ms) off
      // would read as a lever arm of v * 25 ms (0.5 m at 20 m/s).
      const double rate = c.omega_b_radps[k].z() - earth_up;
      const double yaw_mid = yaw + 0.5 * rate * c.grid_dt_s;
      yaw += rate * c.grid_dt_s;
      const double course = std::atan2(-v.x(), v.y());
      if (std::isfinite(last)) unwrapped += std::remainder(course - last, 2 * kPi);
      last = course;
      low = std::min(low, unwrapped), high = std::max(high, unwrapped);
      x.push_back(rate / speed);
      y.push_back(unwrapped - yaw_mid);
    }
    ++k;
    if (x.size() < 40) continue;
    turned += high - low;
    const double mx = std::accumulate(x.begin(), x.end(), 0.0) / x.size();
    const double my = std::accumulate(y.begin(), y.end(), 0.0) / y.size();
    for (size_t i = 0; i < x.size(); ++i) {
      sxx += (x[i] - mx) * (x[i] - mx), sxy += (x[i] - mx) * (y[i] - my), syy += (y[i] - my) * (y[i] - my);
    }
    bins += static_cast<int>(x.size());
  }
  const double declared = s.gnss.lever_arm_b_m.y();
  std::vector<CheckValue> values = {{"declared_forward", declared, "m"}, {"turned", turned * kRadToDeg, "deg"}};
  if (turned < kMinTurn_rad || sxx <= 0 || bins < 100) {
    out->push_back(Make(name, CheckStatus::kOk, c.files.dataset_yaml,
                        Format("gnss.lever_arm_b_m not determinable: %.0f deg turned while moving", turned * kRadToDeg),
                        values));
    return;
  }
  const double estimate = sxy / sxx;
  const double residual = std::max(0.0, syy - estimate * sxy) / std::max(1, bins - 1);
  // Bins are correlated over the DGPS velocity's 1-s window: one independent value per second.
  const double sigma = std::sqrt(residual / sxx * (1.0 / c.grid_dt_s));
  values.push_back({"estimated_forward", estimate, "m"});
  values.push_back({"estimated_forward_sigma", sigma, "m"});
  const std::string finding = Format("the DGPS course in turns puts the antenna %.2f +- %.2f m ahead of the IMU "
                                     "(gnss.lever_arm_b_m y = %.2f m)",
                                     estimate, sigma, declared);
  if (sigma > kMaxLeverArmSigma_m) {
    out->push_back(Make(name, CheckStatus::kOk, c.files.dataset_yaml,
                        Format("gnss.lever_arm_b_m not determinable: the turns give its forward part to +- %.1f m", sigma),
                        values));
  } else if (std::abs(estimate - declared) > std::max(kSigmaMultiple * sigma, kMinLeverArmDifference_m)) {
    out->push_back(Make(name, CheckStatus::kWarning, c.files.dataset_yaml,
                        finding + ": gnss.lever_arm_b_m wrong (axes X right, Y forward, Z up of the IMU)?", values));
  } else {
    out->push_back(Make(name, CheckStatus::kOk, c.files.dataset_yaml, finding, values));
  }
}

}  // namespace

void CheckGnss(const Context& c, std::vector<CheckResult>* out) {
  Eigen::Vector3d rest_ratio = Eigen::Vector3d::Constant(kNaN);
  CheckScatterAtRest(c, out, &rest_ratio);
  const TrackNoise track = TrackNoiseOf(c);
  CheckTrack(c, track, out);
  CheckHeights(c, track, rest_ratio, out);
  CheckLeverArms(c, out);
}

}  // namespace ldvcal::inspection
