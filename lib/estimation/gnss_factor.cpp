#include "ldvcal/estimation/gnss_factor.h"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "ldvcal/estimation/so3_manifold.h"
#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/math/rotation.h"

namespace ldvcal::smoother {

Eigen::Matrix3d GnssResidual::Whitening(double lat_rad, double lon_rad, const Eigen::Vector3d& sigma_enu_m) {
  return sigma_enu_m.cwiseInverse().asDiagonal() * RotationEcefFromEnu(lat_rad, lon_rad).transpose();
}

GnssResidual GnssResidual::Make(const PreintegratedImu& at, const Eigen::Vector3d& lever_arm_b_m,
                                const Eigen::Vector3d& origin_e_m, const Eigen::Vector3d& fix_e_m,
                                const Eigen::Vector3d& sigma_enu_m, const Eigen::Vector3d& G_k,
                                const Eigen::Vector3d& dG, double interval_s) {
  const geodesy::Geodetic fix = geodesy::GeodeticFromEcef(fix_e_m);
  GnssResidual r = Displacement(at.dt_s, at.delta_R, at.delta_p_m, at.d_R_d_bg, at.d_p_d_bg, at.d_p_d_ba,
                                at.gyro_bias_lin_radps, at.accel_bias_lin_mps2, lever_arm_b_m, at.d_R_d_sg,
                                at.d_p_d_sg, at.d_p_d_sa);
  r.SetFix(origin_e_m, fix_e_m, Whitening(fix.lat_rad, fix.lon_rad, sigma_enu_m), G_k, dG, interval_s);
  return r;
}

GnssResidual GnssResidual::Displacement(double tau_s, const Eigen::Matrix3d& delta_R, const Eigen::Vector3d& delta_p_m,
                                        const Eigen::Matrix3d& d_R_d_bg, const Eigen::Matrix3d& d_p_d_bg,
                                        const Eigen::Matrix3d& d_p_d_ba, const Eigen::Vector3d& bg_lin,
                                        const Eigen::Vector3d& ba_lin, const Eigen::Vector3d& lever_arm_b_m,
                                        const Eigen::Matrix3d& d_R_d_sg, const Eigen::Matrix3d& d_p_d_sg,
                                        const Eigen::Matrix3d& d_p_d_sa) {
  GnssResidual r;
  r.tau_s = tau_s;
  // Delta R (l + dphi x l) = Delta R l - Delta R [l]x d_R_d_bg db_g.
  r.B_g = (d_p_d_bg - delta_R * Skew(lever_arm_b_m) * d_R_d_bg).cast<float>();
  r.B_a = d_p_d_ba.cast<float>();
  // With the stored (rounded) B: x_b at the linearisation biases is Delta p + Delta R l.
  r.x_b0 = delta_p_m + delta_R * lever_arm_b_m - r.B_g.cast<double>() * bg_lin - r.B_a.cast<double>() * ba_lin;
  // The same for the scale factors, linearised at s = 0 (nothing to subtract from x_b0).
  r.B_sg = d_p_d_sg - delta_R * Skew(lever_arm_b_m) * d_R_d_sg;
  r.B_sa = d_p_d_sa;
  return r;
}

void GnssResidual::SetFix(const Eigen::Vector3d& origin_e_m, const Eigen::Vector3d& fix_e_m,
                          const Eigen::Matrix3d& whitening, const Eigen::Vector3d& G_k, const Eigen::Vector3d& dG,
                          double interval_s) {
  GnssFixTerms::Set(tau_s, origin_e_m, fix_e_m, whitening, G_k, dG, interval_s);
}

void GnssFixTerms::Set(double tau, const Eigen::Vector3d& origin_e_m, const Eigen::Vector3d& fix_e_m,
                       const Eigen::Matrix3d& whitening, const Eigen::Vector3d& G_k, const Eigen::Vector3d& dG,
                       double interval_s) {
  const Eigen::Vector3d w = EarthRate_e();
  const Eigen::Matrix3d W = Skew(w);
  const Eigen::Matrix3d C_e_i = ExpSO3(-tau * w);
  // int_0^tau int_0^s G_i with G_e linear in time over the interval and G_i = (I + s W) G_e
  // (first order in omega s; the same model as the IMU factor, docs/smoother.md §3.2).
  const double t2 = tau * tau, t3 = t2 * tau;
  const Eigen::Vector3d gg = (0.5 * t2) * G_k + (t3 / 6.0) * (W * G_k) + (t3 / (6.0 * interval_s)) * dG;
  // r_e - origin = (C_e_i - I) origin + C_e_i [p_k + (v_k + w x p_k) tau + C (..) + (w x origin) tau + gg].
  const Eigen::Vector3d constant_e_m =
      (C_e_i - Eigen::Matrix3d::Identity()) * origin_e_m + C_e_i * (w.cross(origin_e_m) * tau + gg);
  SC = whitening * C_e_i;
  offset = whitening * (constant_e_m - (fix_e_m - origin_e_m));
}

double GnssScaleDisplacementBound_m(double tau_s, double specific_force_max_mps2, double rate_max_radps,
                                    double lever_arm_m, double gyro_scale_max, double accel_scale_max) {
  const double t2 = tau_s * tau_s;
  return 0.5 * t2 * specific_force_max_mps2 * accel_scale_max +
         (t2 * tau_s / 6.0 * specific_force_max_mps2 + lever_arm_m * tau_s) * rate_max_radps * gyro_scale_max;
}

ceres::CostFunction* GnssResidual::Create(const GnssResidual& r) { return new GnssFactor(r); }

namespace {

using RowMajor33 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
using RowMajor34 = Eigen::Matrix<double, 3, 4, Eigen::RowMajor>;
using RowMajorX = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Every block has a 3-dimensional tangent space: block b's tangent columns are 3b .. 3b + 2.
constexpr int kTangentPerBlock = 3;
constexpr int kNodeBlocks = 5;  // q_e_b, v, p, b_g, b_a

/// The node's values every fix of it uses (evaluated once per node and evaluation).
struct NodeValues {
  Eigen::Matrix3d C;                  // C_e_b,k
  Eigen::Vector3d p, v_inertial, bg, ba;  // v_inertial = v_k + omega_ie x p_k
  Eigen::Vector3d sg = Eigen::Vector3d::Zero(), sa = Eigen::Vector3d::Zero();  // scale factors
  bool with_scale_factors = false;
  Eigen::Matrix<double, 4, 3> plus_jacobian;  // of q_e_b,k (so3_manifold.h)
  /// `scale_block`: index of the s_g block (s_a follows it), negative without scale factors.
  explicit NodeValues(double const* const* x, int scale_block = -1) {
    const Eigen::Map<const Eigen::Quaterniond> q(x[0]);
    C = q.toRotationMatrix();
    p = Eigen::Map<const Eigen::Vector3d>(x[2]);
    v_inertial = Eigen::Map<const Eigen::Vector3d>(x[1]) + EarthRate_e().cross(p);
    bg = Eigen::Map<const Eigen::Vector3d>(x[3]);
    ba = Eigen::Map<const Eigen::Vector3d>(x[4]);
    if (scale_block >= 0) {
      with_scale_factors = true;
      sg = Eigen::Map<const Eigen::Vector3d>(x[scale_block]);
      sa = Eigen::Map<const Eigen::Vector3d>(x[scale_block + 1]);
    }
    plus_jacobian = QuaternionPlusJacobian(x[0]);
  }
};

/// The correlated error's part of one fix (GnssErrorTerms): its weights and white sigma, with
/// error blocks only.
struct FixError {
  const GnssErrorWeights* weights = nullptr;
  const Eigen::Vector3d* white_sigma_enu_m = nullptr;
};

/// One fix's whitened residual (displacement d, its scale-factor terms sd where the node has
/// them, build terms r_; with the correlated error term of the error states x[5], x[6]
/// where num_error_blocks says, from `error`) and, where J != nullptr, its tangent Jacobian: 3
/// rows of `cols` (row-major), columns [phi, v, p, b_g, b_a, e_k, e_k+1, s_g, s_a] as present.
void EvaluateFix(const GnssDisplacement& d, const GnssScaleDisplacement* sd, const GnssFixTerms& r_,
                 const FixError& error, const NodeValues& n, double const* const* x, int num_error_blocks,
                 double* residual, double* J, int cols) {
  const Eigen::Matrix3d B_g = d.B_g.cast<double>(), B_a = d.B_a.cast<double>();
  Eigen::Vector3d x_b = d.x_b0 + B_g * n.bg + B_a * n.ba;
  if (n.with_scale_factors) x_b += sd->B_sg * n.sg + sd->B_sa * n.sa;
  const double tau = d.tau_s;
  const Eigen::Vector3d inner = n.p + n.v_inertial * tau + n.C * x_b;
  Eigen::Map<Eigen::Vector3d> res(residual);
  res = r_.SC * inner + r_.offset;
  // The correlated error term + diag(1/sigma) (w_k e_k + w_k1 e_k+1) (GnssErrorTerms).
  Eigen::Vector3d w_k = Eigen::Vector3d::Zero(), w_k1 = Eigen::Vector3d::Zero();
  if (num_error_blocks >= 1) {
    const Eigen::Vector3d inv_sigma = error.white_sigma_enu_m->cwiseInverse();
    w_k = error.weights->w_k * inv_sigma;
    w_k1 = error.weights->w_k1 * inv_sigma;
    res += w_k.cwiseProduct(Eigen::Map<const Eigen::Vector3d>(x[5]));
  }
  if (num_error_blocks >= 2) res += w_k1.cwiseProduct(Eigen::Map<const Eigen::Vector3d>(x[6]));
  if (J == nullptr) return;
  Eigen::Map<RowMajorX> Jm(J, 3, cols);
  const Eigen::Matrix3d SCC = r_.SC * n.C;
  // d(C Exp(d) x_b)/dd = -C [x_b]x (right perturbation, Forster 2017 eq. 9).
  Jm.block<3, 3>(0, 0) = -SCC * Skew(x_b);
  Jm.block<3, 3>(0, 3) = tau * r_.SC;
  Jm.block<3, 3>(0, 6) = r_.SC * (Eigen::Matrix3d::Identity() + tau * Skew(EarthRate_e()));
  Jm.block<3, 3>(0, 9) = SCC * B_g;
  Jm.block<3, 3>(0, 12) = SCC * B_a;
  int c = kTangentPerBlock * kNodeBlocks;
  if (num_error_blocks >= 1) {
    Jm.block<3, 3>(0, c) = w_k.asDiagonal();
    c += kTangentPerBlock;
  }
  if (num_error_blocks >= 2) {
    Jm.block<3, 3>(0, c) = w_k1.asDiagonal();
    c += kTangentPerBlock;
  }
  if (n.with_scale_factors) {
    Jm.block<3, 3>(0, c) = SCC * sd->B_sg;
    Jm.block<3, 3>(0, c + kTangentPerBlock) = SCC * sd->B_sa;
  }
}

/// Writes the tangent Jacobian T (rows x 3 per block) as the blocks' Ceres Jacobians, rows
/// `row0` .. `row0 + T.rows() - 1` of each (row-major, num_rows rows): the quaternion's ambient
/// one T_phi 4 PlusJacobian^T (AmbientFromTangentJacobian), the others as they are.
template <typename Tangent>
void WriteBlockJacobians(const Tangent& T, const NodeValues& n, int num_blocks, int row0, double** jacobians) {
  const Eigen::Index rows = T.rows();
  if (jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>>(jacobians[0] + 4 * row0, rows, 4) =
        4.0 * T.leftCols(kTangentPerBlock) * n.plus_jacobian.transpose();
  }
  for (int b = 1; b < num_blocks; ++b) {
    if (jacobians[b] == nullptr) continue;
    Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(jacobians[b] + 3 * row0, rows, 3) =
        T.middleCols(kTangentPerBlock * b, kTangentPerBlock);
  }
}

}  // namespace

bool GnssFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  const NodeValues node(x);
  constexpr int kCols = kTangentPerBlock * kNodeBlocks;
  Eigen::Matrix<double, 3, kCols, Eigen::RowMajor> J;
  EvaluateFix(r_, nullptr, r_, FixError{}, node, x, 0, residuals, jacobians != nullptr ? J.data() : nullptr, kCols);
  if (jacobians != nullptr) WriteBlockJacobians(J, node, kNodeBlocks, 0, jacobians);
  return true;
}

