#include "ldvcal/estimation/smoother_convergence.h"

#include <cmath>

namespace ldvcal::smoother {

ceres::CallbackReturnType ConvergenceCheck::operator()(const ceres::IterationSummary& s) {
  if (s.iteration == 0 || !s.step_is_successful) return ceres::SOLVER_CONTINUE;
  ++steps_;
  const bool gauss_newton = s.trust_region_radius >= kGaussNewtonRadius;
  const double decrease = std::abs(s.cost_change);
  const bool linear = std::abs(s.relative_decrease - 1.0) <= kLinearStepRho;
  converged_ = gauss_newton && (decrease < stop_.cost_decrease || (linear && decrease < stop_.linear_cost_decrease));
  if (!converged_ && !probed_ && stop_.abandon && gauss_newton && decrease < stop_.probe_decrease) {
    probed_ = true;  // once: the residuals change little after
    abandoned_ = stop_.abandon();
  }
  const bool enough = stop_.max_steps > 0 && steps_ >= stop_.max_steps;
  return converged_ || abandoned_ || enough ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
}

}  // namespace ldvcal::smoother
