// The equal-beam-tilt check (beam_tilt_check.h) on synthetic Janus frequencies: the mean of
// phi = atan((f2 - f1) / ((f1 + f2) tan th)) is the tilts' half difference exactly when the
// LDV's velocity pitches about Y_m with zero mean; its standard error is honest; the thresholds
// act as documented; unusable samples and the combined-speed mode are left out.
#include "ldvcal/estimation/beam_tilt_check.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/sensors/janus_ldv.h"

namespace ldvcal {
namespace {

constexpr double kWavelength_m = 532e-9;
constexpr double kDesignTilt_rad = 70.0 * kDegToRad;
constexpr double kPi = 3.141592653589793;

struct Drive {
  double mean_tilt_error_rad = 0.7 * kDegToRad;
  double half_difference_rad = 0.0;
  double speed_mps = 20.0;
  /// Amplitude of the LDV velocity's pitch about Y_m (rad): jolts at 1.2 Hz, whole periods.
  double jolt_rad = 0.3 * kDegToRad;
  double speed_noise_mps = 0.0;  ///< white, per beam, as a velocity along the beam
  int samples = 100000;          ///< at 100 Hz
  unsigned seed = 1;
};

LdvSeries Simulate(const Drive& drive) {
  JanusBeams beams;
  beams.wavelength_m = kWavelength_m;
  beams.tilt1_rad = kDesignTilt_rad + drive.mean_tilt_error_rad + drive.half_difference_rad;
  beams.tilt2_rad = kDesignTilt_rad + drive.mean_tilt_error_rad - drive.half_difference_rad;
  std::mt19937 engine(drive.seed);
  std::normal_distribution<double> noise(0.0, 2.0 * drive.speed_noise_mps / kWavelength_m);
  LdvSeries ldv;
  for (int i = 0; i < drive.samples; ++i) {
    const double t = 0.01 * i;
    const double gamma = drive.jolt_rad * std::sin(2.0 * kPi * 1.2 * t);
    const Eigen::Vector3d v_m(0.0, drive.speed_mps * std::cos(gamma), drive.speed_mps * std::sin(gamma));
    const Eigen::Vector2d f = DopplerFrequencies_hz(v_m, beams);
    LdvSample s;
    s.time_s = t;
    s.f1_hz = f(0) + (drive.speed_noise_mps > 0.0 ? noise(engine) : 0.0);
    s.f2_hz = f(1) + (drive.speed_noise_mps > 0.0 ? noise(engine) : 0.0);
    ldv.samples.push_back(s);
  }
  return ldv;
}

BeamTiltCheck Check(const LdvSeries& ldv, const Drive& drive, const BeamTiltCheckOptions& options = {}) {
  return CheckBeamTilts(ldv, kWavelength_m, kDesignTilt_rad, drive.mean_tilt_error_rad, options);
}

TEST(BeamTiltCheck, MeanAngleIsTheHalfDifferenceExactlyWithoutNoise) {
  for (double h_deg : {-0.1, 0.0, 0.05, 0.3}) {
    Drive drive;
    drive.half_difference_rad = h_deg * kDegToRad;
    drive.samples = 50000;  // 500 s: 600 whole jolt periods, so the mean of gamma is 0
    const BeamTiltCheck c = Check(Simulate(drive), drive);
    ASSERT_TRUE(c.available);
    EXPECT_EQ(c.samples, drive.samples);
    // phi = h + gamma sample by sample (beam_tilt_check.h); the mean of a sine over whole
    // periods is 0 to rounding. The frequencies are stored as float (measurements.h): f2 - f1
    // then carries up to 2^-24 (f1 + f2), so each phi up to 2^-24 / tan(th) (2.2e-8 rad).
    EXPECT_NEAR(c.half_difference_rad, drive.half_difference_rad, kSampleRelativeRounding / std::tan(kDesignTilt_rad))
        << h_deg;
    EXPECT_EQ(c.unequal, std::abs(h_deg) > 0.01) << h_deg;
  }
}

TEST(BeamTiltCheck, DesignTiltAloneWouldScaleTheHalfDifference) {
  // The check takes tan of the estimated mean tilt: with th_d instead, h comes out scaled by
  // tan(th) / tan(th_d) (4 % at 0.7 deg), which the exact result above rules out.
  Drive drive;
  drive.half_difference_rad = 0.1 * kDegToRad;
  drive.samples = 50000;
  const LdvSeries ldv = Simulate(drive);
  const BeamTiltCheck with_design = CheckBeamTilts(ldv, kWavelength_m, kDesignTilt_rad, 0.0);
  const double scale = std::tan(kDesignTilt_rad + drive.mean_tilt_error_rad) / std::tan(kDesignTilt_rad);
  EXPECT_NEAR(with_design.half_difference_rad / drive.half_difference_rad, scale, 1e-4);
  EXPECT_GT(scale, 1.03);
}

TEST(BeamTiltCheck, StandardErrorIsHonestOverManyDrives) {
  // Equal tilts, white frequency noise: z = h / sigma over 200 drives has unit spread and
  // rarely passes the 5-sigma threshold.
  constexpr int kDrives = 200;
  double sum2 = 0.0;
  int unequal = 0;
  for (int k = 0; k < kDrives; ++k) {
    Drive drive;
    drive.speed_noise_mps = 0.02;
    drive.samples = 20000;
    drive.seed = 100 + k;
    BeamTiltCheckOptions options;
    options.min_half_difference_rad = 0.0;  // the sigma threshold alone
    const BeamTiltCheck c = Check(Simulate(drive), drive, options);
    ASSERT_TRUE(c.available);
    sum2 += std::pow(c.half_difference_rad / c.sigma_rad, 2);
    unequal += c.unequal ? 1 : 0;
  }
  const double z_rms = std::sqrt(sum2 / kDrives);
  // t with 19 degrees of freedom has RMS sqrt(19/17) = 1.057; the RMS of 200 of them lies
  // within +-15 % of it far beyond 3 sigma (its relative spread is ~0.07).
  EXPECT_GT(z_rms, 0.85);
  EXPECT_LT(z_rms, 1.25);
  EXPECT_LE(unequal, 1);  // expected 200 x 8e-5 = 0.016
}

TEST(BeamTiltCheck, FindsATenthOfADegreeThroughNoiseAndJolts) {
  Drive drive;
  drive.half_difference_rad = 0.1 * kDegToRad;
  drive.speed_noise_mps = 0.02;
  drive.jolt_rad = 0.5 * kDegToRad;
  const BeamTiltCheck c = Check(Simulate(drive), drive);
  ASSERT_TRUE(c.available);
  EXPECT_TRUE(c.unequal);
  EXPECT_NEAR(c.half_difference_rad, drive.half_difference_rad, 5.0 * c.sigma_rad);
  EXPECT_LT(c.sigma_rad, 0.01 * kDegToRad);
}

TEST(BeamTiltCheck, BelowTheFloorIsNotUnequalHoweverManySigmas) {
  Drive drive;
  drive.half_difference_rad = 0.005 * kDegToRad;  // half of min_half_difference_rad
  drive.jolt_rad = 0.0;
  drive.speed_noise_mps = 1e-4;
  const BeamTiltCheck c = Check(Simulate(drive), drive);
  ASSERT_TRUE(c.available);
  EXPECT_GT(std::abs(c.half_difference_rad), 100.0 * c.sigma_rad);
  EXPECT_FALSE(c.unequal);
  BeamTiltCheckOptions no_floor;
  no_floor.min_half_difference_rad = 0.0;
  EXPECT_TRUE(Check(Simulate(drive), drive, no_floor).unequal);
}

TEST(BeamTiltCheck, LeavesOutLostBeamsAndSlowSamples) {
  Drive drive;
  drive.half_difference_rad = 0.1 * kDegToRad;
  drive.samples = 20000;
  LdvSeries ldv = Simulate(drive);
  // A lost beam (f = 0, SPEC §3) and standing still: garbage phi if they were used.
  for (int i = 0; i < 1000; ++i) ldv.samples[i].f2_hz = 0.0;
  for (int i = 1000; i < 3000; ++i) {
    ldv.samples[i].f1_hz *= 0.05;  // 1 m/s, below min_speed_mps
    ldv.samples[i].f2_hz *= 0.01;
  }
  const BeamTiltCheck c = Check(ldv, drive);
  EXPECT_EQ(c.samples, drive.samples - 3000);
  EXPECT_NEAR(c.half_difference_rad, drive.half_difference_rad, 1e-4 * kDegToRad);
}

TEST(BeamTiltCheck, SaysNothingWithoutBeamFrequenciesOrSamples) {
  Drive drive;
  LdvSeries speed = Simulate(drive);
  speed.mode = LdvMode::kCombinedSpeed;
  EXPECT_FALSE(Check(speed, drive).available);
  drive.samples = 150;  // fewer than 10 per block
  const BeamTiltCheck few = Check(Simulate(drive), drive);
  EXPECT_FALSE(few.available);
  EXPECT_FALSE(few.unequal);
  EXPECT_TRUE(std::isnan(few.half_difference_rad));
}

TEST(BeamTiltCheck, RejectsInvalidOptions) {
  Drive drive;
  drive.samples = 1000;
  const LdvSeries ldv = Simulate(drive);
  BeamTiltCheckOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.blocks = 1;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("blocks"), std::string::npos);
  EXPECT_THROW(Check(ldv, drive, o), InputError);
  o = BeamTiltCheckOptions();
  o.threshold_sigmas = std::nan("");
  EXPECT_THROW(Check(ldv, drive, o), InputError);
  o = BeamTiltCheckOptions();
  o.min_speed_mps = -1.0;
  EXPECT_FALSE(o.IsValid(nullptr));
}

}  // namespace
}  // namespace ldvcal
