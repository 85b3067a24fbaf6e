#pragma once
/// \file
/// IMU scale factors that dataset.yaml leaves unknown (internal to lib/estimation). SPEC §3:
/// an absent key means unknown, not zero. A sensor whose scale-factor sigma is not declared
/// gets its three scale factors as static blocks with a loose zero-mean prior
/// (SmootherOptions::unknown_scale_factor_prior_ppm, 1000 ppm by default: above any tactical-grade IMU's),
/// so that the calibration's sigma includes what they may do. Under the white DGPS model (the
/// one solve of a white-noise drive) they are held at 0 in the solve, which then costs what it
/// did without them, and after it one Gauss-Newton step gives the loose-prior posterior of
/// every static parameter: mean m0 - P[:, s] g, with g the cost's gradient in s at the solution
/// (every other gradient is 0 there) and P their covariance, the nodes eliminated and the scale
/// factors included. Linear in the scale factors, exact to their second order (1e-4 of an
/// increment moves it by 1e-4 of itself). The nodes (trajectory) stay the solve's, at s = 0.
/// Under the Gauss-Markov DGPS model they are solved for (an error they leave in the trajectory
/// would feed the DGPS error model's fit), the step then 0; so too where the beam tilts are
/// estimated (the covariance then holds the pitch and the tilts' half difference, and the step
/// conditioned on them would not move their observable difference). Solved for in the
/// estimation rounds, their covariance is the last round's (FinishDrive: the same elimination at
/// the same solution, not done again; UnknownScaleFactors::held false). The drive's own estimate of their
/// sigma (type-II maximum likelihood, math/prior_variance.h) is reported, not used as the
/// prior: from three axes per sensor it is too uncertain, and shrinking to it made the tilt's
/// sigma 1.28x optimistic on realistic drives (docs/smoother.md §3.4).

#include <Eigen/Core>
#include <vector>

#include "ldvcal/estimation/calibration_result.h"
#include "smoother_covariance.h"
#include "smoother_problem.h"

namespace ldvcal::smoother {

/// The unknown sensors' scale-factor blocks, released, and the cost's gradient there.
struct UnknownScaleFactors {
  bool gyro = false, accel = false;
  bool held = false;          ///< a block was held at 0 in the solve (its gradient below is not 0)
  double loose_sigma = 0.0;   ///< the loose prior's 1-sigma (dimensionless)
  Eigen::VectorXd gradient;   ///< d cost / d s of the unknown blocks, gyro first (3 or 6)
  bool any() const { return gyro || accel; }
};

/// Makes the held blocks of the unknown sensors (x->s*_unknown, x->s*_held) variable in the
/// solved problem, evaluates the gradient there (0 for a block that was solved for) and clears
/// the flags, so that StaticBlocks and the covariance include them (with the loose prior).
/// Nothing unknown: returns {} untouched.
UnknownScaleFactors ReleaseUnknownScaleFactors(BuiltProblem* built, Parameters* x);

/// The Gauss-Newton step above on the covariance `sc` that includes the released blocks: writes
/// the static values into their blocks (through sc->blocks); marks the unknown sensors'
/// priors loose (x->s*_prior_loose, for the assumptions); appends to *notes each unknown
/// sensor's `*_scale_factor_ppm` (the loose prior used) and `*_scale_factor_drive_ppm` (the
/// drive's own estimate of their sigma, with its sigma). With an invalid covariance (sc->ok
/// false) the values stay the solve's.
void FinishUnknownScaleFactors(const UnknownScaleFactors& u, Parameters* x, StaticCovariance* sc,
                               std::vector<NoiseModelValue>* notes);

}  // namespace ldvcal::smoother
