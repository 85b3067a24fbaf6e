#pragma once
/// \file
/// Where one of the smoother's Ceres solves stops: SolveStop, the rule, and ConvergenceCheck,
/// the ceres::IterationCallback that applies it (docs/smoother.md §9; Ceres' function_tolerance
/// stays the backstop). The rule is in cost units (half the sum of squared whitened residuals),
/// so it is a distance in posterior sigmas whatever the drive's length.

#include <ceres/iteration_callback.h>

#include <functional>

namespace ldvcal::smoother {

/// For a Gauss-Newton step the cost falls by 1/2 dx^T H dx, H the information, so a step that
/// lowered the cost by delta moved the estimate by sqrt(2 delta) posterior sigmas along its
/// direction (and no parameter by more). From that close the linearisation error is tiny: the
/// next step's decrease is ~1e-4 of the last one's on the realistic drives (seed 1: 270 then
/// 1.4e-5; 3.97 then 3.5e-4; 0.42 then 3.4e-5), so a solve that ends after a Gauss-Newton step of
/// decrease < 1 is within ~0.01 sigma of its optimum. Ceres' own test (function_tolerance,
/// relative to the cost) sees convergence one linear solve later, in the step that no longer
/// lowers the cost; ending after the step saves that linear solve in every solve.
///
/// A step the quadratic model predicted (Ceres' relative_decrease rho, actual over predicted
/// decrease, within kLinearStepRho of 1) may be larger (session 8): what the next step finds is
/// then the linearisation's error, not a distance the model knew of. On realistic and paper-sim
/// seed 1 the next decrease was 3.5e-4 of such a step's at most (15.8 then 0.0055 at rho 1.012;
/// 55 then 0.0055 at 1.0035; 2.7 then 4.6e-5; 288 then 0.0025), so after a linear step of
/// decrease < linear_cost_decrease (20: a next decrease <= 0.007, <= 0.12 sigma along its
/// direction) the solve ends too: one linear solve and one Jacobian fewer in the Gauss-Markov
/// round that re-converges after an EM update (realistic seed 1: the calibration moved by
/// <= 2e-4 sigma, the DGPS model by <= 0.004 of its sigma; docs/results.md "Speed, session 8").
struct SolveStop {
  /// Converged once a Gauss-Newton step lowered the cost by less than this (cost units).
  double cost_decrease = 1.0;
  /// At most this many successful steps (0: no limit).
  int max_steps = 0;
  /// Called, where set, once a Gauss-Newton step lowered the cost by less than probe_decrease;
  /// true ends the solve as abandoned (its optimum is not wanted: SolveWhiteModel's probe).
  std::function<bool()> abandon;
  double probe_decrease = 0.0;
  /// Converged too once a Gauss-Newton step within kLinearStepRho of the model lowered the cost
  /// by less than this (cost units).
  double linear_cost_decrease = 20.0;
};

/// How close to 1 a step's relative_decrease (actual / the quadratic model's decrease) is for
/// SolveStop::linear_cost_decrease: the steps above had 1.0000 to 1.032.
inline constexpr double kLinearStepRho = 0.05;
/// A step is a Gauss-Newton step while Levenberg-Marquardt's damping is negligible: the trust
/// region still at least this (the solves start at 1e12; only rejected steps reduce it).
inline constexpr double kGaussNewtonRadius = 1e11;

/// Ends a solve at its SolveStop: after a successful Gauss-Newton step below one of its
/// decreases (converged), after max_steps successful steps, or when its probe says abandon.
/// Iteration 0 (the start) and rejected steps never end it. Keeps a reference to `stop`.
class ConvergenceCheck final : public ceres::IterationCallback {
 public:
  explicit ConvergenceCheck(const SolveStop& stop) : stop_(stop) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override;
  bool converged() const { return converged_; }
  bool abandoned() const { return abandoned_; }

 private:
  const SolveStop& stop_;
  int steps_ = 0;
  bool converged_ = false, abandoned_ = false, probed_ = false;
};

}  // namespace ldvcal::smoother
