#pragma once
/// \file
/// The smoother's covariance stage (internal to lib/estimation): the marginal covariance of
/// the static parameters at the solution, by chain elimination (chain_covariance.h) or by
/// ceres::Covariance, with the optional LDV parameters held when they make it rank deficient.

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "ldvcal/estimation/chain_covariance.h"
#include "smoother_problem.h"

namespace ldvcal::smoother {

/// The stacked static parameters (ambient): misalignment (3), tilt (2), then as estimated
/// lever arm (3), time offset (1), and under the constant bias model b_g (3), b_a (3).
struct StaticCovariance {
  std::vector<std::pair<double*, int>> blocks;
  std::vector<int> offset;  ///< of each block in the stacked vector
  int dim = 0;
  Eigen::MatrixXd covariance;  ///< dim x dim, valid when ok
  bool ok = false;
  /// The optional LDV parameters made it rank deficient and were held for the covariance only.
  bool optional_dropped = false;
  std::string message;  ///< why not ok
};

/// The static blocks of one drive in the stacked order above (the LDV blocks through x's
/// accessors: a joint calibration's shared ones where set).
std::vector<std::pair<double*, int>> StaticBlocks(Parameters* x, const SmootherOptions& o);
/// Appends x's nodes (their blocks as ComputeChainMarginalCovariance's layout wants them).
void AppendChainNodes(const Parameters& x, ChainLayout* chain);

/// Computes the covariance of the static blocks of the solved problem `built` (its values in
/// *x). May change manifolds of *built's problem (only evaluated from here on). Warnings go to
/// *warnings.
StaticCovariance ComputeStaticCovariance(BuiltProblem* built, Parameters* x, const SmootherOptions& o,
                                         std::vector<std::unique_ptr<ceres::Manifold>>* manifolds,
                                         std::vector<std::string>* warnings);

}  // namespace ldvcal::smoother
