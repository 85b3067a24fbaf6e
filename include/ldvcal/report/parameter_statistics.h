#pragma once
/// \file
/// Numbers the report derives from a CalibrationResult: the correlation matrix of the estimated
/// parameters, the unit and sign convention of each parameter name, and the observability
/// verdict with its qualification by the residuals' whiteness.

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

/// The residual series of result.whiteness that failed the whiteness test (white == false), in
/// the result's order.
std::vector<ResidualWhiteness> CorrelatedResiduals(const CalibrationResult& result);

/// What an "observable" verdict must say when residual series failed the whiteness test: the
/// σ hold only under the stated noise model, and those the correlated series feed are likely
/// optimistic by about sigma_optimism_factor, e.g. "the gnss_up residuals are correlated: σ
/// likely optimistic by ~2.3×" or "the gnss_east and gnss_up residuals are correlated: σ likely
/// optimistic by ~2.3× (gnss_east), ~1.5× (gnss_up)". Empty when every tested series is white or
/// none was tested (only the smoother tests its residuals).
std::string WhitenessQualification(const CalibrationResult& result);

}  // namespace ldvcal::report
