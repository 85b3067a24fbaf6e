#pragma once
/// \file
/// What every calibration method returns (SPEC §5 calibration.json): named parameters in their
/// output unit (the name says it, e.g. `heading_misalignment_deg`) with 1-sigma from the
/// method's own covariance, the covariance of those parameters, and method-specific extras.

#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "ldvcal/estimation/residual_whiteness.h"

namespace ldvcal {

/// A value of the noise model an estimator used (e.g. the DGPS Gauss-Markov sigma and
/// correlation time), and where it came from, so that the output says what was assumed.
struct NoiseModelValue {
  std::string name;    ///< with its unit, e.g. "gnss_markov_tau_s", "gnss_markov_sigma_e_m"
  double value = 0.0;  ///< in the unit of the name
  double sigma = 0.0;  ///< 1-sigma of an estimated value; NaN where given or not estimated
  std::string source;  ///< "dataset.yaml", "config", "estimated", "default"
};

struct CalibrationParameter {
  std::string name;    ///< SPEC §5 name with unit suffix, e.g. "tilt_error_deg"
  double value = 0.0;  ///< in the unit of the name
  double sigma = 0.0;  ///< 1-sigma, same unit; NaN where the method gives none
  /// False where the drive does not make the parameter observable: value and sigma are then
  /// not to be trusted and reports say so.
  bool observable = true;
};

/// The LDV calibration in SI, as dead reckoning applies it. C_b_m = Rz(heading) Rx(pitch)
/// Ry(roll) (SPEC §2); each beam's true tilt is design + its tilt error.
struct LdvCalibration {
  double heading_misalignment_rad = 0.0;
  double pitch_misalignment_rad = 0.0;
  double roll_misalignment_rad = 0.0;
  double tilt_error_beam1_rad = 0.0;
  double tilt_error_beam2_rad = 0.0;
  Eigen::Vector3d lever_arm_b_m = Eigen::Vector3d::Zero();
  double time_offset_s = 0.0;
  double mean_tilt_error_rad() const { return 0.5 * (tilt_error_beam1_rad + tilt_error_beam2_rad); }
};

/// A joint calibration of several drives of one vehicle (joint_smoother.h; calibration.json
/// "joint", docs/joint-calibration.md): what each drive gave alone and at the joint solution,
/// and whether the drives agree with one calibration.
struct JointDriveSummary {
  std::string label;  ///< the drive's directory as given
  /// The drive solved alone (its parameters, sigmas and warnings): the agreement test's input.
  std::vector<CalibrationParameter> alone;
  /// This drive's parameters at the joint solution with the joint covariance: the shared ones
  /// equal the joint result's; the per-drive ones (JointCalibration::per_drive) its own.
  std::vector<CalibrationParameter> joint;
  /// Residual statistics per sensor at the joint solution (as SensorResidualStatistics).
  struct Residual {
    std::string sensor, unit;
    int count = 0;
    double rms_raw = 0.0, rms_normalised = 0.0, max_abs_normalised = 0.0;
  };
  std::vector<Residual> residuals;
  std::vector<NoiseModelValue> noise_model;  ///< the noise model this drive was solved with
  int gnss_epochs_used = 0;
  int rejected_gnss_epochs = 0;
  double distance_km = 0.0;
};

/// The agreement test of a joint calibration: chi^2 = sum_i (x_i - x)^T P_i^-1 (x_i - x) over the
/// drives' alone estimates x_i (covariance P_i) of the shared parameters about the joint x,
/// chi-square with (drives - 1) x parameters degrees of freedom where the drives share one
/// calibration (docs/joint-calibration.md).
struct JointAgreement {
  std::vector<std::string> parameters;  ///< the shared, estimated parameters tested
  double chi2 = 0.0;
  int dof = 0;
  double p_value = 1.0;   ///< P(chi-square(dof) >= chi2)
  double alpha = 0.01;    ///< significance level: consistent when p_value >= alpha
  bool consistent = true;
  /// Per tested parameter: its own chi^2 over the drives (dof drives - 1) and p-value.
  std::vector<double> chi2_per_parameter, p_value_per_parameter;
  std::string verdict;  ///< one sentence
};

struct JointCalibration {
  /// The LDV blocks each drive had its own of ("misalignment", "tilt_error", "lever_arm",
  /// "time_offset"); the others are shared.
  std::vector<std::string> per_drive;
  std::vector<JointDriveSummary> drives;
  JointAgreement agreement;
};

struct CalibrationResult {
  std::string method;  ///< "smoother", "kf", "kf-veldiff", "fixed-point"
  std::vector<CalibrationParameter> parameters;
  /// Covariance of the parameters in `covariance_names` order, units of their names.
  std::vector<std::string> covariance_names;
  Eigen::MatrixXd covariance;
  double runtime_s = 0.0;
  LdvCalibration calibration;  ///< the same estimate in SI, for dead reckoning
  /// Free-form numbers for the report (e.g. solver iterations, final cost), flat name: value.
  std::map<std::string, double> summary;
  std::vector<std::string> warnings;  ///< e.g. poorly observable parameters
  /// The modelling assumptions under which the parameters are what their names say, one
  /// sentence each, accurate for the run's options (e.g. "equal beam tilt errors ...", "LDV
  /// lever arm held at [0, 0.8, -0.3] m (given, not estimated)").
  std::vector<std::string> assumptions;
  /// Parameter name -> what the data determine in its place where that is not the parameter
  /// itself but a combination equal to it under one of the assumptions (e.g. the smoother's
  /// pitch_misalignment_deg with equal beam tilts: docs/smoother.md §8.2). Written in
  /// calibration.json as the parameter's "identified_as".
  std::map<std::string, std::string> identified_as;
  /// The noise-model values used (smoother): what was given and what was estimated.
  std::vector<NoiseModelValue> noise_model;
  /// Whiteness of each sensor's normalised residuals at the solution (smoother).
  std::vector<ResidualWhiteness> whiteness;
  /// Set by a joint calibration of several drives (the parameters are then the joint ones,
  /// and a per-drive parameter the last drive's).
  std::optional<JointCalibration> joint;

  /// The parameter with this name, or nullptr.
  const CalibrationParameter* Find(const std::string& name) const {
    for (const auto& p : parameters) {
      if (p.name == name) return &p;
    }
    return nullptr;
  }
};

}  // namespace ldvcal
