#include "ldvcal/estimation/kf_error_model.h"

#include <cmath>

#include "ldvcal/geodesy/earth.h"
#include "ldvcal/ins/alignment.h"
#include "ldvcal/math/rotation.h"

namespace ldvcal::kf {

StateMatrix SystemMatrix(const LinearizationPoint& p) {
  // docs/kalman-filter.md §2 derives every entry below; eq. numbers (2.x) refer to it. The
  // latitude derivatives of the radii inside the transport rate are left out: they change the
  // attitude and velocity rows by less than 1e-6 of their entries.
  const double omega = geodesy::kEarthRate_radps;
  const double sin_lat = std::sin(p.lat_rad);
  const double cos_lat = std::cos(p.lat_rad);
  const double tan_lat = sin_lat / cos_lat;
  // Groves 2013 names: R_N the meridian, R_E the transverse radius of curvature.
  const double r_n = geodesy::MeridianRadius_m(p.lat_rad) + p.height_m;
  const double r_e = geodesy::TransverseRadius_m(p.lat_rad) + p.height_m;
  const double ve = p.v_n_mps.x(), vn = p.v_n_mps.y(), vu = p.v_n_mps.z();
  const Eigen::Vector3d omega_ie_n = geodesy::EarthRate_n(p.lat_rad);
  const Eigen::Vector3d omega_en_n = geodesy::TransportRate_n(p.lat_rad, p.height_m, p.v_n_mps);
  const Eigen::Vector3d omega_in_n = omega_ie_n + omega_en_n;
  // d(omega_en_U)/dL = v_E sec^2 L / (R_E + h); per metre of north error divide by R_N + h.
  const double d_omega_en_u_d_lat = ve / (r_e * cos_lat * cos_lat);

  StateMatrix F = StateMatrix::Zero();

  // Attitude (2.3): phi_dot = -omega_in x phi + d omega_in - C_n_b eps.
  // Only the INS rows are filled: the biases and LDV parameters are random constants
  // (PropagateCovariance relies on it).
  F.block<3, 3>(kAttitude, kAttitude) = -Skew(omega_in_n);
  F(kAttitude + 0, kVelocity + 1) = -1.0 / r_n;
  F(kAttitude + 1, kVelocity + 0) = 1.0 / r_e;
  F(kAttitude + 1, kLat) = -omega * sin_lat / r_n;
  F(kAttitude + 2, kVelocity + 0) = tan_lat / r_e;
  F(kAttitude + 2, kLat) = (omega * cos_lat + d_omega_en_u_d_lat) / r_n;
  F.block<3, 3>(kAttitude, kGyroBias) = -p.C_n_b;

  // Velocity (2.5), East and North rows: f x phi + C_n_b nabla - (2 omega_ie + omega_en) x dv
  // - (2 d omega_ie + d omega_en) x v.
  const Eigen::Matrix3d f_cross = Skew(p.f_n_mps2);
  F.block<2, 3>(kVelocity, kAttitude) = f_cross.topRows<2>();
  F.block<2, 2>(kVelocity, kAccelBias) = p.C_n_b.topLeftCorner<2, 2>();
  const double w_up = 2.0 * omega_ie_n.z() + omega_en_n.z();
  // Coriolis on the horizontal error (dV_U = 0): E row +w_U dV_N, N row -w_U dV_E.
  F(kVelocity + 0, kVelocity + 1) += w_up;
  F(kVelocity + 1, kVelocity + 0) -= w_up;
  // -(2 d omega_ie + d omega_en) x v with d omega = u:
  //   u_E = -dV_N / r_n, u_N = -2 Omega sinL dL + dV_E / r_e,
  //   u_U = 2 Omega cosL dL + dV_E tanL / r_e + v_E sec^2 L dL / r_e.
  //   E: -u_N v_U + u_U v_N;  N: -u_U v_E + u_E v_U.
  const double du_up_d_lat = (2.0 * omega * cos_lat + d_omega_en_u_d_lat) / r_n;
  F(kVelocity + 0, kVelocity + 0) += -vu / r_e + vn * tan_lat / r_e;
  F(kVelocity + 0, kLat) += 2.0 * omega * sin_lat * vu / r_n + vn * du_up_d_lat;
  F(kVelocity + 1, kVelocity + 0) += -ve * tan_lat / r_e;
  F(kVelocity + 1, kVelocity + 1) += -vu / r_n;
  F(kVelocity + 1, kLat) += -ve * du_up_d_lat;

  // Position in metres (2.7). In the rate of x_lat = (R_N+h) dL the latitude derivative of R_N
  // cancels and only the height rate remains; x_lon = (R_E+h) cosL dlambda keeps the latitude
  // derivative of R_E (relative size e^2 cos^2 L, 0.5 % of the tan L term):
  //   d x_lon/dt = dV_E + v_E (tanL - R_E'/(R_E+h)) x_lat/(R_N+h)
  //              + (v_U/(R_E+h) + (R_E'/(R_E+h) - tanL) v_N/(R_N+h)) x_lon.
  const double e2 = geodesy::kEccentricitySquared;
  const double d_re_d_lat = geodesy::TransverseRadius_m(p.lat_rad) * e2 * sin_lat * cos_lat /
                            (1.0 - e2 * sin_lat * sin_lat);
  F(kLat, kVelocity + 1) = 1.0;
  F(kLat, kLat) = vu / r_n;
  F(kLon, kVelocity + 0) = 1.0;
  F(kLon, kLat) = ve * (tan_lat - d_re_d_lat / r_e) / r_n;
  F(kLon, kLon) = vu / r_e + (d_re_d_lat / r_e - tan_lat) * vn / r_n;
  return F;
}

NoiseMatrix NoiseInputMatrix(const Eigen::Matrix3d& C_n_b) {
  NoiseMatrix G = NoiseMatrix::Zero();
  G.block<3, 3>(kAttitude, 0) = -C_n_b;
  G.block<2, 3>(kVelocity, 3) = C_n_b.topRows<2>();
  return G;
}

void Discretize(const StateMatrix& F, const NoiseMatrix& G, const Eigen::Vector3d& gyro_psd,
                const Eigen::Vector3d& accel_psd, double dt_s, StateMatrix* Phi, StateMatrix* Q) {
  // The third-order series of DiscretizeLinearModel (ins/alignment.h), evaluated with the
  // structure of this model. Third order is the lowest that carries the position response to a
  // gyro bias (eps -> phi -> dV -> dL) and the exact t^3/3 growth of position variance under
  // accelerometer white noise. With the rows of the random constants zero (SystemMatrix),
  // A = F dt = [a c; 0 0] (a: INS x INS, c: INS x constants), and every power of A is
  // [a^k a^(k-1) c; 0 0]; the white noise drives only the attitude and velocity states (the first
  // kDriven), so Qc' = G Qc G^T is zero outside its kDriven x kDriven corner and every term of Q
  // outside the INS x INS corner. Products of these small fixed blocks are coefficient-based
  // (lazyProduct): Eigen's blocked GEMM would pack them first (docs/results.md "Speed, session 9").
  constexpr int kIns = kNumInsStates;
  constexpr int kConst = kNumStates - kIns;
  constexpr int kDriven = kVelocity + 2;
  using InsMatrix = Eigen::Matrix<double, kIns, kIns>;
  Eigen::Matrix<double, kNumNoises, 1> psd;
  psd << gyro_psd, accel_psd;
  const Eigen::Matrix<double, kDriven, kNumNoises> G_driven = G.topRows<kDriven>();
  const Eigen::Matrix<double, kDriven, kDriven> Qc = G_driven * psd.asDiagonal() * G_driven.transpose();
  // Horner form of I + A + A^2/2 + A^3/6 = I + A (I + A/2 (I + A/3)): with N = I + a/2 (I + a/3)
  // the INS rows are [I + a N, N c].
  const InsMatrix a = F.topLeftCorner<kIns, kIns>() * dt_s;
  const Eigen::Matrix<double, kIns, kConst> c = F.topRightCorner<kIns, kConst>() * dt_s;
  const InsMatrix inner = InsMatrix::Identity() + a / 3.0;
  const InsMatrix N = InsMatrix::Identity() + 0.5 * a.lazyProduct(inner);
  *Phi = StateMatrix::Identity();
  Phi->topLeftCorner<kIns, kIns>() += a.lazyProduct(N);
  Phi->topRightCorner<kIns, kConst>() = N.lazyProduct(c);
  // F Qc' has its rows in the INS states and its columns in the driven ones, and
  // F^2 Qc' = F_INS,INS (F Qc').
  const Eigen::Matrix<double, kIns, kDriven> F_driven = F.topLeftCorner<kIns, kDriven>();
  const Eigen::Matrix<double, kIns, kDriven> FQ = F_driven.lazyProduct(Qc);
  const Eigen::Matrix<double, kIns, kDriven> F2Q = F.topLeftCorner<kIns, kIns>().lazyProduct(FQ);
  const InsMatrix FQFt = FQ.lazyProduct(F_driven.transpose());
  InsMatrix first = InsMatrix::Zero(), second = InsMatrix::Zero();
  first.leftCols<kDriven>() = FQ;
  second.leftCols<kDriven>() = F2Q;
  const double dt2 = dt_s * dt_s, dt3 = dt2 * dt_s;
  Q->setZero();
  Q->topLeftCorner<kIns, kIns>() =
      (first + first.transpose()) * (dt2 / 2.0) + (second + 2.0 * FQFt + second.transpose()) * (dt3 / 6.0);
  Q->topLeftCorner<kDriven, kDriven>() += Qc * dt_s;
}

void PropagateCovariance(const StateMatrix& Phi, const StateMatrix& Q, StateMatrix* P) {
  // Phi = [Phi_a; 0 I] with Phi_a its first kIns rows: (Phi P Phi^T)_aa = Phi_a P Phi_a^T,
  // (Phi P Phi^T)_ab = (Phi_a P)_b, and the constants' block is unchanged.
  constexpr int kIns = kNumInsStates;
  constexpr int kConst = kNumStates - kIns;
  const Eigen::Matrix<double, kIns, kNumStates> T = Phi.topRows<kIns>().lazyProduct(*P);
  P->topLeftCorner<kIns, kIns>() = T.lazyProduct(Phi.topRows<kIns>().transpose());
  P->topRightCorner<kIns, kConst>() = T.rightCols<kConst>();
  P->bottomLeftCorner<kConst, kIns>() = T.rightCols<kConst>().transpose();
  *P += Q;
}

Eigen::Vector2d HorizontalDifference_m(const geodesy::Geodetic& a, const geodesy::Geodetic& b) {
  const Eigen::Vector3d d = geodesy::EnuFromGeodeticDelta(
      b.lat_rad, b.height_m, {a.lat_rad - b.lat_rad, a.lon_rad - b.lon_rad, 0.0});
  return d.head<2>();
}

geodesy::Geodetic PointAtLeverArm(const NavState& state, const Eigen::Vector3d& lever_arm_b_m) {
  const Eigen::Vector3d d_geo = geodesy::GeodeticDeltaFromEnu(
      state.position.lat_rad, state.position.height_m, state.q_n_b * lever_arm_b_m);
  return {state.position.lat_rad + d_geo.x(), state.position.lon_rad + d_geo.y(),
          state.position.height_m + d_geo.z()};
}

NavState CorrectNavState(const NavState& state, const StateVector& x) {
  NavState out = state;
  // C_true = (I - [phi x])^-1 C_computed = Exp(phi) C_computed to first order; Exp keeps it a
  // rotation.
  out.q_n_b = (ExpQuaternion(x.segment<3>(kAttitude)) * state.q_n_b).normalized();
  out.v_n_mps.head<2>() -= x.segment<2>(kVelocity);
  const Eigen::Vector3d d_geo = geodesy::GeodeticDeltaFromEnu(
      state.position.lat_rad, state.position.height_m, {x(kLon), x(kLat), 0.0});
  out.position.lat_rad -= d_geo.x();
  out.position.lon_rad -= d_geo.y();
  return out;
}

double CorrectedLdvSpeed_mps(double raw_speed_mps, const LdvEstimate& e) {
  return raw_speed_mps * std::cos(e.design_tilt_rad) / std::cos(e.design_tilt_rad + e.tilt_error_rad);
}

Eigen::Vector3d LdvImuVelocity_n(double raw_speed_mps, const Eigen::Matrix3d& C_n_b, const LdvEstimate& e,
                                 const Eigen::Vector3d& omega_eb_b_radps, const Eigen::Vector3d& lever_arm_b_m) {
  Eigen::Vector3d v_n;
  HorizontalJacobian H;
  LdvImuVelocityAndJacobian(raw_speed_mps, C_n_b, LdvGeometry(e), omega_eb_b_radps, lever_arm_b_m, &v_n, &H);
  return v_n;
}

Eigen::Vector3d LeverArmVelocity_n(const Eigen::Matrix3d& C_n_b, const Eigen::Vector3d& omega_eb_b_radps,
                                   const Eigen::Vector3d& lever_arm_b_m) {
  return C_n_b * omega_eb_b_radps.cross(lever_arm_b_m);
}

HorizontalJacobian PositionJacobian(const Eigen::Matrix3d& C_n_b, const Eigen::Vector3d& lever_arm_b_m) {
  HorizontalJacobian H = HorizontalJacobian::Zero();
  // (I - [phi x]) C l - C l = (C l) x phi.
  H.block<2, 3>(0, kAttitude) = Skew(C_n_b * lever_arm_b_m).topRows<2>();
  H(0, kLon) = 1.0;
  H(1, kLat) = 1.0;
  return H;
}

HorizontalJacobian VelocityJacobian(const Eigen::Matrix3d& C_n_b, const Eigen::Vector3d& omega_eb_b_radps,
                                    const Eigen::Vector3d& lever_arm_b_m) {
  HorizontalJacobian H = HorizontalJacobian::Zero();
  H.block<2, 3>(0, kAttitude) =
      Skew(LeverArmVelocity_n(C_n_b, omega_eb_b_radps, lever_arm_b_m)).topRows<2>();
  H(0, kVelocity + 0) = 1.0;
  H(1, kVelocity + 1) = 1.0;
  return H;
}

LdvGeometry::LdvGeometry(const LdvEstimate& e)
    : sin_psi(std::sin(e.heading_misalignment_rad)),
      cos_psi(std::cos(e.heading_misalignment_rad)),
      tan_theta(std::tan(e.design_tilt_rad + e.tilt_error_rad)),
      speed_scale(std::cos(e.design_tilt_rad) / std::cos(e.design_tilt_rad + e.tilt_error_rad)) {}

HorizontalJacobian LdvJacobian(double raw_speed_mps, const Eigen::Matrix3d& C_n_b, const LdvEstimate& e,
                               const Eigen::Vector3d& omega_eb_b_radps, const Eigen::Vector3d& lever_arm_b_m) {
  Eigen::Vector3d v_n;
  HorizontalJacobian H;
  LdvImuVelocityAndJacobian(raw_speed_mps, C_n_b, LdvGeometry(e), omega_eb_b_radps, lever_arm_b_m, &v_n, &H);
  return H;
}

void LdvImuVelocityAndJacobian(double raw_speed_mps, const Eigen::Matrix3d& C_n_b, const LdvGeometry& g,
                               const Eigen::Vector3d& omega_eb_b_radps, const Eigen::Vector3d& lever_arm_b_m,
                               Eigen::Vector3d* v_n, HorizontalJacobian* H_out) {
  HorizontalJacobian& H = *H_out;
  H.setZero();
  // LDV axes in n: x_m = C_n_b Rz(psi) [1, 0, 0], y_m = C_n_b Rz(psi) [0, 1, 0].
  const Eigen::Vector3d x_m = C_n_b * Eigen::Vector3d(g.cos_psi, g.sin_psi, 0.0);
  const Eigen::Vector3d y_m = C_n_b * Eigen::Vector3d(-g.sin_psi, g.cos_psi, 0.0);
  const Eigen::Vector3d u = LeverArmVelocity_n(C_n_b, omega_eb_b_radps, lever_arm_b_m);
  const double s = raw_speed_mps * g.speed_scale;
  const double s_imu = s - y_m.dot(u);
  // Attitude: (I - [phi x]) rotates y_m and u alike, so s_imu is unchanged and
  // (I - [phi x]) v_L - v_L = v_L x phi (paper eq. 17, first term).
  H.block<2, 3>(0, kAttitude) = Skew(s_imu * y_m).topRows<2>();
  // x_psi = psi_true - psi_estimate: d y_m / d x_psi = +x_m (docs §3.1), so
  // d v_L / d x_psi = s_imu x_m - y_m (x_m . u).
  H.col(kHeadingMis) = (s_imu * x_m - x_m.dot(u) * y_m).head<2>();
  // d s / d x_theta = -s tan(theta): the estimate's tilt correction (docs §3.1).
  H.col(kTiltError) = (-s * g.tan_theta * y_m).head<2>();
  *v_n = s_imu * y_m;
}

}  // namespace ldvcal::kf
