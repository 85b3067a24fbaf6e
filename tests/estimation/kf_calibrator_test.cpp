// The paper's Kalman-filter calibration (ldvcal/estimation/kalman_calibrator.h), methods A and C,
// end to end on the simulated short drive (tests/data/estimation/kf_short.yaml): error-free data
// must give back the misalignment and tilt put in; noisy data must give errors whose spread over
// seeds matches the filter's own covariance.

#include "ldvcal/estimation/kalman_calibrator.h"

#include <gtest/gtest.h>

#include <cmath>

#include "kf_test_scenarios.h"
#include "ldvcal/core/error.h"
#include "ldvcal/sensors/janus_ldv.h"

namespace ldvcal {
namespace {

double Value(const CalibrationResult& r, const std::string& name) {
  const CalibrationParameter* p = r.Find(name);
  EXPECT_NE(p, nullptr) << name;
  return p ? p->value : NAN;
}

TEST(KalmanCalibration, PaperFilterRecoversMisalignmentAndTiltFromPerfectSensors) {
  const Dataset data = testing::PerfectShortDrive(1.0, 1.0);
  const KalmanRun run = RunKalmanCalibration(data);
  EXPECT_EQ(run.result.method, "kf");
  EXPECT_NEAR(Value(run.result, "heading_misalignment_deg"), 1.0, 0.001);
  EXPECT_NEAR(Value(run.result, "tilt_error_deg"), 1.0, 0.001);
  // No bias in the data: the estimates stay within their (small) sigmas of zero.
  for (const char* name : {"gyro_bias_x_dph", "gyro_bias_y_dph", "gyro_bias_z_dph"}) {
    EXPECT_LT(std::abs(Value(run.result, name)), 3.0 * run.result.Find(name)->sigma) << name;
  }
  // Error-free data against noise-weighted residuals: normalised innovations far below 1.
  EXPECT_LT(run.result.summary.at("mean_nis_per_dof"), 0.05);
  // The SI calibration for dead reckoning carries the same numbers and the configured lever arm.
  EXPECT_NEAR(run.result.calibration.heading_misalignment_rad, 1.0 * kDegToRad, 0.001 * kDegToRad);
  EXPECT_NEAR(run.result.calibration.tilt_error_beam1_rad, run.result.calibration.tilt_error_beam2_rad, 0.0);
  EXPECT_EQ(run.result.calibration.lever_arm_b_m, data.config.ldv.lever_arm_b_m);
}

TEST(KalmanCalibration, VelocityDifferenceFilterRecoversNegativeValuesFromPerfectSensors) {
  const Dataset data = testing::PerfectShortDrive(-0.6, -0.4);
  KalmanOptions options;
  options.variant = KalmanVariant::kVelocityDifferenceC;
  const KalmanRun run = RunKalmanCalibration(data, options);
  EXPECT_EQ(run.result.method, "kf-veldiff");
  EXPECT_NEAR(Value(run.result, "heading_misalignment_deg"), -0.6, 0.001);
  EXPECT_NEAR(Value(run.result, "tilt_error_deg"), -0.4, 0.001);
}

TEST(KalmanCalibration, VelocityDifferenceWithoutDgpsLosesTheScaleNotTheHeading) {
  // Without the DGPS position the velocity difference alone still separates the INS heading
  // error from the misalignment (accelerations, f x phi), but the tilt's scale is tied only to
  // the INS velocity: its sigma grows (docs/kalman-filter.md §3.2).
  const Dataset data = testing::PerfectShortDrive(1.0, 1.0);
  KalmanOptions with, without;
  with.variant = without.variant = KalmanVariant::kVelocityDifferenceC;
  without.veldiff_use_dgps_position = false;
  const KalmanRun a = RunKalmanCalibration(data, with);
  const KalmanRun b = RunKalmanCalibration(data, without);
  EXPECT_EQ(b.result.summary.at("dgps_fixes_used"), 0.0);
  EXPECT_GT(a.result.summary.at("dgps_fixes_used"), 1000.0);
  EXPECT_NEAR(Value(b.result, "heading_misalignment_deg"), 1.0, 0.001);
  EXPECT_NEAR(Value(b.result, "tilt_error_deg"), 1.0, 0.001);
  EXPECT_GT(b.result.Find("tilt_error_deg")->sigma, 2.0 * a.result.Find("tilt_error_deg")->sigma);
  EXPECT_LT(b.result.Find("heading_misalignment_deg")->sigma, 1.5 * a.result.Find("heading_misalignment_deg")->sigma);
}

TEST(KalmanCalibration, CombinedSpeedColumnGivesTheSameCalibrationAsFrequencies) {
  Dataset data = testing::PerfectShortDrive(1.0, 1.0);
  const KalmanRun from_frequencies = RunKalmanCalibration(data);
  // ldv.csv in its v_mps form: eq. 11 at the design tilt, no-signal samples as 0.
  for (LdvSample& s : data.ldv.samples) {
    s.speed_mps = (s.f1_hz > 0 && s.f2_hz > 0)
                      ? JanusSpeed_mps(s.f1_hz, s.f2_hz, data.config.ldv.wavelength_m, data.config.ldv.design_tilt_rad)
                      : 0.0;
  }
  data.ldv.mode = LdvMode::kCombinedSpeed;
  const KalmanRun from_speed = RunKalmanCalibration(data);
  // The speed is stored as float, rounded once (measurements.h): a relative 2^-24 of the speed,
  // which eq. 11 reads as a tilt of at most 2^-24 / tan(th_d) (1.3e-6 deg at 70 deg).
  const double storage_deg = kSampleRelativeRounding / std::tan(data.config.ldv.design_tilt_rad) * kRadToDeg;
  EXPECT_NEAR(Value(from_speed.result, "heading_misalignment_deg"),
              Value(from_frequencies.result, "heading_misalignment_deg"), storage_deg);
  EXPECT_NEAR(Value(from_speed.result, "tilt_error_deg"), Value(from_frequencies.result, "tilt_error_deg"),
              storage_deg);
}

TEST(KalmanCalibration, ReportedSigmaMatchesTheSpreadOverSeeds) {
  // Biases drawn per seed, DGPS, LDV and IMU noise as dataset.yaml declares them: the normalised
  // error e^T C^-1 e of (heading misalignment, tilt error), C the reported 2x2 covariance, is
  // chi-square with 2 degrees of freedom if the covariance is right. Over 8 seeds the sum is
  // chi-square with 16: its mean per degree of freedom lies in [0.32, 2.0] with 99 % probability.
  // The mean normalised error of each parameter (N(0, 1/8)) must stay within 3 sigma of 0.
  const sim::Scenario scenario = testing::ShortScenario();
  constexpr int kSeeds = 8;
  double nees = 0.0;
  Eigen::Vector2d mean_normalised = Eigen::Vector2d::Zero();
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const Dataset data = sim::Simulate(scenario, seed);
    const KalmanRun run = RunKalmanCalibration(data);
    const Eigen::Vector2d error(Value(run.result, "heading_misalignment_deg") - 1.0,
                                Value(run.result, "tilt_error_deg") - 1.0);
    const Eigen::Matrix2d C = run.result.covariance.topLeftCorner<2, 2>();
    ASSERT_EQ(run.result.covariance_names[0], "heading_misalignment_deg");
    ASSERT_EQ(run.result.covariance_names[1], "tilt_error_deg");
    nees += error.dot(C.ldlt().solve(error));
    mean_normalised += error.cwiseQuotient(C.diagonal().cwiseSqrt()) / kSeeds;
  }
  EXPECT_GT(nees / (2 * kSeeds), 0.32);
  EXPECT_LT(nees / (2 * kSeeds), 2.0);
  EXPECT_LT(mean_normalised.cwiseAbs().maxCoeff(), 3.0 / std::sqrt(double(kSeeds)));
}

TEST(KalmanCalibration, TrajectoryHistoryAndResultFollowTheContract) {
  const Dataset data = testing::PerfectShortDrive(1.0, 1.0);
  KalmanOptions options;
  const KalmanRun run = RunKalmanCalibration(data, options);
  // Trajectory: from the static period to the last IMU epoch, strictly increasing, every
  // update interval (one IMU period of jitter).
  ASSERT_GT(run.trajectory.size(), 100u);
  EXPECT_LT(run.trajectory.front().time_s, data.config.alignment.static_end_s);
  EXPECT_NEAR(run.trajectory.back().time_s, data.imu.back().time_s, 1e-9);
  for (std::size_t i = 1; i < run.trajectory.size(); ++i) {
    const double step = run.trajectory[i].time_s - run.trajectory[i - 1].time_s;
    ASSERT_GT(step, 0.0) << i;
    EXPECT_LT(step, options.update_interval_s + 0.0101) << i;
  }
  // The closed-loop trajectory follows the truth (perfect sensors): within centimetres.
  for (const TruthSample& t : data.truth) {
    if (std::abs(t.time_s - run.trajectory.back().time_s) < 1e-9) {
      EXPECT_LT((run.trajectory.back().v_n_mps - t.v_n_mps).head<2>().norm(), 0.01);
    }
  }
  // History: the sigma of both parameters never grows and ends at the reported one.
  ASSERT_GT(run.history.size(), 10u);
  for (std::size_t i = 1; i < run.history.size(); ++i) {
    EXPECT_LE(run.history[i].heading_sigma_rad, run.history[i - 1].heading_sigma_rad * (1 + 1e-9));
    EXPECT_LE(run.history[i].tilt_sigma_rad, run.history[i - 1].tilt_sigma_rad * (1 + 1e-9));
  }
  EXPECT_NEAR(run.history.back().heading_sigma_rad * kRadToDeg,
              run.result.Find("heading_misalignment_deg")->sigma, 1e-12);
  // Covariance: symmetric, positive definite, its diagonal the sigmas squared.
  const Eigen::MatrixXd& C = run.result.covariance;
  ASSERT_EQ(C.rows(), static_cast<int>(run.result.parameters.size()));
  EXPECT_LT((C - C.transpose()).cwiseAbs().maxCoeff(), 1e-15 * C.cwiseAbs().maxCoeff());
  EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(C).info(), Eigen::Success);
  for (int i = 0; i < C.rows(); ++i) {
    EXPECT_NEAR(std::sqrt(C(i, i)), run.result.parameters[i].sigma, 1e-12 * run.result.parameters[i].sigma);
    EXPECT_EQ(run.result.covariance_names[i], run.result.parameters[i].name);
  }
  EXPECT_TRUE(run.result.Find("heading_misalignment_deg")->observable);
  EXPECT_TRUE(run.result.Find("tilt_error_deg")->observable);
}

