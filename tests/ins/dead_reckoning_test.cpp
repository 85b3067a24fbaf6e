// LDV + gyro dead reckoning (ldvcal/ins/dead_reckoning.h) on the simulated short drive
// (tests/data/estimation/kf_short.yaml) with error-free sensors: with the true calibration the
// dead reckoning must follow the DGPS (= truth) to millimetres; a known calibration error must
// produce the error that geometry predicts.

#include "ldvcal/ins/dead_reckoning.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "estimation/kf_test_scenarios.h"
#include "ldvcal/core/error.h"
#include "ldvcal/math/rotation.h"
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

// The simulation's truth as a trajectory file would hold it, with the attitude at every sample
// turned by yaw_offset_rad (C_n_b' = Rz(offset) C_n_b: the yaw's sign, docs/frames.md).
std::vector<TruthSample> TruthTurnedBy(const Dataset& data, double yaw_offset_rad) {
  std::vector<TruthSample> turned = data.truth;
  for (TruthSample& s : turned) s.yaw_rad += yaw_offset_rad;
  return turned;
}

TEST(DeadReckoning, InitialAttitudeFromATrajectoryIsTheOneUsed) {
  // Error-free data: from the true attitude the dead reckoning follows the truth to millimetres;
  // from one turned by delta in yaw, the track is turned by delta about the start, so on the
  // first straight northwards the error is -delta times the distance East (as a heading
  // misalignment of delta, HeadingMisalignmentErrorGivesCrossTrackErrorDeltaTimesDistance).
  const Dataset data = testing::PerfectShortDrive(1.0, 1.0);
  const LdvCalibration truth = TrueCalibration(data);
  const double delta = 0.05 * kDegToRad;
  for (const double offset : {0.0, delta}) {
    const std::vector<TruthSample> trajectory = TruthTurnedBy(data, offset);
    DeadReckoningOptions options;
    options.initial_attitude = [&trajectory](const NavState& aligned) {
      return AttitudeFromTrajectory(trajectory, aligned, "truth");
    };
    const DeadReckoningResult r = DeadReckon(data, truth, options);
    const double yaw_used = EulerFromQuaternion(r.initial_q_n_b).yaw_rad;
    const double yaw_aligned = EulerFromQuaternion(r.alignment.state.q_n_b).yaw_rad;
    EXPECT_NEAR(WrapToPi(yaw_used - yaw_aligned), offset, 1e-8);  // the perfect alignment is the truth
    const DeadReckoningErrorRow& row = At(r, kEndOfFirstStraight_s);
    ASSERT_GT(row.distance_m, 2000.0);
    if (offset == 0.0) {
      EXPECT_LT(r.summary.max_horizontal_error_m, 0.005);
    } else {
      EXPECT_NEAR(row.error_en_m.x(), -delta * row.distance_m, 0.01 * delta * row.distance_m);
      EXPECT_NEAR(row.error_en_m.y(), 0.0, 0.01 * delta * row.distance_m);
    }
  }
}

TEST(DeadReckoning, GyroBiasOverrideIsRemovedInsteadOfTheAlignments) {
  // A constant gyro bias in error-free data, known exactly and given with the true initial
  // attitude (what --initial-attitude trajectory does with the smoother's): the dead reckoning
  // follows the truth. Without removing it, 0.02 deg/h on the vertical axis turns the track by
  // ~0.003 deg in 10 min: ~0.1 m over the 7.5 km, 20 times the bound.
  Dataset data = testing::PerfectShortDrive(1.0, 1.0);
  const Eigen::Vector3d bias_radps = Eigen::Vector3d(0.01, -0.01, 0.02) * kDphToRadps;
  for (std::size_t k = 1; k < data.imu.size(); ++k) {
    data.imu[k].dtheta_b_rad = (data.imu[k].dtheta_b_rad.cast<double>() +
                                bias_radps * (data.imu[k].time_s - data.imu[k - 1].time_s)).cast<SampleScalar>();
  }
  const LdvCalibration truth = TrueCalibration(data);
  DeadReckoningOptions options;
  options.initial_attitude = [&data](const NavState& aligned) {
    return AttitudeFromTrajectory(data.truth, aligned, "truth");
  };
  options.use_alignment_gyro_bias = false;
  const DeadReckoningResult uncorrected = DeadReckon(data, truth, options);
  options.gyro_bias_b_radps = bias_radps;
  const DeadReckoningResult corrected = DeadReckon(data, truth, options);
  EXPECT_EQ(corrected.gyro_bias_b_radps, bias_radps);
  // Measured from the first epoch: the start position is the alignment's, whose mechanization
  // drifts by ~17 mm over the 200 s at rest with this bias in the data (the zero-velocity updates
  // correct the velocity, not the position), the same in both runs.
  const auto largest_change = [](const DeadReckoningResult& r) {
    double largest = 0.0;
    for (const DeadReckoningErrorRow& row : r.errors) {
      largest = std::max(largest, (row.error_en_m - r.errors.front().error_en_m).norm());
    }
    return largest;
  };
  EXPECT_LT(largest_change(corrected), 0.005);
  EXPECT_GT(largest_change(uncorrected), 0.05);
  DeadReckoningOptions bad;
  bad.gyro_bias_b_radps = Eigen::Vector3d(std::nan(""), 0.0, 0.0);
  EXPECT_FALSE(bad.IsValid(nullptr));
}

