#pragma once
/// \file
/// Initial alignment of the strapdown INS on a vehicle standing still (SPEC §3 dataset.yaml
/// alignment.static_start_s .. static_end_s):
///  1. coarse analytic alignment: levelling from the mean specific force, gyrocompassing (yaw)
///     from the mean angular rate in the levelled frame (Groves 2013 §5.6; Titterton & Weston
///     2004, "initial alignment" chapter);
///  2. fine alignment: a zero-velocity Kalman filter over the whole static period, closed loop on
///     the strapdown mechanization, on the phi-angle error model restricted to a vehicle at rest,
///     states [phi_E phi_N phi_U | dV_E dV_N | eps_x eps_y eps_z | nabla_x nabla_y] (the same
///     definitions and order as the calibration filter, ldvcal/estimation/kf_error_model.h, with
///     the position errors left out: the position is known from DGPS).
/// On a vehicle at rest the East gyro bias cannot be told from a heading error: the heading error
/// settles at eps_E / (Omega_ie cos L) (yaw error yaw_computed - yaw_true = +eps_E / (Omega cos L),
/// phi_U = -eps_E / (Omega cos L)); the horizontal accelerometer biases likewise settle into
/// tilt errors nabla / g. The covariance returned carries these correlations so that a filter
/// started from it can separate them once the vehicle moves. Derivation and measured accuracy:
/// docs/alignment.md.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "ldvcal/core/units.h"
#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/ins/mechanization.h"
#include "ldvcal/ins/nav_state.h"
#include "ldvcal/io/dataset.h"
#include "ldvcal/math/rotation.h"
#include "ldvcal/sensors/measurements.h"
#include "ldvcal/sensors/sensor_config.h"

namespace ldvcal {

/// Fine-alignment error state layout.
namespace alignment_state {
inline constexpr int kNumStates = 10;
inline constexpr int kAttitude = 0;    ///< phi_E, phi_N, phi_U (rad)
inline constexpr int kVelocity = 3;    ///< dV_E, dV_N (m/s)
inline constexpr int kGyroBias = 5;    ///< eps_x, eps_y, eps_z (rad/s), body frame
inline constexpr int kAccelBias = 8;   ///< nabla_x, nabla_y (m/s^2), body frame
}  // namespace alignment_state

using AlignmentCovariance = Eigen::Matrix<double, alignment_state::kNumStates, alignment_state::kNumStates>;

/// Discrete transition and process noise of a linear error model x_dot = F x + w with constant F
/// and white-noise covariance density Qc over dt_s, to third order in F dt (docs/kalman-filter.md
/// §4): Phi = I + A + A^2/2 + A^3/6 (A = F dt);
/// Q = Qc dt + (F Qc + Qc F^T) dt^2/2 + (F^2 Qc + 2 F Qc F^T + Qc F^2T) dt^3/6.
/// Shared by the fine alignment and the calibration filter.
template <int N>
void DiscretizeLinearModel(const Eigen::Matrix<double, N, N>& F, const Eigen::Matrix<double, N, N>& Qc,
                           double dt_s, Eigen::Matrix<double, N, N>* Phi, Eigen::Matrix<double, N, N>* Q) {
  using Matrix = Eigen::Matrix<double, N, N>;
  const Matrix A = F * dt_s;
  const Matrix A2 = A * A;
  *Phi = Matrix::Identity() + A + 0.5 * A2 + A2 * A / 6.0;
  const Matrix FQ = F * Qc;
  const Matrix F2Q = F * FQ;
  const Matrix FQFt = FQ * F.transpose();
  *Q = Qc * dt_s + (FQ + FQ.transpose()) * (dt_s * dt_s / 2.0) +
       (F2Q + 2.0 * FQFt + F2Q.transpose()) * (dt_s * dt_s * dt_s / 6.0);
}

/// Result of the analytic coarse alignment.
struct CoarseAlignment {
  Eigen::Matrix3d C_n_b = Eigen::Matrix3d::Identity();
  EulerAngles euler;
  /// Expected 1-sigma errors from the dataset's sensor description (rad): tilt from the
  /// accelerometer bias and velocity random walk, heading from the gyro bias and angle random
  /// walk through eps / (Omega cos L).
  double tilt_sigma_rad = 0.0;
  double heading_sigma_rad = 0.0;
};

/// Coarse alignment from the mean specific force f (m/s^2) and mean angular rate omega (rad/s)
/// sensed at rest, body frame: roll = atan2(-f_x, f_z), pitch = atan2(f_y, hypot(f_x, f_z))
/// (C_n_b = Rz Rx Ry, f_b = C_b_n [0, 0, g]); then omega levelled, omega_l = Rx(pitch) Ry(roll)
/// omega = Rz(yaw)^T [0, Omega cos L, Omega sin L], gives yaw = atan2(omega_l_x, omega_l_y).
/// The sigmas are left at 0 (see CoarseAlignFromImu).
CoarseAlignment CoarseAlign(const Eigen::Vector3d& mean_f_ib_b_mps2, const Eigen::Vector3d& mean_omega_ib_b_radps);

struct AlignmentOptions {
  /// Interval between zero-velocity updates of the fine alignment (s); also the spacing of the
  /// returned trajectory and history.
  double update_interval_s = 0.1;
  /// 1-sigma of the zero-velocity pseudo-measurement (m/s): how still the vehicle stands
  /// (engine vibration, people moving). The default covers a parked car with the engine running.
  double zero_velocity_sigma_mps = 0.005;
  /// Prior 1-sigma of the fine alignment around the coarse solution (rad). Deliberately much
  /// wider than the coarse errors, so that the fine alignment, which uses the same data, does
  /// not count them twice; the coarse attitude is only its linearisation point.
  double prior_tilt_sigma_rad = 1.0e-3;
  double prior_heading_sigma_rad = 1.0 * kDegToRad;
  /// Mechanization settings; the vertical channel is always held at the known height.
  MechanizationOptions mechanization;
  /// A gyro bias known from elsewhere, body frame (rad/s): e.g. the batch smoother's estimate
  /// over a calibration drive (calibration.json gyro_bias_{x,y,z}_dph). It is removed from the
  /// increments of the coarse and the fine alignment, and the fine alignment's bias prior becomes
  /// known_gyro_bias_sigma_radps instead of the dataset's turn-on sigma, so that the heading is
  /// no longer limited by eps_E / (Omega cos L) of the turn-on bias but by the known bias's sigma
  /// and the angle random walk (docs/alignment.md §4). Empty (default): not used.
  std::optional<Eigen::Vector3d> known_gyro_bias_b_radps;
  /// 1-sigma of known_gyro_bias_b_radps per body axis (rad/s); used only with it, must be > 0.
  Eigen::Vector3d known_gyro_bias_sigma_radps = Eigen::Vector3d::Zero();

