#pragma once
/// \file
/// The smoother's outputs (internal to lib/estimation): the SPEC §5 parameters with their
/// covariance and observability verdicts, the residual statistics per sensor and the whiteness
/// test of the normalised residuals, all read from the solved problem.

#include <vector>

#include "ldvcal/estimation/calibration_result.h"
#include "smoother_covariance.h"
#include "smoother_problem.h"

namespace ldvcal::smoother {

/// The calibration parameters of *x in SPEC §5 names and units, their covariance from `sc`,
/// the observability verdicts (warnings name the parameter, the reason and its sigma) and the
/// calibration in SI, into *res.
void WriteParameters(const Parameters& x, const SmootherOptions& o, const StaticCovariance& sc, CalibrationResult* res);

/// The assumptions under which the parameters of *x are what their names say, one sentence each
/// for the run's options and dataset (CalibrationResult::assumptions), and what
/// pitch_misalignment_deg is identified as under equal beam tilts (docs/smoother.md §8.2).
void WriteAssumptions(const Dataset& d, const SmootherOptions& o, const Parameters& x, CalibrationResult* res);

/// The equal-beam-tilt check (beam_tilt_check.h) at the estimated mean tilt: its numbers under
/// summary ("beam_tilt_check_*"); where it finds the tilts unequal while they are assumed equal,
/// a warning with the numbers and pitch_misalignment_deg observable = false.
void ApplyBeamTiltCheck(const Dataset& d, const SmootherOptions& o, CalibrationResult* res);

/// RMS of the raw and whitened residuals per sensor at the solution.
std::vector<SensorResidualStatistics> ResidualStatistics(const BuiltProblem& built, const Dataset& d);

/// The whiteness test (residual_whiteness.h) of the whitened DGPS residuals per ENU axis (at the
/// fix epochs) and of the LDV interval-mean residuals per beam (at the node epochs). Their
/// sigma_optimism_factor is max(1, RMS sqrt(n / n_eff)): a correlated series of normalised RMS
/// r makes a sigma optimistic by r sqrt(n / n_eff) (1 for white residuals that fit their sigma).
std::vector<ResidualWhiteness> ResidualWhitenessTests(const BuiltProblem& built, const NodeLayout& layout,
                                                      const Dataset& d);

}  // namespace ldvcal::smoother
