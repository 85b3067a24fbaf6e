// The IMU preintegration and its factor model against analytic cases, the bias Jacobians
// against re-integration, the covariance against Monte Carlo, and chained predictions against
// the truth and the strapdown mechanization over a one-hour perfect-sensor drive.
#include "ldvcal/estimation/preintegration.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#include "smoother_test_util.h"
#include "ldvcal/core/units.h"
#include "ldvcal/estimation/ecef_earth.h"
#include "ldvcal/estimation/ecef_state.h"
#include "ldvcal/estimation/imu_factor.h"
#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/ins/mechanization.h"
#include "ldvcal/math/rotation.h"
#include "ldvcal/sim/simulate.h"

namespace ldvcal::smoother {
namespace {

const ImuNoiseDensities kPaperNoise{0.0005 * kDpshToRadpss, 20.0 * kUgpsHzToMpsps};

// Standing still on the rotating Earth the gyros see C_b_e omega_ie and the accelerometers
// -C_b_e g; the factor between two identical nodes one second apart must then vanish. Leaving
// out the Earth rotation of the velocity integral would leave omega_ie T g ~ 7e-4 m/s.
TEST(ImuPreintegration, StandingStillOnTheRotatingEarthIsAZeroResidual) {
  const Eigen::Vector3d r_e = geodesy::EcefFromGeodetic({28.2 * kDegToRad, 113.0 * kDegToRad, 50.0});
  const Eigen::Quaterniond q_e_b = Eigen::Quaterniond(ExpSO3(Eigen::Vector3d(0.3, -1.2, 2.0))).normalized();
  const Eigen::Matrix3d C_b_e = q_e_b.toRotationMatrix().transpose();
  const Eigen::Vector3d w = EarthRate_e();
  const Eigen::Vector3d g_e = GravitationEcef(r_e) - w.cross(w.cross(r_e));
  const double dt = 0.01;
  ImuIncrement inc;
  inc.dt_s = dt;
  inc.dtheta_rad = C_b_e * w * dt;
  inc.dvel_mps = -C_b_e * g_e * dt;  // constant in b: the body does not rotate relative to e
  ImuPreintegrator integ(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), kPaperNoise);
  for (int i = 0; i < 100; ++i) integ.Integrate(inc, i > 0 ? &inc : nullptr);
  const PreintegratedImu pre = integ.Result();