  bool IsValid(std::string* why) const;
};

/// One fine-alignment epoch, for plots and docs/alignment.md.
struct AlignmentHistoryRow {
  double time_s = 0.0;
  EulerAngles euler;                    ///< closed-loop attitude (rad)
  Eigen::Vector3d phi_sigma_rad = Eigen::Vector3d::Zero();  ///< 1-sigma of phi_E, phi_N, phi_U
  Eigen::Vector3d gyro_bias_b_radps = Eigen::Vector3d::Zero();  ///< estimate so far
};

struct AlignmentResult {
  /// Closed-loop navigation state at the end of the static period (time = the last IMU epoch
  /// at or before static_end_s): attitude, zero-ish velocity, the known position.
  NavState state;
  /// Covariance of the error of `state` and of the bias estimates, alignment_state order.
  AlignmentCovariance covariance = AlignmentCovariance::Zero();
  /// Bias estimates (already removed from the increments during the fine alignment), body
  /// frame; accel z is 0 (not estimated).
  Eigen::Vector3d gyro_bias_b_radps = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias_b_mps2 = Eigen::Vector3d::Zero();
  CoarseAlignment coarse;
  /// Closed-loop states at the fine alignment's update epochs (after each update).
  std::vector<NavState> trajectory;
  std::vector<AlignmentHistoryRow> history;
  /// Index in the IMU series of the first sample after `state.time_s`: where a navigator that
  /// starts from `state` continues.
  std::size_t next_imu_index = 0;
  /// 1-sigma heading error from the covariance (rad), and its physical limit for the
  /// configured gyro bias, sigma_eps / (Omega_ie cos L) (rad).
  double heading_sigma_rad = 0.0;
  double heading_limit_rad = 0.0;
  int zero_velocity_updates = 0;
};

/// Coarse alignment over the samples with time in (start_s, end_s], with the expected errors of
/// CoarseAlignment filled from `imu_config` and the averaging time.
/// gyro_bias_b_radps (rad/s) is removed from the mean rate first (a known bias; zero: none).
CoarseAlignment CoarseAlignFromImu(const std::vector<ImuSample>& imu, double start_s, double end_s,
                                   double lat_rad, const ImuConfig& imu_config,
                                   const Eigen::Vector3d& gyro_bias_b_radps = Eigen::Vector3d::Zero());

/// Coarse and fine alignment over (static_start_s, static_end_s] at the known IMU position.
/// Throws InputError if the static period holds fewer than two update intervals of IMU data or
/// the options are invalid.
AlignmentResult Align(const std::vector<ImuSample>& imu, const geodesy::Geodetic& imu_position,
                      const ImuConfig& imu_config, double static_start_s, double static_end_s,
                      const AlignmentOptions& options = {});

/// Align() for a dataset: the IMU position is the mean DGPS antenna position over the static
/// period moved by the antenna lever arm (with the coarse attitude); the static period from
/// dataset.config.alignment. Throws InputError if no DGPS sample falls in the static period.
AlignmentResult AlignDataset(const Dataset& dataset, const AlignmentOptions& options = {});

/// Mean DGPS antenna position over [start_s, end_s] (geodetic average of nearby points, exact to
/// below a millimetre for a vehicle at rest), its standard error per ENU axis (m), and the
/// number of samples. Returns 0 samples if none falls in the interval.
struct MeanPosition {
  geodesy::Geodetic position;
  Eigen::Vector3d sigma_enu_m = Eigen::Vector3d::Zero();
  int samples = 0;
};
MeanPosition MeanGnssPosition(const std::vector<GnssSample>& gnss, double start_s, double end_s);

}  // namespace ldvcal