TEST(DeadReckoning, AttitudeFromTrajectoryInterpolatesAndRefusesWhatItCannotUse) {
  // Two samples 2 s apart (the smoother's node interval), yaw 10 and 11 deg: nlerp in between.
  std::vector<TruthSample> trajectory(2);
  trajectory[0].time_s = 100.0;
  trajectory[1].time_s = 102.0;
  for (TruthSample& s : trajectory) {
    s.lat_rad = 28.2 * kDegToRad;
    s.lon_rad = 113.0 * kDegToRad;
    s.roll_rad = 0.2 * kDegToRad;
    s.pitch_rad = -0.1 * kDegToRad;
  }
  trajectory[0].yaw_rad = 10.0 * kDegToRad;
  trajectory[1].yaw_rad = 11.0 * kDegToRad;
  NavState start;
  start.position = {trajectory[0].lat_rad, trajectory[0].lon_rad, 50.0};
  start.time_s = 101.0;
  const EulerAngles middle = EulerFromQuaternion(AttitudeFromTrajectory(trajectory, start, "t.csv"));
  // nlerp of a 1 deg turn at its middle is the slerp's, 10.5 deg, to (1 deg)^3-order terms.
  EXPECT_NEAR(middle.yaw_rad, 10.5 * kDegToRad, 1e-9);
  EXPECT_NEAR(middle.roll_rad, 0.2 * kDegToRad, 1e-6);
  EXPECT_NEAR(middle.pitch_rad, -0.1 * kDegToRad, 1e-6);
  start.time_s = 102.0;  // at a sample: that sample
  EXPECT_NEAR(EulerFromQuaternion(AttitudeFromTrajectory(trajectory, start, "t.csv")).yaw_rad, 11.0 * kDegToRad, 1e-12);

  const auto message = [&](const std::vector<TruthSample>& t, const NavState& s) {
    try {
      AttitudeFromTrajectory(t, s, "t.csv");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  NavState late = start;
  late.time_s = 102.5;
  EXPECT_EQ(message(trajectory, late).rfind("t.csv: the trajectory (100.000 .. 102.000 s) does not reach", 0), 0u)
      << message(trajectory, late);
  EXPECT_EQ(message({}, start).rfind("t.csv: no trajectory sample", 0), 0u);
  std::vector<TruthSample> gap = trajectory;
  gap[1].time_s = 100.0 + kMaxAttitudeInterpolationSpan_s + 1.0;
  NavState in_gap = start;
  in_gap.time_s = 105.0;
  EXPECT_EQ(message(gap, in_gap).rfind("t.csv: no sample between 100.000 and 111.000 s", 0), 0u) << message(gap, in_gap);
  // Another drive's trajectory: 0.001 deg of latitude is 111 m.
  NavState elsewhere = start;
  elsewhere.position.lat_rad += 0.001 * kDegToRad;
  EXPECT_THAT(message(trajectory, elsewhere), ::testing::HasSubstr("m from the static DGPS position"));
}

TEST(DeadReckoning, RejectsBadOptions) {
  const Dataset data = testing::PerfectShortDrive(1.0, 1.0);
  DeadReckoningOptions bad;
  bad.output_interval_s = -1.0;
  EXPECT_THROW(DeadReckon(data, LdvCalibration{}, bad), InputError);
}

}  // namespace
}  // namespace ldvcal
