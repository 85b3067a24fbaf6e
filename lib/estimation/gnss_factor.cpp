#include "ldvcal/estimation/gnss_factor.h"

#include <cmath>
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
  r.B_g = d_p_d_bg - delta_R * Skew(lever_arm_b_m) * d_R_d_bg;
  r.B_a = d_p_d_ba;
  r.x_b0 = delta_p_m + delta_R * lever_arm_b_m - r.B_g * bg_lin - r.B_a * ba_lin;
  // The same for the scale factors, linearised at s = 0 (nothing to subtract from x_b0).
  r.B_sg = d_p_d_sg - delta_R * Skew(lever_arm_b_m) * d_R_d_sg;
  r.B_sa = d_p_d_sa;
  return r;
}

void GnssResidual::SetFix(const Eigen::Vector3d& origin_e_m, const Eigen::Vector3d& fix_e_m,
                          const Eigen::Matrix3d& whitening, const Eigen::Vector3d& G_k, const Eigen::Vector3d& dG,
                          double interval_s) {
  const double tau = tau_s;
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

ceres::CostFunction* GnssResidual::Create(const GnssResidual& r) { return new GnssFactor(r); }

namespace {

using RowMajor33 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
using RowMajor34 = Eigen::Matrix<double, 3, 4, Eigen::RowMajor>;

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

// GnssFactor::Evaluate for any GnssResidual (shared with GnssNodeFactor). `scale_jacobians`
// (with n.with_scale_factors; entries may be nullptr): the row-major 3x3 Jacobians of s_g, s_a.
void EvaluateFix(const GnssResidual& r_, const NodeValues& n, double* residuals, double** jacobians,
                 double** scale_jacobians = nullptr) {
  Eigen::Vector3d x_b = r_.x_b0 + r_.B_g * n.bg + r_.B_a * n.ba;
  if (n.with_scale_factors) x_b += r_.B_sg * n.sg + r_.B_sa * n.sa;
  const double tau = r_.tau_s;
  const Eigen::Vector3d inner = n.p + n.v_inertial * tau + n.C * x_b;
  Eigen::Map<Eigen::Vector3d>{residuals} = r_.SC * inner + r_.offset;
  if (jacobians == nullptr) return;
  const Eigen::Matrix3d SCC = r_.SC * n.C;
  if (jacobians[0] != nullptr) {
    // d(C Exp(d) x_b)/dd = -C [x_b]x (right perturbation, Forster 2017 eq. 9); ambient as in
    // AmbientFromTangentJacobian, with the node's Plus Jacobian computed once.
    const Eigen::Matrix3d J = -SCC * Skew(x_b);
    Eigen::Map<RowMajor34>{jacobians[0]} = 4.0 * J * n.plus_jacobian.transpose();
  }
  if (jacobians[1] != nullptr) Eigen::Map<RowMajor33>{jacobians[1]} = tau * r_.SC;
  if (jacobians[2] != nullptr) {
    Eigen::Map<RowMajor33>{jacobians[2]} = r_.SC * (Eigen::Matrix3d::Identity() + tau * Skew(EarthRate_e()));
  }
  if (jacobians[3] != nullptr) Eigen::Map<RowMajor33>{jacobians[3]} = SCC * r_.B_g;
  if (jacobians[4] != nullptr) Eigen::Map<RowMajor33>{jacobians[4]} = SCC * r_.B_a;
  if (scale_jacobians == nullptr) return;
  if (scale_jacobians[0] != nullptr) Eigen::Map<RowMajor33>{scale_jacobians[0]} = SCC * r_.B_sg;
  if (scale_jacobians[1] != nullptr) Eigen::Map<RowMajor33>{scale_jacobians[1]} = SCC * r_.B_sa;
}

}  // namespace

bool GnssFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  EvaluateFix(r_, NodeValues(x), residuals, jacobians);
  return true;
}

GnssNodeFactor::GnssNodeFactor(std::vector<GnssResidual> fixes, const ceres::LossFunction* loss, int num_error_blocks,
                               bool with_scale_factors)
    : fixes_(std::move(fixes)), loss_(loss), num_error_blocks_(num_error_blocks), with_scale_factors_(with_scale_factors) {
  set_num_residuals(static_cast<int>(3 * fixes_.size()));
  *mutable_parameter_block_sizes() = {4, 3, 3, 3, 3};
  for (int b = 0; b < num_error_blocks_; ++b) mutable_parameter_block_sizes()->push_back(3);
  if (with_scale_factors_) {
    mutable_parameter_block_sizes()->push_back(3);
    mutable_parameter_block_sizes()->push_back(3);
  }
}

