#pragma once
/// \file
/// Marginal covariance of the static parameters of a least-squares problem whose other
/// parameters form a chain: node k shares residual blocks only with node k + 1 and with the static
/// parameters (the smoother: IMU factors link consecutive nodes, DGPS and static factors touch one
/// node, the LDV factors one node and the calibration).
///
/// The nodes are eliminated in time order from the information matrix J^T J at the solution
/// (variable elimination on a chain, Dellaert & Kaess 2017 §3.3; the information form of the
/// square-root information smoother's sweep, Bierman 1977 ch. VII). Each step is a dense Cholesky
/// of one node's block and a Schur update of the next node and of the static block, so the cost is
/// linear in the number of nodes and the full matrix is never formed. This is the same quantity
/// ceres::Covariance returns for these blocks (the inverse of the Schur complement of the static
/// block of J^T J); it is tested against ceres::Covariance (SPARSE_QR) in
/// tests/estimation/chain_covariance_test.cpp, which is kept in the smoother as
/// SmootherCovarianceAlgorithm::kCeresSparseQr.
///
/// Jacobians are those of the cost functions at the parameter values, mapped to the tangent space
/// by each block's manifold (Manifold::PlusJacobian), so the result is in the coordinates
/// ceres::Covariance::GetCovarianceBlock uses: ambient, with zero rows and columns for the
/// coordinates a SubsetManifold holds and for constant blocks. Robust losses must be inside the
/// cost function (as GnssNodeFactor does per fix): a residual block with a Ceres LossFunction is
/// refused.
///
/// Numerics: the information is Jacobi scaled (unit diagonal) before elimination, which makes the
/// Cholesky pivots dimensionless: a pivot is 1 / (H_ii Var(x_i | later variables)). One below
/// `min_relative_pivot` means that coordinate is (numerically) a combination of the others: the
/// problem is rank deficient and no covariance is returned, as ceres::Covariance::Compute returns
/// false.

#include <ceres/problem.h>

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

namespace ldvcal::smoother {

/// Which parameter blocks are the chain's nodes and which are the static ones.
struct ChainLayout {
  /// Node k's parameter blocks (constant ones are allowed and skipped). Every block of the problem
  /// is in exactly one node or in `statics`.
  std::vector<std::vector<const double*>> nodes;
  /// The blocks whose joint covariance is wanted, in output order.
  std::vector<const double*> statics;
};

struct ChainCovarianceOptions {
  int num_threads = 2;  ///< residual-block evaluation (the elimination itself is sequential)
  /// Rank test on the Jacobi-scaled Cholesky pivots (dimensionless, see the file comment). The
  /// smallest pivot of an observable paper-sim problem is ~1e-7 (node positions: their DGPS sigma
  /// against the IMU factor's); exact rank deficiencies give ~1e-16.
  double min_relative_pivot = 1e-12;
};

struct ChainCovarianceResult {
  bool ok = false;
  /// Stacked ambient covariance of `statics` (sum of their ambient sizes, in their order).
  Eigen::MatrixXd covariance;
  /// Why not ok: "rank deficient at node 12 (pivot 3e-17)", "not a chain: ...".
  std::string message;
  double min_pivot = 0.0;  ///< smallest scaled pivot met (diagnostic)
};

/// What of the nodes' posterior is wanted beside the static block's covariance. The forward
/// elimination leaves at each node k the Gaussian conditional x_k | x_{k+1}, s = N(-A_k^-1 (B_k
/// x_{k+1} + C_k s), A_k^-1); a backward pass from the static block's covariance (the
/// Rauch-Tung-Striebel recursion in the information form of the square-root information smoother,
/// Bierman 1977), with G_k = A_k^-1 [B_k C_k] and Y_{k+1} = Cov([x_{k+1}; s]),
///   Cov(x_k, [x_{k+1}; s]) = -G_k Y_{k+1},   Var(x_k) = A_k^-1 + G_k Y_{k+1} G_k^T,
/// gives the joint covariance of [x_k | x_{k+1} | s] at every node in linear time; only the
/// requested parts are kept.
struct ChainPosteriorRequest {
  /// Pairs of blocks of one node or of consecutive nodes k, k + 1 (e.g. a state and its successor):
  /// their joint tangent covariance (lag-one cross covariance included).
  std::vector<std::pair<const double*, const double*>> block_pairs;
  /// Residual blocks: the leverage of each, tr(P J^T J) = the sum over its rows of the posterior
  /// variance of the row's prediction (diag(J P J^T)), with J the block's tangent Jacobian at the
  /// solution and P the joint posterior covariance of its blocks: for whitened residuals, the
  /// degrees of freedom the solution took from them. It depends on J^T J only (so it is the same
  /// for a block that returns its rows compressed, gnss_factor.h). Kept from the forward pass.
  std::vector<ceres::ResidualBlockId> residual_leverages;
};

struct ChainPosteriorResult {
  /// Per requested pair, the (a + b) x (a + b) tangent covariance of [first; second].
  std::vector<Eigen::MatrixXd> block_pair_covariance;
  /// Per requested residual block, tr(P J^T J).
  std::vector<double> residual_leverage;
};

/// Evaluates every residual block of `problem` at the current parameter values and returns the
/// marginal covariance of `layout.statics`. ok = false with a message if the problem does not fit
/// the layout (a block linking nodes more than one apart, a block of no node, a residual block with
/// a LossFunction) or is rank deficient. With `request` (and `posterior`), also what it asks of the
/// nodes' posterior (ChainPosteriorRequest; a pair that is not within one node or two consecutive
/// ones, or a residual block not in the problem or listed twice, makes the result not ok).
ChainCovarianceResult ComputeChainMarginalCovariance(const ceres::Problem& problem, const ChainLayout& layout,
                                                     const ChainCovarianceOptions& options = {},
                                                     const ChainPosteriorRequest* request = nullptr,
                                                     ChainPosteriorResult* posterior = nullptr);

}  // namespace ldvcal::smoother
