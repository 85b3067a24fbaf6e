#include "smoother_covariance.h"

#include <Eigen/QR>

#include <algorithm>

#include "ldvcal/estimation/chain_covariance.h"
#include "ldvcal/estimation/so3_manifold.h"
#include "ldvcal/math/rotation.h"

namespace ldvcal::smoother {

namespace {

/// A linearised factor: residual R (x [-] x0) over [attitude, v, p, b_g, b_a] of one node, with
/// R from the QR of stacked Jacobians. At x = x0 its Jacobian is R: it carries exactly the
/// information (J^T J) of the factors it replaces, which is all ceres::Covariance uses.
class LinearizedNodeFactor final : public ceres::SizedCostFunction<15, 4, 3, 3, 3, 3> {
 public:
  LinearizedNodeFactor(const Eigen::Matrix<double, 15, 15>& R, const double* const* x0) : R_(R) {
    for (int i = 0; i < 4; ++i) q0_[i] = x0[0][i];
    for (int b = 0; b < 4; ++b) {
      for (int i = 0; i < 3; ++i) e0_[3 * b + i] = x0[b + 1][i];
    }
  }
  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
    Eigen::Matrix<double, 15, 1> d;
    const Eigen::Map<const Eigen::Quaterniond> q(x[0]), q0(q0_);
    d.head<3>() = LogQuaternion(q0.conjugate() * q);
    for (int b = 0; b < 4; ++b) {
      for (int i = 0; i < 3; ++i) d(3 + 3 * b + i) = x[b + 1][i] - e0_[3 * b + i];
    }
    Eigen::Map<Eigen::Matrix<double, 15, 1>>{residuals} = R_ * d;
    if (jacobians == nullptr) return true;
    using RowMajor154 = Eigen::Matrix<double, 15, 4, Eigen::RowMajor>;
    using RowMajor153 = Eigen::Matrix<double, 15, 3, Eigen::RowMajor>;
    if (jacobians[0] != nullptr) {
      const Eigen::Matrix<double, 15, 3> J = R_.leftCols<3>() * RightJacobianInverseSO3(d.head<3>());
      Eigen::Map<RowMajor154>{jacobians[0]} = AmbientFromTangentJacobian<15>(J, x[0]);
    }
    for (int b = 0; b < 4; ++b) {
      if (jacobians[b + 1] != nullptr) Eigen::Map<RowMajor153>{jacobians[b + 1]} = R_.middleCols<3>(3 + 3 * b);
    }
    return true;
  }

 private:
  Eigen::Matrix<double, 15, 15> R_;
  double q0_[4];
  double e0_[12];
};

/// The problem ceres::Covariance works on: the solved problem's blocks, factors and manifolds,
/// with each node's DGPS block replaced by one LinearizedNodeFactor carrying the same
/// loss-corrected information. The covariance is the same (the test
/// SmootherCovariance.CompressedDgpsGivesTheSameSigmas checks it). Since the DGPS blocks are
/// themselves compressed (GnssNodeRows::kCompressed: 16 rows a node instead of 3 per fix) this
/// saves only their last, zero row; per fix (3 per fix, twenty fixes a node at 10 Hz) the QR
/// had 4x fewer rows. The linearised factors are owned by *owned.
std::unique_ptr<ceres::Problem> CovarianceProblem(const BuiltProblem& built, bool compress_gnss,
                                                  std::vector<std::unique_ptr<ceres::CostFunction>>* owned) {
  ceres::Problem& P = *built.problem;
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  auto cp = std::make_unique<ceres::Problem>(po);
  std::vector<double*> params;
  P.GetParameterBlocks(&params);
  for (double* b : params) {
    cp->AddParameterBlock(b, P.ParameterBlockSize(b), const_cast<ceres::Manifold*>(P.GetManifold(b)));
    if (P.IsParameterBlockConstant(b)) cp->SetParameterBlockConstant(b);
  }
  std::vector<ceres::ResidualBlockId> ids;
  P.GetResidualBlocks(&ids);
  std::vector<ceres::ResidualBlockId> gnss_ids;
  // Only the blocks of the node's 5 states are compressed (with the correlated error states the
  // block has 7 and stays as it is).
  for (const auto& g : built.gnss) {
    if (g.blocks.size() == 5) gnss_ids.push_back(g.id);
  }
  std::sort(gnss_ids.begin(), gnss_ids.end());
  for (ceres::ResidualBlockId id : ids) {
    if (compress_gnss && std::binary_search(gnss_ids.begin(), gnss_ids.end(), id)) continue;
    std::vector<double*> blocks;
    P.GetParameterBlocksForResidualBlock(id, &blocks);
    cp->AddResidualBlock(const_cast<ceres::CostFunction*>(P.GetCostFunctionForResidualBlock(id)),
                         const_cast<ceres::LossFunction*>(P.GetLossFunctionForResidualBlock(id)), blocks);
  }
  if (!compress_gnss) return cp;
  for (const auto& node : built.gnss) {
    if (node.blocks.size() != 5) continue;
    const Eigen::Index rows = node.factor->num_residuals();  // 3 per fix, or compressed (gnss_factor.h)
    // The block's Jacobian (the per-fix loss is inside GnssNodeFactor), in the tangent space.
    using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    RowMajor Jq(rows, 4), J[4] = {RowMajor(rows, 3), RowMajor(rows, 3), RowMajor(rows, 3), RowMajor(rows, 3)};
    Eigen::VectorXd r(rows);
    double* jac[5] = {Jq.data(), J[0].data(), J[1].data(), J[2].data(), J[3].data()};
    node.factor->Evaluate(node.blocks.data(), r.data(), jac);
    Eigen::MatrixXd A(rows, 15);
    A.leftCols<3>() = Jq * QuaternionPlusJacobian(node.blocks[0]);
    for (int b = 0; b < 4; ++b) A.middleCols<3>(3 + 3 * b) = J[b];
    Eigen::Matrix<double, 15, 15> R = Eigen::Matrix<double, 15, 15>::Zero();
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
    const Eigen::Index kept = std::min<Eigen::Index>(15, rows);
    R.topRows(kept) = qr.matrixQR().topRows(kept).triangularView<Eigen::Upper>();
    owned->push_back(std::make_unique<LinearizedNodeFactor>(R, node.blocks.data()));
    std::vector<double*> blocks(node.blocks.begin(), node.blocks.end());
    cp->AddResidualBlock(owned->back().get(), nullptr, blocks);
  }
  return cp;
}

}  // namespace

