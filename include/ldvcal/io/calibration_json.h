#pragma once
/// \file
/// calibration.json (SPEC §5): what `ldvcal calibrate` writes and `ldvcal deadreckon` reads.
///
/// Layout: "method"; "parameters" {name: {"value", "sigma"[, "observable": false]}} in the
/// order of CalibrationResult::parameters; "covariance" {"names", "matrix"}; "runtime_s"; and the
/// extras "summary" (flat name: number object) and "warnings" (array of strings); where
/// CalibrationResult has any, "noise_model" {name: {"value", "sigma", "source"}} (the noise model
/// the estimator used, in the order of CalibrationResult::noise_model) and "residual_whiteness"
/// [{"series", "count", "sample_interval_s", "lags_s", "autocorrelation",
/// "effective_sample_size", "sigma_optimism_factor", "white"}] (residual_whiteness.h). Numbers are
/// written with shortest round-trip precision, so reading gives back the same doubles; NaN and
/// infinities (e.g. a sigma the method does not give) are written as null and read back as NaN.
/// Details and an example: docs/file-formats.md.

#include <string>
#include <string_view>

#include "ldvcal/estimation/calibration_result.h"

namespace ldvcal {

/// The JSON text (two-space indent, one parameter and one matrix row per line, final newline).
/// Throws std::invalid_argument on a result that cannot be written faithfully: duplicate
/// parameter or noise_model names, a covariance whose size differs from covariance_names, or a
/// whiteness test with a different number of lags and autocorrelations.
std::string CalibrationToJson(const CalibrationResult& result);

/// Writes CalibrationToJson(result) to `path` atomically (atomic_file.h).
void WriteCalibrationJson(const std::string& path, const CalibrationResult& result);

/// Reads calibration.json. Required: "method" (string) and "parameters" with
/// heading_misalignment_deg and tilt_error_deg, each with a numeric "value"; "sigma" may be null
/// (NaN). Optional: "covariance" (square, matching "names"), "runtime_s", "summary", "warnings",
/// "noise_model" (each "value" required, null = NaN; "sigma" and "source" optional) and
/// "residual_whiteness" (every key of each entry required; numbers may be null = NaN, "count" a
/// whole number >= 0, as many autocorrelations as lags); unknown keys are ignored (SPEC §5:
/// more keys may be added).
///
/// `calibration` (SI) is filled from the parameters: heading/pitch/roll_misalignment_deg (absent:
/// 0), tilt_error_beam1_deg and tilt_error_beam2_deg if both are present (one alone is an error),
/// otherwise tilt_error_deg for both beams; ldv_lever_arm_{x,y,z}_m (absent: 0) and
/// ldv_time_offset_s (absent: 0).
///
/// Throws InputError "PATH:LINE: invalid JSON: ..." for syntax errors and "PATH: problem" for a
/// missing or mistyped key.
CalibrationResult ReadCalibrationJson(const std::string& path);

/// As ReadCalibrationJson, from text; `source` names it in error messages.
CalibrationResult CalibrationFromJson(std::string_view text, const std::string& source);

}  // namespace ldvcal
