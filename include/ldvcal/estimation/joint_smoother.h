#pragma once
/// \file
/// Joint calibration of several drives of one vehicle (SPEC §4 `ldvcal calibrate DIR1 DIR2 ...`;
/// docs/joint-calibration.md): one least-squares problem in which the LDV's parameters
/// (misalignment, beam tilt errors, and the lever arm and time offset where estimated) are shared,
/// while each drive keeps its own trajectory nodes, turn-on IMU biases, bias wander, IMU scale
/// factors and correlated DGPS error states, each drive with the noise model its own solve found.
/// The shared parameters' covariance is the marginal of the one problem (the chains of all drives
/// eliminated in turn, chain_covariance.h), so with N alike drives their sigmas shrink about as
/// 1/sqrt(N). Frames and units as in smoother.h.
///
/// Each drive is first solved alone (RunSmoother's stages: initial values, the DGPS error model,
/// outlier and re-linearisation passes). Those solutions are the joint solve's starting point
/// (its noise models and rejected fixes kept) and the agreement test's input: the chi-square of
/// the drives' alone estimates about the joint one says whether they are consistent with one
/// calibration (JointAgreement); a drive whose LDV was remounted fails it, and passes once the
/// moved block is declared per drive (JointCalibrationOptions::per_drive).

#include <string>
#include <vector>

#include "ldvcal/core/progress.h"
#include "ldvcal/estimation/calibration_result.h"
#include "ldvcal/estimation/smoother.h"
#include "ldvcal/io/dataset.h"

namespace ldvcal {

/// The LDV parameter blocks a joint calibration can let differ between drives.
enum class JointBlock {
  kMisalignment,  ///< heading and pitch misalignment: the LDV remounted between drives
  kTiltError,     ///< the beam tilt errors: another optical head
  kLeverArm,      ///< the LDV lever arm (where estimated)
  kTimeOffset,    ///< the LDV time offset (where estimated): another logger
};

/// "misalignment", "tilt_error", "lever_arm", "time_offset" (the config's joint.per_drive names).
const char* JointBlockName(JointBlock block);
/// The block of that name; false where there is none.
bool JointBlockFromName(const std::string& name, JointBlock* block);

struct JointCalibrationOptions {
  /// The blocks each drive estimates for itself; the others are shared. Default: all shared.
  std::vector<JointBlock> per_drive;
  /// Significance level of the agreement test: the drives are reported inconsistent with one
  /// calibration when P(chi-square >= chi2) < agreement_alpha. 0.01: one false alarm in a
  /// hundred consistent campaigns.
  double agreement_alpha = 0.01;
  bool IsValid(std::string* why) const;
};

struct JointDriveRun {
  std::string label;
  SmootherRun alone;  ///< the drive solved alone (RunSmoother's run)
  /// At the joint solution: this drive's parameters with the joint covariance, its trajectory,
  /// biases and residual statistics.
  SmootherRun joint;
};

struct JointSmootherRun {
  /// method "smoother": the shared LDV parameters (a per-drive one: the last drive's) with their
  /// joint covariance, the calibration in SI (the last drive's mounting), and `joint` with every
  /// drive's alone and joint parameters, residuals and the agreement test.
  CalibrationResult result;
  std::vector<JointDriveRun> drives;
  int iterations = 0;  ///< of the joint solve
  bool converged = false;
};

/// Calibrates the LDV over all `drives` (>= 2; `labels` names them, same length) in one problem.
/// Throws InputError for invalid options or a dataset the smoother cannot take.
JointSmootherRun RunJointSmoother(const std::vector<const Dataset*>& drives, const std::vector<std::string>& labels,
                                  const SmootherOptions& smoother, const JointCalibrationOptions& joint = {},
                                  ProgressCallback progress = {});

}  // namespace ldvcal