GnssNodeFactor::GnssNodeFactor(std::shared_ptr<const GnssNodeDisplacements> displacements,
                               std::vector<uint32_t> index, std::vector<GnssFixTerms> terms,
                               const ceres::LossFunction* loss, int num_error_blocks, bool with_scale_factors,
                               GnssNodeRows rows, GnssErrorTerms error)
    : displacements_(std::move(displacements)),
      index_(std::move(index)),
      terms_(std::move(terms)),
      error_(std::move(error)),
      loss_(loss),
      num_error_blocks_(num_error_blocks),
      with_scale_factors_(with_scale_factors) {
  Configure(rows);
}

std::shared_ptr<const GnssNodeDisplacements> GnssNodeDisplacements::Own(std::vector<GnssDisplacement> at,
                                                                        std::vector<GnssScaleDisplacement> scale) {
  if (!scale.empty() && scale.size() != at.size()) {
    throw std::invalid_argument("GnssNodeDisplacements: scale terms not parallel to the displacements");
  }
  struct Block {
    std::vector<GnssDisplacement> at;
    std::vector<GnssScaleDisplacement> scale;
    GnssNodeDisplacements view;
  };
  auto block = std::make_shared<Block>();
  block->at = std::move(at);
  block->scale = std::move(scale);
  block->view = {block->at.data(), block->scale.empty() ? nullptr : block->scale.data(), block->at.size()};
  return std::shared_ptr<const GnssNodeDisplacements>(block, &block->view);
}

