// The simulator's error processes beyond white noise: the Gauss-Markov generator against the
// exact process, the DGPS Gauss-Markov error and its declared total sigma, IMU bias instability
// and scale factors, the LDV's proportional noise and scale wander; that each leaves every
// other stream bit for bit as it was, and that perfect sensors switch them all off.

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "ldvcal/core/units.h"
#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/sim/gnss_simulation.h"
#include "ldvcal/sim/imu_errors.h"
#include "ldvcal/sim/ldv_simulation.h"
#include "ldvcal/sim/random.h"
#include "ldvcal/sim/road_trajectory.h"
#include "ldvcal/sim/scenario.h"
#include "ldvcal/sim/simulate.h"
#include "sim_test_support.h"

namespace ldvcal::sim {
namespace {

// Statistical checks allow this many standard errors of the estimator (fixed seeds: a failure
// is a real change, and 5 sigma keeps a correct model from ever failing by chance on a reseed).
constexpr double kSigmas = 5.0;
constexpr double kPpm = 1e-6;

// Sample autocorrelation at lag k (about the sample mean, normalised by the lag-0 sum).
double Autocorrelation(const std::vector<double>& x, std::size_t k) {
  double mean = 0.0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(x.size());
  double c0 = 0.0, ck = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) c0 += (x[i] - mean) * (x[i] - mean);
  for (std::size_t i = k; i < x.size(); ++i) ck += (x[i] - mean) * (x[i - k] - mean);
  return ck / c0;
}

// ShortScenario with every error process of the simulator switched on.
Scenario WithErrorProcesses(Scenario s) {
  s.imu.gyro_bias_instability_radps = 0.002 * kDphToRadps;
  s.imu.accel_bias_instability_mps2 = 10.0 * kMicroGToMps2;
  s.imu.bias_correlation_s = 3600.0;
  s.imu.gyro_scale_factor_sigma = 7.0 * kPpm;
  s.imu.accel_scale_factor_sigma = 45.0 * kPpm;
  s.ldv.velocity_noise_rel = 0.0005;
  s.ldv.scale_wander_sigma = 5.0 * kPpm;
  s.ldv.scale_wander_tau_s = 1200.0;
  s.gnss.markov_sigma_enu_m = Eigen::Vector3d(0.3, 0.3, 0.5);
  s.gnss.markov_tau_s = 60.0;
  return s;
}

void ExpectSameImu(const Dataset& a, const Dataset& b) {
  ASSERT_EQ(a.imu.size(), b.imu.size());
  for (std::size_t k = 0; k < a.imu.size(); ++k) {
    ASSERT_EQ(a.imu[k].time_s, b.imu[k].time_s);
    ASSERT_EQ(a.imu[k].dtheta_b_rad, b.imu[k].dtheta_b_rad) << k;
    ASSERT_EQ(a.imu[k].dvel_b_mps, b.imu[k].dvel_b_mps) << k;
  }
}
void ExpectSameLdv(const Dataset& a, const Dataset& b) {
  ASSERT_EQ(a.ldv.samples.size(), b.ldv.samples.size());
  for (std::size_t k = 0; k < a.ldv.samples.size(); ++k) {
    ASSERT_EQ(a.ldv.samples[k].time_s, b.ldv.samples[k].time_s);
    ASSERT_EQ(a.ldv.samples[k].f1_hz, b.ldv.samples[k].f1_hz) << k;
    ASSERT_EQ(a.ldv.samples[k].f2_hz, b.ldv.samples[k].f2_hz) << k;
  }
}
void ExpectSameGnss(const Dataset& a, const Dataset& b, bool same_sigma = true) {
  ASSERT_EQ(a.gnss.size(), b.gnss.size());
  for (std::size_t k = 0; k < a.gnss.size(); ++k) {
    ASSERT_EQ(a.gnss[k].time_s, b.gnss[k].time_s);
    ASSERT_EQ(a.gnss[k].lat_rad, b.gnss[k].lat_rad) << k;
    ASSERT_EQ(a.gnss[k].lon_rad, b.gnss[k].lon_rad) << k;
    ASSERT_EQ(a.gnss[k].height_m, b.gnss[k].height_m) << k;
    if (same_sigma) {
      ASSERT_EQ(a.gnss[k].sigma_enu_m, b.gnss[k].sigma_enu_m) << k;
    }
  }
}
// How many samples of the two data sets differ, per sensor.
std::size_t ImuDifferences(const Dataset& a, const Dataset& b) {
  std::size_t n = 0;
  for (std::size_t k = 0; k < a.imu.size(); ++k) {
    n += a.imu[k].dtheta_b_rad != b.imu[k].dtheta_b_rad || a.imu[k].dvel_b_mps != b.imu[k].dvel_b_mps;
  }
  return n;
}
std::size_t LdvDifferences(const Dataset& a, const Dataset& b) {
  std::size_t n = 0;
  for (std::size_t k = 0; k < a.ldv.samples.size(); ++k) {
    n += a.ldv.samples[k].f1_hz != b.ldv.samples[k].f1_hz || a.ldv.samples[k].f2_hz != b.ldv.samples[k].f2_hz;
  }
  return n;
}
std::size_t GnssDifferences(const Dataset& a, const Dataset& b) {
  std::size_t n = 0;
  for (std::size_t k = 0; k < a.gnss.size(); ++k) n += a.gnss[k].lat_rad != b.gnss[k].lat_rad;
  return n;
}

void ExpectSameTruth(const Dataset& a, const Dataset& b) {
  ASSERT_EQ(a.truth.size(), b.truth.size());
  for (std::size_t k = 0; k < a.truth.size(); ++k) {
    ASSERT_EQ(a.truth[k].lat_rad, b.truth[k].lat_rad);
    ASSERT_EQ(a.truth[k].v_n_mps, b.truth[k].v_n_mps);
    ASSERT_EQ(a.truth[k].yaw_rad, b.truth[k].yaw_rad);
  }
}

// ---------------------------------------------------------------- the Gauss-Markov generator

TEST(GaussMarkov, HasTheExactProcessVarianceAndAutocorrelation) {
  // A long series at dt / tau = 0.1 (phi = 0.905): stationary variance sigma^2 and
  // autocorrelation phi^k at lag k. Standard errors for an AR(1) series (Bartlett 1946):
  // var(s^2) = 2 sigma^4 (1 + phi^2) / ((1 - phi^2) N);
  // var(r_k) = [(1 + phi^2)(1 - phi^2k) / (1 - phi^2) - 2 k phi^2k] / N.
  const double sigma = 2.0, tau_s = 10.0, dt_s = 1.0;
  const double phi = std::exp(-dt_s / tau_s);
  const std::size_t n = 400000;
  RandomSource random(7, RandomStream::kGnssMarkov);
  GaussMarkov process(sigma, tau_s);
  std::vector<double> x(n);
  x[0] = process.Start(random);
  for (std::size_t i = 1; i < n; ++i) x[i] = process.Step(dt_s, random);
  EXPECT_EQ(process.value(), x.back());
  const double N = static_cast<double>(n);
  const double p2 = phi * phi;
  const testing::Moments m = testing::MomentsOf(x);
  const double variance_se = sigma * sigma * std::sqrt(2.0 * (1.0 + p2) / ((1.0 - p2) * N));
  EXPECT_NEAR(m.sd * m.sd, sigma * sigma, kSigmas * variance_se);
  EXPECT_NEAR(m.mean, 0.0, kSigmas * sigma * std::sqrt((1.0 + phi) / ((1.0 - phi) * N)));
  for (const std::size_t k : {1u, 2u, 5u, 10u, 30u}) {
    const double pk = std::pow(phi, static_cast<double>(k));
    const double kk = static_cast<double>(k);
    const double se = std::sqrt(((1.0 + p2) * (1.0 - pk * pk) / (1.0 - p2) - 2.0 * kk * pk * pk) / N);
    EXPECT_NEAR(Autocorrelation(x, k), pk, kSigmas * se) << "lag " << k;
  }
}

TEST(GaussMarkov, StartsStationaryAndStepsByTheExactRecursion) {
  // The first value and every later one have variance sigma^2: across many independent starts.
  const double sigma = 0.5, tau_s = 60.0;
  const std::size_t runs = 40000;
  RandomSource random(3, RandomStream::kGyroBiasWander);
  std::vector<double> first(runs), after(runs);
  for (std::size_t r = 0; r < runs; ++r) {
    GaussMarkov process(sigma, tau_s);
    first[r] = process.Start(random);
    after[r] = process.Step(30.0, random);
  }
  const double se = 1.0 / std::sqrt(2.0 * static_cast<double>(runs));  // of s / sigma
  EXPECT_NEAR(testing::MomentsOf(first).sd / sigma, 1.0, kSigmas * se);
  EXPECT_NEAR(testing::MomentsOf(after).sd / sigma, 1.0, kSigmas * se);
  // One step is phi x + sigma sqrt(1 - phi^2) w, with the same normals, whatever the step.
  RandomSource a(11, RandomStream::kLdvScaleWander), b(11, RandomStream::kLdvScaleWander);
  GaussMarkov process(sigma, tau_s);
  double expected = sigma * b.Normal();
  EXPECT_EQ(process.Start(a), expected);
  for (const double dt : {0.01, 0.01, 0.1, 5.0, 0.01}) {
    const double phi = std::exp(-dt / tau_s);
    expected = phi * expected + sigma * std::sqrt(1.0 - phi * phi) * b.Normal();
    EXPECT_NEAR(process.Step(dt, a), expected, 1e-12 * sigma);
  }
}

// ---------------------------------------------------------------- DGPS

TEST(GnssMarkov, SigmaColumnsAndDeclaredSigmaAreTheTotal) {
  Scenario s = testing::ShortScenario();
  s.gnss.sigma_enu_m = Eigen::Vector3d(0.3, 0.3, 0.5);
  EXPECT_EQ(s.gnss.TotalSigma_enu_m(), s.gnss.sigma_enu_m);  // no Gauss-Markov part: the white figure
  s.gnss.markov_sigma_enu_m = Eigen::Vector3d(0.3, 0.4, 0.5);
  s.gnss.markov_tau_s = 60.0;
  const Eigen::Vector3d total(std::hypot(0.3, 0.3), 0.5, std::hypot(0.5, 0.5));
  EXPECT_LT((s.gnss.TotalSigma_enu_m() - total).norm(), 1e-15);
  EXPECT_EQ(s.DeclaredSensors().gnss.sigma_enu_m, s.gnss.TotalSigma_enu_m());
  const Dataset data = Simulate(s, 5);
  ASSERT_FALSE(data.gnss.empty());
  for (const GnssSample& g : data.gnss) ASSERT_EQ(g.sigma_enu_m, s.gnss.TotalSigma_enu_m());
  EXPECT_EQ(data.config.gnss.sigma_enu_m, s.gnss.TotalSigma_enu_m());
  // The declared total stays with perfect sensors, as the other ratings do.
  const Dataset perfect = Simulate(WithPerfectSensors(s), 5);
  for (const GnssSample& g : perfect.gnss) ASSERT_EQ(g.sigma_enu_m, s.gnss.TotalSigma_enu_m());
}

TEST(GnssMarkov, ErrorIsTheGaussMarkovProcessAtTheFixEpochs) {
  // With the white noise off, the antenna's displacement from the clean position is exactly the
  // per-axis recursion on the kGnssMarkov stream (E, N, U per epoch), through an outage too.
  Scenario s = testing::ShortScenario();
  s.gnss.markov_sigma_enu_m = Eigen::Vector3d(0.3, 0.3, 0.5);
  s.gnss.markov_tau_s = 20.0;
  s.gnss.outages = {{40.0, 10.0}};
  const RoadTrajectory road(s.drive, s.misalignment.C_b_m());
  const std::uint64_t seed = 13;
  const std::vector<GnssSample> clean = SimulateGnss(road, s.gnss, Eigen::Vector3d::Zero(), seed, false, nullptr, false);
  const std::vector<GnssSample> markov = SimulateGnss(road, s.gnss, Eigen::Vector3d::Zero(), seed, false);
  ASSERT_EQ(clean.size(), markov.size());
  RandomSource random(seed, RandomStream::kGnssMarkov);
  std::vector<GaussMarkov> expected(3, GaussMarkov(0.0, 1.0));
  for (int i = 0; i < 3; ++i) expected[static_cast<std::size_t>(i)] = GaussMarkov(s.gnss.markov_sigma_enu_m[i], 20.0);
  for (std::size_t k = 0; k < clean.size(); ++k) {
    Eigen::Vector3d e;
    for (int i = 0; i < 3; ++i) {
      GaussMarkov& p = expected[static_cast<std::size_t>(i)];
      e[i] = k == 0 ? p.Start(random) : p.Step(clean[k].time_s - clean[k - 1].time_s, random);
    }
    const geodesy::LocalEnu at_clean({clean[k].lat_rad, clean[k].lon_rad, clean[k].height_m});
    const Eigen::Vector3d d = at_clean.Forward({markov[k].lat_rad, markov[k].lon_rad, markov[k].height_m});
    ASSERT_LT((d - e).norm(), 1e-6) << k;
  }
  // The outage removes epochs but does not shift the process of the others.
  const std::vector<GnssSample> cut = SimulateGnss(road, s.gnss, Eigen::Vector3d::Zero(), seed, true);
  ASSERT_LT(cut.size(), markov.size());
  std::size_t j = 0;
  for (const GnssSample& g : cut) {
    while (markov[j].time_s < g.time_s) ++j;
    ASSERT_EQ(g.lat_rad, markov[j].lat_rad);
    ASSERT_EQ(g.height_m, markov[j].height_m);
  }
}

// ---------------------------------------------------------------- IMU

TEST(ImuScaleFactor, IsAppliedExactlyToTheTrueIncrements) {
  // A drive with no IMU error but a scale factor: measured / true increment = 1 + s per axis.
  Scenario s = testing::ShortScenario();
  s.imu.gyro_bias_radps = Eigen::Vector3d::Zero();
  s.imu.accel_bias_mps2 = Eigen::Vector3d::Zero();
  s.imu.gyro_arw_radpsqrts = 0.0;
  s.imu.accel_vrw_mpspsqrts = 0.0;
  const Dataset ideal = Simulate(s, 2);
  const Eigen::Vector3d gyro_sf(300 * kPpm, -150 * kPpm, 80 * kPpm);
  const Eigen::Vector3d accel_sf(-500 * kPpm, 250 * kPpm, 1000 * kPpm);
  s.imu.gyro_scale_factor = gyro_sf;
  s.imu.accel_scale_factor = accel_sf;
  const Dataset scaled = Simulate(s, 2);
  ASSERT_EQ(ideal.imu.size(), scaled.imu.size());
  std::size_t checked = 0;
  // Both increments are stored in single precision, each rounded once (measurements.h): their
  // ratio is (1 + s) to within two roundings, 2^-23 (still 0.04 % of these scale factors).
  const double ratio_tolerance = 2.0 * kSampleRelativeRounding * (1.0 + 1e-3);
  for (std::size_t k = 0; k < ideal.imu.size(); ++k) {
    for (int i = 0; i < 3; ++i) {
      const double w = static_cast<double>(ideal.imu[k].dtheta_b_rad[i]);
      const double f = static_cast<double>(ideal.imu[k].dvel_b_mps[i]);
      if (std::abs(w) > 1e-9) {
        ASSERT_NEAR(static_cast<double>(scaled.imu[k].dtheta_b_rad[i]) / w, 1.0 + gyro_sf[i], ratio_tolerance) << k;
        ++checked;
      }
      if (std::abs(f) > 1e-9) {
        ASSERT_NEAR(static_cast<double>(scaled.imu[k].dvel_b_mps[i]) / f, 1.0 + accel_sf[i], ratio_tolerance) << k;
      }
    }
  }
  EXPECT_GT(checked, ideal.imu.size());  // the turns and the Earth rate give every gyro axis a signal
  // truth.yaml gets the true values in ppm.
  EXPECT_NEAR(scaled.truth_values.at("gyro_scale_factor_x_ppm"), 300.0, 1e-9);
  EXPECT_NEAR(scaled.truth_values.at("accel_scale_factor_z_ppm"), 1000.0, 1e-9);
  EXPECT_EQ(ideal.truth_values.count("gyro_scale_factor_x_ppm"), 0u);
}

TEST(ImuScaleFactor, IsDrawnPerAxisWithItsSigmaOrFixed) {
  ImuScenario imu;
  imu.gyro_scale_factor_sigma = 7.0 * kPpm;
  imu.accel_scale_factor_sigma = 45.0 * kPpm;
  std::vector<double> gyro, accel;
  const int seeds = 3000;
  for (int seed = 0; seed < seeds; ++seed) {
    const ImuErrors e = DrawImuErrors(imu, static_cast<std::uint64_t>(seed));
    for (int i = 0; i < 3; ++i) {
      gyro.push_back(e.gyro_scale_factor[i]);
      accel.push_back(e.accel_scale_factor[i]);
    }
  }
  const double se = 1.0 / std::sqrt(2.0 * static_cast<double>(gyro.size()));
  EXPECT_NEAR(testing::MomentsOf(gyro).sd / imu.gyro_scale_factor_sigma, 1.0, kSigmas * se);
  EXPECT_NEAR(testing::MomentsOf(accel).sd / imu.accel_scale_factor_sigma, 1.0, kSigmas * se);
  // Drawn on their own stream: the turn-on biases are those of an IMU without scale factors.
  const ImuErrors with = DrawImuErrors(imu, 42), without = DrawImuErrors(ImuScenario(), 42);
  EXPECT_EQ(with.gyro_bias_radps, without.gyro_bias_radps);
  EXPECT_EQ(with.accel_bias_mps2, without.accel_bias_mps2);
  // Given values are used as they are, and fixing the gyro's leaves the accelerometer's draw.
  ImuScenario fixed = imu;
  fixed.gyro_scale_factor = Eigen::Vector3d(1e-6, 2e-6, 3e-6);
  const ImuErrors f = DrawImuErrors(fixed, 42);
  EXPECT_EQ(f.gyro_scale_factor, *fixed.gyro_scale_factor);
  EXPECT_EQ(f.accel_scale_factor, with.accel_scale_factor);
}

TEST(BiasInstability, IsAGaussMarkovWanderOnTopOfTheTurnOnBias) {
  // Zero true increments at 100 Hz: each measured increment / dt is turn-on bias + wander, the
  // wander being the exact recursion on its own stream (x, y, z per sample).
  const std::size_t n = 20000;
  const double dt = 0.01;
  std::vector<ImuSampleDouble> samples(n);
  for (std::size_t k = 0; k < n; ++k) samples[k].time_s = dt * static_cast<double>(k + 1);
  ImuErrors e;
  e.gyro_bias_radps = Eigen::Vector3d(1e-7, -2e-7, 3e-7);
  e.accel_bias_mps2 = Eigen::Vector3d(4e-4, 0.0, -4e-4);
  e.gyro_bias_instability_radps = 0.002 * kDphToRadps;
  e.accel_bias_instability_mps2 = 10.0 * kMicroGToMps2;
  e.bias_correlation_s = 50.0;
  const std::uint64_t seed = 8;
  AddImuErrors(e, dt, seed, &samples);
  RandomSource gyro_random(seed, RandomStream::kGyroBiasWander), accel_random(seed, RandomStream::kAccelBiasWander);
  std::vector<GaussMarkov> gyro(3, GaussMarkov(e.gyro_bias_instability_radps, 50.0));
  std::vector<GaussMarkov> accel(3, GaussMarkov(e.accel_bias_instability_mps2, 50.0));
  double previous_time = samples.front().time_s - dt;
  for (std::size_t k = 0; k < n; ++k) {
    const double interval = samples[k].time_s - previous_time;  // as AddImuErrors takes it
    previous_time = samples[k].time_s;
    for (std::size_t i = 0; i < 3; ++i) {
      const double wg = k == 0 ? gyro[i].Start(gyro_random) : gyro[i].Step(interval, gyro_random);
      const double wa = k == 0 ? accel[i].Start(accel_random) : accel[i].Step(interval, accel_random);
      const Eigen::Index a = static_cast<Eigen::Index>(i);
      ASSERT_NEAR(samples[k].dtheta_b_rad[a] / interval, e.gyro_bias_radps[a] + wg, 1e-14 * e.gyro_bias_radps.norm());
      ASSERT_NEAR(samples[k].dvel_b_mps[a] / interval, e.accel_bias_mps2[a] + wa, 1e-14 * e.accel_bias_mps2.norm());
    }
  }
  // The wander really wanders: over 200 s = 4 tau it moves by about sigma.
  const double moved = samples.back().dtheta_b_rad[0] / dt - samples.front().dtheta_b_rad[0] / dt;
  EXPECT_GT(std::abs(moved), 1e-3 * e.gyro_bias_instability_radps);
}

// ---------------------------------------------------------------- LDV

TEST(LdvRelativeNoise, VarianceGrowsWithTheFrequency) {
  // Per beam, variance sigma_f^2 + (rel f)^2 at a constant true frequency f: with the white
  // noise (sigma_f = 3.6e4 Hz for 0.02 m/s) and without it (then the sd is rel f exactly).
  const std::size_t n = 40000;
  const double rel = 0.005;
  for (const double white_mps : {0.02, 0.0}) {
    LdvScenario ldv;
    ldv.velocity_noise_mps = white_mps;
    ldv.velocity_noise_rel = rel;
    const double sigma_f = FrequencyNoise_hz(ldv.velocity_noise_mps, ldv.wavelength_m, ldv.design_tilt_rad);
    std::vector<double> sd1;
    for (const double f : {1.0e6, 4.0e6, 2.0e7}) {
      SCOPED_TRACE(::testing::Message() << "white " << white_mps << " m/s, f " << f << " Hz");
      LdvSimulator simulator(ldv, 17);
      std::vector<double> f1, f2;
      for (std::size_t k = 0; k < n; ++k) {
        const LdvSample s = simulator.FromIdeal(0.01 * static_cast<double>(k + 1), Eigen::Vector2d(f, 0.5 * f));
        f1.push_back(s.f1_hz);
        f2.push_back(s.f2_hz);
      }
      const double se = 1.0 / std::sqrt(2.0 * static_cast<double>(n));  // relative, of a sample sd
      sd1.push_back(testing::MomentsOf(f1).sd);
      EXPECT_NEAR(sd1.back() / std::hypot(sigma_f, rel * f), 1.0, kSigmas * se);
      EXPECT_NEAR(testing::MomentsOf(f2).sd / std::hypot(sigma_f, rel * 0.5 * f), 1.0, kSigmas * se);
    }
    EXPECT_GT(sd1[2], 2.0 * sd1[0]);  // it grows with f, with the white noise too
    // Without the white noise, proportional: the same normals at every f.
    if (white_mps == 0.0) {
      EXPECT_NEAR(sd1[1] / sd1[0], 4.0, 1e-9);
    }
  }
}

TEST(LdvScaleWander, ScalesBothBeamsByTheSameGaussMarkovFactor) {
  LdvScenario ldv;
  ldv.velocity_noise_mps = 0.0;
  ldv.scale_wander_sigma = 100.0 * kPpm;
  ldv.scale_wander_tau_s = 10.0;
  LdvSimulator simulator(ldv, 23);
  RandomSource random(23, RandomStream::kLdvScaleWander);
  GaussMarkov expected(ldv.scale_wander_sigma, ldv.scale_wander_tau_s);
  const Eigen::Vector2d f(3.0e6, 2.5e6);
  double moved = 0.0, previous = 0.0;
  for (std::size_t k = 0; k < 5000; ++k) {
    const double s = k == 0 ? expected.Start(random) : expected.Step(0.01, random);
    const LdvSample out = simulator.FromIdeal(0.01 * static_cast<double>(k + 1), f);
    // The frequencies are stored as float, rounded once: 2^-24 of the value (measurements.h).
    ASSERT_NEAR(static_cast<double>(out.f1_hz) / f[0] - 1.0, s, kSampleRelativeRounding * (1.0 + 1e-3));
    ASSERT_NEAR(static_cast<double>(out.f2_hz) / f[1] - 1.0, s, kSampleRelativeRounding * (1.0 + 1e-3));
    if (k > 0) moved = std::max(moved, std::abs(s - previous));
    previous = s;
  }
  EXPECT_GT(moved, 0.0);
}

// ---------------------------------------------------------------- streams and switches

TEST(ErrorProcesses, LeaveEveryExistingStreamBitIdentical) {
  // Each process on its own stream: adding it changes only its own sensor's output.
  Scenario base = testing::WithJolts(testing::ShortScenario());
  base.gnss.outliers.fraction = 0.05;
  base.ldv.dropouts = {0.05, 0.05, LdvDropoutMode::kZero};
  const std::uint64_t seed = 31;
  const Dataset reference = Simulate(base, seed);
  const Scenario all = WithErrorProcesses(base);

  Scenario imu_only = base;
  imu_only.imu = all.imu;
  const Dataset imu_data = Simulate(imu_only, seed);
  ExpectSameGnss(reference, imu_data);
  ExpectSameLdv(reference, imu_data);
  ExpectSameTruth(reference, imu_data);
  EXPECT_EQ(ImuDifferences(reference, imu_data), reference.imu.size());

  Scenario gnss_only = base;
  gnss_only.gnss = all.gnss;
  const Dataset gnss_data = Simulate(gnss_only, seed);
  ExpectSameImu(reference, gnss_data);
  ExpectSameLdv(reference, gnss_data);
  EXPECT_GT(GnssDifferences(reference, gnss_data), reference.gnss.size() / 2);
  EXPECT_EQ(gnss_data.gnss.size(), reference.gnss.size());

  Scenario ldv_only = base;
  ldv_only.ldv = all.ldv;
  const Dataset ldv_data = Simulate(ldv_only, seed);
  ExpectSameImu(reference, ldv_data);
  ExpectSameGnss(reference, ldv_data);
  EXPECT_GT(LdvDifferences(reference, ldv_data), reference.ldv.samples.size() / 2);

  // Each process alone gives the same values for its sensor as all of them together.
  const Dataset all_data = Simulate(all, seed);
  ExpectSameImu(imu_data, all_data);
  ExpectSameGnss(gnss_data, all_data);
  ExpectSameLdv(ldv_data, all_data);
  // And declaring the processes changes no data.
  Scenario declared = all;
  declared.declare_error_processes = true;
  const Dataset declared_data = Simulate(declared, seed);
  ExpectSameImu(all_data, declared_data);
  ExpectSameGnss(all_data, declared_data);
  ExpectSameLdv(all_data, declared_data);
}

TEST(ErrorProcesses, PerfectSensorsSwitchThemAllOff) {
  const Scenario plain = WithPerfectSensors(testing::WithJolts(testing::ShortScenario()));
  const Scenario processes = WithPerfectSensors(WithErrorProcesses(testing::WithJolts(testing::ShortScenario())));
  const Dataset a = Simulate(plain, 4), b = Simulate(processes, 4);
  ExpectSameImu(a, b);
  ExpectSameLdv(a, b);
  ExpectSameGnss(a, b, /*same_sigma=*/false);  // the declared total differs, the positions do not
  for (const auto& [name, value] : b.truth_values) {
    EXPECT_EQ(a.truth_values.count(name), 1u) << name << " = " << value << " put in with perfect sensors";
  }
}

TEST(ErrorProcesses, TruthYamlHasTheValuesPutIn) {
  Scenario s = WithErrorProcesses(testing::ShortScenario());
  s.imu.gyro_scale_factor = Eigen::Vector3d(5 * kPpm, -6 * kPpm, 7 * kPpm);
  const Dataset data = Simulate(s, 6);
  const auto& t = data.truth_values;
  EXPECT_NEAR(t.at("gyro_scale_factor_y_ppm"), -6.0, 1e-9);
  const ImuErrors drawn = DrawImuErrors(s.imu, 6);
  EXPECT_NEAR(t.at("accel_scale_factor_x_ppm"), drawn.accel_scale_factor.x() / kPpm, 1e-9);
  EXPECT_NEAR(t.at("gyro_bias_instability_dph"), 0.002, 1e-12);
  EXPECT_NEAR(t.at("accel_bias_instability_ug"), 10.0, 1e-9);
  EXPECT_EQ(t.at("bias_correlation_s"), 3600.0);
  EXPECT_EQ(t.at("gnss_markov_sigma_e_m"), 0.3);
  EXPECT_EQ(t.at("gnss_markov_sigma_n_m"), 0.3);
  EXPECT_EQ(t.at("gnss_markov_sigma_u_m"), 0.5);
  EXPECT_EQ(t.at("gnss_markov_tau_s"), 60.0);
  EXPECT_EQ(t.at("ldv_velocity_noise_rel"), 0.0005);
  EXPECT_NEAR(t.at("ldv_scale_wander_ppm"), 5.0, 1e-9);
  EXPECT_EQ(t.at("ldv_scale_wander_tau_s"), 1200.0);
  // Only the non-zero ones: none of them without the processes.
  const Dataset plain = Simulate(testing::ShortScenario(), 6);
  for (const char* name : {"gyro_scale_factor_x_ppm", "gyro_bias_instability_dph", "bias_correlation_s",
                           "gnss_markov_sigma_e_m", "gnss_markov_tau_s", "ldv_velocity_noise_rel",
                           "ldv_scale_wander_ppm", "ldv_scale_wander_tau_s"}) {
    EXPECT_EQ(plain.truth_values.count(name), 0u) << name;
  }
}

TEST(ErrorProcesses, AreDeclaredInDatasetYamlOnlyWhenAsked) {
  const SensorConfig hidden = RealisticScenario().DeclaredSensors();
  EXPECT_FALSE(hidden.imu.gyro_bias_instability_radps.has_value());
  EXPECT_FALSE(hidden.imu.accel_bias_instability_mps2.has_value());
  EXPECT_FALSE(hidden.imu.bias_correlation_s.has_value());
  EXPECT_FALSE(hidden.imu.gyro_scale_factor.has_value());
  EXPECT_FALSE(hidden.imu.accel_scale_factor.has_value());
  EXPECT_FALSE(hidden.ldv.velocity_noise_rel.has_value());
  EXPECT_FALSE(hidden.gnss.markov_sigma_enu_m.has_value());
  EXPECT_FALSE(hidden.gnss.markov_tau_s.has_value());
  // The total DGPS sigma is declared either way.
  EXPECT_LT((hidden.gnss.sigma_enu_m - Eigen::Vector3d(std::sqrt(0.18), std::sqrt(0.18), std::sqrt(0.5))).norm(),
            1e-15);

  const SensorConfig told = RealisticDeclaredScenario().DeclaredSensors();
  EXPECT_DOUBLE_EQ(*told.imu.gyro_bias_instability_radps, 0.002 * kDphToRadps);
  EXPECT_DOUBLE_EQ(*told.imu.accel_bias_instability_mps2, 10.0 * kMicroGToMps2);
  EXPECT_EQ(*told.imu.bias_correlation_s, 3600.0);
  EXPECT_DOUBLE_EQ(*told.imu.gyro_scale_factor, 7e-6);
  EXPECT_DOUBLE_EQ(*told.imu.accel_scale_factor, 45e-6);
  EXPECT_EQ(*told.ldv.velocity_noise_rel, 0.0005);
  EXPECT_EQ(*told.gnss.markov_sigma_enu_m, Eigen::Vector3d(0.3, 0.3, 0.5));
  EXPECT_EQ(*told.gnss.markov_tau_s, 60.0);
  EXPECT_EQ(told.gnss.sigma_enu_m, hidden.gnss.sigma_enu_m);
}

TEST(ErrorProcesses, RealisticIsPaperSimWithTheProcesses) {
  Scenario r = RealisticScenario();
  EXPECT_EQ(r.name, "realistic");
  EXPECT_FALSE(r.declare_error_processes);
  EXPECT_TRUE(RealisticDeclaredScenario().declare_error_processes);
  // Take the processes away and the white DGPS figure back: paper-sim.
  Scenario p = PaperSimScenario();
  r.name = p.name;
  r.description = p.description;
  r.gnss.sigma_enu_m = p.gnss.sigma_enu_m;
  r.gnss.markov_sigma_enu_m.setZero();
  r.gnss.markov_tau_s = 0.0;
  r.imu.gyro_bias_instability_radps = r.imu.accel_bias_instability_mps2 = r.imu.bias_correlation_s = 0.0;
  r.imu.gyro_scale_factor_sigma = r.imu.accel_scale_factor_sigma = 0.0;
  r.ldv.velocity_noise_rel = 0.0;
  EXPECT_EQ(ScenarioToYaml(r), ScenarioToYaml(p));
}

TEST(ErrorProcesses, InvalidSettingsAreRejected) {
  std::string why;
  Scenario s = testing::ShortScenario();
  s.gnss.markov_sigma_enu_m = Eigen::Vector3d(0.3, 0.3, 0.5);
  EXPECT_FALSE(s.IsValid(&why));
  EXPECT_EQ(why, "gnss.markov_tau_s must be positive where a Gauss-Markov error is");
  s.gnss.markov_tau_s = 60.0;
  EXPECT_TRUE(s.IsValid(&why)) << why;
  s.imu.gyro_bias_instability_radps = 1e-8;
  EXPECT_FALSE(s.IsValid(&why));
  EXPECT_EQ(why, "imu.bias_correlation_s must be positive where a bias instability is");
  s.imu.bias_correlation_s = 100.0;
  s.imu.accel_scale_factor = Eigen::Vector3d(0.0, 0.2, 0.0);
  EXPECT_FALSE(s.IsValid(&why));
  s.imu.accel_scale_factor.reset();
  s.ldv.scale_wander_sigma = 1e-6;
  EXPECT_FALSE(s.IsValid(&why));
  s.ldv.scale_wander_tau_s = 10.0;
  s.ldv.velocity_noise_rel = -0.1;
  EXPECT_FALSE(s.IsValid(&why));
  s.ldv.velocity_noise_rel = 0.001;
  EXPECT_TRUE(s.IsValid(&why)) << why;
}

}  // namespace
}  // namespace ldvcal::sim
