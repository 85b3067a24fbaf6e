#pragma once
/// \file
/// The paper's Kalman-filter calibration (Wang et al. 2019, §2.2, eqs. 15-20): a 14-state
/// closed-loop error-state filter on the strapdown mechanization (ldvcal/ins), started from the
/// static alignment (ldvcal/ins/alignment.h), that estimates the LDV heading misalignment
/// phi_m_psi and the mean beam tilt error dtheta together with the INS errors and IMU biases.
/// State and measurement model: ldvcal/estimation/kf_error_model.h; derivation, processing order
/// and the choices made where the paper is silent: docs/kalman-filter.md.
///
/// Two variants:
///  - kPaperA ("kf", method A): DGPS position and DGPS-derived velocity as the reference; the
///    observations are the INS velocity error, the INS position error and the LDV velocity error
///    (LDV-derived velocity minus the DGPS velocity), paper eq. 20. The DGPS velocity comes from a
///    least-squares line through the INS-minus-DGPS position residuals of a window of
///    `dgps_window_samples` consecutive fixes, used once per window: its noise follows from the
///    fixes' sigmas and is uncorrelated with the window's mean position and with other windows.
///  - kVelocityDifferenceC ("kf-veldiff", method C, paper ref. [13]): the INS-minus-LDV velocity
///    difference is the only LDV observation (averaged over each update interval); the DGPS
///    position is kept as an observation (each fix on its own) unless
///    `veldiff_use_dgps_position` is false, and no DGPS velocity is formed.
/// Sign conventions: heading misalignment as SPEC §2 (C_b_m = Rz(psi), psi > 0 = LDV forward axis
/// counter-clockwise of the IMU's); tilt error = true tilt - design (> 0 makes the uncorrected
/// speed read low by ~tan(theta_d) dtheta).

#include <Eigen/Core>
#include <string>
#include <vector>

#include "ldvcal/core/progress.h"
#include "ldvcal/core/units.h"
#include "ldvcal/estimation/calibration_result.h"
#include "ldvcal/ins/alignment.h"
#include "ldvcal/ins/nav_state.h"
#include "ldvcal/ins/stop_detection.h"
#include "ldvcal/io/dataset.h"

namespace ldvcal {

enum class KalmanVariant {
  kPaperA,               ///< "kf": DGPS position + DGPS-derived velocity reference (method A)
  kVelocityDifferenceC,  ///< "kf-veldiff": INS - LDV velocity difference (method C)
};

/// "kf" or "kf-veldiff" (the CalibrationResult::method and the CLI's --method).
const char* KalmanMethodName(KalmanVariant variant);

struct KalmanOptions {
  KalmanVariant variant = KalmanVariant::kPaperA;
  /// Covariance propagation interval (s), also the spacing of KalmanRun::trajectory and, for
  /// method C, the averaging interval of the LDV observation. The mechanization runs at the IMU
  /// rate. 0.1 s: F changes little within it (the vehicle turns at most ~0.5 deg), and the
  /// whole paper-sim drive then runs in well under a second.
  double update_interval_s = 0.1;
  /// Method A: DGPS fixes per velocity window (consecutive, no gap over twice the nominal
  /// period). At 10 Hz, 10 fixes give one velocity and one position observation per second.
  int dgps_window_samples = 10;
  /// Prior 1-sigma of the LDV parameters (rad). Wide: the filter must find them from the data.
  double initial_heading_misalignment_sigma_rad = 3.0 * kDegToRad;
  double initial_tilt_error_sigma_rad = 3.0 * kDegToRad;
  /// Initial guesses of the LDV parameters (rad): where the closed-loop estimate starts.
  double initial_heading_misalignment_rad = 0.0;
  double initial_tilt_error_rad = 0.0;
  /// 1-sigma across the LDV's direction of travel (m/s per sample). The LDV measures only a
  /// speed; across the track its velocity is exact up to unmodelled effects (side slip, the
  /// m frame's yaw jitter). 0 trusts it fully; the default, a tenth of paper-sim's speed noise,
  /// is a floor for real vehicles that changes sigma(heading) by 1 % on the test drive.
  double ldv_cross_track_sigma_mps = 0.002;
  /// Length of the centred least-squares line through the DGPS antenna heights that holds the
  /// vertical channel (height and vertical velocity), s.
  double height_smoothing_window_s = 10.0;
  /// Method C only: keep the DGPS position observation.
  bool veldiff_use_dgps_position = true;
  /// Spacing of KalmanRun::history rows (s); 0 = one row per update interval.
  double history_interval_s = 1.0;
  /// The static alignment that starts the filter.
  AlignmentOptions alignment;
  /// Not the paper's method (off by default, so that kf and kf-veldiff stay the paper's A and
  /// C): after the alignment, a zero-velocity update (ZUPT) at every update interval that lies
  /// in a stop found in the data (ins/stop_detection.h): z = v_INS (East, North), H = [0 I 0] on
  /// dV, R = zupt_sigma_mps^2 I (docs/kalman-filter.md §7.1).
  bool zupt_at_detected_stops = false;
  /// 1-sigma of the ZUPT (m/s): as alignment.zero_velocity_sigma_mps, how still a vehicle
  /// stands at a light with the engine running.
  double zupt_sigma_mps = 0.005;
  /// The detector's thresholds (used with zupt_at_detected_stops).
  StopDetectionOptions stop_detection;

  bool IsValid(std::string* why) const;
};

/// One row of the calibration's time history (the paper's Figs. 4 and 9 and more).
struct KalmanHistoryRow {
  double time_s = 0.0;
  double heading_misalignment_rad = 0.0, heading_sigma_rad = 0.0;
  double tilt_error_rad = 0.0, tilt_sigma_rad = 0.0;
  /// INS attitude error 1-sigma (phi_E, phi_N, phi_U), rad.
  Eigen::Vector3d attitude_sigma_rad = Eigen::Vector3d::Zero();
  /// Horizontal position 1-sigma (East, North), m.
  Eigen::Vector2d position_sigma_m = Eigen::Vector2d::Zero();
  Eigen::Vector3d gyro_bias_b_radps = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_bias_sigma_radps = Eigen::Vector3d::Zero();
};

struct KalmanRun {
  /// method "kf" or "kf-veldiff"; parameters heading_misalignment_deg, tilt_error_deg,
  /// gyro_bias_{x,y,z}_dph, accel_bias_{x,y}_ug with 1-sigma from P; covariance of all of them.
  CalibrationResult result;
  /// Closed-loop INS state at every update epoch, after that epoch's feedback: first the static
  /// alignment's epochs (every alignment.update_interval_s), then the filter's (every
  /// update_interval_s) to the end of the IMU data. Times strictly increasing.
  std::vector<NavState> trajectory;
  /// Final bias estimates, body frame (accel z = 0: not estimated).
  Eigen::Vector3d gyro_bias_b_radps = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias_b_mps2 = Eigen::Vector3d::Zero();
  std::vector<KalmanHistoryRow> history;
  /// The stops found in the data that got ZUPTs (zupt_at_detected_stops), and the ZUPTs done.
  std::vector<StopInterval> detected_stops;
  int zupt_updates = 0;
  /// The alignment the filter started from.
  AlignmentResult alignment;
};

/// Runs the filter over the dataset: alignment over the static period, then the drive.
/// Throws InputError for invalid options or a dataset the filter cannot use (no IMU data after
/// the static period, no LDV or DGPS data). `progress` gets the fraction of IMU samples done.
KalmanRun RunKalmanCalibration(const Dataset& dataset, const KalmanOptions& options = {},
                               ProgressCallback progress = {});

}  // namespace ldvcal