GnssNodeFactor::GnssNodeFactor(const std::vector<GnssResidual>& fixes, const ceres::LossFunction* loss,
                               int num_error_blocks, bool with_scale_factors, GnssNodeRows rows, GnssErrorTerms error)
    : error_(std::move(error)),
      loss_(loss),
      num_error_blocks_(num_error_blocks),
      with_scale_factors_(with_scale_factors) {
  std::vector<GnssDisplacement> at;
  std::vector<GnssScaleDisplacement> scale;
  for (const GnssResidual& f : fixes) {
    index_.push_back(static_cast<uint32_t>(at.size()));
    at.push_back(f);
    scale.push_back(f);
    terms_.push_back(f);
  }
  displacements_ = GnssNodeDisplacements::Own(std::move(at), std::move(scale));
  Configure(rows);
}

void GnssNodeFactor::Configure(GnssNodeRows rows) {
  if (displacements_ == nullptr || index_.size() != terms_.size() ||
      (with_scale_factors_ && displacements_->scale == nullptr && displacements_->count > 0)) {
    throw std::invalid_argument("GnssNodeFactor: displacements, indices and terms do not match");
  }
  if (num_error_blocks_ > 0 && (error_.white_sigma_enu_m == nullptr || error_.weights.size() != terms_.size())) {
    throw std::invalid_argument("GnssNodeFactor: error blocks without the white sigma and weights of every fix");
  }
  for (const uint32_t i : index_) {
    if (i >= displacements_->count) throw std::invalid_argument("GnssNodeFactor: displacement index out of range");
  }
  *mutable_parameter_block_sizes() = {4, 3, 3, 3, 3};
  for (int b = 0; b < num_error_blocks_; ++b) mutable_parameter_block_sizes()->push_back(3);
  if (with_scale_factors_) {
    mutable_parameter_block_sizes()->push_back(3);
    mutable_parameter_block_sizes()->push_back(3);
  }
  tangent_size_ = kTangentPerBlock * static_cast<int>(parameter_block_sizes().size());
  const int per_fix_rows = static_cast<int>(3 * terms_.size());
  compressed_ = rows == GnssNodeRows::kCompressed && per_fix_rows > tangent_size_ + 1;
  set_num_residuals(compressed_ ? tangent_size_ + 1 : per_fix_rows);
}

