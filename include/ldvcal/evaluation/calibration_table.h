#pragma once
/// \file
/// Several calibration.json results as one CSV table (`ldvcal tabulate`, an extension beyond
/// SPEC §4; docs/evaluation.md §8): e.g. the calibrations of a fleet's drives run in parallel
/// by xargs or Slurm (examples/calibrate_drives/).

#include <string>
#include <vector>

#include "ldvcal/estimation/calibration_result.h"

namespace ldvcal::evaluation {

/// One row per result, labelled by `labels` (same length; e.g. the file names): columns
/// `source,method,runtime_s`, then for every parameter name in the order first met over the
/// results `NAME,NAME_sigma,NAME_observable` (units in the names, SPEC §5). A parameter a
/// result does not hold is an empty cell; a NaN sigma is "nan". Numbers with 10 significant
/// digits. Throws InputError if the lengths differ or a label holds a comma, quote or newline.
std::string CalibrationTableCsv(const std::vector<std::string>& labels, const std::vector<CalibrationResult>& results);

}  // namespace ldvcal::evaluation
