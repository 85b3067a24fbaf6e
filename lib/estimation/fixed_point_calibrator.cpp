#include "ldvcal/estimation/fixed_point_calibrator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <string>

#include "ldvcal/core/error.h"
#include "ldvcal/estimation/beam_tilt_check.h"
#include "ldvcal/core/units.h"
#include "ldvcal/estimation/kf_error_model.h"
#include "ldvcal/geodesy/coordinates.h"

namespace ldvcal {
namespace {

// Below this baseline, in units of the displacement's DGPS sigma, the angle between the two
// displacements is uncertain by more than 0.1 rad: the parameters are reported unobservable.
constexpr double kMinBaselineSigmas = 10.0;
// The passes stop when a pass changes neither parameter by more than this (rad, 2e-6 deg): far below any
// sigma the method can reach.
constexpr double kConvergedAngle_rad = 1e-8;

// Indices into dr.errors of the fixed points (FixedPointOptions::fixed_point_times_s).
std::vector<std::size_t> FixedPoints(const DeadReckoningResult& dr, const std::vector<Eigen::Vector2d>& displacement,
                                     const std::vector<double>& times_s) {
  std::vector<std::size_t> points;
  if (times_s.empty()) {
    std::size_t farthest = 0;
    for (std::size_t i = 0; i < dr.errors.size(); ++i) {
      if (displacement[i].norm() > displacement[farthest].norm()) farthest = i;
    }
    points.push_back(farthest);
    if (farthest + 1 != dr.errors.size()) points.push_back(dr.errors.size() - 1);
    return points;
  }
  for (double t : times_s) {
    if (t <= dr.summary.start_time_s || t > dr.errors.back().time_s + 1.0) {
      throw InputError("fixed-point: fixed point at " + std::to_string(t) + " s is not within the dead reckoning (" +
                       std::to_string(dr.summary.start_time_s) + ", " + std::to_string(dr.errors.back().time_s) +
                       "] s");
    }
    std::size_t best = 0;
    for (std::size_t i = 0; i < dr.errors.size(); ++i) {
      if (std::abs(dr.errors[i].time_s - t) < std::abs(dr.errors[best].time_s - t)) best = i;
    }
    points.push_back(best);
  }
  return points;
}

}  // namespace

bool FixedPointOptions::IsValid(std::string* why) const {
  if (max_passes < 1) {
    if (why) *why = "max_passes must be >= 1";
    return false;
  }
  for (double t : fixed_point_times_s) {
    if (!std::isfinite(t)) {
      if (why) *why = "fixed_point_times_s must be finite";
      return false;
    }
  }
  return alignment.IsValid(why);
}

CalibrationResult CalibrateFixedPoint(const Dataset& dataset, const FixedPointOptions& options) {
  const auto start_clock = std::chrono::steady_clock::now();
  std::string why;
  if (!options.IsValid(&why)) throw InputError("fixed-point options: " + why);

  // Iterated (docs/kalman-filter.md §8): the first pass dead-reckons with the uncalibrated LDV
  // (design tilts, no misalignment), as ref. [12]; each further pass dead-reckons with the
  // estimate so far and fits the rotation and scale that remain. The uncalibrated path is off by
  // kilometres, and on the curved Earth its own north drifts by (position error / R) tan L:
  // a rotation the planar model z_true = c z_DR does not have (0.005 deg on paper-sim). Near the
  // truth it vanishes, and the passes converge in two or three.
  LdvCalibration estimate;
  estimate.lever_arm_b_m = dataset.config.ldv.lever_arm_b_m;
  const double theta_d = dataset.config.ldv.design_tilt_rad;
  DeadReckoningOptions dr_options;
  dr_options.velocity_model = options.velocity_model;
  dr_options.output_interval_s = 0.0;  // every DGPS epoch
  dr_options.alignment = options.alignment;
  // The fixed points' geometry is the DGPS's: the dead reckoning's height, which an unmodelled
  // LDV pitch misalignment makes drift (-700 m over paper-sim), would scale its track by h / R
  // (0.001 deg of tilt on paper-sim).
  dr_options.height_source = HeightSource::kDgps;

  DeadReckoningResult dr;
  std::vector<std::size_t> points;
  std::vector<Eigen::Vector2d> true_displacement, sigma_en;
  std::complex<double> c = 1.0;
  double sum_dr2 = 0.0, sum_var = 0.0, baseline = 0.0, first_pass_scale = 1.0;
  int passes = 0;
  for (; passes < options.max_passes; ++passes) {
    dr = DeadReckon(dataset, estimate, dr_options);
    if (passes == 0) {
      // Displacements from the start, East-North metres in the start's tangent frame. The start
      // antenna position is the static DGPS mean (where the dead reckoning starts).
      const geodesy::Geodetic start_antenna =
          kf::PointAtLeverArm(dr.alignment.state, dataset.config.gnss.lever_arm_b_m);
      const geodesy::LocalEnu enu(start_antenna);
      true_displacement.resize(dr.errors.size());
      sigma_en.resize(dr.errors.size());
      std::size_t g = 0;
      for (std::size_t i = 0; i < dr.errors.size(); ++i) {
        while (g < dataset.gnss.size() && dataset.gnss[g].time_s < dr.errors[i].time_s) ++g;
        const GnssSample& fix = dataset.gnss[g];
        true_displacement[i] = enu.Forward({fix.lat_rad, fix.lon_rad, fix.height_m}).head<2>();
        sigma_en[i] = fix.sigma_enu_m.head<2>();
      }
      points = FixedPoints(dr, true_displacement, options.fixed_point_times_s);
    }
    // Least-squares rotation and scale of what is left, z_true = c z_DR.
    std::complex<double> numerator = 0.0;
    sum_dr2 = sum_var = baseline = 0.0;
    for (std::size_t i : points) {
      const Eigen::Vector2d d_true = true_displacement[i];
      const Eigen::Vector2d d_dr = d_true + dr.errors[i].error_en_m;
      const std::complex<double> z_true(d_true.x(), d_true.y()), z_dr(d_dr.x(), d_dr.y());
      numerator += std::conj(z_dr) * z_true;
      sum_dr2 += std::norm(z_dr);
      sum_var += 0.5 * sigma_en[i].squaredNorm();
      baseline = std::max(baseline, d_true.norm());
    }
    if (!(sum_dr2 > 0.0)) throw InputError("fixed-point: the dead reckoning does not move from the start");
    c = numerator / sum_dr2;
    // The dead reckoning's speed is k = cos(theta_true) / cos(theta_estimate) of the truth:
    // cos(theta_true) = cos(theta_estimate) / |c|.
    const double k = 1.0 / std::abs(c);
    if (passes == 0) first_pass_scale = k;
    const double theta_estimate = theta_d + estimate.tilt_error_beam1_rad;
    const double dtheta = std::acos(std::clamp(k * std::cos(theta_estimate), -1.0, 1.0)) - theta_d;
    const double step_psi = std::arg(c);
    const double step_theta = dtheta - estimate.tilt_error_beam1_rad;
    estimate.heading_misalignment_rad += step_psi;
    estimate.tilt_error_beam1_rad = estimate.tilt_error_beam2_rad = dtheta;
    if (std::abs(step_psi) < kConvergedAngle_rad && std::abs(step_theta) < kConvergedAngle_rad) {
      ++passes;
      break;
    }
  }
  const AlignmentResult& alignment = dr.alignment;
  const double psi = estimate.heading_misalignment_rad;
  const double dtheta = estimate.tilt_error_beam1_rad;

  // Error budget (docs/kalman-filter.md §8).
  // (1) The alignment's heading error rotates the whole path.
  const double sigma_alignment = alignment.heading_sigma_rad;
  // (2) The vertical gyro bias left after the alignment turns the heading at eps_U: the path's
  //     rotation is its distance-weighted mean, eps_U times the distance-weighted mean time.
  const Eigen::Matrix3d P_gyro = alignment.covariance.block<3, 3>(alignment_state::kGyroBias, alignment_state::kGyroBias);
  const Eigen::Vector3d up_row = alignment.state.q_n_b.toRotationMatrix().row(2).transpose();
  const double sigma_eps_up = std::sqrt(up_row.dot(P_gyro * up_row));
  const std::size_t last = *std::max_element(points.begin(), points.end());
  double sum_t_dd = 0.0, sum_dd = 0.0;
  for (std::size_t i = 1; i <= last; ++i) {
    const double dd = dr.errors[i].distance_m - dr.errors[i - 1].distance_m;
    sum_t_dd += (dr.errors[i].time_s - dr.summary.start_time_s) * dd;
    sum_dd += dd;
  }
  const double mean_time = sum_dd > 0.0 ? sum_t_dd / sum_dd : 0.0;
  const double sigma_drift = sigma_eps_up * mean_time;
  // (3) DGPS at the fixed points: per component of c, var = sigma^2 / sum |z_DR|^2 (the start's
  //     static mean is known to sigma / sqrt(N), negligible).
  const double sigma_c = std::sqrt(sum_var / static_cast<double>(points.size()) / sum_dr2);
  const double sigma_position = sigma_c / std::abs(c);
  // (4) The LDV's white speed noise integrated along the path (along-track only: scale).
  const double dt_ldv = dataset.ldv.samples.size() > 1
                            ? (dataset.ldv.samples.back().time_s - dataset.ldv.samples.front().time_s) /
                                  (dataset.ldv.samples.size() - 1)
                            : 0.0;
  const double along_track_sigma =
      dataset.config.ldv.velocity_noise_mps * dt_ldv * std::sqrt(static_cast<double>(dr.summary.ldv_samples_used));
  const double sigma_scale_ldv = baseline > 0.0 ? along_track_sigma / baseline : 0.0;

  const double sigma_psi = std::sqrt(sigma_alignment * sigma_alignment + sigma_drift * sigma_drift +
                                     sigma_position * sigma_position);
  // At convergence |c| = 1: cos(theta) = k cos(theta_estimate) gives d theta = -cot(theta) dk.
  const double sigma_scale = std::hypot(sigma_c, sigma_scale_ldv);
  const double sigma_dtheta = sigma_scale / std::tan(theta_d + dtheta);

  CalibrationResult result;
  result.method = "fixed-point";
  const bool observable = baseline >= kMinBaselineSigmas * std::sqrt(sum_var / points.size());
  CalibrationParameter heading{"heading_misalignment_deg", psi * kRadToDeg, sigma_psi * kRadToDeg, observable};
  CalibrationParameter tilt{"tilt_error_deg", dtheta * kRadToDeg, sigma_dtheta * kRadToDeg, observable};
  result.parameters = {heading, tilt};
  result.covariance_names = {heading.name, tilt.name};
  result.covariance = Eigen::Matrix2d::Zero();
  result.covariance(0, 0) = heading.sigma * heading.sigma;
  result.covariance(1, 1) = tilt.sigma * tilt.sigma;
  if (!observable) {
    result.warnings.push_back("fixed-point: baseline " + std::to_string(baseline) +
                              " m is too short for the DGPS sigma; the calibration is not observable");
  }
  result.calibration.heading_misalignment_rad = psi;
  result.calibration.tilt_error_beam1_rad = dtheta;
  result.calibration.tilt_error_beam2_rad = dtheta;
  result.calibration.lever_arm_b_m = dataset.config.ldv.lever_arm_b_m;
  // What the method (paper ref. [12]: dead reckoning against fixed points) takes as known.
  const auto vector_m = [](const Eigen::Vector3d& v) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "[%.4g, %.4g, %.4g] m", v.x(), v.y(), v.z());
    return std::string(buf);
  };
  result.assumptions = {
      "equal beam tilt errors: tilt_error_deg is the scale of the combined Janus speed (paper eq. 11), the "
      "beams' mean",
      "pitch and roll misalignment 0 (not estimated: the dead reckoning is horizontal)",
      "LDV wavelength and design tilt as given: an error in either shows as tilt_error_deg (the speed scale)",
      "LDV lever arm held at " + vector_m(dataset.config.ldv.lever_arm_b_m) + " in b (given, not estimated)",
      "DGPS antenna lever arm held at " + vector_m(dataset.config.gnss.lever_arm_b_m) + " in b (given, not estimated)",
      "no LDV time offset (not modelled)",
      "the static alignment's heading and gyro biases hold over the dead reckoning (their sigma is in the "
      "heading's); no IMU scale-factor errors",
  };
  const BeamTiltCheck tilts = CheckBeamTilts(dataset.ldv, dataset.config.ldv.wavelength_m,
                                             dataset.config.ldv.design_tilt_rad, dtheta);
  if (tilts.available) {
    result.summary["beam_tilt_check_half_difference_deg"] = tilts.half_difference_rad * kRadToDeg;
    result.summary["beam_tilt_check_sigma_deg"] = tilts.sigma_rad * kRadToDeg;
    if (tilts.unequal) {
      result.warnings.push_back("fixed-point: " + UnequalTiltsMessage(tilts) +
                                ". tilt_error_deg is their mean (the combined speed sees the mean to first order)");
    }
  }
  result.summary["fixed_points"] = static_cast<double>(points.size());
  result.summary["displacement_m"] = baseline;
  result.summary["distance_m"] = dr.errors[last].distance_m;
  result.summary["last_fixed_point_time_s"] = dr.errors[last].time_s;
  result.summary["scale_uncalibrated_over_true"] = first_pass_scale;
  result.summary["passes"] = passes;
  result.summary["sigma_heading_alignment_deg"] = sigma_alignment * kRadToDeg;
  result.summary["sigma_heading_gyro_drift_deg"] = sigma_drift * kRadToDeg;
  result.summary["sigma_heading_position_deg"] = sigma_position * kRadToDeg;
  result.runtime_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_clock).count();
  return result;
}

}  // namespace ldvcal