namespace {

/// Adds the correlated error term of fix r to its whitened residual (blocks 5, 6: e_k, e_k+1).
void AddErrorTerm(const GnssResidual& r, double const* const* x, int num_error_blocks, double* residual) {
  Eigen::Map<Eigen::Vector3d> res(residual);
  if (num_error_blocks >= 1) res += r.error_weight_k * r.error_inv_sigma_enu.cwiseProduct(Eigen::Map<const Eigen::Vector3d>(x[5]));
  if (num_error_blocks >= 2) res += r.error_weight_k1 * r.error_inv_sigma_enu.cwiseProduct(Eigen::Map<const Eigen::Vector3d>(x[6]));
}

}  // namespace

Eigen::Vector3d GnssNodeFactor::RawResidual(size_t i, double const* const* x) const {
  Eigen::Vector3d r;
  EvaluateFix(fixes_[i], NodeValues(x, with_scale_factors_ ? 5 + num_error_blocks_ : -1), r.data(), nullptr);
  AddErrorTerm(fixes_[i], x, num_error_blocks_, r.data());
  return r;
}

bool GnssNodeFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  // Blocks: node 0-4, error states 5 .. 4 + num_error_blocks_, then s_g, s_a.
  constexpr int kSizes[9] = {4, 3, 3, 3, 3, 3, 3, 3, 3};
  double J_storage[3 * 28];
  double* J[9] = {J_storage,      J_storage + 12, J_storage + 21, J_storage + 30, J_storage + 39,
                  J_storage + 48, J_storage + 57, J_storage + 66, J_storage + 75};
  const int scale_block = with_scale_factors_ ? 5 + num_error_blocks_ : -1;
  const int num_blocks = 5 + num_error_blocks_ + (with_scale_factors_ ? 2 : 0);
  const NodeValues node(x, scale_block);
  double* J_scale[2] = {with_scale_factors_ ? J[5 + num_error_blocks_] : nullptr,
                        with_scale_factors_ ? J[6 + num_error_blocks_] : nullptr};
  for (size_t i = 0; i < fixes_.size(); ++i) {
    Eigen::Map<Eigen::Vector3d> r(residuals + 3 * i);
    const GnssResidual& fix = fixes_[i];
    EvaluateFix(fix, node, r.data(), jacobians != nullptr ? J : nullptr,
                jacobians != nullptr && with_scale_factors_ ? J_scale : nullptr);
    AddErrorTerm(fix, x, num_error_blocks_, r.data());
    if (jacobians != nullptr && num_error_blocks_ >= 1) {
      Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>{J[5]} =
          (fix.error_weight_k * fix.error_inv_sigma_enu).asDiagonal();
    }
    if (jacobians != nullptr && num_error_blocks_ >= 2) {
      Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>{J[6]} =
          (fix.error_weight_k1 * fix.error_inv_sigma_enu).asDiagonal();
    }
    // Per-fix loss: r' = g(s) r, g = sqrt(rho(s)/s) (rho(0)/0 -> rho'(0) = 1 for Ceres' losses).
    double g = 1.0, two_dg = 0.0;
    if (loss_ != nullptr) {
      const double s = r.squaredNorm();
      double rho[3];
      loss_->Evaluate(s, rho);
      if (s > 0.0 && rho[0] != s) {
        g = std::sqrt(rho[0] / s);
        two_dg = (rho[1] * s - rho[0]) / (s * s * g);  // 2 dg/ds
      }
    }
    const Eigen::Vector3d r_raw = r;
    r = g * r_raw;
    if (jacobians == nullptr) continue;
    for (int b = 0; b < num_blocks; ++b) {
      if (jacobians[b] == nullptr) continue;
      const Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>> Ji(J[b], 3, kSizes[b]);
      Eigen::Map<Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>> out(jacobians[b] + 3 * i * kSizes[b], 3,
                                                                                 kSizes[b]);
      if (two_dg == 0.0) {
        out = g * Ji;
      } else {
        out = g * Ji + two_dg * r_raw * (r_raw.transpose() * Ji);
      }
    }
  }
  return true;
}

}  // namespace ldvcal::smoother