std::vector<std::pair<double*, int>> StaticBlocks(Parameters* x_in, const SmootherOptions& o) {
  Parameters& x = *x_in;
  // The static bias blocks: the constant biases or the turn-on biases of a wander.
  double* const gyro_static = const_cast<double*>(x.GyroStatic());
  double* const accel_static = const_cast<double*>(x.AccelStatic());
  const bool const_bias = gyro_static != nullptr && accel_static != nullptr;
  // Stacked ambient vector: misalignment(3) tilt(2) lever(3) tau(1) bg(3) ba(3) s_g(3) s_a(3).
  std::vector<std::pair<double*, int>> blocks = {{x.Misalignment(), 3}, {x.Tilt(), 2}};
  if (o.estimate_lever_arm) blocks.push_back({x.Lever(), 3});
  if (o.estimate_ldv_time_offset) blocks.push_back({x.TimeOffset(), 1});
  if (const_bias) {
    blocks.push_back({gyro_static, 3});
    blocks.push_back({accel_static, 3});
  }
  // The IMU scale factors, each sensor's where it has a prior and is not held at 0 (a sensor
  // without a prior, or an unknown one still held: smoother_scale_factors.h).
  if (x.scale_factors && x.sg_prior_sigma > 0.0 && !x.sg_held) blocks.push_back({x.sg.data(), 3});
  if (x.scale_factors && x.sa_prior_sigma > 0.0 && !x.sa_held) blocks.push_back({x.sa.data(), 3});
  return blocks;
}

void AppendChainNodes(const Parameters& x, ChainLayout* chain) {
  // Node k's attitude, velocity, position (and biases under the random walk or a wander, and
  // the correlated DGPS error).
  for (size_t k = 0; k < x.q.size(); ++k) {
    std::vector<const double*> node = {x.q[k].data(), x.v[k].data(), x.p[k].data()};
    if (x.bg.size() > 1) node.push_back(x.bg[k].data());
    if (x.ba.size() > 1) node.push_back(x.ba[k].data());
    if (!x.gnss_error.empty()) node.push_back(x.gnss_error[k].data());
    chain->nodes.push_back(std::move(node));
  }
}

