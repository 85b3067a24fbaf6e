// The IMU's axes in motion: the vehicle's speed changes (from the LDV, else the DGPS) must be
// sensed along body +Y (RFU forward), and its turns (the DGPS course) by the gyro about +Z with
// gain +1. At rest only the vertical is seen; these see forward and the sense of rotation.

#include <algorithm>
#include <cmath>
#include <numeric>

#include "checks.h"
#include "ldvcal/geodesy/earth.h"
#include "ldvcal/inspection/thresholds.h"

namespace ldvcal::inspection {
namespace {

// Along-track acceleration of the reference speed (LDV where it has a signal, else DGPS) on
// the grid, and the IMU's specific force smoothed to the same band; NaN where undefined.
struct AccelSignals {
  std::vector<double> a_ref_mps2, f_x_mps2, f_y_mps2;
  std::string source;
};

AccelSignals Accelerations(const Context& c) {
  const int n = c.grid_size;
  const int w = std::max(1, static_cast<int>(std::lround(kAccelSmoothing_s / c.grid_dt_s)));
  int ldv_bins = 0, moving = 0;
  for (int k = 0; k < n; ++k) {
    if (!c.Moving(k)) continue;
    ++moving;
    if (std::isfinite(c.ldv_speed_mps[k])) ++ldv_bins;
  }
  const bool use_ldv = moving > 0 && ldv_bins > moving / 2;
  std::vector<double> speed(n, kNaN);
  for (int k = 0; k < n; ++k) {
    if (use_ldv) {
      // The LDV speed, and 0 where standing (no signal, DGPS still), so that starts count.
      speed[k] = std::isfinite(c.ldv_speed_mps[k]) ? c.ldv_speed_mps[k]
                 : (c.ldv_rows[k] > 0 && !c.Moving(k) && std::isfinite(c.GnssSpeed(k))) ? 0.0
                                                                                           : kNaN;
    } else {
      speed[k] = c.GnssSpeed(k);
    }
  }
  const std::vector<double> smooth = MovingAverage(speed, w);
  AccelSignals s;
  s.source = use_ldv ? c.files.ldv : c.files.gnss;
  s.a_ref_mps2.assign(n, kNaN);
  std::vector<double> fx(n), fy(n);
  for (int k = 0; k < n; ++k) fx[k] = c.f_b_mps2[k].x(), fy[k] = c.f_b_mps2[k].y();
  // The central difference over +-w/2 bins is a moving average of width w of the derivative:
  // the specific force gets the same two averages.
  const int h = std::max(1, w / 2);
  for (int k = h; k + h < n; ++k) {
    s.a_ref_mps2[k] = (smooth[k + h] - smooth[k - h]) / (2 * h * c.grid_dt_s);
  }
  s.f_x_mps2 = MovingAverage(MovingAverage(fx, w), 2 * h);
  s.f_y_mps2 = MovingAverage(MovingAverage(fy, w), 2 * h);
  return s;
}

void CheckForwardAxis(const Context& c, std::vector<CheckResult>* out) {
  const AccelSignals s = Accelerations(c);
  double n = 0, sa = 0, sx = 0, sy = 0, saa = 0, sax = 0, say = 0;
  for (int k = 0; k < c.grid_size; ++k) {
    const double a = s.a_ref_mps2[k], x = s.f_x_mps2[k], y = s.f_y_mps2[k];
    if (!std::isfinite(a) || !std::isfinite(x) || !std::isfinite(y)) continue;
    n += 1, sa += a, sx += x, sy += y, saa += a * a, sax += a * x, say += a * y;
  }
  const std::string name = "imu_axes_in_motion";
  const double var_a = n > 1 ? saa - sa * sa / n : 0.0;
  const double energy = var_a * c.grid_dt_s;
  std::vector<CheckValue> values = {{"accel_energy", energy, "m^2/s^3"}};
  if (energy < kMinAccelEnergy_m2ps3) {
    out->push_back(Make(name, CheckStatus::kOk, c.files.imu,
                        Format("forward axis not determinable: too few speed changes (%.2g m^2/s^3 < %.0f)", energy,
                               kMinAccelEnergy_m2ps3),
                        values));
    return;
  }
  const double gx = (sax - sa * sx / n) / var_a, gy = (say - sa * sy / n) / var_a;
  const double angle = std::atan2(gx, gy);  // 0: +Y; > 0 toward +X (right)
  values.push_back({"response_x", gx, "-"});
  values.push_back({"response_y", gy, "-"});
  values.push_back({"forward_axis_angle", angle * kRadToDeg, "deg"});
  const std::string finding =
      Format("speed changes (from %s) are sensed along [%.2f, %.2f] in the body X-Y plane, %.1f deg from +Y (forward)",
             s.source.c_str(), gx / std::hypot(gx, gy), gy / std::hypot(gx, gy), angle * kRadToDeg);
  const double off = std::abs(angle);
  if (off <= kMaxForwardAxisWarning_rad) {
    out->push_back(Make(name, CheckStatus::kOk, c.files.imu, finding, values));
  } else if (off <= kMaxForwardAxisError_rad) {
    out->push_back(Make(name, CheckStatus::kWarning, c.files.imu,
                        finding + ": the IMU mounted this far off the vehicle's axis?", values));
  } else {
    const std::string declared = ImuAxesName(c.dataset->config.imu.axes);
    std::string cause;
    if (std::abs(angle - kPi / 2) < kPi / 4) {
      cause = declared == "RFU" ? "forward is +X: FLU or FRD data declared RFU (dataset.yaml imu.axes)?"
                                : "forward is +X: the axes of imu.csv are not imu.axes " + declared + "?";
    } else if (std::abs(angle + kPi / 2) < kPi / 4) {
      cause = "forward is -X: the axes of imu.csv are not imu.axes " + declared + "?";
    } else {
      cause = "forward is -Y: imu.csv's horizontal axes reversed (not imu.axes " + declared + ")?";
    }
    out->push_back(Make(name, CheckStatus::kError, c.files.imu, finding + ": " + cause, values));
  }
}

void CheckYawRate(const Context& c, std::vector<CheckResult>* out) {
  const double earth_up = geodesy::kEarthRate_radps * std::sin(c.lat_rad);
  double sxx = 0, sxy = 0, syy = 0, turned = 0;
  int k = 0;
  while (k < c.grid_size) {
    // One moving segment: consecutive bins above kMinRatioSpeed_mps with IMU and DGPS.
    std::vector<double> course, yaw;
    double integrated = 0.0, last_course = kNaN, unwrapped = 0.0;
    for (; k < c.grid_size; ++k) {
      const Eigen::Vector3d& v = c.gnss_v_enu_mps[k];
      const double speed = v.head<2>().norm();
      if (!(speed > kMinRatioSpeed_mps) || !std::isfinite(c.omega_b_radps[k].z())) break;
      const double rate = c.omega_b_radps[k].z() - earth_up;
      const double at_middle = integrated + 0.5 * rate * c.grid_dt_s;  // where the course is taken
      integrated += rate * c.grid_dt_s;
      const double heading = std::atan2(-v.x(), v.y());  // SPEC yaw: counter-clockwise from North
      if (std::isfinite(last_course)) unwrapped += std::remainder(heading - last_course, 2 * kPi);
      last_course = heading;
      course.push_back(unwrapped);
      yaw.push_back(at_middle);
    }
    ++k;
    if (course.size() < 20) continue;
    const double mc = std::accumulate(course.begin(), course.end(), 0.0) / course.size();
    const double my = std::accumulate(yaw.begin(), yaw.end(), 0.0) / yaw.size();
    for (size_t i = 0; i < course.size(); ++i) {
      sxx += (yaw[i] - my) * (yaw[i] - my);
      sxy += (yaw[i] - my) * (course[i] - mc);
      syy += (course[i] - mc) * (course[i] - mc);
    }
    turned += *std::max_element(course.begin(), course.end()) - *std::min_element(course.begin(), course.end());
  }
  const std::string name = "imu_yaw_rate_sign";
  std::vector<CheckValue> values = {{"turned", turned * kRadToDeg, "deg"}};
  if (turned < kMinTurn_rad || sxx <= 0.0) {
    out->push_back(Make(name, CheckStatus::kOk, c.files.imu,
                        Format("gyro yaw against the DGPS course not determinable: %.0f deg turned while moving", turned * kRadToDeg),
                        values));
    return;
  }
  const double gain = sxy / sxx;
  const double correlation = sxy / std::sqrt(sxx * syy);
  values.push_back({"gain", gain, "-"});
  values.push_back({"correlation", correlation, "-"});
  const std::string finding = Format("the DGPS course follows the gyro's yaw about +Z with gain %.3f (%.0f deg turned)",
                                     gain, turned * kRadToDeg);
  if (std::abs(gain - 1.0) <= kYawGainTolerance) {
    out->push_back(Make(name, CheckStatus::kOk, c.files.imu, finding, values));
  } else if (gain < 0.0) {
    out->push_back(Make(name, CheckStatus::kError, c.files.imu,
                        finding + ": the gyro turns the wrong way: Z axis or gyro sign reversed (imu.axes " +
                            std::string(ImuAxesName(c.dataset->config.imu.axes)) + " wrong?)",
                        values));
  } else {
    out->push_back(Make(name, CheckStatus::kWarning, c.files.imu,
                        finding + " (expected 1): gyro scale wrong, or Z not near the vertical?", values));
  }
}

}  // namespace

void CheckImuInMotion(const Context& c, std::vector<CheckResult>* out) {
  CheckForwardAxis(c, out);
  CheckYawRate(c, out);
}

}  // namespace ldvcal::inspection
