#include "ldvcal/estimation/gnss_factor.h"

#include <cmath>

#include "ldvcal/estimation/so3_manifold.h"
#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/math/rotation.h"

namespace ldvcal::smoother {

GnssResidual GnssResidual::Make(const PreintegratedImu& at, const Eigen::Vector3d& lever_arm_b_m,
                                const Eigen::Vector3d& origin_e_m, const Eigen::Vector3d& fix_e_m,
                                const Eigen::Vector3d& sigma_enu_m, const Eigen::Vector3d& G_k,
                                const Eigen::Vector3d& dG, double interval_s) {
  GnssResidual r;
  r.at = at;
  r.lever_arm_b_m = lever_arm_b_m;
  const double tau = at.dt_s;
  const Eigen::Vector3d w = EarthRate_e();
  const Eigen::Matrix3d W = Skew(w);
  r.C_e_i = ExpSO3(-tau * w);
  // int_0^tau int_0^s G_i with G_e linear in time over the interval and G_i = (I + s W) G_e
  // (first order in omega s; the same model as the IMU factor, docs/smoother.md §3.2).
  const double t2 = tau * tau, t3 = t2 * tau;
  const Eigen::Vector3d gg = (0.5 * t2) * G_k + (t3 / 6.0) * (W * G_k) + (t3 / (6.0 * interval_s)) * dG;
  // r_e - origin = (C_e_i - I) origin + C_e_i [p_k + (v_k + w x p_k) tau + C (..) + (w x origin) tau + gg].
  r.constant_e_m = (r.C_e_i - Eigen::Matrix3d::Identity()) * origin_e_m + r.C_e_i * (w.cross(origin_e_m) * tau + gg);
  r.measured_rel_e_m = fix_e_m - origin_e_m;
  const geodesy::Geodetic fix = geodesy::GeodeticFromEcef(fix_e_m);
  const Eigen::Matrix3d C_n_e = RotationEcefFromEnu(fix.lat_rad, fix.lon_rad).transpose();
  r.whitening = sigma_enu_m.cwiseInverse().asDiagonal() * C_n_e;
  return r;
}

ceres::CostFunction* GnssResidual::Create(const GnssResidual& r) { return new GnssFactor(r); }

namespace {

// GnssFactor::Evaluate for any GnssResidual (shared with GnssNodeFactor).
void EvaluateFix(const GnssResidual& r_, double const* const* x, double* residuals, double** jacobians) {
  const Eigen::Map<const Eigen::Quaterniond> q(x[0]);
  const Eigen::Map<const Eigen::Vector3d> v(x[1]), p(x[2]), bg(x[3]), ba(x[4]);
  const PreintegratedImu& at = r_.at;
  const Eigen::Vector3d dbg = bg - at.gyro_bias_lin_radps;
  const Eigen::Vector3d dba = ba - at.accel_bias_lin_mps2;
  const Eigen::Vector3d& l = r_.lever_arm_b_m;
  const Eigen::Vector3d dphi = at.d_R_d_bg * dbg;
  const Eigen::Vector3d xb = at.delta_p_m + at.d_p_d_bg * dbg + at.d_p_d_ba * dba + at.delta_R * (l + dphi.cross(l));
  const Eigen::Vector3d w = EarthRate_e();
  const double tau = at.dt_s;
  const Eigen::Matrix3d C = q.toRotationMatrix();
  const Eigen::Vector3d inner = p + (v + w.cross(p)) * tau + C * xb;
  Eigen::Map<Eigen::Vector3d> res(residuals);
  res = r_.whitening * (r_.constant_e_m + r_.C_e_i * inner - r_.measured_rel_e_m);
  if (jacobians == nullptr) return;
  const Eigen::Matrix3d SC = r_.whitening * r_.C_e_i;
  using RowMajor33 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
  using RowMajor34 = Eigen::Matrix<double, 3, 4, Eigen::RowMajor>;
  if (jacobians[0] != nullptr) {
    const Eigen::Matrix3d J = -SC * C * Skew(xb);
    Eigen::Map<RowMajor34>{jacobians[0]} = AmbientFromTangentJacobian<3>(J, x[0]);
  }
  if (jacobians[1] != nullptr) Eigen::Map<RowMajor33>{jacobians[1]} = tau * SC;
  if (jacobians[2] != nullptr) Eigen::Map<RowMajor33>{jacobians[2]} = SC * (Eigen::Matrix3d::Identity() + tau * Skew(w));
  if (jacobians[3] != nullptr) {
    Eigen::Map<RowMajor33>{jacobians[3]} = SC * C * (at.d_p_d_bg - at.delta_R * Skew(l) * at.d_R_d_bg);
  }
  if (jacobians[4] != nullptr) Eigen::Map<RowMajor33>{jacobians[4]} = SC * C * at.d_p_d_ba;
}

}  // namespace

bool GnssFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  EvaluateFix(r_, x, residuals, jacobians);
  return true;
}

GnssNodeFactor::GnssNodeFactor(const std::vector<GnssResidual>& fixes, const ceres::LossFunction* loss)
    : fixes_(fixes), loss_(loss) {
  set_num_residuals(static_cast<int>(3 * fixes.size()));
  *mutable_parameter_block_sizes() = {4, 3, 3, 3, 3};
}

Eigen::Vector3d GnssNodeFactor::RawResidual(size_t i, double const* const* x) const {
  Eigen::Vector3d r;
  EvaluateFix(fixes_[i], x, r.data(), nullptr);
  return r;
}

bool GnssNodeFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  constexpr int kSizes[5] = {4, 3, 3, 3, 3};
  double J_storage[3 * 16];
  double* J[5] = {J_storage, J_storage + 12, J_storage + 21, J_storage + 30, J_storage + 39};
  for (size_t i = 0; i < fixes_.size(); ++i) {
    Eigen::Map<Eigen::Vector3d> r(residuals + 3 * i);
    EvaluateFix(fixes_[i], x, r.data(), jacobians != nullptr ? J : nullptr);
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
    for (int b = 0; b < 5; ++b) {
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
