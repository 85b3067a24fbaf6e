// The chain elimination's marginal covariance (chain_covariance.h) against ceres::Covariance: on
// random linear chains with a SubsetManifold and a constant block (dense SVD, exact), on the
// smoother's own problems (SPARSE_QR, with optional parameters, and with a bias per node), and
// its refusals: rank deficiency, a block that breaks the chain, a Ceres LossFunction.
#include "ldvcal/estimation/chain_covariance.h"

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "ldvcal/core/units.h"
#include "ldvcal/estimation/smoother.h"
#include "ldvcal/sim/simulate.h"
#include "smoother_test_util.h"

namespace ldvcal::smoother {
namespace {

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// r = sum_i A_i x_i + b: a linear residual over any blocks.
class LinearCost final : public ceres::CostFunction {
 public:
  LinearCost(std::vector<RowMajorMatrix> A, Eigen::VectorXd b) : A_(std::move(A)), b_(std::move(b)) {
    set_num_residuals(static_cast<int>(b_.size()));
    for (const auto& a : A_) mutable_parameter_block_sizes()->push_back(static_cast<int32_t>(a.cols()));
  }
  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
    Eigen::Map<Eigen::VectorXd> r(residuals, b_.size());
    r = b_;
    for (size_t i = 0; i < A_.size(); ++i) {
      r += A_[i] * Eigen::Map<const Eigen::VectorXd>(x[i], A_[i].cols());
      if (jacobians != nullptr && jacobians[i] != nullptr) {
        Eigen::Map<RowMajorMatrix>(jacobians[i], A_[i].rows(), A_[i].cols()) = A_[i];
      }
    }
    return true;
  }

 private:
  std::vector<RowMajorMatrix> A_;
  Eigen::VectorXd b_;
};

/// A random linear chain: n nodes of 3, statics a (3, coordinate 1 held by a SubsetManifold) and b
/// (2), a constant block c (2) some factors use.
struct RandomChain {
  static constexpr int kNodes = 30;
  std::vector<std::array<double, 3>> x = std::vector<std::array<double, 3>>(kNodes);
  std::array<double, 3> a{};
  std::array<double, 2> b{}, c{{0.3, -0.2}};
  ceres::SubsetManifold a_manifold{3, {1}};
  ceres::Problem problem{ProblemOptions()};
  std::mt19937 rng{7};