namespace {

/// Fix i's residual and tangent Jacobian (J: nullptr for none) with the per-fix loss:
/// r' = g(s) r, J' = g J + 2 g'(s) r r^T J, g = sqrt(rho(s)/s) (rho(0)/0 -> rho'(0) = 1 for
/// Ceres' losses).
void FixRowsWithLoss(const GnssDisplacement& d, const GnssScaleDisplacement* sd, const GnssFixTerms& t,
                     const FixError& error, const NodeValues& node, double const* const* x, int num_error_blocks,
                     const ceres::LossFunction* loss, double* residual, double* J, int cols) {
  EvaluateFix(d, sd, t, error, node, x, num_error_blocks, residual, J, cols);
  if (loss == nullptr) return;
  Eigen::Map<Eigen::Vector3d> r(residual);
  const double s = r.squaredNorm();
  double rho[3];
  loss->Evaluate(s, rho);
  if (!(s > 0.0) || rho[0] == s) return;  // g = 1, g' = 0
  const double g = std::sqrt(rho[0] / s);
  const double two_dg = (rho[1] * s - rho[0]) / (s * s * g);  // 2 dg/ds
  if (J != nullptr) {
    Eigen::Map<RowMajorX> Jm(J, 3, cols);
    const Eigen::RowVectorXd rTJ = r.transpose() * Jm;
    Jm = g * Jm + two_dg * r * rTJ;
  }
  r *= g;
}

/// Fix i's correlated-error part of factor f (none without error blocks).
FixError FixErrorOf(const GnssNodeFactor& f, size_t i) {
  if (f.num_error_blocks() == 0) return {};
  return {&f.error_weights(i), &f.white_sigma_enu_m(i)};
}

}  // namespace