  const Eigen::Vector3d origin = r_e + Eigen::Vector3d(100.0, -50.0, 20.0);
  const GravitationLinearization g = GravitationLinearization::At(origin, r_e - origin);
  ImuFactor factor(pre, origin, g, g);
  Eigen::Quaterniond q = q_e_b;
  Eigen::Vector3d v = Eigen::Vector3d::Zero(), p = r_e - origin, bg = Eigen::Vector3d::Zero(), ba = bg;
  Eigen::Quaterniond q1 = q;
  Eigen::Vector3d v1 = v, p1 = p;
  const double* params[] = {q.coeffs().data(), v.data(), p.data(), q1.coeffs().data(), v1.data(), p1.data(),
                            bg.data(), ba.data()};
  const Eigen::Matrix<double, 9, 1> raw = factor.RawResidual(params);
  EXPECT_LT(raw.head<3>().norm(), 1e-12);        // rad
  EXPECT_LT(raw.segment<3>(3).norm(), 1e-7);     // m/s (the neglected (omega T)^2 g T / 6 ~ 9e-9)
  EXPECT_LT(raw.tail<3>().norm(), 1e-7);         // m
}

// First-order bias Jacobians against re-integration at a moved bias: the remaining difference
// must be second order, i.e. tiny against the first-order change itself.
TEST(ImuPreintegration, BiasJacobiansPredictReintegration) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::vector<ImuIncrement> incs(100);
  for (auto& inc : incs) {
    inc.dt_s = 0.01;
    inc.dtheta_rad = Eigen::Vector3d(0.05 + 0.02 * n01(rng), -0.02 * n01(rng), 0.3 + 0.05 * n01(rng)) * inc.dt_s;
    inc.dvel_mps = Eigen::Vector3d(0.5 * n01(rng), 1.0 + 0.3 * n01(rng), 9.8 + 0.2 * n01(rng)) * inc.dt_s;
  }
  auto integrate = [&](const Eigen::Vector3d& bg, const Eigen::Vector3d& ba) {
    ImuPreintegrator integ(bg, ba, kPaperNoise);
    for (size_t i = 0; i < incs.size(); ++i) integ.Integrate(incs[i], i > 0 ? &incs[i - 1] : nullptr);
    return integ.Result();
  };
  const Eigen::Vector3d bg0(1e-7, -2e-7, 5e-8), ba0(3e-4, -2e-4, 5e-4);
  // A 100x navigation-grade bias change: 1e-5 rad/s and 5e-3 m/s^2.
  const Eigen::Vector3d dbg(1e-5, -0.7e-5, 0.4e-5), dba(5e-3, -3e-3, 2e-3);
  const PreintegratedImu lin = integrate(bg0, ba0);
  const PreintegratedImu moved = integrate(bg0 + dbg, ba0 + dba);
  const double rot_change = LogSO3(lin.delta_R.transpose() * moved.delta_R).norm();
  const double rot_error = LogSO3(lin.CorrectedDeltaR(bg0 + dbg).transpose() * moved.delta_R).norm();
  EXPECT_LT(rot_error, 1e-3 * rot_change);
  const double v_change = (moved.delta_v_mps - lin.delta_v_mps).norm();
  EXPECT_LT((lin.CorrectedDeltaV(bg0 + dbg, ba0 + dba) - moved.delta_v_mps).norm(), 1e-2 * v_change);
  const double p_change = (moved.delta_p_m - lin.delta_p_m).norm();
  EXPECT_LT((lin.CorrectedDeltaP(bg0 + dbg, ba0 + dba) - moved.delta_p_m).norm(), 1e-2 * p_change);
}

