// What the smoother reports is what the drive determines, under the assumptions it states
// (docs/smoother.md §8.2): with unequal beam tilts the default output presents no pitch value as
// the pitch; with equal tilts the pitch stands; the pitch and the tilts' half difference enter
// the beams only as p - h; the assumptions listed follow the options. Shortened paper-sim
// drives (smoother_test_util.h) with paper-sim's noisy sensors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "ldvcal/core/units.h"
#include "ldvcal/estimation/fixed_point_calibrator.h"
#include "ldvcal/estimation/kalman_calibrator.h"
#include "ldvcal/estimation/smoother.h"
#include "ldvcal/sim/simulate.h"
#include "smoother_test_util.h"

namespace ldvcal {
namespace {

using smoother::testing::ShortPaperSim;

// 2 min static, the paper's manoeuvres with 300-s straights: ~17 min of driving.
Dataset Drive(double pitch_deg, double tilt1_deg, double tilt2_deg, unsigned seed) {
  sim::Scenario s = ShortPaperSim(120.0, 300.0);
  s.misalignment.pitch_rad = pitch_deg * kDegToRad;
  s.ldv.tilt_error_beam1_rad = tilt1_deg * kDegToRad;
  s.ldv.tilt_error_beam2_rad = tilt2_deg * kDegToRad;
  return sim::Simulate(s, seed);
}

// stress-unequal-tilts' LDV: fore 0.8, aft 0.6 deg (h = 0.1 deg), pitch -0.4 deg.
const Dataset& UnequalDrive() {
  static const Dataset d = Drive(-0.4, 0.8, 0.6, 7);
  return d;
}
const Dataset& EqualDrive() {
  static const Dataset d = Drive(0.5, 1.0, 1.0, 7);
  return d;
}

const CalibrationParameter& Param(const SmootherRun& run, const std::string& name) {
  const CalibrationParameter* p = run.result.Find(name);
  if (p == nullptr) throw std::runtime_error("no parameter " + name);
  return *p;
}

bool AnyContains(const std::vector<std::string>& lines, const std::string& text) {
  return std::any_of(lines.begin(), lines.end(), [&](const std::string& l) { return l.find(text) != std::string::npos; });
}

TEST(SmootherIdentifiability, UnequalBeamTiltsGiveNoPitchValueToReadAsThePitch) {
  const SmootherRun run = RunSmoother(UnequalDrive());
  const CalibrationParameter& pitch = Param(run, "pitch_misalignment_deg");
  // The beams determine their bisector's pitch p - h = -0.5 deg, not p = -0.4 deg ...
  EXPECT_NEAR(pitch.value, -0.5, 5.0 * pitch.sigma + 0.002);
  EXPECT_GT(std::abs(pitch.value + 0.4), 100.0 * pitch.sigma);
  // ... so the output says it is not the pitch: unobservable, identified as the combination,
  // and the check's warning with the half difference it found.
  EXPECT_FALSE(pitch.observable);
  ASSERT_EQ(run.result.identified_as.count("pitch_misalignment_deg"), 1u);
  EXPECT_NE(run.result.identified_as.at("pitch_misalignment_deg").find("tilt_error_beam1_deg - tilt_error_beam2_deg"),
            std::string::npos);
  EXPECT_TRUE(AnyContains(run.result.warnings, "beam tilt errors look unequal"));
  const double h = run.result.summary.at("beam_tilt_check_half_difference_deg");
  const double h_sigma = run.result.summary.at("beam_tilt_check_sigma_deg");
  std::printf("unequal tilts: pitch %.5f +- %.2g deg, check h %.5f +- %.2g deg\n", pitch.value, pitch.sigma, h, h_sigma);
  EXPECT_NEAR(h, 0.1, 5.0 * h_sigma + 0.005);  // + the mean body pitch of the acceleration
  // With the travel direction the pitch comes back: bisector + h.
  EXPECT_NEAR(pitch.value + h, -0.4, 0.01);
  // The heading and the mean tilt are what their names say.
  EXPECT_TRUE(Param(run, "heading_misalignment_deg").observable);
  EXPECT_NEAR(Param(run, "tilt_error_deg").value, 0.7, 5.0 * Param(run, "tilt_error_deg").sigma + 1e-3);
}

TEST(SmootherIdentifiability, EqualBeamTiltsKeepThePitchAndWarnOfNothing) {
  const SmootherRun run = RunSmoother(EqualDrive());
  const CalibrationParameter& pitch = Param(run, "pitch_misalignment_deg");
  EXPECT_TRUE(pitch.observable);
  EXPECT_NEAR(pitch.value, 0.5, 5.0 * pitch.sigma + 1e-3);
  EXPECT_FALSE(AnyContains(run.result.warnings, "beam tilt"));
  const double h = run.result.summary.at("beam_tilt_check_half_difference_deg");
  std::printf("equal tilts: pitch %.5f +- %.2g deg, check h %.5f +- %.2g deg\n", pitch.value, pitch.sigma, h,
              run.result.summary.at("beam_tilt_check_sigma_deg"));
  EXPECT_LT(std::abs(h), 0.01);
  // The pitch still carries the assumption it rests on.
  EXPECT_EQ(run.result.identified_as.count("pitch_misalignment_deg"), 1u);
  EXPECT_TRUE(AnyContains(run.result.assumptions, "equal beam tilt errors"));
}

// The beams' directions in b depend on p and h only through p - h (docs/smoother.md §8.2):
// estimating h as well leaves p - h, the heading and the mean tilt where the default puts them
// and makes p and each beam's tilt unobservable.
TEST(SmootherIdentifiability, PitchAndHalfDifferenceEnterOnlyAsTheirDifference) {
  const SmootherRun fixed = RunSmoother(UnequalDrive());
  SmootherOptions o;
  o.estimate_beam_tilts = true;
  const SmootherRun free = RunSmoother(UnequalDrive(), o);
  const double h_deg = 0.5 * (Param(free, "tilt_error_beam1_deg").value - Param(free, "tilt_error_beam2_deg").value);
  EXPECT_NEAR(Param(free, "pitch_misalignment_deg").value - h_deg, Param(fixed, "pitch_misalignment_deg").value, 1e-5);
  EXPECT_NEAR(Param(free, "heading_misalignment_deg").value, Param(fixed, "heading_misalignment_deg").value, 1e-5);
  EXPECT_NEAR(Param(free, "tilt_error_deg").value, Param(fixed, "tilt_error_deg").value, 1e-6);
  for (const char* name : {"pitch_misalignment_deg", "tilt_error_beam1_deg", "tilt_error_beam2_deg"}) {
    EXPECT_FALSE(Param(free, name).observable) << name;
  }
  EXPECT_EQ(free.result.identified_as.count("pitch_misalignment_deg"), 0u);
  EXPECT_FALSE(AnyContains(free.result.assumptions, "equal beam tilt"));
}

TEST(SmootherIdentifiability, InvalidCheckOptionsMakeInvalidSmootherOptions) {
  SmootherOptions o;
  o.beam_tilt_check.blocks = 1;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("blocks"), std::string::npos) << why;
}

TEST(SmootherIdentifiability, AssumptionsFollowTheOptions) {
  const SmootherRun defaults = RunSmoother(EqualDrive());
  const std::vector<std::string>& a = defaults.result.assumptions;
  EXPECT_TRUE(AnyContains(a, "LDV lever arm held at [0, 0.8, -0.3] m"));
  EXPECT_TRUE(AnyContains(a, "DGPS antenna lever arm held at [0, 0.5, 1.2] m"));
  EXPECT_TRUE(AnyContains(a, "LDV time offset held at 0 s"));
  EXPECT_TRUE(AnyContains(a, "roll misalignment held at 0 deg"));
  EXPECT_TRUE(AnyContains(a, "gyro bias: one constant (turn-on) bias"));
  EXPECT_TRUE(AnyContains(a, "zero-mean prior of 1-sigma 0.01 deg/h"));
  EXPECT_TRUE(AnyContains(a, "gyro scale factors not declared in dataset.yaml: estimated with a loose zero-mean prior "
                             "of 1-sigma 1000 ppm"));
  EXPECT_FALSE(AnyContains(a, "pitch misalignment held"));

  SmootherOptions o;
  o.estimate_lever_arm = true;
  o.estimate_ldv_time_offset = true;
  o.estimate_pitch_misalignment = false;
  o.bias_model = SmootherBiasModel::kRandomWalk;
  o.use_bias_prior = false;
  o.estimate_scale_factors = false;
  const SmootherRun other = RunSmoother(EqualDrive(), o);
  const std::vector<std::string>& b = other.result.assumptions;
  EXPECT_FALSE(AnyContains(b, "LDV lever arm held"));
  EXPECT_FALSE(AnyContains(b, "time offset held"));
  EXPECT_TRUE(AnyContains(b, "pitch misalignment held at 0 deg"));
  EXPECT_TRUE(AnyContains(b, "gyro bias: a random walk"));
  EXPECT_FALSE(AnyContains(b, "prior"));
  EXPECT_TRUE(AnyContains(b, "scale factors 0 (estimate.scale_factors off)"));
  EXPECT_TRUE(AnyContains(b, "equal beam tilt errors"));
  EXPECT_EQ(other.result.identified_as.count("pitch_misalignment_deg"), 0u) << "no pitch reported";
}

TEST(SmootherIdentifiability, DeclaredScaleFactorsAreListedWithTheirPrior) {
  Dataset d = EqualDrive();
  d.config.imu.gyro_scale_factor = 10.0 * kPpm;
  SmootherOptions o;
  o.unknown_scale_factor_prior_ppm = 0.0;  // the undeclared accelerometers' then taken as 0
  const SmootherRun run = RunSmoother(d, o);
  EXPECT_TRUE(AnyContains(run.result.assumptions, "gyro scale factors estimated with a zero-mean prior of 1-sigma 10 ppm"));
  EXPECT_TRUE(AnyContains(run.result.assumptions, "accelerometer scale factors 0 (not declared in dataset.yaml)"));
}

TEST(FilterAssumptions, TheFilterStatesWhatItsStatesLeaveOut) {
  const KalmanRun run = RunKalmanCalibration(EqualDrive());
  const std::vector<std::string>& a = run.result.assumptions;
  EXPECT_TRUE(AnyContains(a, "equal beam tilt errors"));
  EXPECT_TRUE(AnyContains(a, "pitch and roll misalignment 0"));
  EXPECT_TRUE(AnyContains(a, "LDV lever arm held at [0, 0.8, -0.3] m"));
  EXPECT_TRUE(AnyContains(a, "no LDV time offset"));
  EXPECT_EQ(run.result.Find("pitch_misalignment_deg"), nullptr);
  EXPECT_FALSE(AnyContains(run.result.warnings, "look unequal"));
}

// The filter and the fixed-point method assume equal tilts too and say so when the LDV's
// frequencies contradict it (their tilt_error_deg is the mean, to first order).
TEST(FilterAssumptions, TheFilterAndFixedPointWarnOfUnequalTilts) {
  const KalmanRun kf = RunKalmanCalibration(UnequalDrive());
  EXPECT_TRUE(AnyContains(kf.result.warnings, "kf: the beam tilt errors look unequal"));
  EXPECT_NEAR(kf.result.summary.at("beam_tilt_check_half_difference_deg"), 0.1, 0.01);
  const CalibrationResult fp = CalibrateFixedPoint(UnequalDrive());
  EXPECT_TRUE(AnyContains(fp.warnings, "fixed-point: the beam tilt errors look unequal"));
  EXPECT_TRUE(AnyContains(fp.assumptions, "equal beam tilt errors"));
  EXPECT_FALSE(AnyContains(CalibrateFixedPoint(EqualDrive()).warnings, "look unequal"));
}

}  // namespace
}  // namespace ldvcal
