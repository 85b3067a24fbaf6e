// The 14-state error model of the paper's filter (ldvcal/estimation/kf_error_model.h) against
// numeric linearisation of the nonlinear models it approximates:
//  - F: the error rate of an INS solution relative to the truth, both integrating the full
//    nonlinear navigation equations written out independently here (attitude, velocity with
//    Coriolis, transport rate and gravity, latitude/longitude rates), is differenced with respect
//    to each error state at several trajectories.
//  - H: each residual function the filter uses (antenna position, antenna velocity, LDV-derived
//    velocity built from Doppler frequencies of the true beams) is differenced with respect to
//    each state through CorrectNavState, the same mapping the filter feeds back with.

#include "ldvcal/estimation/kf_error_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "ldvcal/core/units.h"
#include "ldvcal/geodesy/earth.h"
#include "ldvcal/ins/alignment.h"
#include "ldvcal/math/rotation.h"
#include "ldvcal/sensors/janus_ldv.h"

namespace ldvcal::kf {
namespace {

// A linearisation point away from every special case: tilted, turning heading, moving in three
// axes, accelerating, at 40 deg latitude.
LinearizationPoint ManoeuvringPoint() {
  LinearizationPoint point;
  point.C_n_b = DcmFromEuler({0.02, -0.01, 1.0});
  point.v_n_mps = {10.0, -5.0, 0.2};
  point.lat_rad = 0.7;
  point.f_n_mps2 = {0.5, 1.0, 9.8};
  return point;
}

// Q against a reference, entry by entry relative to sqrt(Q_ref_ii Q_ref_jj) (the correlation
// scale); where the reference's scale is 0 the entry must be exactly 0.
void ExpectCovarianceNear(const StateMatrix& Q, const StateMatrix& Q_ref, double tolerance, const std::string& what) {
  for (int i = 0; i < kNumStates; ++i) {
    for (int j = 0; j < kNumStates; ++j) {
      const double scale = std::sqrt(Q_ref(i, i) * Q_ref(j, j));
      if (scale == 0.0) {
        EXPECT_EQ(Q(i, j), 0.0) << i << "," << j << " " << what;
      } else {
        EXPECT_NEAR(Q(i, j) / scale, Q_ref(i, j) / scale, tolerance) << i << "," << j << " " << what;
      }
    }
  }
}

// A true (or computed) navigation state with the sensed body rate and specific force.
struct Kinematics {
  Eigen::Matrix3d C_n_b;
  Eigen::Vector3d v_n;  // ENU
  double lat = 0.0, lon = 0.0, h = 0.0;
  Eigen::Vector3d omega_ib_b;  // rad/s
  Eigen::Vector3d f_ib_b;      // m/s^2
};

struct Rates {
  Eigen::Matrix3d C_dot;
  Eigen::Vector3d v_dot;
  double lat_dot, lon_dot;
};

// The nonlinear strapdown equations in ENU (Groves 2013 eqs. 5.27, 5.54, 5.56 in ENU form),
// written here independently of the library's error model.
Rates NavigationRates(const Kinematics& k) {
  const Eigen::Vector3d w_ie = geodesy::EarthRate_n(k.lat);
  const Eigen::Vector3d w_en = geodesy::TransportRate_n(k.lat, k.h, k.v_n);
  Rates r;
  r.C_dot = k.C_n_b * Skew(k.omega_ib_b) - Skew(w_ie + w_en) * k.C_n_b;
  r.v_dot = k.C_n_b * k.f_ib_b + geodesy::Gravity_n(k.lat, k.h) - (2.0 * w_ie + w_en).cross(k.v_n);
  r.lat_dot = k.v_n.y() / (geodesy::MeridianRadius_m(k.lat) + k.h);
  r.lon_dot = k.v_n.x() / ((geodesy::TransverseRadius_m(k.lat) + k.h) * std::cos(k.lat));
  return r;
}

Eigen::Vector3d Vee(const Eigen::Matrix3d& A) {
  return {0.5 * (A(2, 1) - A(1, 2)), 0.5 * (A(0, 2) - A(2, 0)), 0.5 * (A(1, 0) - A(0, 1))};
}

NavState ToNavState(const Kinematics& k) {
  NavState s;
  s.q_n_b = Eigen::Quaterniond(k.C_n_b);
  s.v_n_mps = k.v_n;
  s.position = {k.lat, k.lon, k.h};
  return s;
}

// The computed solution that the error state x describes: attitude, horizontal velocity and
// position from CorrectNavState(truth, -x); the vertical channel equal to the truth (held to
// DGPS); sensed rates carrying the residual biases x_eps, x_nabla.
Kinematics Computed(const Kinematics& truth, const StateVector& x) {
  const NavState s = CorrectNavState(ToNavState(truth), -x);
  Kinematics c = truth;
  c.C_n_b = s.q_n_b.toRotationMatrix();
  c.v_n = s.v_n_mps;
  c.lat = s.position.lat_rad;
  c.lon = s.position.lon_rad;
  c.omega_ib_b = truth.omega_ib_b + x.segment<3>(kGyroBias);
  c.f_ib_b = truth.f_ib_b + Eigen::Vector3d(x(kAccelBias), x(kAccelBias + 1), 0.0);
  return c;
}

// d/dt of the error state (definitions of kf_error_model.h) for the computed solution of x,
// from the nonlinear rates of both solutions.
StateVector ErrorRate(const Kinematics& truth, const StateVector& x) {
  const Kinematics c = Computed(truth, x);
  const Rates rt = NavigationRates(truth);
  const Rates rc = NavigationRates(c);
  StateVector e_dot = StateVector::Zero();
  // phi = -vee(asym(C_c C_t^T)) (equal to the phi of (I - [phi x]) to third order).
  const Eigen::Matrix3d D_dot = rc.C_dot * truth.C_n_b.transpose() + c.C_n_b * rt.C_dot.transpose();
  e_dot.segment<3>(kAttitude) = -Vee(D_dot);
  e_dot.segment<2>(kVelocity) = (rc.v_dot - rt.v_dot).head<2>();
  // x_lat = (lat_c - lat_t)(R_N(lat_t) + h), x_lon = (lon_c - lon_t)(R_E(lat_t) + h) cos lat_t.
  constexpr double kStep = 1e-6;  // rad, for the radius derivatives
  const double rm = geodesy::MeridianRadius_m(truth.lat) + truth.h;
  const double rn = geodesy::TransverseRadius_m(truth.lat) + truth.h;
  const double d_rm = (geodesy::MeridianRadius_m(truth.lat + kStep) -
                       geodesy::MeridianRadius_m(truth.lat - kStep)) / (2 * kStep);
  const double d_rn = (geodesy::TransverseRadius_m(truth.lat + kStep) -
                       geodesy::TransverseRadius_m(truth.lat - kStep)) / (2 * kStep);
  const double h_dot = truth.v_n.z();
  e_dot(kLat) = (rc.lat_dot - rt.lat_dot) * rm + (c.lat - truth.lat) * (d_rm * rt.lat_dot + h_dot);
  const double scale_lon = rn * std::cos(truth.lat);
  const double scale_lon_dot = (d_rn * rt.lat_dot + h_dot) * std::cos(truth.lat) -
                               rn * std::sin(truth.lat) * rt.lat_dot;
  e_dot(kLon) = (rc.lon_dot - rt.lon_dot) * scale_lon + (c.lon - truth.lon) * scale_lon_dot;
  return e_dot;  // biases and LDV parameters are constants
}

// Typical size of each state, to judge F entries on a common scale.
StateVector TypicalState() {
  StateVector s;
  s << 1e-4, 1e-4, 1e-3,  // phi, rad
      0.05, 0.05,          // dV, m/s
      2.0, 2.0,            // position, m
      5e-8, 5e-8, 5e-8,    // gyro bias, rad/s (0.01 deg/h)
      5e-4, 5e-4,          // accel bias, m/s^2 (50 micro-g)
      1e-2, 1e-2;          // LDV parameters, rad
  return s;
}

std::vector<Kinematics> TestTrajectories() {
  std::vector<Kinematics> out;
  Kinematics k;
  // Static, level, at the latitude of Changsha (the paper's experiment).
  k.C_n_b = DcmFromEuler({0.0, 0.0, 0.0});
  k.v_n.setZero();
  k.lat = 28.2 * kDegToRad;
  k.lon = 112.9 * kDegToRad;
  k.h = 50.0;
  k.omega_ib_b = k.C_n_b.transpose() * geodesy::EarthRate_n(k.lat);
  k.f_ib_b = -k.C_n_b.transpose() * geodesy::Gravity_n(k.lat, k.h);
  out.push_back(k);
  // Driving north-east at 20 m/s, climbing, turning, braking, tilted.
  k.C_n_b = DcmFromEuler({3.0 * kDegToRad, -2.0 * kDegToRad, -40.0 * kDegToRad});
  k.v_n = {12.0, 16.0, 0.4};
  k.omega_ib_b = {0.01, -0.02, 0.15};
  k.f_ib_b = {1.5, -2.0, 9.9};
  out.push_back(k);
  // High latitude, fast westward, large height.
  k.lat = 62.0 * kDegToRad;
  k.lon = -20.0 * kDegToRad;
  k.h = 900.0;
  k.C_n_b = DcmFromEuler({-5.0 * kDegToRad, 4.0 * kDegToRad, 95.0 * kDegToRad});
  k.v_n = {-30.0, 2.0, -0.8};
  k.omega_ib_b = {-0.05, 0.03, -0.2};
  k.f_ib_b = {-0.8, 3.0, 9.5};
  out.push_back(k);
  return out;
}

TEST(KfErrorModel, SystemMatrixMatchesNumericLinearisationOfTheNavigationEquations) {
  const StateVector typical = TypicalState();
  int trajectory = 0;
  for (const Kinematics& truth : TestTrajectories()) {
    LinearizationPoint point;
    point.C_n_b = truth.C_n_b;
    point.v_n_mps = truth.v_n;
    point.lat_rad = truth.lat;
    point.height_m = truth.h;
    point.f_n_mps2 = truth.C_n_b * truth.f_ib_b;
    const StateMatrix F = SystemMatrix(point);
    for (int j = 0; j < kNumStates; ++j) {
      StateVector dx = StateVector::Zero();
      dx(j) = typical(j);
      const StateVector column = (ErrorRate(truth, dx) - ErrorRate(truth, -dx)) / (2.0 * typical(j));
      for (int i = 0; i < kNumStates; ++i) {
        // Rate of state i caused by a typical state j, in typical units of i per hour: the
        // entries left out (latitude derivatives of the radii, gravity) are below 1e-3 of that.
        const double scale = typical(j) / typical(i) * kSecondsPerHour;
        EXPECT_NEAR(F(i, j) * scale, column(i) * scale, 1e-6 + 1e-6 * std::abs(F(i, j) * scale))
            << "trajectory " << trajectory << " F(" << i << "," << j << ")";
      }
    }
    ++trajectory;
  }
}

TEST(KfErrorModel, SystemMatrixHasTheTextbookStaticEntries) {
  // Static and level: dV_E_dot = -g phi_N, dV_N_dot = g phi_E; phi_E_dot = -eps_E etc.
  LinearizationPoint point;
  point.lat_rad = 30.0 * kDegToRad;
  const double g = -geodesy::Gravity_n(point.lat_rad, 0.0).z();
  point.f_n_mps2 = {0.0, 0.0, g};
  const StateMatrix F = SystemMatrix(point);
  EXPECT_DOUBLE_EQ(F(kVelocity + 0, kAttitude + 1), -g);
  EXPECT_DOUBLE_EQ(F(kVelocity + 1, kAttitude + 0), g);
  EXPECT_DOUBLE_EQ(F(kAttitude + 0, kGyroBias + 0), -1.0);
  EXPECT_DOUBLE_EQ(F(kAttitude + 2, kGyroBias + 2), -1.0);
  // phi_E_dot contains -Omega cos L phi_U: the gyrocompassing coupling.
  EXPECT_NEAR(F(kAttitude + 0, kAttitude + 2), -geodesy::kEarthRate_radps * std::cos(point.lat_rad), 1e-18);
  EXPECT_TRUE(F.row(kHeadingMis).isZero());
  EXPECT_TRUE(F.row(kTiltError).isZero());
}

TEST(KfErrorModel, DiscretizationMatchesFineStepIntegration) {
  const LinearizationPoint point = ManoeuvringPoint();
  const StateMatrix F = SystemMatrix(point);
  const NoiseMatrix G = NoiseInputMatrix(point.C_n_b);
  const Eigen::Vector3d gyro_psd = Eigen::Vector3d::Constant(1e-12);
  const Eigen::Vector3d accel_psd = Eigen::Vector3d::Constant(4e-8);
  const double dt = 0.1;
  StateMatrix Phi, Q;
  Discretize(F, G, gyro_psd, accel_psd, dt, &Phi, &Q);
  // Reference: 1000 substeps of the same scheme converge to exp(F dt) and the integral
  // of Phi(s) G Qc G^T Phi(s)^T ds (the scheme's own error falls as the fourth power of the step).
  constexpr int kSubsteps = 1000;
  StateMatrix Phi_ref = StateMatrix::Identity(), Q_ref = StateMatrix::Zero();
  for (int k = 0; k < kSubsteps; ++k) {
    StateMatrix Phi_k, Q_k;
    Discretize(F, G, gyro_psd, accel_psd, dt / kSubsteps, &Phi_k, &Q_k);
    Phi_ref = Phi_k * Phi_ref;
    Q_ref = Phi_k * Q_ref * Phi_k.transpose() + Q_k;
  }
  EXPECT_LT((Phi - Phi_ref).cwiseAbs().maxCoeff(), 1e-5);
  ExpectCovarianceNear(Q, Q_ref, 1e-3, "fine steps");
}

// Discretize evaluates the series in blocks (the constants' rows of F and the undriven states'
// noise are zero); the dense series of the alignment (DiscretizeLinearModel) is the reference.
TEST(KfErrorModel, StructuredDiscretizationEqualsTheDenseSeries) {
  const LinearizationPoint point = ManoeuvringPoint();
  const StateMatrix F = SystemMatrix(point);
  const NoiseMatrix G = NoiseInputMatrix(point.C_n_b);
  const Eigen::Vector3d gyro_psd(1e-12, 2e-12, 3e-12), accel_psd(4e-8, 5e-8, 6e-8);
  Eigen::Matrix<double, kNumNoises, 1> psd;
  psd << gyro_psd, accel_psd;
  const StateMatrix Qc = G * psd.asDiagonal() * G.transpose();
  // 10 s (100 update intervals) makes the third-order terms large enough to matter.
  for (const double dt : {0.1, 10.0}) {
    StateMatrix Phi, Q, Phi_dense, Q_dense;
    Discretize(F, G, gyro_psd, accel_psd, dt, &Phi, &Q);
    DiscretizeLinearModel<kNumStates>(F, Qc, dt, &Phi_dense, &Q_dense);
    EXPECT_LT((Phi - Phi_dense).cwiseAbs().maxCoeff(), 1e-14 * Phi_dense.cwiseAbs().maxCoeff()) << dt;
    ExpectCovarianceNear(Q, Q_dense, 1e-13, "dt " + std::to_string(dt));
  }
}

TEST(KfErrorModel, StructuredCovariancePropagationEqualsTheDenseProduct) {
  const LinearizationPoint point = ManoeuvringPoint();
  StateMatrix Phi, Q;
  Discretize(SystemMatrix(point), NoiseInputMatrix(point.C_n_b), Eigen::Vector3d::Constant(1e-12),
             Eigen::Vector3d::Constant(4e-8), 0.1, &Phi, &Q);
  // Rows of the random constants are the identity's.
  EXPECT_TRUE(Phi.bottomRows<kNumStates - kNumInsStates>().isApprox(
      StateMatrix::Identity().bottomRows<kNumStates - kNumInsStates>()));
  const StateMatrix A = StateMatrix::Random();
  const StateMatrix P0 = A * A.transpose();
  StateMatrix P = P0;
  PropagateCovariance(Phi, Q, &P);
  const StateMatrix dense = Phi * P0 * Phi.transpose() + Q;
  EXPECT_LT((P - dense).cwiseAbs().maxCoeff(), 1e-12 * dense.cwiseAbs().maxCoeff());
}

TEST(KfErrorModel, CorrectNavStateUndoesThePerturbationItDescribes) {
  const Kinematics truth = TestTrajectories()[1];
  StateVector x = TypicalState();
  x.segment<3>(kAttitude) *= 10.0;
  const NavState wrong = CorrectNavState(ToNavState(truth), -x);
  const NavState back = CorrectNavState(wrong, x);
  // Second order in x: attitude (1e-3 rad)^2, position (2 m)^2 / R.
  EXPECT_LT(LogSO3(back.q_n_b.toRotationMatrix() * truth.C_n_b.transpose()).norm(), 1e-6);
  EXPECT_LT((back.v_n_mps - truth.v_n).norm(), 1e-12);
  EXPECT_LT(kf::HorizontalDifference_m(back.position, {truth.lat, truth.lon, truth.h}).norm(), 1e-6);
  // The perturbation is what the state says: phi of (I - [phi x]), dV, metres of position.
  const Eigen::Matrix3d D = wrong.q_n_b.toRotationMatrix() * truth.C_n_b.transpose();
  EXPECT_LT((-LogSO3(D) - x.segment<3>(kAttitude)).norm(), 1e-12);
  EXPECT_LT(((wrong.v_n_mps - truth.v_n).head<2>() - x.segment<2>(kVelocity)).norm(), 1e-12);
  const Eigen::Vector2d d_pos = HorizontalDifference_m(wrong.position, {truth.lat, truth.lon, truth.h});
  EXPECT_NEAR(d_pos.x(), x(kLon), 1e-6);
  EXPECT_NEAR(d_pos.y(), x(kLat), 1e-6);
}

// Numeric Jacobian of a residual r(x) (2-vector) by central differences with steps of 1/100
// of the typical state sizes (the LDV speed correction has a large third derivative).
template <typename Residual>
HorizontalJacobian NumericJacobian(const Residual& residual, const StateVector& x0) {
  const StateVector typical = TypicalState();
  HorizontalJacobian J;
  for (int j = 0; j < kNumStates; ++j) {
    StateVector dx = StateVector::Zero();
    dx(j) = 0.01 * typical(j);
    J.col(j) = (residual(x0 + dx) - residual(x0 - dx)) / (2.0 * dx(j));
  }
  return J;
}

void ExpectJacobiansNear(const HorizontalJacobian& analytic, const HorizontalJacobian& numeric,
                         double tolerance, const std::string& what) {
  const StateVector typical = TypicalState();
  for (int j = 0; j < kNumStates; ++j) {
    for (int i = 0; i < 2; ++i) {
      // Residual change (m or m/s) caused by a typical state j.
      EXPECT_NEAR(analytic(i, j) * typical(j), numeric(i, j) * typical(j), tolerance)
          << what << " H(" << i << "," << j << ")";
    }
  }
}

TEST(KfErrorModel, PositionJacobianMatchesTheAntennaResidual) {
  const Eigen::Vector3d lever_arm_b(0.4, -1.2, 1.6);
  for (const Kinematics& truth : TestTrajectories()) {
    const geodesy::Geodetic reference = PointAtLeverArm(ToNavState(truth), lever_arm_b);
    auto residual = [&](const StateVector& x) {
      const NavState computed = CorrectNavState(ToNavState(truth), -x);
      return Eigen::Vector2d(HorizontalDifference_m(PointAtLeverArm(computed, lever_arm_b), reference));
    };
    StateVector x0 = 0.5 * TypicalState();  // a point with non-zero error
    const NavState at = CorrectNavState(ToNavState(truth), -x0);
    const HorizontalJacobian H = PositionJacobian(at.q_n_b.toRotationMatrix(), lever_arm_b);
    // 1e-5 m: second-order terms of a 2 m position and 1e-3 rad attitude error.
    ExpectJacobiansNear(H, NumericJacobian(residual, x0), 1e-5, "position");
    EXPECT_LT(residual(StateVector::Zero()).norm(), 1e-9);
  }
}

TEST(KfErrorModel, VelocityJacobianMatchesTheAntennaVelocityResidual) {
  const Eigen::Vector3d lever_arm_b(0.4, -1.2, 1.6);
  for (const Kinematics& truth : TestTrajectories()) {
    auto omega_eb = [&](const Eigen::Matrix3d& C_n_b, double lat) {
      return Eigen::Vector3d(truth.omega_ib_b - C_n_b.transpose() * geodesy::EarthRate_n(lat));
    };
    const Eigen::Vector3d reference =
        truth.v_n + LeverArmVelocity_n(truth.C_n_b, omega_eb(truth.C_n_b, truth.lat), lever_arm_b);
    auto residual = [&](const StateVector& x) {
      const NavState computed = CorrectNavState(ToNavState(truth), -x);
      const Eigen::Matrix3d C = computed.q_n_b.toRotationMatrix();
      const Eigen::Vector3d v =
          computed.v_n_mps + LeverArmVelocity_n(C, omega_eb(C, computed.position.lat_rad), lever_arm_b);
      return Eigen::Vector2d((v - reference).head<2>());
    };
    const StateVector x0 = 0.5 * TypicalState();
    const NavState at = CorrectNavState(ToNavState(truth), -x0);
    const Eigen::Matrix3d C = at.q_n_b.toRotationMatrix();
    const HorizontalJacobian H = VelocityJacobian(C, omega_eb(C, at.position.lat_rad), lever_arm_b);
    // 1e-6 m/s: second order, and the Earth-rate part of omega_eb seen through phi.
    ExpectJacobiansNear(H, NumericJacobian(residual, x0), 1e-6, "velocity");
  }
}

TEST(KfErrorModel, LdvModelIsExactAndItsJacobianMatchesTheBeamModel) {
  const double design = 70.0 * kDegToRad;
  const double lambda = 532e-9;
  const Eigen::Vector3d lever_arm_b(0.1, 0.8, -0.3);  // LDV ahead of and below the IMU
  const double psi_true = 1.0 * kDegToRad, dtheta_true = -0.7 * kDegToRad;
  const Eigen::Matrix3d C_b_m = RotZ(psi_true);
  int cases = 0;
  for (const Kinematics& base : TestTrajectories()) {
    for (bool pure_yaw : {true, false}) {
      // The IMU origin moves along Y_m without side slip (SPEC §2). With a pure yaw rate the
      // LDV origin's velocity in m has no Z_m part and the model is exact; otherwise eq. 11's
      // |v_yz| differs from v_y at second order, which only the exactness check would see.
      Kinematics truth = base;
      const double speed = std::max(5.0, truth.v_n.norm());
      truth.C_n_b = DcmFromEuler({0.02, -0.01, 0.7 + cases}) ;
      const Eigen::Matrix3d C_n_m = truth.C_n_b * C_b_m;
      truth.v_n = C_n_m * Eigen::Vector3d(0.0, speed, 0.0);
      const Eigen::Vector3d omega_eb_b =
          pure_yaw ? Eigen::Vector3d(C_b_m * Eigen::Vector3d(0, 0, 0.2)) : Eigen::Vector3d(0.05, -0.03, 0.2);
      truth.omega_ib_b = omega_eb_b + truth.C_n_b.transpose() * geodesy::EarthRate_n(truth.lat);
      auto omega_eb_of = [&](const Eigen::Matrix3d& C, double lat) {
        return Eigen::Vector3d(truth.omega_ib_b - C.transpose() * geodesy::EarthRate_n(lat));
      };
      // True LDV: the LDV origin's ground velocity in m through beams tilted by dtheta.
      const Eigen::Vector3d v_ldv_m =
          C_n_m.transpose() * (truth.v_n + LeverArmVelocity_n(truth.C_n_b, omega_eb_b, lever_arm_b));
      const Eigen::Vector2d f =
          DopplerFrequencies_hz(v_ldv_m, {lambda, design + dtheta_true, design + dtheta_true});
      const double raw_speed = JanusSpeed_mps(f[0], f[1], lambda, design);
      auto residual = [&](const StateVector& x) {
        const NavState computed = CorrectNavState(ToNavState(truth), -x);
        const Eigen::Matrix3d C = computed.q_n_b.toRotationMatrix();
        const LdvEstimate estimate{psi_true - x(kHeadingMis), dtheta_true - x(kTiltError), design};
        const Eigen::Vector3d v = LdvImuVelocity_n(raw_speed, C, estimate,
                                                   omega_eb_of(C, computed.position.lat_rad), lever_arm_b);
        return Eigen::Vector2d((v - truth.v_n).head<2>());
      };
      if (pure_yaw) {
        // With the true parameters and attitude the model gives the IMU velocity exactly (eq. 11
        // inverted exactly, the lateral lever-arm velocity removed).
        EXPECT_LT(residual(StateVector::Zero()).norm(), 1e-9 * speed);
      }
      const StateVector x0 = 0.5 * TypicalState();
      const NavState at = CorrectNavState(ToNavState(truth), -x0);
      const Eigen::Matrix3d C = at.q_n_b.toRotationMatrix();
      const LdvEstimate estimate{psi_true - x0(kHeadingMis), dtheta_true - x0(kTiltError), design};
      const HorizontalJacobian H =
          LdvJacobian(raw_speed, C, estimate, omega_eb_of(C, at.position.lat_rad), lever_arm_b);
      // 1e-6 m/s per m/s of speed: second-order terms of the 0.5-typical base error.
      ExpectJacobiansNear(H, NumericJacobian(residual, x0), 2e-6 * speed, "ldv");
      ++cases;
    }
  }
}

TEST(KfErrorModel, TiltAndMisalignmentColumnsHaveThePapersSigns) {
  const double design = 70.0 * kDegToRad;
  const LdvEstimate none{0.0, 0.0, design};
  const Eigen::Vector3d no_rate = Eigen::Vector3d::Zero(), no_arm = Eigen::Vector3d::Zero();
  // Level, heading north (C_n_b = I), 10 m/s. Paper C_theta: -s tan(theta_d) along travel.
  const HorizontalJacobian H = LdvJacobian(10.0, Eigen::Matrix3d::Identity(), none, no_rate, no_arm);
  EXPECT_NEAR(H(1, kTiltError), -10.0 * std::tan(design), 1e-12);
  EXPECT_NEAR(H(0, kTiltError), 0.0, 1e-12);
  // Paper C_phi: a positive misalignment (LDV forward axis to the left of the IMU's, SPEC §2)
  // not yet estimated puts the uncorrected LDV velocity clockwise of the truth: measured minus
  // true points right (East) by s per radian.
  EXPECT_NEAR(H(0, kHeadingMis), 10.0, 1e-12);
  EXPECT_NEAR(H(1, kHeadingMis), 0.0, 1e-12);
  // The corrected speed inverts the tilt exactly.
  EXPECT_NEAR(CorrectedLdvSpeed_mps(10.0 * std::cos(design + 0.01) / std::cos(design), {0.0, 0.01, design}),
              10.0, 1e-12);
}

TEST(KfErrorModel, LdvLeverArmRemovesOnlyTheForwardPartOfItsVelocity) {
  const LdvEstimate none{0.0, 0.0, 70.0 * kDegToRad};
  // Turning left at 0.2 rad/s with the LDV 0.8 m ahead: it moves 0.16 m/s to the left, which the
  // beams do not see; the IMU velocity is the LDV speed along Y.
  const Eigen::Vector3d v = LdvImuVelocity_n(10.0, Eigen::Matrix3d::Identity(), none,
                                             Eigen::Vector3d(0, 0, 0.2), Eigen::Vector3d(0, 0.8, 0));
  EXPECT_NEAR(v.x(), 0.0, 1e-12);
  EXPECT_NEAR(v.y(), 10.0, 1e-12);
  // Pitching at 0.1 rad/s with the LDV 0.5 m below: it moves forward by 0.05 m/s more than the IMU.
  const Eigen::Vector3d w = LdvImuVelocity_n(10.0, Eigen::Matrix3d::Identity(), none,
                                             Eigen::Vector3d(0.1, 0, 0), Eigen::Vector3d(0, 0, -0.5));
  EXPECT_NEAR(w.y(), 10.0 - 0.05, 1e-12);
}

}  // namespace
}  // namespace ldvcal::kf