  explicit RandomChain(bool link_a_into_b_sum_only = false) {
    for (auto& node : x) problem.AddParameterBlock(node.data(), 3);
    problem.AddParameterBlock(a.data(), 3, &a_manifold);
    problem.AddParameterBlock(b.data(), 2);
    problem.AddParameterBlock(c.data(), 2);
    problem.SetParameterBlockConstant(c.data());
    Add({x[0].data()}, 3);
    for (int k = 0; k + 1 < kNodes; ++k) {
      Add({x[k].data(), x[k + 1].data(), a.data(), c.data()}, 3);
      Add({x[k].data(), b.data()}, 2);
    }
    Add({b.data()}, 2);  // a prior on the statics alone
    if (link_a_into_b_sum_only) {
      // b's two coordinates only ever as their sum: rank deficient.
      problem.RemoveParameterBlock(b.data());
      for (int k = 0; k < kNodes; ++k) AddSum(x[k].data());
    }
  }
  static ceres::Problem::Options ProblemOptions() {
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // a_manifold is a member
    return po;
  }
  RowMajorMatrix Random(int rows, int cols) {
    std::normal_distribution<double> g(0.0, 1.0);
    RowMajorMatrix m(rows, cols);
    for (int i = 0; i < rows; ++i) {
      for (int j = 0; j < cols; ++j) m(i, j) = g(rng);
    }
    return m;
  }
  void Add(const std::vector<double*>& blocks, int rows) {
    std::vector<RowMajorMatrix> A;
    for (double* blk : blocks) A.push_back(Random(rows, problem.ParameterBlockSize(blk)));
    problem.AddResidualBlock(new LinearCost(A, Random(rows, 1)), nullptr, blocks);
  }
  void AddSum(double* node) {
    problem.AddParameterBlock(b.data(), 2);
    RowMajorMatrix Ab = RowMajorMatrix::Ones(2, 2);
    problem.AddResidualBlock(new LinearCost({Random(2, 3), Ab}, Random(2, 1)), nullptr,
                             std::vector<double*>{node, b.data()});
  }
  ChainLayout Layout() {
    ChainLayout layout;
    for (auto& node : x) layout.nodes.push_back({node.data()});
    layout.statics = {a.data(), b.data()};
    return layout;
  }
};

Eigen::MatrixXd CeresCovariance(ceres::Problem* problem, const std::vector<std::pair<double*, int>>& blocks,
                                ceres::CovarianceAlgorithmType algorithm) {
  ceres::Covariance::Options o;
  o.algorithm_type = algorithm;
  ceres::Covariance covariance(o);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (size_t i = 0; i < blocks.size(); ++i) {
    for (size_t j = 0; j < blocks.size(); ++j) pairs.emplace_back(blocks[i].first, blocks[j].first);
  }
  EXPECT_TRUE(covariance.Compute(pairs, problem));
  int dim = 0;
  for (const auto& b : blocks) dim += b.second;
  Eigen::MatrixXd out(dim, dim);
  int row = 0;
  for (const auto& bi : blocks) {
    int col = 0;
    for (const auto& bj : blocks) {
      RowMajorMatrix blk(bi.second, bj.second);
      covariance.GetCovarianceBlock(bi.first, bj.first, blk.data());
      out.block(row, col, bi.second, bj.second) = blk;
      col += bj.second;
    }
    row += bi.second;
  }
  return out;
}

// Each entry against sqrt(C_ii C_jj): the scale of a correlation.
double MaxNormalisedDifference(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  double worst = 0.0;
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    for (Eigen::Index j = 0; j < A.cols(); ++j) {
      const double scale = std::sqrt(B(i, i) * B(j, j));
      if (scale == 0.0) {
        worst = std::max(worst, std::abs(A(i, j)));
        continue;
      }
      worst = std::max(worst, std::abs(A(i, j) - B(i, j)) / scale);
    }
  }
  return worst;
}

TEST(ChainCovariance, EqualsCeresDenseSvdOnARandomChain) {
  RandomChain chain;
  const ChainCovarianceResult r = ComputeChainMarginalCovariance(chain.problem, chain.Layout());
  ASSERT_TRUE(r.ok) << r.message;
  const Eigen::MatrixXd ref =
      CeresCovariance(&chain.problem, {{chain.a.data(), 3}, {chain.b.data(), 2}}, ceres::DENSE_SVD);
  ASSERT_EQ(r.covariance.rows(), 5);
  EXPECT_LT(MaxNormalisedDifference(r.covariance, ref), 1e-10);
  // The coordinate the SubsetManifold holds has no variance, as in ceres::Covariance.
  EXPECT_EQ(r.covariance.row(1).norm(), 0.0);
  EXPECT_EQ(r.covariance.col(1).norm(), 0.0);
  EXPECT_GT(r.covariance(0, 0), 0.0);
  EXPECT_GT(r.min_pivot, 1e-6);
}

