#pragma once
/// \file
/// LDV + gyro dead reckoning (paper §3.2, Figs. 8, 10, 11) and its error against DGPS.
///
/// From the end of the static alignment (ldvcal/ins/alignment.h), with its attitude or one given
/// (DeadReckoningOptions::initial_attitude, e.g. the batch smoother's), the attitude is carried by the
/// gyros alone (ldvcal::UpdateAttitude with the Earth and transport rates, two-sample coning;
/// the alignment's gyro bias estimate removed) and the position by the LDV velocity in n:
///   v_n = C_n_b C_b_m (v_m - P (C_m_b (omega_eb_b x l_LDV))),
/// with v_m the calibrated LDV velocity in m (LdvVelocityModel), C_b_m = Rz(heading) Rx(pitch)
/// Ry(roll) of the calibration (SPEC §2), and P keeping the components of the LDV's lever-arm
/// velocity that v_m measures (Y_m, and Z_m for the beam-plane model): the lateral velocity is
/// zero at the IMU origin, the no-side-slip point (as in the filter, docs/kalman-filter.md §3.1).
/// Positions integrate the velocity by the trapezoidal rule between LDV samples. The DGPS is
/// used only to start (the static mean position) and to measure the error, with the antenna
/// lever arm.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "ldvcal/estimation/calibration_result.h"
#include "ldvcal/ins/alignment.h"
#include "ldvcal/ins/nav_state.h"
#include "ldvcal/io/dataset.h"

namespace ldvcal {

/// What of the LDV's output the dead reckoning uses as its velocity in m.
enum class LdvVelocityModel {
  /// The paper's: the Janus speed of eq. 11 (with the calibrated tilts) along Y_m, eq. 13. The
  /// body's vertical motion in m enters as sqrt(1 + (v_z/v_y)^2) - 1 (eq. 12).
  kJanusSpeed,
  /// Both beam-plane components (v_y, v_z) from eqs. 8-9 solved exactly with the calibrated
  /// tilts: exact for any motion in the Y_m-Z_m plane (needs frequencies, not v_mps).
  kJanusBeamPlane,
  /// Beam 1 alone along Y_m (eq. 3 with its calibrated tilt): the paper's "LDV subsystem",
  /// sensitive to pitch changes (eq. 6).
  kSingleBeam,
};

/// "janus", "janus-beam-plane" or "single-beam".
const char* LdvVelocityModelName(LdvVelocityModel model);

/// Where the dead reckoning takes the LDV lever arm from.
enum class LeverArmSource {
  kDataset,      ///< dataset.yaml ldv.lever_arm_b_m (the calibration did not estimate it)
  kCalibration,  ///< LdvCalibration::lever_arm_b_m (estimated, e.g. ldv_lever_arm_*_m)
};

/// Where the dead reckoning's height comes from. The height only scales the horizontal metres
/// into latitude and longitude (R + h), but an LDV pitch misalignment the calibration does not
/// model tilts the LDV velocity and makes a dead-reckoned height drift (0.5 deg at 20 m/s:
/// -0.17 m/s), which then scales the horizontal track by h / R.
enum class HeightSource {
  kDeadReckoned,  ///< integrated from the vertical component of the LDV velocity in n
  kDgps,          ///< the DGPS antenna height (interpolated) minus the lever arm's Up part
};

struct DeadReckoningOptions {
  LdvVelocityModel velocity_model = LdvVelocityModel::kJanusSpeed;
  LeverArmSource lever_arm_source = LeverArmSource::kDataset;
  HeightSource height_source = HeightSource::kDeadReckoned;
  /// Spacing of the error time series (s): the first DGPS epoch at or after each multiple.
  /// The summary's maximum uses every DGPS epoch.
  double output_interval_s = 1.0;
  /// A "no signal" LDV sample (zero frequency or zero speed) after a speed below this (m/s)
  /// means the vehicle stands still (velocity 0); after a faster one it is a dropout, bridged by
  /// the trapezoid between the valid samples around it.
  double standstill_speed_mps = 0.5;
  /// Remove the alignment's gyro bias estimate from the increments (its North component is
  /// observable at rest).
  bool use_alignment_gyro_bias = true;
  /// Two-sample coning correction in the attitude update.
  bool coning = true;
  AlignmentOptions alignment;
  /// Attitude at the start (C_n_b as q_n_b) known from elsewhere instead of the static
  /// alignment's: the batch smoother's own (AttitudeFromTrajectory on calibrate's
  /// <stem>_trajectory.csv), or the truth of a simulation. Called once with the alignment's state
  /// at the end of the static period, which still gives the start time and position. Empty
  /// (default): the static alignment's attitude, as SPEC §4 and the paper (§3.2) dead-reckon
  /// (docs/alignment.md §6).
  std::function<Eigen::Quaterniond(const NavState& aligned)> initial_attitude;
  /// Gyro bias removed from the increments during the dead reckoning (rad/s, body) instead of the
  /// alignment's estimate: with initial_attitude from the smoother, the smoother's own bias, so that
  /// its attitude is carried on with the bias it was solved with. Empty: the alignment's (or
  /// none, use_alignment_gyro_bias = false).
  std::optional<Eigen::Vector3d> gyro_bias_b_radps;