StaticCovariance ComputeStaticCovariance(BuiltProblem* built_problem, Parameters* x_in, const SmootherOptions& o,
                                         std::vector<std::unique_ptr<ceres::Manifold>>* manifolds,
                                         std::vector<std::string>* warnings) {
  BuiltProblem& built = *built_problem;
  Parameters& x = *x_in;
  ceres::Problem& P = *built.problem;
  std::vector<std::pair<double*, int>> blocks = StaticBlocks(&x, o);
  std::vector<int> offset(blocks.size(), 0);
  int dim = 0;
  for (size_t i = 0; i < blocks.size(); ++i) {
    offset[i] = dim;
    dim += blocks[i].second;
  }
  ChainLayout chain;
  AppendChainNodes(x, &chain);
  for (const auto& b : blocks) chain.statics.push_back(b.first);
  bool use_chain = o.covariance_algorithm == SmootherCovarianceAlgorithm::kChainElimination;
  std::vector<std::unique_ptr<ceres::CostFunction>> linearized_factors;
  std::unique_ptr<ceres::Problem> covariance_problem;  // ceres::Covariance's, built when needed
  std::string covariance_message = "ceres::Covariance::Compute failed";
  auto ceres_problem = [&]() -> ceres::Problem& {
    if (!covariance_problem) {
      covariance_problem = CovarianceProblem(built, o.compress_gnss_for_covariance, &linearized_factors);
    }
    return *covariance_problem;
  };
  auto compute_covariance = [&](Eigen::MatrixXd* cov) {
    if (use_chain) {
      ChainCovarianceOptions chain_options;
      chain_options.num_threads = o.num_threads;
      const ChainCovarianceResult r = ComputeChainMarginalCovariance(P, chain, chain_options);
      if (r.ok) {
        *cov = r.covariance;
        return true;
      }
      if (r.message.rfind("rank deficient", 0) == 0) {
        covariance_message = r.message;
        return false;
      }
      // Not a chain (a factor this elimination does not know): the general method.
      warnings->push_back("smoother: covariance by ceres::Covariance (" + r.message + ")");
      use_chain = false;
    }
    ceres::Problem& CP = ceres_problem();
    ceres::Covariance::Options co;
    co.num_threads = o.num_threads;
    co.algorithm_type = ceres::SPARSE_QR;
    co.sparse_linear_algebra_library_type = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)
                                                ? ceres::SUITE_SPARSE
                                                : ceres::EIGEN_SPARSE;
    ceres::Covariance covariance(co);
    std::vector<std::pair<const double*, const double*>> pairs;
    for (size_t i = 0; i < blocks.size(); ++i) {
      for (size_t j = i; j < blocks.size(); ++j) pairs.emplace_back(blocks[i].first, blocks[j].first);
    }
    covariance_message = "ceres::Covariance::Compute failed";
    if (!covariance.Compute(pairs, &CP)) return false;
    cov->setZero(dim, dim);
    for (size_t i = 0; i < blocks.size(); ++i) {
      for (size_t j = i; j < blocks.size(); ++j) {
        Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> blk(blocks[i].second, blocks[j].second);
        covariance.GetCovarianceBlock(blocks[i].first, blocks[j].first, blk.data());
        cov->block(offset[i], offset[j], blocks[i].second, blocks[j].second) = blk;
        cov->block(offset[j], offset[i], blocks[j].second, blocks[i].second) = blk.transpose();
      }
    }
    return true;
  };
  Eigen::MatrixXd cov;
  bool have_cov = compute_covariance(&cov);
  bool optional_dropped = false;
  if (!have_cov &&
      (o.estimate_pitch_misalignment || o.estimate_beam_tilts || o.estimate_lever_arm || o.estimate_ldv_time_offset)) {
    // Rank deficient with the optional LDV parameters: hold them for the covariance only, so
    // that the always-estimated ones still get a sigma; the optional ones are unobservable.
    // (The solve is over: P is only evaluated from here on.)
    ceres::Problem& Q = use_chain ? P : ceres_problem();
    manifolds->push_back(std::make_unique<ceres::SubsetManifold>(3, std::vector<int>{1, 2}));
    Q.SetManifold(x.Misalignment(), manifolds->back().get());
    manifolds->push_back(std::make_unique<ceres::SubsetManifold>(2, std::vector<int>{1}));
    Q.SetManifold(x.Tilt(), manifolds->back().get());
    if (o.estimate_lever_arm) Q.SetParameterBlockConstant(x.Lever());
    if (o.estimate_ldv_time_offset) Q.SetParameterBlockConstant(x.TimeOffset());
    have_cov = compute_covariance(&cov);
    optional_dropped = true;
    warnings->push_back(
        "smoother: the covariance is rank deficient with the optional LDV parameters (pitch misalignment, "
        "beam tilts, lever arm, time offset): the drive does not make them observable");
  }
  StaticCovariance out;
  out.blocks = std::move(blocks);
  out.offset = std::move(offset);
  out.dim = dim;
  out.ok = have_cov;
  out.optional_dropped = optional_dropped;
  out.message = covariance_message;
  if (have_cov) out.covariance = std::move(cov);
  return out;
}

}  // namespace ldvcal::smoother
