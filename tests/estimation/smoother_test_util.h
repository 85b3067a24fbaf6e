#pragma once
// Shared helpers of the smoother's tests: shortened paper-sim drives and truth access.

#include <cmath>
#include <vector>

#include "ldvcal/core/units.h"
#include "ldvcal/estimation/smoother.h"
#include "ldvcal/ins/nav_state.h"
#include "ldvcal/io/dataset.h"
#include "ldvcal/math/rotation.h"
#include "ldvcal/sim/scenario.h"

namespace ldvcal::smoother::testing {

/// paper-sim (paper §3.1: static, 1 m/s^2 to 20 m/s, straight, right 90 deg, straight, left
/// 90 deg, straight) with the static period and the straights cut to the given lengths, so
/// that a test runs in seconds. Jolts, body response, lever arms and sensor ratings stay.
inline sim::Scenario ShortPaperSim(double static_s, double straight_s) {
  sim::Scenario s = sim::PaperSimScenario();
  for (auto& seg : s.drive.segments) {
    if (seg.type == sim::SegmentType::kStop) seg.duration_s = static_s;
    if (seg.type == sim::SegmentType::kCruise) seg.duration_s = straight_s;
  }
  return s;
}

/// ShortPaperSim(120, 300), a 19-min drive with white DGPS, whose accelerometer bias wanders by
/// 150 micro-g and the gyro bias by `gyro_dph` (deg/h), tau 1 h, none of it declared
/// (dataset.yaml leaves the instability unknown).
inline sim::Scenario WanderingShortDrive(double gyro_dph) {
  sim::Scenario s = ShortPaperSim(120.0, 300.0);
  s.imu.accel_bias_instability_mps2 = 150.0 * kMicroGToMps2;
  s.imu.gyro_bias_instability_radps = gyro_dph * kDphToRadps;
  s.imu.bias_correlation_s = 3600.0;
  return s;
}

/// The same drive with perfect sensors and only a heading misalignment and a common tilt error
/// put back in (the brief's "known misalignment and tilt").
inline sim::Scenario PerfectWithCalibration(sim::Scenario s, double heading_rad, double pitch_rad,
                                            double tilt_rad) {
  s = sim::WithPerfectSensors(s);
  s.misalignment.heading_rad = heading_rad;
  s.misalignment.pitch_rad = pitch_rad;
  s.ldv.tilt_error_beam1_rad = tilt_rad;
  s.ldv.tilt_error_beam2_rad = tilt_rad;
  return s;
}

/// The true IMU state at truth sample i as a NavState.
inline NavState TruthNav(const Dataset& d, size_t i) {
  const TruthSample& t = d.truth[i];
  NavState s;
  s.time_s = t.time_s;
  s.position = {t.lat_rad, t.lon_rad, t.height_m};
  s.v_n_mps = t.v_n_mps;
  s.q_n_b = QuaternionFromEuler({t.roll_rad, t.pitch_rad, t.yaw_rad});
  return s;
}

inline std::vector<NavState> TruthTrajectory(const Dataset& d) {
  std::vector<NavState> out;
  out.reserve(d.truth.size());
  for (size_t i = 0; i < d.truth.size(); ++i) out.push_back(TruthNav(d, i));
  return out;
}

/// The smoother's start at the truth: the true trajectory and a calibration of the given
/// misalignment and common beam tilt error (PerfectWithCalibration's).
inline SmootherInitialGuess TruthGuess(const Dataset& d, double heading_rad, double pitch_rad, double tilt_rad) {
  SmootherInitialGuess guess;
  guess.trajectory = TruthTrajectory(d);
  guess.calibration.heading_misalignment_rad = heading_rad;
  guess.calibration.pitch_misalignment_rad = pitch_rad;
  guess.calibration.tilt_error_beam1_rad = guess.calibration.tilt_error_beam2_rad = tilt_rad;
  return guess;
}

}  // namespace ldvcal::smoother::testing
