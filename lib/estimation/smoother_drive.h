#pragma once
/// \file
/// One drive through the smoother (internal to lib/estimation): its layout, problem, parameter
/// values and run, kept together from the solve to the outputs, so that RunSmoother (one drive)
/// and RunJointSmoother (several drives in one problem, joint_smoother.h) share every stage.
/// smoother.cpp defines these; frames and units as in smoother_problem.h.

#include <ceres/ceres.h>

#include <array>
#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ldvcal/estimation/smoother.h"
#include "ldvcal/estimation/so3_manifold.h"
#include "smoother_bias_wander.h"
#include "smoother_covariance.h"
#include "smoother_problem.h"

namespace ldvcal::smoother {

/// What the solve passes carry from one call to the next: the preintegration, the rejected
/// fixes and the assembled problem (kept for the covariance and the outputs).
struct PassState {
  std::vector<IntervalData> intervals;
  std::vector<bool> rejected;
  std::vector<std::unique_ptr<ceres::Manifold>> manifolds;
  BuiltProblem built;
  So3RightManifold so3;
  std::unique_ptr<ceres::LossFunction> loss;
  /// Fixes were rejected after the last solve and not yet solved without (resolve_outliers off).
  bool pending_rejections = false;
  /// The filter's initial values, still being computed: adopted after the first build
  /// (AdoptFilterGuess); the DGPS start's warning is kept for the case the filter gives none.
  std::future<SmootherInitialGuess>* pending_guess = nullptr;
  std::string dgps_start_warning;
  /// The static parameters' covariance at the current solution where an estimation round's
  /// chain elimination (PosteriorUpdate) already computed it; reset by every solve. FinishDrive
  /// uses it instead of computing the same again.
  std::optional<StaticCovariance> covariance_at_solution;
  /// The bias-wander test of the constant-bias solution (kAuto, an instability unknown) and the
  /// last evidence update of each estimated wander's sigma (gyro, accelerometer), for noise_model.
  BiasWanderTest wander_test;
  std::array<GaussMarkovSigmaUpdate, 2> wander_fit{};
  /// The sigma each estimated wander's factors had in the problem the covariance is taken from
  /// (WanderSigmaForCovariance; 0 where not estimated), for noise_model.
  std::array<double, 2> wander_sigma_for_covariance{};
};

/// One drive's smoother state. Context refers to the members before it, so a DriveSolve stays
/// where it was made (held by unique_ptr).
struct DriveSolve {
  DriveSolve(const Dataset& dataset, const SmootherOptions& o, ProgressCallback progress);
  DriveSolve(const DriveSolve&) = delete;
  DriveSolve& operator=(const DriveSolve&) = delete;

  const Dataset& d;
  const SmootherOptions options;
  const NodeLayout layout;
  const SensorTimes times;
  Context c;
  PassState s;
  Parameters x;
  SmootherRun run;
  /// The paper's filter running for the initial values (SmootherInitialization::kKalmanFilter
  /// with num_threads > 1), consumed by the first build.
  std::future<SmootherInitialGuess> filter;
  std::chrono::steady_clock::time_point t_start;
  std::function<void(double)> report;  ///< progress, 0..1 (nothing where no callback was given)
};

/// Solves one drive: initial values (options.initialization, or `guess` where not null), the
/// DGPS error model stage with its solve, outlier and re-linearisation passes. The covariance
/// and the outputs are FinishDrive's.
/// `filter_start` (not null): the filter's start, computed by the caller (RunSmoother with a future).
std::unique_ptr<DriveSolve> SolveDrive(const Dataset& d, const SmootherOptions& o, const SmootherInitialGuess* guess,
                                       ProgressCallback progress,
                                       std::future<SmootherInitialGuess>* filter_start = nullptr);

/// The covariance (`given`, e.g. a joint calibration's, or computed from ds->s.built) and every
/// output of the run into ds->run: parameters, assumptions, the beam-tilt check, trajectory,
/// residual statistics, whiteness, summary.
void FinishDrive(DriveSolve* ds, const StaticCovariance* given = nullptr);

/// Sets each estimated bias wander's sigma in *x (gyro, accelerometer) to the one its covariance
/// is taken at, s.wander_sigma_for_covariance, where that is above the estimate
/// (SmootherOptions::wander_sigma_uncertainty; docs/smoother.md §3.3 item 4), for a problem
/// built for the covariance only. Returns the estimates, for RestoreWanderSigmas once that
/// problem is built, or nothing where neither sigma moved.
std::optional<std::array<double, 2>> RaiseWanderSigmasForCovariance(const PassState& s, Parameters* x);
void RestoreWanderSigmas(const std::array<double, 2>& estimate, Parameters* x);

/// One Ceres solve of an assembled problem to convergence with the smoother's settings; returns
/// the iterations and whether Ceres reported convergence (its BriefReport in *report).
int SolveAssembled(ceres::Problem* problem, const SmootherOptions& o, bool* converged, std::string* report);

}  // namespace ldvcal::smoother