// The backward pass: every node's marginal and lag-one cross covariance, a node against a static
// block, and each residual block's leverage tr(P J^T J) = sum of diag(J P J^T), against
// ceres::Covariance (dense SVD, exact) of the same blocks; the static block's covariance is
// unchanged by asking.
TEST(ChainCovariance, BackwardPassGivesTheNodesPosteriorAsCeresDenseSvd) {
  RandomChain chain;
  ChainPosteriorRequest request;
  for (int k = 0; k + 1 < RandomChain::kNodes; ++k) {
    request.block_pairs.emplace_back(chain.x[k].data(), chain.x[k + 1].data());
  }
  request.block_pairs.emplace_back(chain.x[7].data(), chain.b.data());   // a node with a static block
  request.block_pairs.emplace_back(chain.x[29].data(), chain.x[29].data());  // the last node alone
  std::vector<ceres::ResidualBlockId> ids;
  chain.problem.GetResidualBlocks(&ids);
  request.residual_leverages = ids;  // the linking, the node-static and the static-only blocks
  ChainPosteriorResult posterior;
  const ChainCovarianceResult r =
      ComputeChainMarginalCovariance(chain.problem, chain.Layout(), {}, &request, &posterior);
  ASSERT_TRUE(r.ok) << r.message;
  const ChainCovarianceResult plain = ComputeChainMarginalCovariance(chain.problem, chain.Layout());
  EXPECT_EQ((r.covariance - plain.covariance).cwiseAbs().maxCoeff(), 0.0);
  ASSERT_EQ(posterior.block_pair_covariance.size(), request.block_pairs.size());
  for (int k = 0; k + 1 < RandomChain::kNodes; ++k) {
    const Eigen::MatrixXd ref =
        CeresCovariance(&chain.problem, {{chain.x[k].data(), 3}, {chain.x[k + 1].data(), 3}}, ceres::DENSE_SVD);
    EXPECT_LT(MaxNormalisedDifference(posterior.block_pair_covariance[static_cast<size_t>(k)], ref), 1e-9) << "node " << k;
  }
  const size_t node_static = RandomChain::kNodes - 1, last = RandomChain::kNodes;
  EXPECT_LT(MaxNormalisedDifference(posterior.block_pair_covariance[node_static],
                                    CeresCovariance(&chain.problem, {{chain.x[7].data(), 3}, {chain.b.data(), 2}},
                                                    ceres::DENSE_SVD)),
            1e-9);
  const Eigen::MatrixXd last_ref = CeresCovariance(&chain.problem, {{chain.x[29].data(), 3}}, ceres::DENSE_SVD);
  Eigen::MatrixXd last_twice(6, 6);  // [x_29; x_29]
  last_twice << last_ref, last_ref, last_ref, last_ref;
  EXPECT_LT(MaxNormalisedDifference(posterior.block_pair_covariance[last], last_twice), 1e-9);
  // Leverages: J (ambient) times the ambient joint covariance of the block's parameters (the held
  // coordinate of a has zero variance there, so the tangent and ambient forms agree).
  ASSERT_EQ(posterior.residual_leverage.size(), ids.size());
  double worst = 0.0;
  for (size_t i = 0; i < ids.size(); ++i) {
    std::vector<double*> blocks;
    chain.problem.GetParameterBlocksForResidualBlock(ids[i], &blocks);
    std::vector<std::pair<double*, int>> free;
    std::vector<RowMajorMatrix> jac_storage;
    const ceres::CostFunction* f = chain.problem.GetCostFunctionForResidualBlock(ids[i]);
    const int m = f->num_residuals();
    std::vector<double*> jac;
    for (double* blk : blocks) {
      jac_storage.emplace_back(m, chain.problem.ParameterBlockSize(blk));
      jac.push_back(jac_storage.back().data());
    }
    Eigen::VectorXd res(m);
    ASSERT_TRUE(f->Evaluate(blocks.data(), res.data(), jac.data()));
    RowMajorMatrix J(m, 0);
    for (size_t b = 0; b < blocks.size(); ++b) {
      if (chain.problem.IsParameterBlockConstant(blocks[b])) continue;
      free.emplace_back(blocks[b], chain.problem.ParameterBlockSize(blocks[b]));
      RowMajorMatrix wider(m, J.cols() + jac_storage[b].cols());
      wider << J, jac_storage[b];
      J = wider;
    }
    const Eigen::MatrixXd C = CeresCovariance(&chain.problem, free, ceres::DENSE_SVD);
    const double ref = (J * C * J.transpose()).trace();
    ASSERT_GT(ref, 0.0);
    worst = std::max(worst, std::abs(posterior.residual_leverage[i] - ref) / ref);
  }
  EXPECT_LT(worst, 1e-8);
}

