#pragma once
/// \file
/// The error model of the paper's 14-state Kalman filter (eqs. 15-20), re-derived for ldvcal's
/// frames and signs: the phi-angle INS error model in ENU (Groves 2013 ch. 14, local-navigation-
/// frame form; Savage 2000 "Strapdown Analytics" ch. 12) and the Janus LDV velocity error model.
/// The derivation of every entry is in docs/kalman-filter.md; the tests check F and H against
/// numeric linearisation of the nonlinear navigation and measurement equations.
///
/// State vector (paper eq. 19, same order):
///   x = [phi_E phi_N phi_U | dV_E dV_N | dL dlambda | eps_x eps_y eps_z | nabla_x nabla_y |
///        phi_m_psi | dtheta]
/// with these definitions (all "computed minus true" for the INS, "true minus current estimate"
/// for the sensor parameters, so that in open loop they are the paper's quantities):
///  - phi (rad): C_n_b(computed) = (I - [phi x]) C_n_b(true) (paper eq. 16, docs/frames.md).
///  - dV (m/s): v_n(computed) - v_n(true), East and North (the vertical channel is held to DGPS).
///  - dL, dlambda: latitude and longitude error, carried in metres for conditioning:
///    x[kLat] = (R_N + h) dL (north, m), x[kLon] = (R_E + h) cos L dlambda (east, m), where R_N is
///    the meridian and R_E the transverse radius of curvature (geodesy/earth.h).
///  - eps (rad/s), nabla (m/s^2): residual gyro and x/y accelerometer biases in the IMU body
///    frame b, true bias minus the bias already removed from the increments.
///  - phi_m_psi (rad): LDV heading misalignment (SPEC §2 heading_misalignment, C_b_m = Rz(psi)...)
///    minus its current estimate.
///  - dtheta (rad): mean beam tilt error (SPEC §2 tilt_error) minus its current estimate.
/// Measurement residuals are written "predicted from the state minus reference", so that
/// z = H x + noise with x as above.

#include <Eigen/Core>

#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/ins/nav_state.h"

