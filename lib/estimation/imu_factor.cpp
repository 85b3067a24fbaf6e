#include "ldvcal/estimation/imu_factor.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <stdexcept>
#include <utility>

#include "ldvcal/estimation/so3_manifold.h"
#include "ldvcal/math/rotation.h"

namespace ldvcal::smoother {
namespace {

// Weights of int_0^T G_i ds and int_0^T int_0^s G_i with G_e linear in time between G_k and
// G_k+1 and G_i = (I + s [omega]) G_e to first order in omega s (docs/smoother.md §3.2).
void GravitationWeights(double T, const Eigen::Matrix3d& W, Eigen::Matrix3d* K_v_k, Eigen::Matrix3d* K_v_k1,
                        Eigen::Matrix3d* K_p_k, Eigen::Matrix3d* K_p_k1) {
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  *K_v_k = 0.5 * T * I + (T * T / 6.0) * W;
  *K_v_k1 = 0.5 * T * I + (T * T / 3.0) * W;
  *K_p_k = (T * T / 3.0) * I + (T * T * T / 12.0) * W;
  *K_p_k1 = (T * T / 6.0) * I + (T * T * T / 12.0) * W;
}

}  // namespace

ImuFactor::ImuFactor(std::shared_ptr<const PreintegratedImu> pre, const Eigen::Vector3d& origin_e_m,
                     const GravitationLinearization& grav_k, const GravitationLinearization& grav_k1,
                     bool with_scale_factors)
    : pre_(std::move(pre)),
      with_scale_factors_(with_scale_factors),
      origin_e_m_(origin_e_m),
      grav_k_(grav_k),
      grav_k1_(grav_k1) {
  if (pre_ == nullptr) throw std::invalid_argument("ImuFactor: no preintegration");
  set_num_residuals(kNumResiduals);
  *mutable_parameter_block_sizes() = {4, 3, 3, 4, 3, 3, 3, 3};
  if (with_scale_factors_) {
    mutable_parameter_block_sizes()->push_back(3);
    mutable_parameter_block_sizes()->push_back(3);
  }
  const double T = pre_->dt_s;
  const Eigen::Vector3d w = EarthRate_e();
  C_ie_ = ExpSO3(T * w);
  w_r0_ = w.cross(origin_e_m_);
  d_pos0_ = (C_ie_ - Eigen::Matrix3d::Identity()) * origin_e_m_;
  d_vel0_ = (C_ie_ - Eigen::Matrix3d::Identity()) * w_r0_;
  // Whitening: residual' = L^-1 residual with covariance = L L^T.
  const Eigen::LLT<Eigen::Matrix<double, 9, 9>> llt(pre_->covariance);
  sqrt_info_ = llt.matrixL().solve(Eigen::Matrix<double, 9, 9>::Identity());
}

Eigen::Matrix<double, 9, 1> ImuFactor::RawResidual(double const* const* x) const {
  Eigen::Matrix<double, 9, 1> r;
  Evaluate(x, r.data(), nullptr);
  // Undo the whitening with L, refactored from the covariance (the same L as the constructor's).
  const Eigen::Matrix<double, 9, 9> sqrt_cov = Eigen::LLT<Eigen::Matrix<double, 9, 9>>(pre_->covariance).matrixL();
  return sqrt_cov * r;
}

bool ImuFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  const Eigen::Map<const Eigen::Quaterniond> q_k(x[0]);
  const Eigen::Map<const Eigen::Vector3d> v_k(x[1]), p_k(x[2]);
  const Eigen::Map<const Eigen::Quaterniond> q_k1(x[3]);
  const Eigen::Map<const Eigen::Vector3d> v_k1(x[4]), p_k1(x[5]), bg(x[6]), ba(x[7]);
  const PreintegratedImu& pre = *pre_;
  const double T = pre.dt_s;
  const Eigen::Matrix3d W = Skew(EarthRate_e());  // [omega_ie]x
  Eigen::Matrix3d K_v_k, K_v_k1, K_p_k, K_p_k1;  // gravitation integral weights
  GravitationWeights(T, W, &K_v_k, &K_v_k1, &K_p_k, &K_p_k1);

  const Eigen::Matrix3d C_k = q_k.toRotationMatrix();
  const Eigen::Matrix3d C_k1 = q_k1.toRotationMatrix();
  const Eigen::Matrix3d C_kT = C_k.transpose();

