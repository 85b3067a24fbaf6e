// An IMU bias instability that dataset.yaml leaves unknown (smoother_bias_wander.h,
// docs/smoother.md §3.3): the smoother's wander test finds a strong one on a short drive and its
// sigma comes from the drive; a drive without one keeps the constant bias, with the test's
// statistics in noise_model.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "ldvcal/core/units.h"
#include "ldvcal/estimation/gauss_markov.h"
#include "ldvcal/estimation/smoother.h"
#include "ldvcal/sim/simulate.h"
#include "smoother_test_util.h"

namespace ldvcal {
namespace {

using smoother::testing::ShortPaperSim;
using smoother::testing::WanderingShortDrive;

const NoiseModelValue* FindNoise(const SmootherRun& run, const std::string& name) {
  for (const NoiseModelValue& v : run.result.noise_model) {
    if (v.name == name) return &v;
  }
  return nullptr;
}

double ValueOf(const SmootherRun& run, const char* name) { return run.result.Find(name)->value; }
double SigmaOf(const SmootherRun& run, const char* name) { return run.result.Find(name)->sigma; }

// A 19-min drive (shortened paper-sim, white DGPS) with an accelerometer bias instability of
// 150 micro-g and a gyro one of 0.03 deg/h, tau 1 h (the default the smoother assumes where the
// correlation time is unknown too), none of it declared. The wander test finds it, the rounds
// estimate both sigmas (one realisation of a wander seen over a third of its tau: measured 160 +-
// 9 micro-g for the accelerometers, asserted within a factor 1.6; the gyro's, 0.012 deg/h, is
// barely seen, gamma ~2, and not asserted), and the pitch misalignment, which the constant-bias
// model takes 6.6 sigma off on this seed, comes within 3 sigma of the truth (measured 0.11).
TEST(SmootherBiasWander, AnUndeclaredWanderIsFoundAndItsSigmaEstimated) {
  const Dataset d = sim::Simulate(WanderingShortDrive(0.03), 3);
  ASSERT_FALSE(d.config.imu.accel_bias_instability_mps2.has_value());  // unknown, not zero

  const SmootherRun run = RunSmoother(d);
  const NoiseModelValue* accel = FindNoise(run, "accel_bias_instability_ug");
  const NoiseModelValue* gyro = FindNoise(run, "gyro_bias_instability_dph");
  ASSERT_NE(accel, nullptr);
  ASSERT_NE(gyro, nullptr);
  EXPECT_EQ(accel->source.rfind("estimated", 0), 0u) << accel->source;
  EXPECT_EQ(gyro->source.rfind("estimated", 0), 0u) << gyro->source;
  EXPECT_GT(accel->value, 150.0 / 1.6);
  EXPECT_LT(accel->value, 150.0 * 1.6);
  EXPECT_GT(accel->sigma, 0.0);
  EXPECT_LT(accel->sigma, accel->value);
  const NoiseModelValue* tau = FindNoise(run, "bias_correlation_s");
  ASSERT_NE(tau, nullptr);
  EXPECT_EQ(tau->value, 3600.0);
  EXPECT_EQ(tau->source.rfind("default", 0), 0u) << tau->source;
  EXPECT_GT(run.result.summary.at("bias_wander_kpss_max"), run.result.summary.at("bias_wander_kpss_critical"));
  EXPECT_FALSE(run.summary.gnss_markov);  // the DGPS stays white: the wander is the IMU's
  EXPECT_TRUE(run.summary.converged);

  const double pitch_z = (ValueOf(run, "pitch_misalignment_deg") - 0.5) / SigmaOf(run, "pitch_misalignment_deg");
  EXPECT_LT(std::abs(pitch_z), 3.0);
  SmootherOptions constant;
  constant.bias_model = SmootherBiasModel::kConstant;
  const SmootherRun plain = RunSmoother(d, constant);
  const double plain_z = (ValueOf(plain, "pitch_misalignment_deg") - 0.5) / SigmaOf(plain, "pitch_misalignment_deg");
  std::printf("pitch z %.2f (wander) %.2f (constant); accel %.1f +- %.1f ug, gyro %.4f dph\n", pitch_z, plain_z, accel->value, accel->sigma, gyro->value);
  EXPECT_GT(std::abs(plain_z), 2.0 * std::abs(pitch_z));
}

// WanderSigmaForCovariance (gauss_markov.h): the posterior mean of a variance whose
// logarithm has the evidence's error bar sqrt(2 / gamma), E[sigma^2] = sigma^2 exp(1 / gamma),
// between the estimate and the turn-on sigma.
TEST(SmootherBiasWander, TheCovarianceSigmaIsThePosteriorMeanOfTheVariance) {
  smoother::GaussMarkovSigmaUpdate fit;
  fit.well_determined = 1.0;
  EXPECT_NEAR(smoother::WanderSigmaForCovariance(fit, 2e-3, 1.0), 2e-3 * std::exp(0.5), 1e-15);
  fit.well_determined = 400.0;  // well seen: the estimate, to 0.13 %
  EXPECT_NEAR(smoother::WanderSigmaForCovariance(fit, 2e-3, 1.0), 2e-3 * std::exp(1.0 / 800.0), 1e-15);
  fit.well_determined = 0.1;    // e^5 = 148: at the cap
  EXPECT_EQ(smoother::WanderSigmaForCovariance(fit, 2e-3, 0.01), 0.01);
  fit.well_determined = 0.0;    // nothing seen: the cap
  EXPECT_EQ(smoother::WanderSigmaForCovariance(fit, 2e-3, 0.01), 0.01);
  EXPECT_EQ(smoother::WanderSigmaForCovariance(fit, 0.02, 0.01), 0.02);  // never below the estimate
}

// The drive of AnUndeclaredWanderIsFoundAndItsSigmaEstimated with realistic's gyro wander,
// 0.002 deg/h, which 19 min barely show: the covariance at the posterior-mean wander sigma (the
// default) against the one at the estimate. The estimates are the solve's either way, bit for
// bit; the wander's factors only lose weight in the covariance's problem, so the information
// decreases in the Loewner order and no parameter's sigma may shrink (measured: the gyro biases'
// 1.05-1.31x, the gyro scale factors' 1.02-1.05x, the pitch's 1.019x; the heading's, the
// tilt's and the accelerometers' within 0.9 %).
TEST(SmootherBiasWander, TheCovarianceAveragesOverTheWanderSigmaNotTheEstimates) {
  const Dataset d = sim::Simulate(WanderingShortDrive(0.002), 3);
  const SmootherRun run = RunSmoother(d);
  SmootherOptions at_estimate;
  at_estimate.wander_sigma_uncertainty = false;
  const SmootherRun plain = RunSmoother(d, at_estimate);
  ASSERT_EQ(run.result.parameters.size(), plain.result.parameters.size());
  for (size_t i = 0; i < run.result.parameters.size(); ++i) {
    const auto& p = run.result.parameters[i];
    const auto& q = plain.result.parameters[i];
    ASSERT_EQ(p.name, q.name);
    EXPECT_EQ(p.value, q.value) << p.name;
    EXPECT_GE(p.sigma, q.sigma * (1.0 - 1e-9)) << p.name;
    std::printf("%s: sigma ratio %.4f\n", p.name.c_str(), p.sigma / q.sigma);
  }
  EXPECT_GT(SigmaOf(run, "gyro_bias_y_dph"), 1.05 * SigmaOf(plain, "gyro_bias_y_dph"));
  const NoiseModelValue* gyro = FindNoise(run, "gyro_bias_instability_dph");
  const NoiseModelValue* used = FindNoise(run, "gyro_bias_instability_for_covariance_dph");
  const NoiseModelValue* used_plain = FindNoise(plain, "gyro_bias_instability_for_covariance_dph");
  ASSERT_NE(gyro, nullptr);
  ASSERT_NE(used, nullptr);
  ASSERT_NE(used_plain, nullptr);
  EXPECT_EQ(gyro->value, FindNoise(plain, "gyro_bias_instability_dph")->value);
  EXPECT_GT(used->value, gyro->value);
  EXPECT_LE(used->value, d.config.imu.gyro_bias_radps / kDphToRadps);
  EXPECT_EQ(used_plain->value, gyro->value);
}

// The same drive without the wander: the test finds none, the bias stays constant and the run
// is the constant-bias model's (one solve pass, the same calibration), and noise_model says so.
TEST(SmootherBiasWander, AWhiteDriveKeepsTheConstantBias) {
  const Dataset d = sim::Simulate(ShortPaperSim(120.0, 300.0), 3);
  const SmootherRun run = RunSmoother(d);
  const NoiseModelValue* accel = FindNoise(run, "accel_bias_instability_ug");
  ASSERT_NE(accel, nullptr);
  EXPECT_NE(accel->source.find("not modelled"), std::string::npos) << accel->source;
  EXPECT_NE(accel->source.find("all below"), std::string::npos) << accel->source;
  EXPECT_EQ(FindNoise(run, "bias_correlation_s"), nullptr);
  EXPECT_EQ(run.summary.gnss_model_rounds, 0);
  SmootherOptions constant;
  constant.bias_model = SmootherBiasModel::kConstant;
  const SmootherRun plain = RunSmoother(d, constant);
  EXPECT_EQ(ValueOf(run, "pitch_misalignment_deg"), ValueOf(plain, "pitch_misalignment_deg"));
  EXPECT_EQ(SigmaOf(run, "tilt_error_deg"), SigmaOf(plain, "tilt_error_deg"));
}

// A 19-min drive with a correlated DGPS error (white 0.3/0.3/0.5 m plus Gauss-Markov 0.3/0.3/0.5
// m, tau 60 s) and an accelerometer bias instability of 150 micro-g, nothing declared: the white
// model fails, and the DGPS model and the wanders' sigmas (from the turn-on sigmas) are estimated
// in the same rounds, the wanders' extrapolated in sigma (WanderSquaremStep). Where the rounds
// stop (gnss_model_tolerance 3 %) against rounds to a 30 times tighter tolerance: the
// accelerometer wander's sigma within one of its own 1-sigma (measured 160.0 against 160.7 +- 9.1
// micro-g), the calibration within 0.05 sigma (measured 0.005 / 0.004 / 0.022) and its sigma
// within 8 %: measured 0.2 / 5.6 / 0.7 % (heading / pitch / tilt), the pitch's because the
// rounds stop by their tolerance per round, short of the limit, where the drive says little:
// the DGPS model's up sigma (EM converges linearly: 0.495 against 0.525 m) and the gyro wander's
// sigma, barely seen (0.0128 +- 0.0064 against 0.0052 deg/h). The rounds count is printed, not
// asserted (a speed, not a behaviour: 4 here, 7 to the tighter tolerance).
TEST(SmootherBiasWander, TheRoundsStopWhereTighterRoundsConverge) {
  sim::Scenario s = ShortPaperSim(120.0, 300.0);
  s.gnss.sigma_enu_m = Eigen::Vector3d(0.3, 0.3, 0.5);
  s.gnss.markov_sigma_enu_m = Eigen::Vector3d(0.3, 0.3, 0.5);
  s.gnss.markov_tau_s = 60.0;
  s.imu.accel_bias_instability_mps2 = 150.0 * kMicroGToMps2;
  s.imu.bias_correlation_s = 3600.0;
  const Dataset d = sim::Simulate(s, 3);
  const SmootherRun run = RunSmoother(d);
  SmootherOptions tight;
  tight.gnss_model_tolerance = 0.001;
  tight.gnss_model_max_rounds = 30;
  const SmootherRun limit = RunSmoother(d, tight);
  ASSERT_TRUE(run.summary.gnss_markov);
  for (const std::string& w : limit.result.warnings) EXPECT_EQ(w.find("had not settled"), std::string::npos) << w;
  for (const std::string& w : run.result.warnings) EXPECT_EQ(w.find("had not settled"), std::string::npos) << w;
  const NoiseModelValue* accel = FindNoise(run, "accel_bias_instability_ug");
  const NoiseModelValue* accel_limit = FindNoise(limit, "accel_bias_instability_ug");
  ASSERT_NE(accel, nullptr);
  ASSERT_NE(accel_limit, nullptr);
  EXPECT_EQ(accel->source.rfind("estimated", 0), 0u) << accel->source;
  std::printf("rounds %d (tolerance 3 %%), %d (0.1 %%); accel wander %.2f +- %.2f ug (limit %.2f)\n",
              run.summary.gnss_model_rounds, limit.summary.gnss_model_rounds, accel->value, accel->sigma,
              accel_limit->value);
  EXPECT_NEAR(accel->value, accel_limit->value, accel_limit->sigma);
  for (const char* name : {"heading_misalignment_deg", "pitch_misalignment_deg", "tilt_error_deg"}) {
    std::printf("%s: %.3g sigma from the limit, sigma ratio %.5f\n", name,
                (ValueOf(run, name) - ValueOf(limit, name)) / SigmaOf(limit, name), SigmaOf(run, name) / SigmaOf(limit, name));
    EXPECT_NEAR(ValueOf(run, name), ValueOf(limit, name), 0.05 * SigmaOf(limit, name)) << name;
    EXPECT_NEAR(SigmaOf(run, name), SigmaOf(limit, name), 0.08 * SigmaOf(limit, name)) << name;
  }
}

}  // namespace
}  // namespace ldvcal