namespace ldvcal::kf {

inline constexpr int kNumStates = 14;
inline constexpr int kAttitude = 0;       ///< phi_E, phi_N, phi_U (3)
inline constexpr int kVelocity = 3;       ///< dV_E, dV_N (2)
inline constexpr int kLat = 5;            ///< dL as north metres (1)
inline constexpr int kLon = 6;            ///< dlambda as east metres (1)
inline constexpr int kGyroBias = 7;       ///< eps_x, eps_y, eps_z (3)
inline constexpr int kAccelBias = 10;     ///< nabla_x, nabla_y (2)
inline constexpr int kHeadingMis = 12;    ///< phi_m_psi (1)
inline constexpr int kTiltError = 13;     ///< dtheta (1)
/// INS error states (attitude, velocity, position); the rest are random constants.
inline constexpr int kNumInsStates = kGyroBias;
/// Continuous white noise inputs: gyro (3, rad/s/sqrt(Hz)) then accelerometer (3, m/s^2/sqrt(Hz)).
inline constexpr int kNumNoises = 6;

using StateVector = Eigen::Matrix<double, kNumStates, 1>;
using StateMatrix = Eigen::Matrix<double, kNumStates, kNumStates>;
using NoiseMatrix = Eigen::Matrix<double, kNumStates, kNumNoises>;
/// Jacobian of a horizontal (East, North) residual.
using HorizontalJacobian = Eigen::Matrix<double, 2, kNumStates>;

/// Where the system matrix is evaluated: the computed navigation solution.
struct LinearizationPoint {
  Eigen::Matrix3d C_n_b = Eigen::Matrix3d::Identity();
  Eigen::Vector3d v_n_mps = Eigen::Vector3d::Zero();   ///< ENU; the Up component is used too
  double lat_rad = 0.0;
  double height_m = 0.0;
  Eigen::Vector3d f_n_mps2 = Eigen::Vector3d::Zero();  ///< specific force resolved in n
};

/// F(t) of paper eq. 19, x_dot = F x + G w (docs/kalman-filter.md §2). Biases and LDV
/// parameters are random constants. The latitude derivatives of the radii of curvature inside
/// the transport rate are left out (below 1e-6 of the entries they would change).
StateMatrix SystemMatrix(const LinearizationPoint& point);

/// G(t): gyro white noise enters phi_dot as -C_n_b w_g, accelerometer white noise enters
/// dV_dot as C_n_b w_a (East and North rows).
NoiseMatrix NoiseInputMatrix(const Eigen::Matrix3d& C_n_b);

/// Discrete transition and process noise over dt_s for constant F, G, to third order in F dt:
/// Phi = I + A + A^2/2 + A^3/6 (A = F dt), Q = Qc' dt + (F Qc' + Qc' F^T) dt^2/2
/// + (F^2 Qc' + 2 F Qc' F^T + Qc' F^2T) dt^3/6 with Qc' = G Qc G^T and
/// Qc = diag(gyro_psd (3), accel_psd (3)) in (rad/s)^2/Hz and (m/s^2)^2/Hz. Evaluated in blocks
/// for F and G of SystemMatrix and NoiseInputMatrix: F's rows for the random constants and G's
/// rows below the velocity are zero (docs/kalman-filter.md §4).
void Discretize(const StateMatrix& F, const NoiseMatrix& G, const Eigen::Vector3d& gyro_psd,
                const Eigen::Vector3d& accel_psd, double dt_s, StateMatrix* Phi, StateMatrix* Q);

/// P <- Phi P Phi^T + Q for Phi, Q of Discretize, using the structure of this model: the rows of
/// F for the biases and the LDV parameters (random constants) are zero, so only the first
/// kNumInsStates rows of Phi differ from the identity. Same result as the dense product, at a
/// third of the cost (the filter calls it at every update interval).
void PropagateCovariance(const StateMatrix& Phi, const StateMatrix& Q, StateMatrix* P);

/// Horizontal position difference a - b as [East, North] metres, first order in the difference,
/// with the radii of curvature at b (geodesy::EnuFromGeodeticDelta).
Eigen::Vector2d HorizontalDifference_m(const geodesy::Geodetic& a, const geodesy::Geodetic& b);

/// Geodetic position of the point at lever arm l (in b) from the navigation state:
/// p + C_n_b l, with the ENU offset converted by the radii at p (first order; the second-order
/// error is below 1e-9 m for arms of metres).
geodesy::Geodetic PointAtLeverArm(const NavState& state, const Eigen::Vector3d& lever_arm_b_m);

/// Closed-loop feedback (docs/kalman-filter.md §5): the navigation state corrected by the INS
/// part of x: C_n_b <- Exp(phi) C_n_b, v_EN <- v_EN - dV, latitude and longitude <- minus the
/// position error (metres converted with the radii at the state's own position). Height and
/// vertical velocity are untouched (held to DGPS). CorrectNavState(truth, -x) is the erroneous
/// state that x describes.
NavState CorrectNavState(const NavState& state, const StateVector& x);

/// The current estimate of the LDV parameters that the filter applies to the measured speed.
struct LdvEstimate {
  double heading_misalignment_rad = 0.0;  ///< psi of C_b_m = Rz(psi) (SPEC §2)
  double tilt_error_rad = 0.0;            ///< mean tilt error, true tilt = design + this
  double design_tilt_rad = 0.0;           ///< theta_d (dataset.yaml ldv.design_tilt_deg)
};

/// The Janus speed of eq. 11 corrected for a tilt error estimate: for equal true tilts
/// theta = theta_d + dtheta the uncorrected speed is |v_yz| cos(theta) / cos(theta_d), so
/// speed * cos(theta_d) / cos(theta_d + dtheta) is exact (not only to first order).
double CorrectedLdvSpeed_mps(double raw_speed_mps, const LdvEstimate& estimate);

/// The IMU-origin velocity in n derived from one LDV speed (paper eqs. 13-14 with the lever
/// arm): C_n_b Rz(psi) [0, s_imu, 0], where s_imu = s - y_m . C_n_b (omega_eb_b x l) is the
/// corrected LDV speed s minus the forward (Y_m) part of the LDV's lever-arm velocity, y_m the
/// LDV forward axis in n. The zero lateral velocity of eq. 13 is applied at the IMU origin, the
/// vehicle's no-side-slip point (SPEC §2, docs/kalman-filter.md §3.1): a yaw rate moves an LDV
/// mounted ahead of it sideways, which its beams (in the Y_m-Z_m plane) do not see. Pitch and
/// roll misalignment are not modelled (paper §2.1).
Eigen::Vector3d LdvImuVelocity_n(double raw_speed_mps, const Eigen::Matrix3d& C_n_b, const LdvEstimate& estimate,
                                 const Eigen::Vector3d& omega_eb_b_radps, const Eigen::Vector3d& lever_arm_b_m);

/// Ground velocity of a point at lever arm l (in b) minus that of the IMU:
/// C_n_b (omega_eb_b x l), omega_eb_b = omega_ib_b - C_b_n omega_ie_n: exact for a rigid body
/// (d/dt of r_e = r_eb + C_e_b l; the lever-arm velocity of Groves 2013 ch. 14).
Eigen::Vector3d LeverArmVelocity_n(const Eigen::Matrix3d& C_n_b, const Eigen::Vector3d& omega_eb_b_radps,
                                   const Eigen::Vector3d& lever_arm_b_m);

/// d/dx of the computed position of a point at lever arm l (antenna), p + C_n_b l, in East-North
/// metres: the position error block (East -> kLon, North -> kLat) and [(C_n_b l) x] for phi.
HorizontalJacobian PositionJacobian(const Eigen::Matrix3d& C_n_b, const Eigen::Vector3d& lever_arm_b_m);

/// d/dx of the computed ground velocity of a point at lever arm l, v + C_n_b (omega_eb_b x l):
/// identity on dV and [(C_n_b (omega x l)) x] for phi (the gyro-bias term, |eps x l|, is below
/// 1e-6 m/s for lever arms of metres and is left out).
HorizontalJacobian VelocityJacobian(const Eigen::Matrix3d& C_n_b, const Eigen::Vector3d& omega_eb_b_radps,
                                    const Eigen::Vector3d& lever_arm_b_m);

/// d/dx of LdvImuVelocity_n (paper eqs. 17-18 re-derived, docs/kalman-filter.md §3.1):
/// [v_L x] for phi (the lever-arm term is invariant under a common rotation), for phi_m_psi
/// C_n_b Rz(psi) [s_imu, 0, 0] - y_m (x_m . u) (the paper's C_phi, plus the lateral lever-arm
/// velocity u seen through the rotated axis) and for dtheta y_m (-s tan(theta)) (the paper's
/// C_theta), with theta = theta_d + the tilt estimate.
HorizontalJacobian LdvJacobian(double raw_speed_mps, const Eigen::Matrix3d& C_n_b, const LdvEstimate& estimate,
                               const Eigen::Vector3d& omega_eb_b_radps, const Eigen::Vector3d& lever_arm_b_m);

/// The trigonometry of an LdvEstimate, computed once per estimate: the filter evaluates the LDV
/// model for every sample (100 Hz) but changes the estimate only at its updates.
struct LdvGeometry {
  explicit LdvGeometry(const LdvEstimate& estimate);
  double sin_psi = 0.0, cos_psi = 1.0;
  double tan_theta = 0.0;    ///< tan(theta_d + tilt estimate)
  double speed_scale = 1.0;  ///< cos(theta_d) / cos(theta_d + tilt estimate), CorrectedLdvSpeed_mps
};

/// LdvImuVelocity_n and LdvJacobian from one evaluation (the filter's per-sample call).
void LdvImuVelocityAndJacobian(double raw_speed_mps, const Eigen::Matrix3d& C_n_b, const LdvGeometry& geometry,
                               const Eigen::Vector3d& omega_eb_b_radps, const Eigen::Vector3d& lever_arm_b_m,
                               Eigen::Vector3d* v_n, HorizontalJacobian* H);

}  // namespace ldvcal::kf