TEST(ChainCovariance, BackwardPassRefusesWhatItCannotGive) {
  RandomChain chain;
  ChainPosteriorRequest request;
  request.block_pairs.emplace_back(chain.x[3].data(), chain.x[5].data());
  ChainPosteriorResult posterior;
  const ChainCovarianceResult r =
      ComputeChainMarginalCovariance(chain.problem, chain.Layout(), {}, &request, &posterior);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("more than one node apart"), std::string::npos) << r.message;
  std::vector<ceres::ResidualBlockId> ids;
  chain.problem.GetResidualBlocks(&ids);
  ChainPosteriorRequest twice;
  twice.residual_leverages = {ids[3], ids[3]};
  const ChainCovarianceResult t = ComputeChainMarginalCovariance(chain.problem, chain.Layout(), {}, &twice, &posterior);
  EXPECT_FALSE(t.ok);
  EXPECT_NE(t.message.find("listed twice"), std::string::npos) << t.message;
}

TEST(ChainCovariance, ThreadsGiveTheSameBits) {
  RandomChain chain;
  ChainCovarianceOptions one;
  one.num_threads = 1;
  ChainCovarianceOptions three;
  three.num_threads = 3;
  const ChainCovarianceResult a = ComputeChainMarginalCovariance(chain.problem, chain.Layout(), one);
  const ChainCovarianceResult b = ComputeChainMarginalCovariance(chain.problem, chain.Layout(), three);
  ASSERT_TRUE(a.ok && b.ok);
  EXPECT_EQ((a.covariance - b.covariance).cwiseAbs().maxCoeff(), 0.0);
}

TEST(ChainCovariance, DetectsRankDeficiency) {
  RandomChain chain(/*link_a_into_b_sum_only=*/true);
  const ChainCovarianceResult r = ComputeChainMarginalCovariance(chain.problem, chain.Layout());
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.message.rfind("rank deficient", 0), 0u) << r.message;
  // ceres::Covariance says the same of this problem.
  ceres::Covariance::Options o;
  o.algorithm_type = ceres::SPARSE_QR;
  ceres::Covariance covariance(o);
  const std::vector<std::pair<const double*, const double*>> pairs = {{chain.b.data(), chain.b.data()}};
  EXPECT_FALSE(covariance.Compute(pairs, &chain.problem));
}

TEST(ChainCovariance, AStaticCoordinateWithoutInformationIsRankDeficient) {
  RandomChain chain;
  std::array<double, 1> lonely{{0.0}};
  chain.problem.AddParameterBlock(lonely.data(), 1);
  ChainLayout layout = chain.Layout();
  layout.statics.push_back(lonely.data());
  const ChainCovarianceResult r = ComputeChainMarginalCovariance(chain.problem, layout);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("no information"), std::string::npos) << r.message;
}

TEST(ChainCovariance, RefusesWhatIsNotAChain) {
  {
    RandomChain chain;
    chain.Add({chain.x[3].data(), chain.x[5].data()}, 2);  // skips node 4
    const ChainCovarianceResult r = ComputeChainMarginalCovariance(chain.problem, chain.Layout());
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.message.find("links nodes 3 and 5"), std::string::npos) << r.message;
  }
  {
    RandomChain chain;
    std::array<double, 2> stray{};
    chain.problem.AddParameterBlock(stray.data(), 2);
    chain.Add({chain.x[2].data(), stray.data()},
              2);  // a variable block in no node
    const ChainCovarianceResult r = ComputeChainMarginalCovariance(chain.problem, chain.Layout());
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.message.find("not a chain"), std::string::npos) << r.message;
  }
  {
    RandomChain chain;
    chain.problem.AddResidualBlock(new LinearCost({chain.Random(2, 3)}, chain.Random(2, 1)), new ceres::HuberLoss(1.0),
                                   chain.x[1].data());
    const ChainCovarianceResult r = ComputeChainMarginalCovariance(chain.problem, chain.Layout());
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.message.find("LossFunction"), std::string::npos) << r.message;
  }
}