Eigen::Vector3d GnssNodeFactor::RawResidual(size_t i, double const* const* x) const {
  Eigen::Vector3d r;
  const uint32_t k = index_[i];
  const NodeValues node(x, with_scale_factors_ ? kNodeBlocks + num_error_blocks_ : -1);
  EvaluateFix(displacements_->at[k], with_scale_factors_ ? &displacements_->scale[k] : nullptr, terms_[i],
              FixErrorOf(*this, i), node, x, num_error_blocks_, r.data(), nullptr, tangent_size_);
  return r;
}

bool GnssNodeFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  const int num_blocks = static_cast<int>(parameter_block_sizes().size());
  const NodeValues node(x, with_scale_factors_ ? kNodeBlocks + num_error_blocks_ : -1);
  const int cols = tangent_size_;
  const size_t n = terms_.size();
  // Fix i's loss-corrected rows (J: nullptr for none).
  auto fix_rows = [&](size_t i, double* r, double* J) {
    const uint32_t k = index_[i];
    FixRowsWithLoss(displacements_->at[k], with_scale_factors_ ? &displacements_->scale[k] : nullptr, terms_[i],
                    FixErrorOf(*this, i), node, x, num_error_blocks_, loss_, r, J, cols);
  };
  if (!compressed_) {
    // Per fix: 3 rows each, written as they come.
    Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor> J(3, cols);
    for (size_t i = 0; i < n; ++i) {
      fix_rows(i, residuals + 3 * i, jacobians != nullptr ? J.data() : nullptr);
      if (jacobians != nullptr) WriteBlockJacobians(J, node, num_blocks, static_cast<int>(3 * i), jacobians);
    }
    return true;
  }
  const int rows = num_residuals();
  Eigen::Map<Eigen::VectorXd> out(residuals, rows);
  if (jacobians == nullptr) {
    // The cost only: (|r|, 0, ..., 0).
    double squared = 0.0;
    for (size_t i = 0; i < n; ++i) {
      Eigen::Vector3d r;
      fix_rows(i, r.data(), nullptr);
      squared += r.squaredNorm();
    }
    out.setZero();
    out(0) = std::sqrt(squared);
    return true;
  }
  const Eigen::Index m = static_cast<Eigen::Index>(3 * n);
  RowMajorX J(m, cols);
  Eigen::VectorXd r(m);
  for (size_t i = 0; i < n; ++i) {
    fix_rows(i, r.data() + 3 * i, J.row(3 * i).data());
  }
  const double r_squared = r.squaredNorm();
  // R^T R = J^T J by Cholesky of the Gram matrix (~half the flops of a QR of the 3n x n_t J);
  // r_c = R^-T J^T r solves R^T r_c = J^T r.
  Eigen::MatrixXd R(cols, cols);
  Eigen::VectorXd r_c(cols);
  double rho_squared = -1.0;
  {
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(cols, cols);
    H.selfadjointView<Eigen::Lower>().rankUpdate(J.transpose());
    const Eigen::LLT<Eigen::MatrixXd, Eigen::Lower> llt(H);
    if (llt.info() == Eigen::Success) {
      R = llt.matrixU();
      r_c = llt.matrixL().solve(J.transpose() * r);
      rho_squared = r_squared - r_c.squaredNorm();
    }
  }
  // A Gram matrix singular to working precision (a column of zeros, e.g. v at tau = 0 only)
  // fails the Cholesky or loses |r_c| <= |r|: the Householder QR of [J r] instead, whose last
  // column is [r_c; rho] with R^T R = J^T J, R^T r_c = J^T r, |r_c|^2 + rho^2 = |r|^2 for any rank.
  constexpr double kCostTolerance = 1e-12;  // relative: |r_c|^2 may exceed |r|^2 only by rounding
  if (rho_squared < -kCostTolerance * r_squared) {
    Eigen::MatrixXd A(m, cols + 1);
    A.leftCols(cols) = J;
    A.col(cols) = r;
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
    const Eigen::MatrixXd upper = qr.matrixQR().topRows(cols + 1).triangularView<Eigen::Upper>();
    R = upper.topLeftCorner(cols, cols);
    r_c = upper.col(cols).head(cols);
    rho_squared = upper(cols, cols) * upper(cols, cols);
  }
  out.head(cols) = r_c;
  out(cols) = std::sqrt(std::max(0.0, rho_squared));
  RowMajorX T = RowMajorX::Zero(rows, cols);  // the last row: zero Jacobian
  T.topRows(cols) = R;
  WriteBlockJacobians(T, node, num_blocks, 0, jacobians);
  return true;
}

}  // namespace ldvcal::smoother