  const Eigen::Vector3d dbg = bg - pre.gyro_bias_lin_radps;
  const Eigen::Vector3d dba = ba - pre.accel_bias_lin_mps2;
  Eigen::Vector3d rot_corr = pre.d_R_d_bg * dbg;
  Eigen::Vector3d dv_hat = pre.delta_v_mps + pre.d_v_d_bg * dbg + pre.d_v_d_ba * dba;
  Eigen::Vector3d dp_hat = pre.delta_p_m + pre.d_p_d_bg * dbg + pre.d_p_d_ba * dba;
  if (with_scale_factors_) {  // first order at s = 0, as the biases (preintegration.h)
    const Eigen::Map<const Eigen::Vector3d> sg(x[8]), sa(x[9]);
    rot_corr += pre.d_R_d_sg * sg;
    dv_hat += pre.d_v_d_sg * sg + pre.d_v_d_sa * sa;
    dp_hat += pre.d_p_d_sg * sg + pre.d_p_d_sa * sa;
  }
  const Eigen::Matrix3d dR_hat = pre.delta_R * ExpSO3(rot_corr);

  const Eigen::Vector3d G_k = grav_k_.Evaluate<double>(p_k);
  const Eigen::Vector3d G_k1 = grav_k1_.Evaluate<double>(p_k1);

  // Inertial-frame differences, written relative to the origin to keep the 6e6 m apart.
  const Eigen::Vector3d vi_k_rel = v_k + W * p_k;  // v^i_k minus omega x origin
  const Eigen::Vector3d a_v = C_ie_ * (v_k1 + W * p_k1) - vi_k_rel + d_vel0_ - K_v_k * G_k - K_v_k1 * G_k1;
  const Eigen::Vector3d a_p = d_pos0_ + C_ie_ * p_k1 - p_k - (vi_k_rel + w_r0_) * T - K_p_k * G_k - K_p_k1 * G_k1;

  const Eigen::Matrix3d Q = dR_hat.transpose() * C_kT * C_ie_ * C_k1;
  const Eigen::Vector3d r_R = LogSO3(Q);
  const Eigen::Vector3d b_v = C_kT * a_v;
  const Eigen::Vector3d b_p = C_kT * a_p;

  Eigen::Matrix<double, 9, 1> raw;
  raw << r_R, b_v - dv_hat, b_p - dp_hat;
  Eigen::Map<Eigen::Matrix<double, 9, 1>> res(residuals);
  res = sqrt_info_ * raw;

  if (jacobians == nullptr) return true;
  const Eigen::Matrix3d Jr_inv = RightJacobianInverseSO3(r_R);
  using J93 = Eigen::Matrix<double, 9, 3>;
  using RowMajor94 = Eigen::Matrix<double, 9, 4, Eigen::RowMajor>;
  using RowMajor93 = Eigen::Matrix<double, 9, 3, Eigen::RowMajor>;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();

