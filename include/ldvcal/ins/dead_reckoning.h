#pragma once
/// \file
/// LDV + gyro dead reckoning (paper §3.2, Figs. 8, 10, 11) and its error against DGPS.
///
/// From the end of the static alignment (ldvcal/ins/alignment.h) the attitude is carried by the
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
#include <limits>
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
};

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
/// compared with DGPS. The LDV lever arm comes from options.lever_arm_source; the calibration's
/// time_offset_s shifts the LDV samples (a sample stamped t measured at t - time_offset_s), as
/// the simulator's ldv.time_offset_s defines it. Throws InputError
/// for invalid options, or when there is no IMU, LDV or DGPS data after the static period.
DeadReckoningResult DeadReckon(const Dataset& dataset, const LdvCalibration& calibration,
                               const DeadReckoningOptions& options = {});

}  // namespace ldvcal