  bool IsValid(std::string* why) const;
};

/// One DGPS epoch of the comparison.
struct DeadReckoningErrorRow {
  double time_s = 0.0;
  double distance_m = 0.0;                               ///< travelled since the start
  Eigen::Vector2d error_en_m = Eigen::Vector2d::Zero();  ///< DR antenna - DGPS, East/North
  double horizontal_error_m = 0.0;
};

struct DeadReckoningSummary {
  double start_time_s = 0.0, end_time_s = 0.0;
  double distance_m = 0.0;                  ///< horizontal path length of the dead reckoning
  double max_horizontal_error_m = 0.0;      ///< over all DGPS epochs
  double max_error_time_s = 0.0;
  double final_horizontal_error_m = 0.0;    ///< at the last DGPS epoch
  double max_error_percent = 0.0;           ///< of the distance travelled
  double final_error_percent = 0.0;
  int ldv_samples_used = 0;
  int ldv_dropouts = 0;                     ///< no-signal samples bridged while moving
  int dgps_epochs = 0;
  LdvVelocityModel velocity_model = LdvVelocityModel::kJanusSpeed;
};

struct DeadReckoningResult {
  DeadReckoningSummary summary;
  std::vector<DeadReckoningErrorRow> errors;  ///< every output_interval_s
  /// Dead-reckoned IMU state at the same epochs (velocity from the LDV).
  std::vector<NavState> trajectory;
  AlignmentResult alignment;
  /// Attitude the dead reckoning started from (options.initial_attitude's or the alignment's), and
  /// the gyro bias it removed from the increments (rad/s, body).
  Eigen::Quaterniond initial_q_n_b = Eigen::Quaterniond::Identity();
  Eigen::Vector3d gyro_bias_b_radps = Eigen::Vector3d::Zero();
};

/// Largest spacing (s) of the trajectory samples around the time AttitudeFromTrajectory
/// interpolates at. The smoother's nodes are 2 s apart (SmootherOptions::node_interval_s) and the
/// vehicle stands still at the end of the static period, where the dead reckoning starts, so
/// nlerp there is exact; 10 s admits coarser nodes, and refuses a trajectory with a gap there
/// (an outage, a file cut short) rather than interpolating an attitude across a drive.
inline constexpr double kMaxAttitudeInterpolationSpan_s = 10.0;
/// Largest horizontal distance (m) between the trajectory's position at the start and the
/// alignment's (the static DGPS mean): the smoother's differs by centimetres (paper-sim seed 1:
/// its node at 780 s is 3 mm from the truth, the alignment's position 9 cm); farther than this,
/// the file is not this drive's (a drive from the same parking place gets through: `deadreckon`
/// warns of its heading instead).
inline constexpr double kMaxTrajectoryStartOffset_m = 10.0;

/// Attitude C_n_b (as q_n_b) at start.time_s from a trajectory with truth.csv's columns (the truth
/// of a simulation, or `ldvcal calibrate --method smoother`'s <stem>_trajectory.csv): nlerp
/// between the samples around it. Throws InputError naming `source` when the trajectory does not
/// reach start.time_s, its samples around it are more than kMaxAttitudeInterpolationSpan_s apart,
/// or its position there is more than kMaxTrajectoryStartOffset_m from start.position.
Eigen::Quaterniond AttitudeFromTrajectory(const std::vector<TruthSample>& trajectory, const NavState& start,
                                          const std::string& source);

/// Calibrated velocity of the LDV origin in m from one sample (m/s), with the calibrated tilts
/// th_i = th_d + dth_i. Frequencies: (v_y, v_z) solve f1 = 2 (v_y cos th1 - v_z sin th1) / lambda,
/// f2 = 2 (v_y cos th2 + v_z sin th2) / lambda (eqs. 8-9); kJanusBeamPlane returns [0, v_y, v_z],
/// kJanusSpeed [0, |(v_y, v_z)|, 0] (eq. 11, which it equals for equal tilts), kSingleBeam
/// [0, lambda f1 / (2 cos th1), 0] (eq. 3). Combined-speed mode (ldv.csv v_mps, eq. 11 at the
/// design tilt): [0, v cos th_d / cos(th_d + mean tilt error), 0] for every model. Returns false
/// for a "no signal" sample (a zero frequency used, or a zero speed).
bool CalibratedLdvVelocity_m(const LdvSample& sample, LdvMode mode, const LdvConfig& config,
                             const LdvCalibration& calibration, LdvVelocityModel model,
                             Eigen::Vector3d* v_m_mps);

/// Sets options->alignment.known_gyro_bias_b_radps (and its sigma) from a calibration that
/// estimated the gyro biases (calibration.json gyro_bias_{x,y,z}_dph, observable, with a sigma:
/// the batch smoother's), so that the static alignment is no longer limited by the turn-on
/// bias's eps_E / (Omega cos L) (docs/alignment.md §5). Returns false and leaves the options
/// unchanged when the calibration holds no usable gyro bias (the filters' and fixed point's).
bool UseCalibratedGyroBias(const CalibrationResult& calibration, DeadReckoningOptions* options);

/// Dead reckoning over the dataset from the end of the static period (dataset.yaml alignment),
/// from the alignment's attitude or options.initial_attitude's, compared with DGPS. The LDV lever
/// arm comes from options.lever_arm_source; the calibration's
/// time_offset_s shifts the LDV samples (a sample stamped t measured at t - time_offset_s), as
/// the simulator's ldv.time_offset_s defines it. Throws InputError
/// for invalid options, or when there is no IMU, LDV or DGPS data after the static period.
DeadReckoningResult DeadReckon(const Dataset& dataset, const LdvCalibration& calibration,
                               const DeadReckoningOptions& options = {});

}  // namespace ldvcal
