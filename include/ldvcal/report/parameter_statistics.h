#pragma once
/// \file
/// Numbers the report derives from a CalibrationResult: the correlation matrix of the estimated
/// parameters, the unit and sign convention of each parameter name, and the observability
/// verdict.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "ldvcal/estimation/calibration_result.h"

namespace ldvcal::report {

/// rho_ij = P_ij / sqrt(P_ii P_jj) of result.covariance (covariance_names order); NaN where a
/// variance is not positive and finite. Empty when there is no covariance.
Eigen::MatrixXd CorrelationMatrix(const CalibrationResult& result);

/// The unit of a SPEC §5 parameter name from its suffix: "_deg" -> "deg", "_dph" -> "deg/h",
/// "_ug" -> "micro-g", "_m" -> "m", "_s" -> "s"; "" for a name without a known suffix.
std::string ParameterUnit(const std::string& name);

/// One sentence stating what a positive value of the parameter means (SPEC §2 conventions);
/// empty for a name it does not know.
std::string SignConvention(const std::string& name);

/// True for the LDV's own parameters (misalignments, tilt errors, lever arm, time offset), as
/// opposed to the IMU biases estimated alongside.
bool IsLdvParameter(const std::string& name);

/// One line per LDV parameter the method reports as not observable, with its estimate and σ,
/// e.g. "heading_misalignment_deg is poorly observable on this drive: 0.93 ± 0.41 deg (1σ); do
/// not use it without a drive with turns". Empty when every LDV parameter is observable.
std::vector<std::string> PoorlyObservableWarnings(const CalibrationResult& result);

}  // namespace ldvcal::report
