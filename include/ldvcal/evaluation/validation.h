#pragma once
/// \file
/// Validation of a calibration on another drive (`ldvcal validate`, docs/validation.md): the
/// drive is dead-reckoned with the calibration (ldvcal/ins/dead_reckoning.h, as `ldvcal
/// deadreckon` does) and its error against DGPS is set beside the error the calibration's
/// covariance and the drive's declared sensor errors predict.
///
/// Frames: errors and covariances are East/North (n frame, ENU) metres of the dead-reckoned
/// antenna position minus the DGPS fix, at the DGPS epochs of DeadReckoningResult::errors.
///
/// Predicted covariance of that error at each epoch, P = P_cal + P_imu + P_arw + P_ldv + P_dgps:
///  - P_cal = J P_c J^T: P_c the calibration.json covariance of the LDV parameters dead
///    reckoning applies (misalignment, beam tilts, LDV lever arm where estimated, time offset);
///    J the sensitivity of the dead-reckoned position to each, by central differences of the
///    whole dead reckoning, parameter +- step_sigmas of its sigma. IMU biases in the file are
///    the calibration drive's turn-on biases, not this drive's: they are not applied and not
///    propagated (ValidationResult::ignored_parameters).
///  - P_imu = sum over the six IMU axes of J_a sigma_a^2 J_a^T: this drive's unknown turn-on gyro
///    and accelerometer biases with the 1-sigma dataset.yaml declares; J_a by central
///    differences of the dead reckoning of the data with +-sigma_a added to that axis's
///    increments. This carries them through the static alignment (the East gyro bias becomes a
///    heading error eps_E / (Omega cos L), docs/alignment.md) and the whole drive.
///  - P_arw: the heading error the sensor noise leaves. At the start, the static alignment's
///    heading variance less its turn-on-bias part (AlignmentResult heading_sigma^2 -
///    heading_limit^2; the bias part is in P_imu): the angle random walk and velocity noise
///    averaged over the static period, however far the fine alignment converged (a short static
///    period leaves far more than the gyrocompass limit N^2 / ((Omega cos L)^2 T)). During the
///    drive the angle random walk N (rad/sqrt(s)) is a heading random walk. A heading error
///    psi(s) turns the rest of the track about the point reached, so
///    P_arw(t) = R [sigma_psi0^2 d(t) d(t)^T + N^2 \int (d(t) - d(s)) (d(t) - d(s))^T ds] R^T,
///    d the dead-reckoned East/North displacement from the start, R the 90 deg rotation
///    (E, N) -> (-N, E).
///  - P_ldv: the declared white LDV speed noise sigma_v per sample, integrated along the track:
///    sigma_v^2 dt_ldv \int u u^T ds, u the direction of travel.
///  - P_dgps = diag(sigma_e^2, sigma_n^2) of the compared fix (gnss.csv).
/// Not predicted: error processes dataset.yaml may declare beyond these (bias instability,
/// scale factors, proportional LDV noise, a correlated DGPS error beyond its total sigma).
///
/// How prediction and actual are compared: the normalised horizontal error |e| / sigma_h with
/// sigma_h = sqrt(trace P) (E[|e|^2] = trace P, so its RMS over a Monte Carlo is 1 for a right
/// P), and the two-dimensional NEES e^T P^-1 e (mean 2). On a simulated drive (truth.yaml) the
/// calibration's own part is measured too: the drive is also dead-reckoned with the true
/// calibration, and the difference of the two tracks (the error the calibration alone causes)
/// is compared with P_cal alone.

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "ldvcal/core/progress.h"
#include "ldvcal/estimation/calibration_result.h"
#include "ldvcal/ins/dead_reckoning.h"
#include "ldvcal/io/dataset.h"

namespace ldvcal::evaluation {

struct ValidationOptions {
  /// The dead reckoning (velocity model, height source, output interval ...). Its alignment
  /// never uses the calibration's gyro bias: that is the calibration drive's turn-on bias.
  DeadReckoningOptions dead_reckoning;
  /// Central-difference step of each parameter and IMU bias, in its 1-sigma (> 0). One sigma
  /// linearises where the errors are expected to lie.
  double step_sigmas = 1.0;
  /// Also predict the drive's own sensor errors (P_imu, P_arw, P_ldv); false: P_cal + P_dgps.
  bool include_sensor_errors = true;