  if (jacobians[0] != nullptr) {  // q_k (tangent: right perturbation)
    J93 J = J93::Zero();
    J.block<3, 3>(0, 0) = -Jr_inv * Q.transpose() * dR_hat.transpose();
    J.block<3, 3>(3, 0) = Skew(b_v);
    J.block<3, 3>(6, 0) = Skew(b_p);
    Eigen::Map<RowMajor94>{jacobians[0]} = AmbientFromTangentJacobian<9>(sqrt_info_ * J, x[0]);
  }
  if (jacobians[1] != nullptr) {  // v_k
    J93 J = J93::Zero();
    J.block<3, 3>(3, 0) = -C_kT;
    J.block<3, 3>(6, 0) = -T * C_kT;
    Eigen::Map<RowMajor93>{jacobians[1]} = sqrt_info_ * J;
  }
  if (jacobians[2] != nullptr) {  // p_k
    J93 J = J93::Zero();
    J.block<3, 3>(3, 0) = C_kT * (-W - K_v_k * grav_k_.gradient_per_s2);
    J.block<3, 3>(6, 0) = C_kT * (-I - T * W - K_p_k * grav_k_.gradient_per_s2);
    Eigen::Map<RowMajor93>{jacobians[2]} = sqrt_info_ * J;
  }
  if (jacobians[3] != nullptr) {  // q_k+1
    J93 J = J93::Zero();
    J.block<3, 3>(0, 0) = Jr_inv;
    Eigen::Map<RowMajor94>{jacobians[3]} = AmbientFromTangentJacobian<9>(sqrt_info_ * J, x[3]);
  }
  if (jacobians[4] != nullptr) {  // v_k+1
    J93 J = J93::Zero();
    J.block<3, 3>(3, 0) = C_kT * C_ie_;
    Eigen::Map<RowMajor93>{jacobians[4]} = sqrt_info_ * J;
  }
  if (jacobians[5] != nullptr) {  // p_k+1
    J93 J = J93::Zero();
    J.block<3, 3>(3, 0) = C_kT * (C_ie_ * W - K_v_k1 * grav_k1_.gradient_per_s2);
    J.block<3, 3>(6, 0) = C_kT * (C_ie_ - K_p_k1 * grav_k1_.gradient_per_s2);
    Eigen::Map<RowMajor93>{jacobians[5]} = sqrt_info_ * J;
  }
  if (jacobians[6] != nullptr) {  // gyro bias
    J93 J;
    J.block<3, 3>(0, 0) = -Jr_inv * Q.transpose() * RightJacobianSO3(rot_corr) * pre.d_R_d_bg;
    J.block<3, 3>(3, 0) = -pre.d_v_d_bg;
    J.block<3, 3>(6, 0) = -pre.d_p_d_bg;
    Eigen::Map<RowMajor93>{jacobians[6]} = sqrt_info_ * J;
  }
  if (jacobians[7] != nullptr) {  // accel bias
    J93 J = J93::Zero();
    J.block<3, 3>(3, 0) = -pre.d_v_d_ba;
    J.block<3, 3>(6, 0) = -pre.d_p_d_ba;
    Eigen::Map<RowMajor93>{jacobians[7]} = sqrt_info_ * J;
  }
  if (!with_scale_factors_) return true;
  if (jacobians[8] != nullptr) {  // gyro scale factor: rot_corr = d_R_d_bg db_g + d_R_d_sg s_g
    J93 J;
    J.block<3, 3>(0, 0) = -Jr_inv * Q.transpose() * RightJacobianSO3(rot_corr) * pre.d_R_d_sg;
    J.block<3, 3>(3, 0) = -pre.d_v_d_sg;
    J.block<3, 3>(6, 0) = -pre.d_p_d_sg;
    Eigen::Map<RowMajor93>{jacobians[8]} = sqrt_info_ * J;
  }
  if (jacobians[9] != nullptr) {  // accelerometer scale factor
    J93 J = J93::Zero();
    J.block<3, 3>(3, 0) = -pre.d_v_d_sa;
    J.block<3, 3>(6, 0) = -pre.d_p_d_sa;
    Eigen::Map<RowMajor93>{jacobians[9]} = sqrt_info_ * J;
  }
  return true;
}

EcefNavState ImuFactor::Predict(const EcefNavState& s, const PreintegratedImu& pre,
                                const Eigen::Vector3d& bg, const Eigen::Vector3d& ba) {
  const double T = pre.dt_s;
  const Eigen::Vector3d w = EarthRate_e();
  const Eigen::Matrix3d W = Skew(w);
  const Eigen::Matrix3d C_ie = ExpSO3(T * w);
  Eigen::Matrix3d K_v_k, K_v_k1, K_p_k, K_p_k1;
  GravitationWeights(T, W, &K_v_k, &K_v_k1, &K_p_k, &K_p_k1);
  const Eigen::Matrix3d C_k = s.q_e_b.toRotationMatrix();
  const Eigen::Vector3d dv = pre.CorrectedDeltaV(bg, ba);
  const Eigen::Vector3d dp = pre.CorrectedDeltaP(bg, ba);
  const Eigen::Vector3d vi_k = s.v_e_mps + w.cross(s.r_e_m);
  const Eigen::Vector3d G_k = GravitationEcef(s.r_e_m);

  EcefNavState out;
  out.time_s = s.time_s + T;
  out.q_e_b = Eigen::Quaterniond(C_ie.transpose() * C_k * pre.CorrectedDeltaR(bg)).normalized();
  // Gravitation at the end point depends on it: two fixed-point passes converge to ~1e-12 m.
  Eigen::Vector3d G_k1 = G_k;
  for (int pass = 0; pass < 3; ++pass) {
    const Eigen::Vector3d ri_k1 = s.r_e_m + vi_k * T + C_k * dp + K_p_k * G_k + K_p_k1 * G_k1;
    const Eigen::Vector3d vi_k1 = vi_k + C_k * dv + K_v_k * G_k + K_v_k1 * G_k1;
    out.r_e_m = C_ie.transpose() * ri_k1;
    out.v_e_mps = C_ie.transpose() * vi_k1 - w.cross(out.r_e_m);
    G_k1 = GravitationEcef(out.r_e_m);
  }
  return out;
}

}  // namespace ldvcal::smoother