// First-order scale-factor Jacobians (measured = (I + diag(s)) true + bias dt) against
// re-integration of the increments corrected by the scale factors, (1 - s) * measured: per column
// by central differences in s, and the first-order prediction at s = 1e-3 (100x a 10-ppm
// scale-factor error) against re-integration there. What the Jacobians leave out, as the bias
// Jacobians do, are the derivatives of the two-sample and rotation-compensation terms, relative
// size |theta| / 2 ~ 2e-3 per sample here.
TEST(ImuPreintegration, ScaleFactorJacobiansPredictReintegrationWithScaledIncrements) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::vector<ImuIncrement> incs(200);
  for (auto& inc : incs) {
    inc.dt_s = 0.01;
    inc.dtheta_rad = Eigen::Vector3d(0.05 + 0.02 * n01(rng), -0.1 + 0.02 * n01(rng), 0.3 + 0.05 * n01(rng)) * inc.dt_s;
    inc.dvel_mps = Eigen::Vector3d(0.5 * n01(rng), 1.0 + 0.3 * n01(rng), 9.8 + 0.2 * n01(rng)) * inc.dt_s;
  }
  const Eigen::Vector3d bg0(1e-7, -2e-7, 5e-8), ba0(3e-4, -2e-4, 5e-4);
  auto integrate = [&](const Eigen::Vector3d& sg, const Eigen::Vector3d& sa) {
    std::vector<ImuIncrement> scaled = incs;
    for (auto& inc : scaled) {
      inc.dtheta_rad -= sg.cwiseProduct(inc.dtheta_rad);
      inc.dvel_mps -= sa.cwiseProduct(inc.dvel_mps);
    }
    ImuPreintegrator integ(bg0, ba0, kPaperNoise);
    for (size_t i = 0; i < scaled.size(); ++i) integ.Integrate(scaled[i], i > 0 ? &scaled[i - 1] : nullptr);
    return integ.Result();
  };
  const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
  const PreintegratedImu lin = integrate(zero, zero);
  // Columns by central differences (the preintegration is smooth in s; h = 1e-5 leaves a
  // truncation error ~h^2 and a rounding error ~1e-16/h, both far below the tolerance).
  const double h = 1e-5;
  double worst[5] = {0, 0, 0, 0, 0};
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(i);
    const PreintegratedImu gp = integrate(e, zero), gm = integrate(-e, zero);
    const PreintegratedImu ap = integrate(zero, e), am = integrate(zero, -e);
    const Eigen::Vector3d dR = (LogSO3(lin.delta_R.transpose() * gp.delta_R) -
                                LogSO3(lin.delta_R.transpose() * gm.delta_R)) / (2.0 * h);
    const Eigen::Vector3d dv_g = (gp.delta_v_mps - gm.delta_v_mps) / (2.0 * h);
    const Eigen::Vector3d dp_g = (gp.delta_p_m - gm.delta_p_m) / (2.0 * h);
    const Eigen::Vector3d dv_a = (ap.delta_v_mps - am.delta_v_mps) / (2.0 * h);
    const Eigen::Vector3d dp_a = (ap.delta_p_m - am.delta_p_m) / (2.0 * h);
    // Each column against the norm of its Jacobian.
    worst[0] = std::max(worst[0], (lin.d_R_d_sg.col(i) - dR).norm() / lin.d_R_d_sg.norm());
    worst[1] = std::max(worst[1], (lin.d_v_d_sg.col(i) - dv_g).norm() / lin.d_v_d_sg.norm());
    worst[2] = std::max(worst[2], (lin.d_p_d_sg.col(i) - dp_g).norm() / lin.d_p_d_sg.norm());
    worst[3] = std::max(worst[3], (lin.d_v_d_sa.col(i) - dv_a).norm() / lin.d_v_d_sa.norm());
    worst[4] = std::max(worst[4], (lin.d_p_d_sa.col(i) - dp_a).norm() / lin.d_p_d_sa.norm());
  }
  std::printf("scale-factor Jacobians vs central differences (relative): R/sg %.2g, v/sg %.2g, p/sg %.2g, "
              "v/sa %.2g, p/sa %.2g\n",
              worst[0], worst[1], worst[2], worst[3], worst[4]);
  for (int k = 0; k < 5; ++k) EXPECT_LT(worst[k], 1e-2) << "Jacobian " << k;
  // The rotation Jacobian has no left-out term of the velocity's size: it is that of the bias
  // (-J_r dt -> -J_r diag(theta)), to the coning term's theta / 12.
  EXPECT_LT(worst[0], 2e-3);
  // Not trivially zero: a yaw scale-factor error turns the attitude by diag(theta) s.
  EXPECT_GT(lin.d_R_d_sg.norm(), 0.5);
  EXPECT_GT(lin.d_v_d_sa.norm(), 10.0);

  // The first-order prediction at s = 1e-3 against re-integration there.
  const Eigen::Vector3d sg(1e-3, -0.7e-3, 0.4e-3), sa(0.5e-3, -0.3e-3, 1e-3);
  const PreintegratedImu moved = integrate(sg, sa);
  const double rot_change = LogSO3(lin.delta_R.transpose() * moved.delta_R).norm();
  const Eigen::Matrix3d R_pred = lin.delta_R * ExpSO3(lin.d_R_d_sg * sg);
  EXPECT_LT(LogSO3(R_pred.transpose() * moved.delta_R).norm(), 1e-2 * rot_change);
  const Eigen::Vector3d v_pred = lin.delta_v_mps + lin.d_v_d_sg * sg + lin.d_v_d_sa * sa;
  const Eigen::Vector3d p_pred = lin.delta_p_m + lin.d_p_d_sg * sg + lin.d_p_d_sa * sa;
  EXPECT_LT((v_pred - moved.delta_v_mps).norm(), 1e-2 * (moved.delta_v_mps - lin.delta_v_mps).norm());
  EXPECT_LT((p_pred - moved.delta_p_m).norm(), 1e-2 * (moved.delta_p_m - lin.delta_p_m).norm());

  // Without Jacobians and covariance they are not computed.
  ImuPreintegrator cheap(bg0, ba0, kPaperNoise, true, false);
  for (size_t i = 0; i < incs.size(); ++i) cheap.Integrate(incs[i], i > 0 ? &incs[i - 1] : nullptr);
  EXPECT_EQ(cheap.d_R_d_sg(), Eigen::Matrix3d::Zero());
  EXPECT_EQ(cheap.d_v_d_sa(), Eigen::Matrix3d::Zero());
}