TEST(KalmanCalibration, WithoutLdvSignalTheLdvParametersAreReportedUnobservable) {
  Dataset data = testing::PerfectShortDrive(1.0, 1.0);
  for (LdvSample& s : data.ldv.samples) s.f1_hz = s.f2_hz = 0.0;  // "no Doppler signal"
  KalmanOptions options;
  const KalmanRun run = RunKalmanCalibration(data, options);
  const CalibrationParameter* heading = run.result.Find("heading_misalignment_deg");
  const CalibrationParameter* tilt = run.result.Find("tilt_error_deg");
  EXPECT_FALSE(heading->observable);
  EXPECT_FALSE(tilt->observable);
  EXPECT_NEAR(heading->sigma, options.initial_heading_misalignment_sigma_rad * kRadToDeg, 1e-9);
  EXPECT_NEAR(tilt->value, 0.0, 1e-12);
  EXPECT_FALSE(run.result.warnings.empty());
  // The IMU biases are still learnt from the DGPS (the drive turns and accelerates): observable.
  EXPECT_TRUE(run.result.Find("accel_bias_x_ug")->observable);
  EXPECT_EQ(run.result.summary.at("ldv_samples_used"), 0.0);
}

TEST(KalmanCalibration, RejectsBadOptionsAndUnusableDatasets) {
  Dataset data = testing::PerfectShortDrive(1.0, 1.0);
  KalmanOptions bad;
  bad.update_interval_s = 0.0;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_NE(why.find("update_interval_s"), std::string::npos);
  EXPECT_THROW(RunKalmanCalibration(data, bad), InputError);
  Dataset no_ldv = data;
  no_ldv.ldv.samples.clear();
  EXPECT_THROW(RunKalmanCalibration(no_ldv), InputError);
  Dataset static_beyond = data;
  static_beyond.config.alignment.static_start_s = data.imu.back().time_s + 10.0;
  static_beyond.config.alignment.static_end_s = data.imu.back().time_s + 20.0;
  EXPECT_THROW(RunKalmanCalibration(static_beyond), InputError);
}

}  // namespace
}  // namespace ldvcal
