// LDV + gyro dead reckoning (ldvcal/ins/dead_reckoning.h) on the simulated short drive
// (tests/data/estimation/kf_short.yaml) with error-free sensors: with the true calibration the
// dead reckoning must follow the DGPS (= truth) to millimetres; a known calibration error must
// produce the error that geometry predicts.

#include "ldvcal/ins/dead_reckoning.h"

#include <gtest/gtest.h>

#include <cmath>

#include "estimation/kf_test_scenarios.h"
#include "ldvcal/core/error.h"
#include "ldvcal/sensors/janus_ldv.h"

namespace ldvcal {
namespace {

LdvCalibration TrueCalibration(const Dataset& data) {
  const auto& t = data.truth_values;
  LdvCalibration c;
  c.heading_misalignment_rad = t.at("heading_misalignment_deg") * kDegToRad;
  c.pitch_misalignment_rad = t.at("pitch_misalignment_deg") * kDegToRad;
  c.roll_misalignment_rad = t.at("roll_misalignment_deg") * kDegToRad;
  c.tilt_error_beam1_rad = t.at("tilt_error_beam1_deg") * kDegToRad;
  c.tilt_error_beam2_rad = t.at("tilt_error_beam2_deg") * kDegToRad;
  c.lever_arm_b_m = data.config.ldv.lever_arm_b_m;
  return c;
}

// The error row nearest to time t.
const DeadReckoningErrorRow& At(const DeadReckoningResult& r, double t) {
  std::size_t best = 0;
  for (std::size_t i = 0; i < r.errors.size(); ++i) {
    if (std::abs(r.errors[i].time_s - t) < std::abs(r.errors[best].time_s - t)) best = i;
  }
  return r.errors[best];
}

// kf_short: static 200 s, 22 s to 20 m/s northwards, 100 s straight, then the first turn.
constexpr double kEndOfFirstStraight_s = 321.0;

TEST(DeadReckoning, TrueCalibrationFollowsTheTruthToMillimetres) {
  const Dataset data = testing::PerfectShortDrive(1.0, 1.0);
  const LdvCalibration truth = TrueCalibration(data);
  for (LdvVelocityModel model : {LdvVelocityModel::kJanusSpeed, LdvVelocityModel::kJanusBeamPlane}) {
    DeadReckoningOptions options;
    options.velocity_model = model;
    const DeadReckoningResult r = DeadReckon(data, truth, options);
    // 7.5 km in 10 min, 2 turns: gyro-only attitude and trapezoidal position at 100 Hz.
    EXPECT_LT(r.summary.max_horizontal_error_m, 0.005) << LdvVelocityModelName(model);
    EXPECT_GT(r.summary.distance_m, 7000.0);
    EXPECT_NEAR(r.summary.max_error_percent, 100.0 * r.summary.max_horizontal_error_m / r.summary.distance_m, 1e-12);
    EXPECT_EQ(r.summary.ldv_dropouts, 0);
  }
}

TEST(DeadReckoning, DistanceIsThePathLengthOfTheTruth) {
  const Dataset data = testing::PerfectShortDrive(1.0, 1.0);
  const DeadReckoningResult r = DeadReckon(data, TrueCalibration(data));
  double truth_length = 0.0;
  for (std::size_t i = 1; i < data.truth.size(); ++i) {
    if (data.truth[i].time_s <= r.summary.start_time_s || data.truth[i].time_s > r.summary.end_time_s) continue;
    const double dt = data.truth[i].time_s - data.truth[i - 1].time_s;
    truth_length += 0.5 * (data.truth[i].v_n_mps.head<2>().norm() + data.truth[i - 1].v_n_mps.head<2>().norm()) * dt;
  }
  EXPECT_NEAR(r.summary.distance_m, truth_length, 0.01);
}

TEST(DeadReckoning, HeadingMisalignmentErrorGivesCrossTrackErrorDeltaTimesDistance) {
  const Dataset data = testing::PerfectShortDrive(1.0, 1.0);
  LdvCalibration wrong = TrueCalibration(data);
  const double delta = 0.05 * kDegToRad;
  wrong.heading_misalignment_rad += delta;
  const DeadReckoningResult r = DeadReckon(data, wrong);
  // Driving North on a straight road: the LDV velocity turned counter-clockwise by delta puts the
  // dead reckoning to the left (West) of the truth by delta times the distance.
  const DeadReckoningErrorRow& row = At(r, kEndOfFirstStraight_s);
  ASSERT_GT(row.distance_m, 2000.0);
  EXPECT_NEAR(row.error_en_m.x(), -delta * row.distance_m, 0.01 * delta * row.distance_m);
  EXPECT_NEAR(row.error_en_m.y(), 0.0, 0.05 * delta * row.distance_m);
  // Over the whole drive a constant rotation moves the end by delta times the chord.
  const DeadReckoningResult reference = DeadReckon(data, TrueCalibration(data));
  const double chord_m = [&] {
    const TruthSample& a = data.truth.front();
    const TruthSample& b = data.truth.back();
    return geodesy::LocalEnu({a.lat_rad, a.lon_rad, a.height_m}).Forward({b.lat_rad, b.lon_rad, b.height_m}).head<2>().norm();
  }();
  EXPECT_NEAR(r.summary.final_horizontal_error_m, delta * chord_m, 0.01 * delta * chord_m);
  EXPECT_GT(r.summary.final_horizontal_error_m, 100.0 * reference.summary.final_horizontal_error_m);
}

TEST(DeadReckoning, TiltErrorGivesAlongTrackErrorTanThetaTimesDistance) {
  const Dataset data = testing::PerfectShortDrive(1.0, 1.0);
  LdvCalibration wrong = TrueCalibration(data);
  const double dtheta = 0.01 * kDegToRad;
  wrong.tilt_error_beam1_rad += dtheta;
  wrong.tilt_error_beam2_rad += dtheta;
  const DeadReckoningResult r = DeadReckon(data, wrong);
  // A tilt estimate too large corrects the speed up by tan(theta) dtheta: the dead reckoning
  // runs ahead (North) of the truth.
  const double theta = data.config.ldv.design_tilt_rad + 1.0 * kDegToRad;
  const DeadReckoningErrorRow& row = At(r, kEndOfFirstStraight_s);
  const double expected = std::tan(theta) * dtheta * row.distance_m;
  EXPECT_NEAR(row.error_en_m.y(), expected, 0.02 * expected);
  EXPECT_NEAR(row.error_en_m.x(), 0.0, 0.05 * expected);
}

TEST(DeadReckoning, SingleBeamSuffersFromPitchChangesTheJanusPairCancels) {
  // Jolts and squat pitch the body relative to the road: one beam reads v (1 + tan(theta) dpitch)
  // (paper eq. 6), the pair only sqrt(1 + (v_z/v_y)^2) (eq. 12).
  sim::Scenario scenario = sim::WithPerfectSensors(testing::ShortScenario());
  scenario.drive.jolts.pitch_rms_rad = 0.2 * kDegToRad;
  scenario.drive.jolts.heave_rms_m = 0.01;
  const Dataset data = sim::Simulate(scenario, 1);
  const LdvCalibration truth = TrueCalibration(data);
  DeadReckoningOptions janus, single, plane;
  single.velocity_model = LdvVelocityModel::kSingleBeam;
  plane.velocity_model = LdvVelocityModel::kJanusBeamPlane;
  const double e_janus = DeadReckon(data, truth, janus).summary.max_horizontal_error_m;
  const double e_single = DeadReckon(data, truth, single).summary.max_horizontal_error_m;
  const double e_plane = DeadReckon(data, truth, plane).summary.max_horizontal_error_m;
  EXPECT_GT(e_single, 10.0 * e_janus);
  EXPECT_GT(e_single, 0.1);  // squat of 0.15 deg for 20 s: 0.4 % of 200 m
  // The eq. 11 speed reads high by (v_z/v_y)^2/2, the beam-plane velocity is exact.
  EXPECT_LT(e_plane, 0.005);
  EXPECT_GT(e_janus, e_plane);
}

TEST(DeadReckoning, CombinedSpeedColumnGivesTheSameAsFrequencies) {
  Dataset data = testing::PerfectShortDrive(1.0, 1.0);
  const LdvCalibration truth = TrueCalibration(data);
  const DeadReckoningResult from_frequencies = DeadReckon(data, truth);
  for (LdvSample& s : data.ldv.samples) {
    s.speed_mps = (s.f1_hz > 0 && s.f2_hz > 0)
                      ? JanusSpeed_mps(s.f1_hz, s.f2_hz, data.config.ldv.wavelength_m, data.config.ldv.design_tilt_rad)
                      : 0.0;
  }
  data.ldv.mode = LdvMode::kCombinedSpeed;
  const DeadReckoningResult from_speed = DeadReckon(data, truth);
  // Equal for motion along Y_m; with a vertical velocity v_z in m the rescaled design-tilt speed
  // is sqrt(v_y^2 + v_z^2 tan^2(theta) / tan^2(theta_d)) instead of |(v_y, v_z)|: with the
  // centimetre-per-second v_z of squat and turns, 1e-8 of the distance.
  EXPECT_NEAR(from_speed.summary.final_horizontal_error_m, from_frequencies.summary.final_horizontal_error_m, 2e-4);
  EXPECT_NEAR(from_speed.summary.distance_m, from_frequencies.summary.distance_m, 2e-4);
}

TEST(DeadReckoning, TimeOffsetOfTheCalibrationUndoesLdvLatency) {
  Dataset data = testing::PerfectShortDrive(1.0, 1.0);
  constexpr double kLatency_s = 0.05;
  for (LdvSample& s : data.ldv.samples) s.time_s += kLatency_s;  // stamped late
  LdvCalibration truth = TrueCalibration(data);
  const double without = DeadReckon(data, truth).summary.max_horizontal_error_m;
  truth.time_offset_s = kLatency_s;
  const double with = DeadReckon(data, truth).summary.max_horizontal_error_m;
  EXPECT_LT(with, 0.01);
  // Late by 50 ms: the position lags by 50 ms of travel at 20 m/s, and more in the turns.
  EXPECT_GT(without, 0.9);
}

TEST(DeadReckoning, DropoutWhileMovingIsBridged) {
  // A "no signal" stretch while moving at 20 m/s is a dropout (counted), bridged by the
  // trapezoid between the valid samples around it, not taken for a stop.
  Dataset data = testing::PerfectShortDrive(1.0, 1.0);
  const LdvCalibration truth = TrueCalibration(data);
  int dropped = 0;
  for (LdvSample& s : data.ldv.samples) {
    if (s.time_s > 400.0 && s.time_s < 400.5) {
      s.f1_hz = s.f2_hz = 0.0;
      ++dropped;
    }
  }
  const DeadReckoningResult r = DeadReckon(data, truth);
  EXPECT_EQ(r.summary.ldv_dropouts, dropped);
  // 0.5 s bridged by the trapezoid between constant-speed samples: no error.
  EXPECT_LT(r.summary.max_horizontal_error_m, 0.005);
}

TEST(DeadReckoning, CalibratedGyroBiasGoesIntoTheAlignmentOnlyWhenComplete) {
  CalibrationResult calibration;
  calibration.parameters = {{"gyro_bias_x_dph", 0.01, 0.0005, true},
                            {"gyro_bias_y_dph", -0.02, 0.0004, true},
                            {"gyro_bias_z_dph", 0.005, 0.0006, true}};
  DeadReckoningOptions options;
  ASSERT_TRUE(UseCalibratedGyroBias(calibration, &options));
  ASSERT_TRUE(options.alignment.known_gyro_bias_b_radps.has_value());
  EXPECT_NEAR((*options.alignment.known_gyro_bias_b_radps - Eigen::Vector3d(0.01, -0.02, 0.005) * kDphToRadps).norm(),
              0.0, 1e-20);
  EXPECT_NEAR((options.alignment.known_gyro_bias_sigma_radps -
               Eigen::Vector3d(0.0005, 0.0004, 0.0006) * kDphToRadps).norm(), 0.0, 1e-20);
  EXPECT_TRUE(options.IsValid(nullptr));
  // An axis missing, unobservable or without a sigma: the alignment keeps its own estimate.
  for (int broken = 0; broken < 3; ++broken) {
    CalibrationResult partial = calibration;
    if (broken == 0) partial.parameters.pop_back();
    if (broken == 1) partial.parameters[1].observable = false;
    if (broken == 2) partial.parameters[2].sigma = std::nan("");
    DeadReckoningOptions untouched;
    EXPECT_FALSE(UseCalibratedGyroBias(partial, &untouched));
    EXPECT_FALSE(untouched.alignment.known_gyro_bias_b_radps.has_value());
  }
}

TEST(DeadReckoning, RejectsBadOptions) {
  const Dataset data = testing::PerfectShortDrive(1.0, 1.0);
  DeadReckoningOptions bad;
  bad.output_interval_s = -1.0;
  EXPECT_THROW(DeadReckon(data, LdvCalibration{}, bad), InputError);
}

}  // namespace
}  // namespace ldvcal
