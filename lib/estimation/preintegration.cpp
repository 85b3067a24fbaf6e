#include "ldvcal/estimation/preintegration.h"

#include <Eigen/Geometry>

#include "ldvcal/math/rotation.h"

namespace ldvcal::smoother {

Eigen::Matrix3d PreintegratedImu::CorrectedDeltaR(const Eigen::Vector3d& bg) const {
  return delta_R * ExpSO3(d_R_d_bg * (bg - gyro_bias_lin_radps));
}

Eigen::Vector3d PreintegratedImu::CorrectedDeltaV(const Eigen::Vector3d& bg, const Eigen::Vector3d& ba) const {
  return delta_v_mps + d_v_d_bg * (bg - gyro_bias_lin_radps) + d_v_d_ba * (ba - accel_bias_lin_mps2);
}

Eigen::Vector3d PreintegratedImu::CorrectedDeltaP(const Eigen::Vector3d& bg, const Eigen::Vector3d& ba) const {
  return delta_p_m + d_p_d_bg * (bg - gyro_bias_lin_radps) + d_p_d_ba * (ba - accel_bias_lin_mps2);
}

ImuPreintegrator::ImuPreintegrator(const Eigen::Vector3d& bg, const Eigen::Vector3d& ba,
                                   const ImuNoiseDensities& noise, bool coning_sculling,
                                   bool with_jacobians_and_covariance)
    : noise_(noise), coning_sculling_(coning_sculling), full_(with_jacobians_and_covariance) {
  r_.gyro_bias_lin_radps = bg;
  r_.accel_bias_lin_mps2 = ba;
}

void ImuPreintegrator::Integrate(const ImuIncrement& cur, const ImuIncrement* prev) {
  const double dt = cur.dt_s;
  const Eigen::Vector3d theta = cur.dtheta_rad - r_.gyro_bias_lin_radps * dt;
  const Eigen::Vector3d w = cur.dvel_mps - r_.accel_bias_lin_mps2 * dt;
  // Rotation vector of the interval and velocity increment resolved in the body frame at its
  // start: rotation compensation 1/2 theta x w (Savage 1998 eq. 7.2.2.2-22 first term).
  Eigen::Vector3d phi = theta;
  Eigen::Vector3d dv_b = w + 0.5 * theta.cross(w);
  if (coning_sculling_ && prev != nullptr) {
    const Eigen::Vector3d theta_p = prev->dtheta_rad - r_.gyro_bias_lin_radps * prev->dt_s;
    const Eigen::Vector3d w_p = prev->dvel_mps - r_.accel_bias_lin_mps2 * prev->dt_s;
    phi += theta_p.cross(theta) / 12.0;                          // two-sample coning (Savage 7.1.1.1-11)
    dv_b += (theta_p.cross(w) + w_p.cross(theta)) / 12.0;        // two-sample sculling (Savage 7.2.2.2-22)
  }
  const Eigen::Matrix3d dR_step = ExpSO3(phi);
  const Eigen::Matrix3d R = r_.delta_R;  // at the start of the interval

  if (full_) {
    // Bias Jacobians (Forster 2017 appendix A, with a*dt -> w and omega*dt -> theta); order
    // matters: p uses the old v and R Jacobians, v the old R Jacobian.
    const Eigen::Matrix3d R_wx = R * Skew(w);
    r_.d_p_d_ba += r_.d_v_d_ba * dt - 0.5 * dt * dt * R;
    r_.d_p_d_bg += r_.d_v_d_bg * dt - 0.5 * dt * R_wx * r_.d_R_d_bg;
    r_.d_v_d_ba -= dt * R;
    r_.d_v_d_bg -= R_wx * r_.d_R_d_bg;
    const Eigen::Matrix3d Jr_phi = RightJacobianSO3(phi);
    r_.d_R_d_bg = dR_step.transpose() * r_.d_R_d_bg - Jr_phi * dt;

    // Scale-factor Jacobians at s = 0: the same recursion with d theta / d s_g = -diag(theta_meas)
    // for d theta / d b_g = -I dt (and -diag(w_meas) for -I dt of the accelerometers), the
    // two-sample and rotation-compensation terms left out of the Jacobians as for the biases.
    const Eigen::Vector3d& theta_meas = cur.dtheta_rad;
    const Eigen::Vector3d& w_meas = cur.dvel_mps;
    const Eigen::Matrix3d R_w_meas = R * w_meas.asDiagonal();
    r_.d_p_d_sa += r_.d_v_d_sa * dt - 0.5 * dt * R_w_meas;
    r_.d_p_d_sg += r_.d_v_d_sg * dt - 0.5 * dt * R_wx * r_.d_R_d_sg;
    r_.d_v_d_sa -= R_w_meas;
    r_.d_v_d_sg -= R_wx * r_.d_R_d_sg;
    r_.d_R_d_sg = dR_step.transpose() * r_.d_R_d_sg - Jr_phi * theta_meas.asDiagonal();

    // Covariance Sigma' = A Sigma A^T + noise, A = [[Phi,0,0],[M,I,0],[dt/2 M, dt I, I]],
    // Phi = dR_step^T, M = -R [w]x (Forster 2017 eq. 62), evaluated block by block.
    const Eigen::Matrix3d Phi = dR_step.transpose();
    const Eigen::Matrix3d M = -R_wx;
    const double h = 0.5 * dt;
    const Eigen::Matrix3d X_RR = Phi * s_RR_, X_Rv = Phi * s_Rv_, X_Rp = Phi * s_Rp_;
    const Eigen::Matrix3d MS_RR = M * s_RR_;
    const Eigen::Matrix3d X_vR = MS_RR + s_Rv_.transpose();
    const Eigen::Matrix3d X_vv = M * s_Rv_ + s_vv_;
    const Eigen::Matrix3d X_vp = M * s_Rp_ + s_vp_;
    const Eigen::Matrix3d X_pR = h * MS_RR + dt * s_Rv_.transpose() + s_Rp_.transpose();
    const Eigen::Matrix3d X_pv = h * (X_vv - s_vv_) + dt * s_vv_ + s_vp_.transpose();
    const Eigen::Matrix3d X_pp = h * (X_vp - s_vp_) + dt * s_vp_ + s_pp_;
    const Eigen::Matrix3d Mt = M.transpose();
    const Eigen::Matrix3d X_RR_Mt = X_RR * Mt;
    const Eigen::Matrix3d X_vR_Mt = X_vR * Mt;
    s_RR_ = X_RR * Phi.transpose();
    s_Rv_ = X_RR_Mt + X_Rv;
    s_Rp_ = h * X_RR_Mt + dt * X_Rv + X_Rp;
    s_vv_ = X_vR_Mt + X_vv;
    s_vp_ = h * X_vR_Mt + dt * X_vv + X_vp;
    s_pp_ = h * (X_pR * Mt) + dt * X_pv + X_pp;
    // White noise of this interval: the rotation noise enters through J_r(phi), J_r J_r^T = I to
    // O(|phi|^2) < 1e-5 here; the velocity noise through R (orthonormal) and dt/2 R for position.
    const double var_theta = noise_.gyro_arw_radpsqrts * noise_.gyro_arw_radpsqrts * dt;
    const double var_w = noise_.accel_vrw_mpspsqrts * noise_.accel_vrw_mpspsqrts * dt;
    s_RR_.diagonal().array() += var_theta;
    s_vv_.diagonal().array() += var_w;
    s_vp_.diagonal().array() += h * var_w;
    s_pp_.diagonal().array() += h * h * var_w;
  }

  // Position over the interval: int_0^dt int_0^s R(u) f du ds with R(u) = I + [omega u]x is
  // dt (w/2 + theta x w / 6) for constant rates (the 1/6, not the 1/4 of dt/2 * dv_b).
  r_.delta_p_m += r_.delta_v_mps * dt + dt * (R * (0.5 * w + theta.cross(w) / 6.0));
  r_.delta_v_mps += R * dv_b;
  r_.delta_R = R * dR_step;
  r_.dt_s += dt;
  ++r_.num_samples;
}

void ImuPreintegrator::PartialDeltas(const ImuIncrement& cur, double alpha, Eigen::Matrix3d* delta_R,
                                     Eigen::Vector3d* delta_v, Eigen::Vector3d* delta_p) const {
  const double dt = alpha * cur.dt_s;
  const Eigen::Vector3d theta = alpha * cur.dtheta_rad - r_.gyro_bias_lin_radps * dt;
  const Eigen::Vector3d w = alpha * cur.dvel_mps - r_.accel_bias_lin_mps2 * dt;
  const Eigen::Vector3d dv_b = w + 0.5 * theta.cross(w);
  *delta_p = r_.delta_p_m + r_.delta_v_mps * dt + (0.5 * dt) * (r_.delta_R * dv_b);
  *delta_v = r_.delta_v_mps + r_.delta_R * dv_b;
  *delta_R = r_.delta_R * ExpSO3(theta);
}

PreintegratedImu ImuPreintegrator::Result() const {
  PreintegratedImu p = r_;
  p.covariance.block<3, 3>(0, 0) = s_RR_;
  p.covariance.block<3, 3>(0, 3) = s_Rv_;
  p.covariance.block<3, 3>(0, 6) = s_Rp_;
  p.covariance.block<3, 3>(3, 0) = s_Rv_.transpose();
  p.covariance.block<3, 3>(3, 3) = s_vv_;
  p.covariance.block<3, 3>(3, 6) = s_vp_;
  p.covariance.block<3, 3>(6, 0) = s_Rp_.transpose();
  p.covariance.block<3, 3>(6, 3) = s_vp_.transpose();
  p.covariance.block<3, 3>(6, 6) = s_pp_;
  // Products of ~100 rotations drift from orthonormality by ~1e-14; project back.
  p.delta_R = Eigen::Quaterniond(p.delta_R).normalized().toRotationMatrix();
  return p;
}

}  // namespace ldvcal::smoother
