#include "ldvcal/sim/simulate.h"

#include <gtest/gtest.h>

#include <cmath>

#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/math/rotation.h"
#include "ldvcal/sim/ideal_imu.h"
#include "ldvcal/sim/road_trajectory.h"
#include "sim_test_support.h"

namespace ldvcal::sim {
namespace {

TEST(Simulate, WritesEverySensorOnTheSpecsTimeBase) {
  const Scenario s = testing::ShortScenario();
  SimulationReport report;
  double last_progress = -1.0;
  bool monotonic = true;
  const Dataset data = Simulate(s, 4, [&](double f) {
    monotonic = monotonic && f >= last_progress;
    last_progress = f;
  }, &report);
  EXPECT_TRUE(monotonic);
  EXPECT_EQ(last_progress, 1.0);
  // imu.csv: the first interval ends one period after the start (SPEC §3).
  ASSERT_FALSE(data.imu.empty());
  EXPECT_DOUBLE_EQ(data.imu.front().time_s, 0.01);
  EXPECT_NEAR(data.imu.back().time_s, s.drive.Duration_s(), 0.01);
  for (std::size_t k = 1; k < data.imu.size(); ++k) ASSERT_GT(data.imu[k].time_s, data.imu[k - 1].time_s);
  // LDV and truth at the IMU epochs; DGPS at 10 Hz on every tenth of them.
  ASSERT_EQ(data.ldv.samples.size(), data.imu.size());
  ASSERT_EQ(data.truth.size(), data.imu.size());
  EXPECT_EQ(data.ldv.mode, LdvMode::kFrequencies);
  for (std::size_t k = 0; k < data.imu.size(); ++k) {
    ASSERT_EQ(data.ldv.samples[k].time_s, data.imu[k].time_s);
    ASSERT_EQ(data.truth[k].time_s, data.imu[k].time_s);
  }
  ASSERT_EQ(data.gnss.size(), data.imu.size() / 10);
  for (std::size_t j = 0; j < data.gnss.size(); ++j) ASSERT_EQ(data.gnss[j].time_s, data.imu[10 * j + 9].time_s);
  EXPECT_EQ(report.imu_samples, data.imu.size());
  EXPECT_EQ(report.gnss_samples, data.gnss.size());
  EXPECT_NEAR(report.duration_s, s.drive.Duration_s(), 1e-9);
  EXPECT_DOUBLE_EQ(report.static_end_s, 20.0);
}

TEST(Simulate, DeclaresTheSensorsAndTellsTheTruth) {
  Scenario s = testing::ShortScenario();
  s.misalignment = {-0.31209 * kDegToRad, 0.25 * kDegToRad, -0.15 * kDegToRad};
  s.ldv.tilt_error_beam1_rad = 0.7 * kDegToRad;
  s.ldv.tilt_error_beam2_rad = 0.5 * kDegToRad;
  s.ldv.lever_arm_b_m = Eigen::Vector3d(0.1, 0.8, -0.3);
  s.gnss.lever_arm_b_m = Eigen::Vector3d(0.0, 0.5, 1.2);
  const Dataset data = Simulate(s, 4);
  const std::map<std::string, double>& t = data.truth_values;
  EXPECT_NEAR(t.at("heading_misalignment_deg"), -0.31209, 1e-12);
  EXPECT_NEAR(t.at("pitch_misalignment_deg"), 0.25, 1e-12);
  EXPECT_NEAR(t.at("roll_misalignment_deg"), -0.15, 1e-12);
  EXPECT_NEAR(t.at("tilt_error_deg"), 0.6, 1e-12);  // the mean of the beams (SPEC §5)
  EXPECT_NEAR(t.at("tilt_error_beam1_deg"), 0.7, 1e-12);
  EXPECT_NEAR(t.at("tilt_error_beam2_deg"), 0.5, 1e-12);
  EXPECT_EQ(t.at("ldv_lever_arm_x_m"), 0.1);
  EXPECT_EQ(t.at("gnss_lever_arm_z_m"), 1.2);
  EXPECT_EQ(t.at("ldv_time_offset_s"), 0.0);
  for (const char* key : {"gyro_bias_x_dph", "gyro_bias_y_dph", "gyro_bias_z_dph", "accel_bias_x_ug",
                          "accel_bias_y_ug", "accel_bias_z_ug"}) {
    EXPECT_NE(t.at(key), 0.0) << key;  // drawn for this seed
  }
  const SensorConfig& c = data.config;
  EXPECT_EQ(c.ldv.lever_arm_b_m, s.ldv.lever_arm_b_m);
  EXPECT_EQ(c.gnss.sigma_enu_m, s.gnss.sigma_enu_m);
  EXPECT_DOUBLE_EQ(c.imu.gyro_arw_radpsqrts, s.imu.gyro_arw_radpsqrts);
  EXPECT_DOUBLE_EQ(c.alignment.static_end_s, 20.0);
  // The truth is the IMU's state: at rest its attitude is the mount, C_n_b = C_n_m C_b_m^T.
  const TruthSample& rest = data.truth.front();
  const Eigen::Matrix3d C_n_b = DcmFromEuler({rest.roll_rad, rest.pitch_rad, rest.yaw_rad});
  EXPECT_LT((C_n_b - RotZ(s.drive.start_yaw_rad) * s.misalignment.C_b_m().transpose()).norm(), 1e-14);
  EXPECT_EQ(rest.v_n_mps, Eigen::Vector3d::Zero());
}

TEST(Simulate, PerfectSensorsTellZeroErrorsAndKeepTheRatings) {
  const Scenario s = WithPerfectSensors(testing::ShortScenario());
  const Dataset data = Simulate(s, 4);
  for (const auto& [name, value] : data.truth_values) {
    if (name.find("lever_arm") == std::string::npos) {
      EXPECT_EQ(value, 0.0) << name;
    }
  }
  EXPECT_DOUBLE_EQ(data.config.ldv.velocity_noise_mps, 0.02);
}

TEST(Simulate, IsDeterministicBySeedAndKeepsTheSensorsStreamsApart) {
  const Scenario s = testing::ShortScenario();
  const Dataset a = Simulate(s, 99), b = Simulate(s, 99), c = Simulate(s, 100);
  ASSERT_EQ(a.imu.size(), b.imu.size());
  for (std::size_t k = 0; k < a.imu.size(); k += 97) {
    EXPECT_EQ(a.imu[k].dtheta_b_rad, b.imu[k].dtheta_b_rad);
    EXPECT_EQ(a.imu[k].dvel_b_mps, b.imu[k].dvel_b_mps);
    EXPECT_EQ(a.ldv.samples[k].f1_hz, b.ldv.samples[k].f1_hz);
  }
  EXPECT_NE(a.imu[500].dtheta_b_rad, c.imu[500].dtheta_b_rad);
  EXPECT_NE(a.gnss[50].lat_rad, c.gnss[50].lat_rad);
  EXPECT_EQ(a.truth[500].lat_rad, c.truth[500].lat_rad);  // same drive
  // A different DGPS noise leaves the IMU and LDV data bit for bit as they were.
  Scenario other = s;
  other.gnss.sigma_enu_m *= 3.0;
  const Dataset d = Simulate(other, 99);
  for (std::size_t k = 0; k < a.imu.size(); k += 97) {
    EXPECT_EQ(a.imu[k].dtheta_b_rad, d.imu[k].dtheta_b_rad);
    EXPECT_EQ(a.ldv.samples[k].f2_hz, d.ldv.samples[k].f2_hz);
  }
  EXPECT_NE(a.gnss[50].lat_rad, d.gnss[50].lat_rad);
}

TEST(Simulate, ThreadsDoNotChangeTheDataAndTheIncrementsAreIdealImuIncrements) {
  const Scenario s = testing::WithJolts(testing::ShortScenario());
  SimulationOptions one, three;
  one.threads = 1;
  three.threads = 3;
  const Dataset a = Simulate(s, 5, {}, nullptr, one), b = Simulate(s, 5, {}, nullptr, three);
  ASSERT_EQ(a.imu.size(), b.imu.size());
  for (std::size_t k = 0; k < a.imu.size(); ++k) {
    ASSERT_EQ(a.imu[k].time_s, b.imu[k].time_s);
    ASSERT_EQ(a.imu[k].dtheta_b_rad, b.imu[k].dtheta_b_rad);
    ASSERT_EQ(a.imu[k].dvel_b_mps, b.imu[k].dvel_b_mps);
    ASSERT_EQ(a.ldv.samples[k].f1_hz, b.ldv.samples[k].f1_hz);
    ASSERT_EQ(a.ldv.samples[k].f2_hz, b.ldv.samples[k].f2_hz);
    ASSERT_EQ(a.truth[k].lat_rad, b.truth[k].lat_rad);
    ASSERT_EQ(a.truth[k].yaw_rad, b.truth[k].yaw_rad);
  }
  // The parallel chunks compute exactly what IdealImuIncrements computes.
  Scenario perfect = s;
  perfect.perfect_sensors = true;
  const Dataset c = Simulate(perfect, 5, {}, nullptr, three);
  const RoadTrajectory trajectory(s.drive, s.misalignment.C_b_m());
  // Stored in single precision, rounded once from the double increments (measurements.h).
  const std::vector<ImuSampleDouble> ideal = IdealImuIncrements(trajectory, s.imu.rate_hz);
  ASSERT_EQ(ideal.size(), c.imu.size());
  for (std::size_t k = 0; k < ideal.size(); ++k) {
    ASSERT_EQ(ideal[k].time_s, c.imu[k].time_s);
    ASSERT_EQ(ideal[k].dtheta_b_rad.cast<float>(), c.imu[k].dtheta_b_rad);
    ASSERT_EQ(ideal[k].dvel_b_mps.cast<float>(), c.imu[k].dvel_b_mps);
  }
}

TEST(Simulate, LatencyDelaysTheLdv) {
  Scenario s = WithPerfectSensors(testing::ShortScenario());
  const Dataset now = Simulate(s, 1);
  s.ldv.time_offset_s = 0.05;  // 5 samples late
  const Dataset late = Simulate(s, 1);
  EXPECT_EQ(late.truth_values.at("ldv_time_offset_s"), 0.05);
  for (std::size_t k = 3000; k < 3100; ++k) {
    EXPECT_NEAR(late.ldv.samples[k].f1_hz, now.ldv.samples[k - 5].f1_hz, 1e-6 * now.ldv.samples[k - 5].f1_hz);
  }
}

TEST(Simulate, RejectsAnInvalidScenario) {
  Scenario s = testing::ShortScenario();
  s.imu.rate_hz = 0.0;
  EXPECT_THROW(Simulate(s, 1), InputError);
}

}  // namespace
}  // namespace ldvcal::sim
