// At rest: the mean rotation rate and specific force of the still part of dataset.yaml's
// alignment window against the Earth's rate and normal gravity, in magnitude and direction
// (Groves 2013 §5.6: at rest the gyros sense omega_ie and the accelerometers -g). Magnitudes
// catch unit and scale errors, the direction of the specific force catches the axis
// convention, and the Earth's rate's elevation above the horizontal plane (which is the
// latitude, Groves eq. 5.41) catches a latitude of the wrong sign.

#include <algorithm>
#include <cmath>

#include "checks.h"
#include "ldvcal/geodesy/earth.h"
#include "ldvcal/inspection/thresholds.h"
#include "ldvcal/io/dataset.h"

namespace ldvcal::inspection {
namespace {

bool Near(double ratio, double factor) { return std::abs(ratio / factor - 1.0) < kUnitFactorTolerance; }

std::string RateText(double rate_radps) {
  return rate_radps < 1e-3 ? Format("%.4g deg/h", rate_radps * kRadToDeg * kSecondsPerHour)
                           : Format("%.3g deg/s", rate_radps * kRadToDeg);
}

void CheckRotationRate(const Context& c, std::vector<CheckResult>* out) {
  const ImuConfig& imu = c.dataset->config.imu;
  const double duration_s = c.rest_end_s - c.rest_start_s;
  const double sigma_radps = std::hypot(imu.gyro_bias_radps, imu.gyro_arw_radpsqrts / std::sqrt(duration_s));
  const double tolerance_radps = kSigmaMultiple * std::sqrt(3.0) * sigma_radps;
  const double earth = geodesy::kEarthRate_radps;
  const double rate = c.rest_omega_b_radps.norm();
  const double ratio = rate / earth;
  std::vector<CheckValue> values = {{"rate_at_rest", rate * kRadToDeg * kSecondsPerHour, "deg/h"},
                                    {"earth_rate", earth * kRadToDeg * kSecondsPerHour, "deg/h"},
                                    {"ratio_to_earth_rate", ratio, "-"},
                                    {"tolerance", tolerance_radps * kRadToDeg * kSecondsPerHour, "deg/h"},
                                    {"rest_duration", duration_s, "s"}};
  const std::string finding = Format("rotation rate at rest %s, %s the Earth's rate at %s", RateText(rate).c_str(),
                                     Times(ratio).c_str(), LatitudeText(c.lat_rad).c_str());
  const std::string name = "imu_rotation_rate_at_rest";
  if (std::abs(rate - earth) <= tolerance_radps) {
    out->push_back(Make(name, CheckStatus::kOk, c.files.imu, finding, values));
    return;
  }
  const double dt = c.imu_period_s;
  std::string cause;
  if (Near(ratio, kRadToDeg)) cause = "dtheta in degrees, not radians?";
  else if (Near(ratio, 1.0 / dt)) cause = "dtheta holds rates (rad/s), not angle increments (rad)?";
  else if (Near(ratio, kRadToDeg / dt)) cause = "dtheta holds rates in deg/s, not angle increments in rad?";
  else if (Near(ratio, kRadToDeg * kSecondsPerHour / dt)) cause = "dtheta holds rates in deg/h?";
  if (!cause.empty()) {
    out->push_back(Make(name, CheckStatus::kError, c.files.imu, finding + ": " + cause, values));
  } else if (ratio > kMaxRateRatio || (ratio < 1.0 / kMaxRateRatio && tolerance_radps < 0.5 * earth)) {
    out->push_back(Make(name, CheckStatus::kError, c.files.imu,
                        finding + ": gyro units or scale wrong, or the vehicle not at rest in the alignment window?",
                        values));
  } else {
    out->push_back(Make(name, CheckStatus::kWarning, c.files.imu,
                        finding + Format(" (declared gyro bias %.3g deg/h allows %s): gyro bias larger than declared "
                                         "(imu.gyro_bias_dph), or the vehicle not quite at rest?",
                                         imu.gyro_bias_radps * kRadToDeg * kSecondsPerHour,
                                         RateText(tolerance_radps).c_str()),
                        values));
  }
}

void CheckSpecificForce(const Context& c, std::vector<CheckResult>* out) {
  const ImuConfig& imu = c.dataset->config.imu;
  const double duration_s = c.rest_end_s - c.rest_start_s;
  const double g = geodesy::Gravity_n(c.lat_rad, c.height_m).norm();
  const double sigma = std::hypot(imu.accel_bias_mps2, imu.accel_vrw_mpspsqrts / std::sqrt(duration_s));
  const double tolerance = kSigmaMultiple * std::sqrt(3.0) * sigma + kGravityAnomalyFraction * g;
  const double f = c.rest_f_b_mps2.norm();
  const double ratio = f / g;
  std::vector<CheckValue> values = {{"specific_force_at_rest", f, "m/s^2"},
                                    {"normal_gravity", g, "m/s^2"},
                                    {"ratio_to_gravity", ratio, "-"},
                                    {"tolerance", tolerance, "m/s^2"}};
  const std::string finding =
      Format("specific force at rest %.5g m/s^2, %s normal gravity %.5g m/s^2 at %s", f, Times(ratio).c_str(), g,
             LatitudeText(c.lat_rad).c_str());
  const std::string name = "imu_specific_force_at_rest";
  if (std::abs(f - g) <= tolerance) {
    out->push_back(Make(name, CheckStatus::kOk, c.files.imu, finding, values));
    return;
  }
  const double dt = c.imu_period_s;
  std::string cause;
  if (Near(ratio, 1.0 / kStandardGravity_mps2)) cause = "dvel in units of g, not m/s?";
  else if (Near(ratio, 1.0 / dt)) cause = "dvel holds accelerations (m/s^2), not velocity increments (m/s)?";
  else if (Near(ratio, 1.0 / (kStandardGravity_mps2 * dt))) cause = "dvel holds accelerations in g, not velocity increments?";
  else if (Near(ratio, kFeetPerMetre)) cause = "dvel in ft/s, not m/s?";
  if (!cause.empty()) {
    out->push_back(Make(name, CheckStatus::kError, c.files.imu, finding + ": " + cause, values));
  } else if (std::abs(ratio - 1.0) > kMaxGravityError) {
    out->push_back(Make(name, CheckStatus::kError, c.files.imu,
                        finding + ": accelerometer units or scale wrong, or the vehicle not at rest?", values));
  } else {
    out->push_back(Make(name, CheckStatus::kWarning, c.files.imu,
                        finding + Format(" (allowed %.3g m/s^2): accelerometer bias larger than declared "
                                         "(imu.accel_bias_ug)?", tolerance),
                        values));
  }
}

void CheckGravityDirection(const Context& c, std::vector<CheckResult>* out) {
  const Eigen::Vector3d up_b = c.rest_f_b_mps2.normalized();  // at rest f = -g points up
  const double tilt = std::acos(std::clamp(up_b.z(), -1.0, 1.0));
  std::vector<CheckValue> values = {{"up_x", up_b.x(), "-"}, {"up_y", up_b.y(), "-"}, {"up_z", up_b.z(), "-"},
                                    {"tilt_from_z", tilt * kRadToDeg, "deg"}};
  const std::string declared = ImuAxesName(c.dataset->config.imu.axes);
  const std::string finding = Format("specific force at rest along [%.3f, %.3f, %.3f] in the body frame (RFU after "
                                     "imu.axes %s), %.1f deg from +Z (up)",
                                     up_b.x(), up_b.y(), up_b.z(), declared.c_str(), tilt * kRadToDeg);
  const std::string name = "imu_axes_at_rest";
  if (tilt <= kMaxRestTiltWarning_rad) {
    out->push_back(Make(name, CheckStatus::kOk, c.files.imu, finding, values));
  } else if (tilt <= kMaxRestTiltError_rad) {
    out->push_back(Make(name, CheckStatus::kWarning, c.files.imu,
                        finding + ": the IMU tilted this much, or parked on a steep slope?", values));
  } else if (up_b.z() < -std::cos(kMaxRestTiltError_rad)) {
    const std::string cause = declared == "RFU"   ? "forward-right-down (FRD) data declared RFU (dataset.yaml imu.axes)?"
                              : declared == "FRD" ? "RFU or FLU data declared FRD (dataset.yaml imu.axes)?"
                                                  : "FRD data declared FLU (dataset.yaml imu.axes)?";
    out->push_back(Make(name, CheckStatus::kError, c.files.imu, finding + ": Z points down: " + cause, values));
  } else {
    int axis = 0;
    up_b.cwiseAbs().maxCoeff(&axis);
    const std::string along = std::string(up_b[axis] > 0 ? "+" : "-") + "XYZ"[axis];
    out->push_back(Make(name, CheckStatus::kError, c.files.imu,
                        finding + ": up is along " + along + ": the axes of imu.csv are not imu.axes " + declared +
                            " (X right, Y forward, Z up after mapping)?",
                        values));
  }
}

void CheckEarthRateDirection(const Context& c, std::vector<CheckResult>* out) {
  const ImuConfig& imu = c.dataset->config.imu;
  const double duration_s = c.rest_end_s - c.rest_start_s;
  const double sigma_radps = std::hypot(imu.gyro_bias_radps, imu.gyro_arw_radpsqrts / std::sqrt(duration_s));
  const double earth = geodesy::kEarthRate_radps;
  const double rate = c.rest_omega_b_radps.norm();
  // The angle a bias of kSigmaMultiple sigma per axis turns the Earth's rate by, rad.
  const double tolerance = kSigmaMultiple * std::sqrt(3.0) * sigma_radps / earth + kLatitudeSlack_rad;
  const Eigen::Vector3d up_b = c.rest_f_b_mps2.normalized();
  const double elevation = rate > 0 ? std::asin(std::clamp(c.rest_omega_b_radps.dot(up_b) / rate, -1.0, 1.0)) : 0.0;
  std::vector<CheckValue> values = {{"earth_rate_elevation", elevation * kRadToDeg, "deg"},
                                    {"gnss_latitude", c.lat_rad * kRadToDeg, "deg"},
                                    {"tolerance", tolerance * kRadToDeg, "deg"}};
  const std::string name = "earth_rate_direction_at_rest";
  const std::string finding = Format("the Earth's rate at rest %.1f deg %s the horizontal, the DGPS latitude %s",
                                     std::abs(elevation) * kRadToDeg, elevation >= 0 ? "above" : "below",
                                     LatitudeText(c.lat_rad).c_str());
  // Determinable only where the declared gyro resolves the Earth's rate's direction. A scale
  // error (degrees for radians) leaves the direction as it is, so it is decided on regardless.
  if (tolerance > kPi / 4) {
    out->push_back(Make(name, CheckStatus::kOk, c.files.gnss,
                        finding + ": not determinable (the declared gyro bias hides the Earth's rate's direction)",
                        values));
    return;
  }
  if (std::abs(elevation - c.lat_rad) <= tolerance) {
    out->push_back(Make(name, CheckStatus::kOk, c.files.gnss, finding, values));
  } else if (std::abs(elevation + c.lat_rad) <= tolerance && std::abs(c.lat_rad) > tolerance) {
    out->push_back(Make(name, CheckStatus::kError, c.files.gnss,
                        Format("latitude %s, but the Earth's rate at rest is %.1f deg %s the horizontal, as at %s: "
                               "latitude sign wrong (or a gyro sign in imu.csv)?",
                               LatitudeText(c.lat_rad).c_str(), std::abs(elevation) * kRadToDeg,
                               elevation >= 0 ? "above" : "below", LatitudeText(elevation).c_str()),
                        values));
  } else {
    out->push_back(Make(name, CheckStatus::kWarning, c.files.imu,
                        finding + Format(" (allowed %.1f deg): gyro bias larger than declared, or not at rest?",
                                         tolerance * kRadToDeg),
                        values));
  }
}

}  // namespace

void CheckAtRest(const Context& c, std::vector<CheckResult>* out) {
  if (!c.has_rest) {
    out->push_back(Make("imu_at_rest", CheckStatus::kWarning, c.files.dataset_yaml,
                        Format("alignment window %.1f-%.1f s holds less than %.0f s of still IMU data: the at-rest "
                               "checks (units, axes, latitude) cannot run",
                               c.dataset->config.alignment.static_start_s, c.dataset->config.alignment.static_end_s,
                               kMinRestDuration_s)));
    return;
  }
  CheckRotationRate(c, out);
  CheckSpecificForce(c, out);
  CheckGravityDirection(c, out);
  CheckEarthRateDirection(c, out);
}

}  // namespace ldvcal::inspection