// The propagated covariance against the sample covariance of 1000 noisy preintegrations.
TEST(ImuPreintegration, CovarianceMatchesMonteCarlo) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n01(0.0, 1.0);
  const int samples = 100, runs = 1000;
  const double dt = 0.01;
  auto truth_inc = [&](int i) {
    ImuIncrement inc;
    inc.dt_s = dt;
    inc.dtheta_rad = Eigen::Vector3d(0.1 * std::sin(0.1 * i), 0.05, 0.3) * dt;
    inc.dvel_mps = Eigen::Vector3d(0.5, 2.0 * std::cos(0.05 * i), 9.8) * dt;
    return inc;
  };
  // Larger noise than the paper's so that 1000 runs resolve it, still far in the linear regime.
  const ImuNoiseDensities noise{1e-3, 1e-2};
  auto run = [&](bool noisy) {
    ImuPreintegrator integ(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), noise, false);
    for (int i = 0; i < samples; ++i) {
      ImuIncrement inc = truth_inc(i);
      if (noisy) {
        for (int a = 0; a < 3; ++a) {
          inc.dtheta_rad(a) += noise.gyro_arw_radpsqrts * std::sqrt(dt) * n01(rng);
          inc.dvel_mps(a) += noise.accel_vrw_mpspsqrts * std::sqrt(dt) * n01(rng);
        }
      }
      integ.Integrate(inc, nullptr);
    }
    return integ.Result();
  };
  const PreintegratedImu clean = run(false);
  Eigen::Matrix<double, 9, 9> sample = Eigen::Matrix<double, 9, 9>::Zero();
  for (int r = 0; r < runs; ++r) {
    const PreintegratedImu noisy = run(true);
    Eigen::Matrix<double, 9, 1> e;
    e << LogSO3(clean.delta_R.transpose() * noisy.delta_R), noisy.delta_v_mps - clean.delta_v_mps,
        noisy.delta_p_m - clean.delta_p_m;
    sample += e * e.transpose() / runs;
  }
  // 1000 runs: a variance is known to sqrt(2/1000) = 4.5 %; 15 % is > 3 sigma.
  for (int i = 0; i < 9; ++i) {
    EXPECT_NEAR(sample(i, i) / clean.covariance(i, i), 1.0, 0.15) << "component " << i;
  }
  // The velocity-position correlation (dt/2 structure), known to ~3 %.
  for (int a = 0; a < 3; ++a) {
    const double rho_model = clean.covariance(3 + a, 6 + a) / std::sqrt(clean.covariance(3 + a, 3 + a) * clean.covariance(6 + a, 6 + a));
    const double rho_sample = sample(3 + a, 6 + a) / std::sqrt(sample(3 + a, 3 + a) * sample(6 + a, 6 + a));
    EXPECT_NEAR(rho_sample, rho_model, 0.05);
  }
}

