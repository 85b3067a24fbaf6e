// Where the smoother's solves stop (smoother_convergence.h): the rule on hand-made iteration
// summaries, and on a real Ceres solve of a linear problem, whose Gauss-Newton step lowers the
// cost by exactly 1/2 dx^T H dx with rho = 1.

#include "ldvcal/estimation/smoother_convergence.h"

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <cmath>

namespace ldvcal::smoother {
namespace {

// A successful step of Levenberg-Marquardt: Gauss-Newton while the trust region is wide.
ceres::IterationSummary Step(int iteration, double cost_decrease, double rho, bool gauss_newton = true) {
  ceres::IterationSummary s;
  s.iteration = iteration;
  s.step_is_successful = true;
  s.cost_change = cost_decrease;
  s.relative_decrease = rho;
  s.trust_region_radius = gauss_newton ? 1e12 : 1e4;
  return s;
}

TEST(SmootherConvergence, TheStartAndRejectedStepsNeverEndASolve) {
  const SolveStop stop;
  ConvergenceCheck check(stop);
  ceres::IterationSummary start = Step(0, 0.0, 1.0);
  EXPECT_EQ(check(start), ceres::SOLVER_CONTINUE);
  ceres::IterationSummary rejected = Step(1, 0.0, -3.0);
  rejected.step_is_successful = false;
  EXPECT_EQ(check(rejected), ceres::SOLVER_CONTINUE);
  EXPECT_FALSE(check.converged());
}

TEST(SmootherConvergence, AGaussNewtonStepBelowTheDecreaseEndsItAndADampedOneDoesNot) {
  const SolveStop stop;  // cost_decrease 1
  ConvergenceCheck damped(stop);
  EXPECT_EQ(damped(Step(1, 0.5, 0.5, /*gauss_newton=*/false)), ceres::SOLVER_CONTINUE);
  EXPECT_FALSE(damped.converged());
  ConvergenceCheck check(stop);
  // Far from the model (rho 0.5): only the plain rule applies.
  EXPECT_EQ(check(Step(1, 1.5, 0.5)), ceres::SOLVER_CONTINUE);
  EXPECT_EQ(check(Step(2, 0.9, 0.5)), ceres::SOLVER_TERMINATE_SUCCESSFULLY);
  EXPECT_TRUE(check.converged());
}

// A step the quadratic model predicted (rho within kLinearStepRho of 1) ends the solve below
// linear_cost_decrease; one the model did not predict, or a larger one, does not.
TEST(SmootherConvergence, ALinearStepEndsItBelowTheLinearDecrease) {
  const SolveStop stop;  // linear_cost_decrease 20
  for (const double rho : {1.0, 1.0 + 0.9 * kLinearStepRho, 1.0 - 0.9 * kLinearStepRho}) {
    ConvergenceCheck check(stop);
    EXPECT_EQ(check(Step(1, 19.0, rho)), ceres::SOLVER_TERMINATE_SUCCESSFULLY) << rho;
    EXPECT_TRUE(check.converged());
  }
  for (const double rho : {1.0 + 1.1 * kLinearStepRho, 1.0 - 1.1 * kLinearStepRho}) {
    ConvergenceCheck check(stop);
    EXPECT_EQ(check(Step(1, 19.0, rho)), ceres::SOLVER_CONTINUE) << rho;
  }
  ConvergenceCheck large(stop);
  EXPECT_EQ(large(Step(1, 21.0, 1.0)), ceres::SOLVER_CONTINUE);
  ConvergenceCheck damped(stop);
  EXPECT_EQ(damped(Step(1, 19.0, 1.0, /*gauss_newton=*/false)), ceres::SOLVER_CONTINUE);
}

TEST(SmootherConvergence, MaxStepsEndsItWithoutCallingItConverged) {
  SolveStop stop;
  stop.max_steps = 2;
  ConvergenceCheck check(stop);
  EXPECT_EQ(check(Step(1, 500.0, 0.7)), ceres::SOLVER_CONTINUE);
  ceres::IterationSummary rejected = Step(2, 0.0, -1.0);
  rejected.step_is_successful = false;
  EXPECT_EQ(check(rejected), ceres::SOLVER_CONTINUE);  // not a step
  EXPECT_EQ(check(Step(3, 400.0, 0.7)), ceres::SOLVER_TERMINATE_SUCCESSFULLY);
  EXPECT_FALSE(check.converged());
  EXPECT_FALSE(check.abandoned());
}

// The probe is asked once, on the first Gauss-Newton step below probe_decrease that has not
// already converged; its answer true abandons the solve.
TEST(SmootherConvergence, TheProbeIsAskedOnceAndCanAbandon) {
  for (const bool answer : {false, true}) {
    int asked = 0;
    SolveStop stop;
    stop.probe_decrease = 100.0;
    stop.abandon = [&] {
      ++asked;
      return answer;
    };
    ConvergenceCheck check(stop);
    EXPECT_EQ(check(Step(1, 150.0, 0.7)), ceres::SOLVER_CONTINUE);
    EXPECT_EQ(asked, 0);
    const auto first = check(Step(2, 50.0, 0.7));
    EXPECT_EQ(asked, 1);
    EXPECT_EQ(first, answer ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE);
    EXPECT_EQ(check.abandoned(), answer);
    if (!answer) {
      EXPECT_EQ(check(Step(3, 40.0, 0.7)), ceres::SOLVER_CONTINUE);
      EXPECT_EQ(asked, 1);
    }
  }
}

// Two linear residuals (x - a_i) / sigma: the Gauss-Newton step lands on their mean, lowering
// the cost by 1/2 H (x0 - x*)^2 = k^2 / 2 from k posterior sigmas away (H = 2 / sigma^2), with
// rho = 1. From 5 sigmas (decrease 12.5 < 20) the solve ends after that one step; from 10 (50)
// the linear rule does not apply and Ceres solves once more to see convergence. Tolerances
// as in the smoother's solves (smoother.cpp Solve), so that Ceres' own tests do not end it first.
struct Offset {
  template <typename T>
  bool operator()(const T* x, T* r) const {
    r[0] = (x[0] - T(kFirst)) / T(kSigma);
    r[1] = (x[0] - T(kSecond)) / T(kSigma);
    return true;
  }
  static constexpr double kFirst = 3.0, kSecond = 3.1, kSigma = 0.2;
};

TEST(SmootherConvergence, ARealLinearSolveEndsAfterItsGaussNewtonStep) {
  const double optimum = 0.5 * (Offset::kFirst + Offset::kSecond);
  const double posterior_sigma = Offset::kSigma / std::sqrt(2.0);
  for (const double start_sigmas : {5.0, 10.0}) {
    double x = optimum + start_sigmas * posterior_sigma;
    ceres::Problem problem;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Offset, 2, 1>(new Offset), nullptr, &x);
    const SolveStop stop;
    ConvergenceCheck check(stop);
    ceres::Solver::Options options;
    options.initial_trust_region_radius = 1e12;  // as the smoother's solves: Gauss-Newton
    options.function_tolerance = 1e-10;
    options.gradient_tolerance = 1e-14;
    options.parameter_tolerance = 1e-12;
    options.callbacks.push_back(&check);
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    ASSERT_GE(summary.iterations.size(), 2u);
    const ceres::IterationSummary& first = summary.iterations[1];
    EXPECT_NEAR(first.cost_change, 0.5 * start_sigmas * start_sigmas, 1e-6) << start_sigmas;
    EXPECT_NEAR(first.relative_decrease, 1.0, 1e-6);
    EXPECT_NEAR(x, optimum, 1e-9);
    if (start_sigmas < 6.0) {
      EXPECT_TRUE(check.converged());
      EXPECT_EQ(summary.termination_type, ceres::USER_SUCCESS);
      EXPECT_EQ(summary.iterations.size(), 2u);  // the start and the one step
    } else {
      // Ceres' own test ends it, one linear solve later (its step ~1e-13 of x: the parameter
      // tolerance).
      EXPECT_FALSE(check.converged());
      EXPECT_EQ(summary.termination_type, ceres::CONVERGENCE) << summary.FullReport();
    }
  }
}

}  // namespace
}  // namespace ldvcal::smoother