// The smoother's own problem: every sigma and correlation as ceres::Covariance (SPARSE_QR) gives
// them, with the optional LDV parameters this short drive makes observable (pitch, lever arm, time
// offset), and with a bias per node (the biases are then node blocks). Measured: 7e-11 and 1.4e-10
// of a sigma apart, 1.4e-10 and 2.8e-10 of sqrt(C_ii C_jj); the tolerance is 1e-7.
void ExpectSameAsCeres(const Dataset& d, SmootherOptions o) {
  o.covariance_algorithm = SmootherCovarianceAlgorithm::kChainElimination;
  const SmootherRun chain = RunSmoother(d, o);
  o.covariance_algorithm = SmootherCovarianceAlgorithm::kCeresSparseQr;
  const SmootherRun ceres_run = RunSmoother(d, o);
  ASSERT_EQ(chain.result.parameters.size(), ceres_run.result.parameters.size());
  for (size_t i = 0; i < chain.result.parameters.size(); ++i) {
    const CalibrationParameter& a = chain.result.parameters[i];
    const CalibrationParameter& b = ceres_run.result.parameters[i];
    ASSERT_EQ(a.name, b.name);
    // The solve is the same; the values then take the unknown scale factors' Gauss-Newton step
    // m0 - P g (smoother_scale_factors.h) through each method's covariance: to its 1e-7.
    EXPECT_NEAR(a.value, b.value, 1e-7 * b.sigma) << a.name;
    EXPECT_TRUE(std::isfinite(a.sigma)) << a.name;
    EXPECT_NEAR(a.sigma, b.sigma, 1e-7 * b.sigma) << a.name;
    EXPECT_EQ(a.observable, b.observable) << a.name;
  }
  EXPECT_LT(MaxNormalisedDifference(chain.result.covariance, ceres_run.result.covariance), 1e-7);
}

// With the beam tilts too the short drive is rank deficient: both methods say so, and the smoother
// then holds the optional parameters for the covariance (smoother.h).
TEST(ChainCovariance, AgreesWithCeresSparseQrOnWhatIsRankDeficient) {
  const Dataset d = sim::Simulate(testing::ShortPaperSim(120.0, 100.0), 5);
  SmootherOptions o;
  o.estimate_beam_tilts = true;
  o.estimate_lever_arm = true;
  o.estimate_ldv_time_offset = true;
  o.covariance_algorithm = SmootherCovarianceAlgorithm::kChainElimination;
  const SmootherRun chain = RunSmoother(d, o);
  o.covariance_algorithm = SmootherCovarianceAlgorithm::kCeresSparseQr;
  const SmootherRun ceres_run = RunSmoother(d, o);
  for (size_t i = 0; i < chain.result.parameters.size(); ++i) {
    const CalibrationParameter& a = chain.result.parameters[i];
    const CalibrationParameter& b = ceres_run.result.parameters[i];
    ASSERT_EQ(a.name, b.name);
    EXPECT_EQ(a.observable, b.observable) << a.name;
    EXPECT_EQ(std::isfinite(a.sigma), std::isfinite(b.sigma)) << a.name;
    if (std::isfinite(b.sigma)) {
      EXPECT_NEAR(a.sigma, b.sigma, 1e-7 * b.sigma) << a.name;
    }
  }
  // Held back, the always-estimated ones keep their sigma; the optional ones have none.
  EXPECT_TRUE(std::isfinite(chain.result.Find("heading_misalignment_deg")->sigma));
  EXPECT_FALSE(std::isfinite(chain.result.Find("ldv_time_offset_s")->sigma));
}

TEST(ChainCovariance, EqualsCeresSparseQrOnTheSmootherWithTheOptionalParameters) {
  const Dataset d = sim::Simulate(testing::ShortPaperSim(120.0, 100.0), 5);
  SmootherOptions o;
  o.estimate_lever_arm = true;
  o.estimate_ldv_time_offset = true;
  ExpectSameAsCeres(d, o);
}

TEST(ChainCovariance, EqualsCeresSparseQrWithABiasPerNode) {
  const Dataset d = sim::Simulate(testing::ShortPaperSim(120.0, 100.0), 6);
  SmootherOptions o;
  o.bias_model = SmootherBiasModel::kRandomWalk;
  ExpectSameAsCeres(d, o);
}

}  // namespace
}  // namespace ldvcal::smoother