  bool IsValid(std::string* why) const;
};

/// A predicted horizontal error distribution: covariance (East/North, m^2) and its measures.
struct HorizontalPrediction {
  Eigen::Matrix2d covariance_en_m2 = Eigen::Matrix2d::Zero();
  double sigma_h_m = 0.0;  ///< sqrt(trace): the RMS of |e|
  double r95_m = 0.0;      ///< radius holding |e| with probability 0.95 (HorizontalRadius)
};

/// One epoch of the validation track (the dead reckoning's error rows).
struct ValidationRow {
  double time_s = 0.0;
  double distance_m = 0.0;
  Eigen::Vector2d error_en_m = Eigen::Vector2d::Zero();  ///< dead-reckoned antenna - DGPS
  double horizontal_error_m = 0.0;
  HorizontalPrediction total;        ///< P
  HorizontalPrediction calibration;  ///< P_cal
  double sigma_h_sensors_m = 0.0;    ///< sqrt(trace(P_imu + P_arw + P_ldv))
  double sigma_h_dgps_m = 0.0;       ///< sqrt(trace P_dgps)
  /// Dead reckoning with this calibration minus with the true one (NaN without truth.yaml).
  Eigen::Vector2d calibration_error_en_m = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
};

/// A calibration parameter propagated into the track.
struct PropagatedParameter {
  std::string name;   ///< calibration.json name, unit in the name
  double sigma = 0.0; ///< sqrt of its covariance diagonal
  /// Position change at the last epoch per +1 sigma (East/North, m).
  Eigen::Vector2d final_sensitivity_en_m = Eigen::Vector2d::Zero();
};

/// The comparison at one epoch (normalised errors: see the file comment).
struct ValidationComparison {
  double time_s = 0.0;
  double horizontal_error_m = 0.0;
  double normalized_error = 0.0;  ///< |e| / sigma_h of P
  double nees = 0.0;              ///< e^T P^-1 e (2 dof)
  /// The calibration's part (simulated drives; NaN otherwise): |e_cal| / sigma_h of P_cal and
  /// e_cal^T P_cal^-1 e_cal with e_cal = DR(calibration) - DR(truth).
  double calibration_error_m = 0.0;
  double calibration_normalized_error = 0.0;
  double calibration_nees = 0.0;
};

struct ValidationResult {
  DeadReckoningResult dead_reckoning;  ///< with the calibration, as `deadreckon` (errors, summary)
  LdvCalibration applied;              ///< what was applied (lever arm as `deadreckon` chooses)
  std::vector<ValidationRow> rows;     ///< one per dead_reckoning.errors row
  std::vector<PropagatedParameter> parameters;
  std::vector<std::string> ignored_parameters;  ///< covariance names not applied to this drive
  bool has_truth = false;              ///< truth.yaml held the calibration
  ValidationComparison final_epoch;    ///< at the last row
  /// Share of the rows whose |e| lies within the predicted r95 (0.95 for a right P; the rows
  /// are strongly correlated in time, so this is a picture, not a test).
  double within_r95 = 0.0;
  int dead_reckoning_runs = 0;         ///< how many dead reckonings the Jacobians took
};

/// Radius r with P(|e| <= r) = probability for e ~ N(0, covariance) in the plane: for
/// eigenvalues l1, l2, P(|e| <= r) = E_theta[1 - exp(-r^2 / (2 (l1 cos^2 theta + l2 sin^2 theta)))]
/// over a uniform angle (z = rho (cos, sin), rho Rayleigh), solved by bisection.
double HorizontalRadius(const Eigen::Matrix2d& covariance_en_m2, double probability);

/// The validation of `calibration` on `dataset` (see the file comment). Throws InputError for
/// invalid options, a calibration whose covariance does not match its names, or what
/// DeadReckon throws. `progress` gets the fraction of dead reckonings done.
ValidationResult Validate(const Dataset& dataset, const CalibrationResult& calibration,
                          const ValidationOptions& options = {}, ProgressCallback progress = {});

}  // namespace ldvcal::evaluation