// One hour of driving with perfect sensors: the factor's prediction chained node to node (1 s)
// from the true initial state follows the truth and our strapdown mechanization.
TEST(ImuPreintegration, ChainedPredictionReproducesTheMechanizationOverAnHour) {
  sim::Scenario scenario = sim::WithPerfectSensors(testing::ShortPaperSim(60.0, 1120.0));
  const Dataset d = sim::Simulate(scenario, 1);
  ASSERT_GT(d.imu.back().time_s - d.imu.front().time_s, 3500.0);
  const size_t step = std::getenv("LDVCAL_STEP") ? std::atoi(std::getenv("LDVCAL_STEP")) : 100;  // 1 s at 100 Hz
  const size_t i0 = 1;
  EcefNavState node = EcefFromNav(testing::TruthNav(d, i0));
  StrapdownMechanization mech(testing::TruthNav(d, i0));
  double max_pos_vs_truth = 0.0, max_pos_vs_mech = 0.0, max_att_vs_mech = 0.0, max_vel_vs_mech = 0.0;
  double max_height_vs_truth = 0.0, max_height_mech_vs_truth = 0.0;
  const ImuNoiseDensities noise = kPaperNoise;
  size_t i = i0;
  while (i + step < d.imu.size()) {
    ImuPreintegrator integ(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), noise);
    ImuIncrement prev;
    for (size_t j = i + 1; j <= i + step; ++j) {
      ImuIncrement inc{d.imu[j].dtheta_b_rad.cast<double>(), d.imu[j].dvel_b_mps.cast<double>(),
                       d.imu[j].time_s - d.imu[j - 1].time_s};
      prev = ImuIncrement{d.imu[j - 1].dtheta_b_rad.cast<double>(), d.imu[j - 1].dvel_b_mps.cast<double>(),
                          d.imu[j - 1].time_s - (j >= 2 ? d.imu[j - 2].time_s : d.imu[j - 1].time_s - 0.01)};
      integ.Integrate(inc, &prev);
      mech.Update(d.imu[j]);
    }
    node = ImuFactor::Predict(node, integ.Result(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    i += step;
    const EcefNavState truth = EcefFromNav(testing::TruthNav(d, i));
    const EcefNavState m = EcefFromNav(mech.state());
    // Horizontal: the free vertical channel diverges for both (Groves 2013 §5.7.1).
    const Eigen::Vector3d up = truth.r_e_m.normalized();
    auto horizontal = [&](const Eigen::Vector3d& dr) { return (dr - up * up.dot(dr)).norm(); };
    max_pos_vs_truth = std::max(max_pos_vs_truth, horizontal(node.r_e_m - truth.r_e_m));
    max_pos_vs_mech = std::max(max_pos_vs_mech, horizontal(node.r_e_m - m.r_e_m));
    max_vel_vs_mech = std::max(max_vel_vs_mech, horizontal(node.v_e_mps - m.v_e_mps));
    max_att_vs_mech = std::max(max_att_vs_mech, LogQuaternion(node.q_e_b.conjugate() * m.q_e_b).norm());
    max_height_vs_truth = std::max(max_height_vs_truth, std::abs(up.dot(node.r_e_m - truth.r_e_m)));
    max_height_mech_vs_truth = std::max(max_height_mech_vs_truth, std::abs(up.dot(m.r_e_m - truth.r_e_m)));
  }
  RecordProperty("max_horizontal_position_vs_truth_m", std::to_string(max_pos_vs_truth));
  RecordProperty("max_horizontal_position_vs_mechanization_m", std::to_string(max_pos_vs_mech));
  RecordProperty("max_attitude_vs_mechanization_rad", std::to_string(max_att_vs_mech));
  std::printf("1 h chained preintegration: horizontal position vs truth %.3g m, vs mechanization %.3g m; "
              "velocity vs mechanization %.3g m/s; attitude vs mechanization %.3g rad\n",
              max_pos_vs_truth, max_pos_vs_mech, max_vel_vs_mech, max_att_vs_mech);
  std::printf("  height vs truth: preintegration %.3g m, mechanization %.3g m\n", max_height_vs_truth,
              max_height_mech_vs_truth);
  EXPECT_LT(max_pos_vs_truth, 1.0);
  EXPECT_LT(max_pos_vs_mech, 1.0);
  EXPECT_LT(max_att_vs_mech, 1e-10);
}

}  // namespace
}  // namespace ldvcal::smoother
