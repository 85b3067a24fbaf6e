#pragma once
/// \file
/// The sensor description of a dataset (dataset.yaml, SPEC §3), converted to SI on load.
/// Defaults are the SPEC's defaults (the paper's §3.1 simulation values).

#include <Eigen/Core>
#include <optional>
#include <string>

#include "ldvcal/core/units.h"

namespace ldvcal {

/// Axis convention of the body axes in imu.csv; mapped to RFU at load time.
enum class ImuAxes { kRFU, kFRD, kFLU };

struct ImuConfig {
  ImuAxes axes = ImuAxes::kRFU;
  /// 1-sigma turn-on gyro bias, rad/s (dataset.yaml: gyro_bias_dph, default 0.01 deg/h).
  double gyro_bias_radps = 0.01 * kDphToRadps;
  /// Angle random walk, rad/sqrt(s) (gyro_arw_dpsh, default 0.0005 deg/sqrt(h)).
  double gyro_arw_radpsqrts = 0.0005 * kDpshToRadpss;
  /// 1-sigma turn-on accelerometer bias, m/s^2 (accel_bias_ug, default 50 micro-g).
  double accel_bias_mps2 = 50.0 * kMicroGToMps2;
  /// Velocity random walk, m/s/sqrt(s) (accel_vrw_ugpsHz, default 20 micro-g/sqrt(Hz)).
  double accel_vrw_mpspsqrts = 20.0 * kUgpsHzToMpsps;
  // Optional error processes (SPEC §3): empty means *unknown*, not zero.
  /// 1-sigma of the first-order Gauss-Markov gyro bias wander, rad/s (gyro_bias_instability_dph).
  std::optional<double> gyro_bias_instability_radps;
  /// 1-sigma of the Gauss-Markov accelerometer bias wander, m/s^2 (accel_bias_instability_ug).
  std::optional<double> accel_bias_instability_mps2;
  /// Correlation time of both bias wanders, s (bias_correlation_s).
  std::optional<double> bias_correlation_s;
  /// 1-sigma of the gyro / accelerometer scale-factor errors, dimensionless (…_scale_factor_ppm).
  std::optional<double> gyro_scale_factor;
  std::optional<double> accel_scale_factor;
};

struct LdvConfig {
  double wavelength_m = 532.0e-9;
  double design_tilt_rad = 70.0 * kDegToRad;  ///< theta_d, angle of each beam from Y_m
  double velocity_noise_mps = 0.02;           ///< 1-sigma per combined-speed sample
  Eigen::Vector3d lever_arm_b_m = Eigen::Vector3d::Zero();  ///< LDV origin in b
  /// Per-beam frequency noise proportional to the frequency, a fraction (velocity_noise_rel):
  /// the beam's 1-sigma is sqrt(sigma_f^2 + (rel f)^2). Empty: unknown (SPEC §3).
  std::optional<double> velocity_noise_rel;
};

struct GnssConfig {
  Eigen::Vector3d lever_arm_b_m = Eigen::Vector3d::Zero();  ///< antenna in b
  /// Per-axis ENU 1-sigma used where gnss.csv has no sigma columns (sigma_m or sigma_enu_m).
  Eigen::Vector3d sigma_enu_m = Eigen::Vector3d::Constant(0.5);
  /// The time-correlated (first-order Gauss-Markov) part of the DGPS error per ENU axis, m
  /// (markov_sigma_enu_m), and its correlation time, s (markov_tau_s). The 1-sigma figures
  /// above and in gnss.csv are the total, white and correlated together. Empty: unknown.
  std::optional<Eigen::Vector3d> markov_sigma_enu_m;
  std::optional<double> markov_tau_s;
};

struct AlignmentConfig {
  double static_start_s = 0.0;  ///< the vehicle stands still from here ...
  double static_end_s = 780.0;  ///< ... to here; calibration and dead reckoning start after it
};

struct SensorConfig {
  ImuConfig imu;
  LdvConfig ldv;
  GnssConfig gnss;
  AlignmentConfig alignment;
};

}  // namespace ldvcal
