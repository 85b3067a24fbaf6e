// The Cramér-Rao bound: evaluated at a zero-residual truth, equal to the smoother's own sigma on
// noisy data of the same drive, scaling exactly with all the noise, and growing by at most the
// factor of one noise source when only that source is scaled.
#include "ldvcal/evaluation/crlb.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "evaluation_test_util.h"
#include "ldvcal/core/units.h"
#include "ldvcal/sim/simulate.h"

namespace ldvcal::evaluation {
namespace {

using testing::ShortPaperSim;

const std::vector<std::string> kParameters = {"heading_misalignment_deg", "pitch_misalignment_deg",
                                              "tilt_error_deg"};

TEST(Crlb, NoiseFreeScenarioKeepsTheDeclaredNoiseAndTheTrueCalibration) {
  sim::Scenario s = ShortPaperSim();
  s.ldv.time_offset_s = 0.02;
  const sim::Scenario n = NoiseFreeWithTrueCalibration(s);
  EXPECT_TRUE(n.perfect_sensors);
  EXPECT_EQ(n.misalignment.heading_rad, s.misalignment.heading_rad);
  EXPECT_EQ(n.misalignment.pitch_rad, s.misalignment.pitch_rad);
  EXPECT_EQ(n.ldv.tilt_error_beam1_rad, s.ldv.tilt_error_beam1_rad);
  EXPECT_EQ(n.ldv.time_offset_s, 0.02);
  EXPECT_EQ(n.ldv.min_trackable_speed_mps, s.ldv.min_trackable_speed_mps);
  // The weights the smoother uses come from dataset.yaml: the same as for the noisy data.
  const SensorConfig a = s.DeclaredSensors(), b = n.DeclaredSensors();
  EXPECT_EQ(a.imu.gyro_arw_radpsqrts, b.imu.gyro_arw_radpsqrts);
  EXPECT_EQ(a.imu.accel_vrw_mpspsqrts, b.imu.accel_vrw_mpspsqrts);
  EXPECT_EQ(a.imu.gyro_bias_radps, b.imu.gyro_bias_radps);
  EXPECT_EQ(a.imu.accel_bias_mps2, b.imu.accel_bias_mps2);
  EXPECT_EQ(a.ldv.velocity_noise_mps, b.ldv.velocity_noise_mps);
  EXPECT_EQ(a.gnss.sigma_enu_m, b.gnss.sigma_enu_m);
  // And the simulated datasets declare them too.
  EXPECT_EQ(sim::Simulate(n, 1).config.ldv.velocity_noise_mps, s.ldv.velocity_noise_mps);
}

TEST(Crlb, TruthIsAZeroResidualPointAndTheBoundMatchesTheSmootherSigma) {
  const sim::Scenario s = ShortPaperSim();
  SmootherOptions o;
  o.num_threads = 1;
  const CrlbResult crlb = ComputeCrlb(s, o);
  // The model reproduces the noise-free data: every sensor's whitened residual far below 1.
  ASSERT_FALSE(crlb.residuals.empty());
  for (const SensorResidualStatistics& r : crlb.residuals) {
    EXPECT_LT(r.rms_normalised, 0.1) << r.sensor;
  }
  // The parameters are the truth; the bound is finite and positive.
  for (const std::string& name : kParameters) {
    ASSERT_TRUE(std::isfinite(crlb.Sigma(name)) && crlb.Sigma(name) > 0.0) << name;
  }
  EXPECT_NEAR(crlb.parameters[0].value, 1.0, 1e-12);
  // On noisy data of the same drive the smoother's sigma is the inverse information at its
  // estimate, a few sigma from the truth: the same to a few per cent (measured: < 1 %).
  const SmootherRun noisy = RunSmoother(sim::Simulate(s, 3), o);
  for (const std::string& name : kParameters) {
    const double sigma = noisy.result.Find(name)->sigma;
    EXPECT_NEAR(sigma / crlb.Sigma(name), 1.0, 0.03) << name;
  }
}

// Every weight of the model scaled by k: the information scales by 1/k^2, the bound by k.
// Scaling only the LDV noise by 2 can raise a bound by at most 2 (the other sources' information
// is unchanged) and at least not lower it.
TEST(Crlb, BoundScalesWithTheNoise) {
  const sim::Scenario s = ShortPaperSim();
  SmootherOptions o;
  o.num_threads = 1;
  // The bound of the noise alone: the scale factors' prior (a parameter's, not noise) held out.
  // (With them free the LDV holds less of the tilt's information, measured x1.23, not x1.47.)
  o.unknown_scale_factor_prior_ppm = 0.0;
  const CrlbResult base = ComputeCrlb(s, o);

  constexpr double k = 2.0;
  sim::Scenario all = s;
  all.imu.gyro_arw_radpsqrts *= k;
  all.imu.accel_vrw_mpspsqrts *= k;
  all.imu.gyro_bias_sigma_radps *= k;
  all.imu.accel_bias_sigma_mps2 *= k;
  all.ldv.velocity_noise_mps *= k;
  all.gnss.sigma_enu_m *= k;
  SmootherOptions all_o = o;
  all_o.side_slip_sigma_mps *= k;
  all_o.zero_velocity_sigma_mps *= k;
  all_o.zero_rotation_sigma_rad *= k;
  const CrlbResult scaled = ComputeCrlb(all, all_o);
  for (const std::string& name : kParameters) {
    EXPECT_NEAR(scaled.Sigma(name) / base.Sigma(name), k, 2e-3 * k) << name;
  }

  sim::Scenario ldv = s;
  ldv.ldv.velocity_noise_mps *= k;
  const CrlbResult ldv_only = ComputeCrlb(ldv, o);
  for (const std::string& name : kParameters) {
    const double ratio = ldv_only.Sigma(name) / base.Sigma(name);
    EXPECT_GE(ratio, 1.0 - 1e-6) << name;
    EXPECT_LE(ratio, k + 1e-6) << name;
    std::printf("LDV noise x2: %s bound x%.3f\n", name.c_str(), ratio);
  }
  // The mean tilt error is a scale factor of the LDV speed against the DGPS/INS velocity: the
  // LDV noise dominates it, so its bound grows by most of the factor (measured x1.47: the LDV
  // holds ~72 % of the tilt's information), more than the heading's (x1.12), which the
  // no-side-slip constraint and the DGPS track also fix.
  const double tilt_ratio = ldv_only.Sigma("tilt_error_deg") / base.Sigma("tilt_error_deg");
  EXPECT_GT(tilt_ratio, 1.3);
  EXPECT_GT(tilt_ratio, ldv_only.Sigma("heading_misalignment_deg") / base.Sigma("heading_misalignment_deg"));
}

// The coloured-noise bound (crlb.h): with the same total DGPS sigma, putting half of its
// variance into a Gauss-Markov part (tau 60 s) raises the bound of every LDV parameter (the
// correlated part no longer averages down over the fixes), and the bias wander raises it
// further (the scale factors, undeclared, are in all three with the loose prior); each is the
// model's own sigma at the truth (no estimation).
TEST(Crlb, ColouredNoiseRaisesTheBound) {
  const sim::Scenario s = ShortPaperSim();
  SmootherOptions o;
  o.num_threads = 1;
  const CrlbResult white = ComputeCrlb(s, o);
  sim::Scenario coloured = s;
  coloured.gnss.markov_sigma_enu_m = s.gnss.sigma_enu_m / std::sqrt(2.0);
  coloured.gnss.sigma_enu_m = s.gnss.sigma_enu_m / std::sqrt(2.0);  // the same total
  coloured.gnss.markov_tau_s = 60.0;
  const CrlbResult gm = ComputeCrlb(coloured, o);
  EXPECT_TRUE(gm.summary.gnss_markov);
  sim::Scenario more = coloured;
  more.imu.gyro_bias_instability_radps = 0.002 * kDphToRadps;
  more.imu.accel_bias_instability_mps2 = 10.0 * kMicroGToMps2;
  more.imu.bias_correlation_s = 3600.0;
  more.imu.gyro_scale_factor_sigma = 7e-6;
  more.imu.accel_scale_factor_sigma = 45e-6;
  const CrlbResult all = ComputeCrlb(more, o);
  for (const std::string& name : kParameters) {
    std::printf("%s: white %.3g, + Gauss-Markov DGPS %.3g, + bias wander %.3g\n", name.c_str(),
                white.Sigma(name), gm.Sigma(name), all.Sigma(name));
    EXPECT_GT(gm.Sigma(name), white.Sigma(name)) << name;
    EXPECT_GE(all.Sigma(name), gm.Sigma(name) * (1.0 - 1e-9)) << name;
  }
}

// The scale factors are parameters: the bound has them as the smoother models them on the
// method's dataset.yaml (crlb.h), whatever the scenario's truth (here none). Three more unknowns
// per sensor never lower a bound, and a tighter prior gives one between: not modelled (prior 0)
// <= declared 7 / 45 ppm <= the loose 1000 ppm (the default for undeclared ones).
TEST(Crlb, ScaleFactorsEnterAsTheSmootherModelsThem) {
  const sim::Scenario s = ShortPaperSim();
  SmootherOptions o;
  o.num_threads = 1;
  const CrlbResult loose = ComputeCrlb(s, o);
  SensorConfig datasheet = s.DeclaredSensors();
  datasheet.imu.gyro_scale_factor = 7e-6;
  datasheet.imu.accel_scale_factor = 45e-6;
  const CrlbResult declared = ComputeCrlb(s, o, {}, &datasheet);
  SmootherOptions zero = o;
  zero.unknown_scale_factor_prior_ppm = 0.0;
  const CrlbResult none = ComputeCrlb(s, zero);
  for (const CrlbResult* r : {&loose, &declared}) {
    EXPECT_TRUE(std::isfinite(r->Sigma("gyro_scale_factor_z_ppm")));
    EXPECT_TRUE(std::isfinite(r->Sigma("accel_scale_factor_x_ppm")));
  }
  EXPECT_TRUE(std::isnan(none.Sigma("gyro_scale_factor_z_ppm")));
  // A prior's 1-sigma bounds the parameter's (the data only add information).
  EXPECT_LE(declared.Sigma("gyro_scale_factor_x_ppm"), 7.0 * (1.0 + 1e-9));
  EXPECT_LE(loose.Sigma("gyro_scale_factor_x_ppm"), 1000.0 * (1.0 + 1e-9));
  for (const std::string& name : kParameters) {
    std::printf("%s: bound %.4g (not modelled), %.4g (declared 7 / 45 ppm), %.4g (loose 1000 ppm)\n", name.c_str(),
                none.Sigma(name), declared.Sigma(name), loose.Sigma(name));
    EXPECT_GE(declared.Sigma(name), none.Sigma(name) * (1.0 - 1e-9)) << name;
    EXPECT_GE(loose.Sigma(name), declared.Sigma(name) * (1.0 - 1e-9)) << name;
  }
  // On this drive the loose scale factors cost the pitch most (session 7, paper-sim: +15 %).
  EXPECT_GT(loose.Sigma("pitch_misalignment_deg"), 1.05 * none.Sigma("pitch_misalignment_deg"));
}

}  // namespace
}  // namespace ldvcal::evaluation
