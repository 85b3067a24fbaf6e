// The simulator's faults (issue #8): DGPS outliers and outages, LDV dropouts. Each fault draws
// from its own random stream, so the same seed gives the same clean noise with and without
// faults (the clean-vs-faulty comparisons of benchmarks/robustness depend on it); the fractions,
// magnitudes, directions and burst lengths are checked statistically with fixed seeds against
// bounds of four standard errors; and the shipped stress scenarios are paper-sim with exactly
// one thing changed.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <set>
#include <string>
#include <vector>

#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/sim/gnss_simulation.h"
#include "ldvcal/sim/ldv_simulation.h"
#include "ldvcal/sim/road_trajectory.h"
#include "ldvcal/sim/scenario.h"
#include "ldvcal/sim/simulate.h"
#include "sim_test_support.h"

namespace ldvcal::sim {
namespace {

// Bounds of this many standard errors: a correct simulator fails one with probability < 1e-4.
constexpr double kStandardErrors = 4.0;

Scenario WithAllFaults(Scenario s) {
  s.gnss.outliers = {0.05, 5.0, 50.0};
  s.gnss.outages = {{40.0, 12.5}, {90.0, 3.0}};
  s.ldv.dropouts.fraction = 0.1;
  s.ldv.dropouts.mean_burst_s = 0.1;
  s.ldv.dropouts.mode = LdvDropoutMode::kZero;
  return s;
}

// ENU displacement of b from a, m (GeographicLib local frame at a).
Eigen::Vector3d EnuFrom(const GnssSample& a, const GnssSample& b) {
  const geodesy::LocalEnu local({a.lat_rad, a.lon_rad, a.height_m});
  return local.Forward({b.lat_rad, b.lon_rad, b.height_m});
}

TEST(Faults, SameSeedGivesTheSameCleanNoiseWithAndWithoutFaults) {
  const Scenario clean = testing::ShortScenario();
  const Scenario faulty = WithAllFaults(clean);
  SimulationReport report;
  const Dataset a = Simulate(clean, 31);
  const Dataset b = Simulate(faulty, 31, {}, &report);

  // IMU and truth: untouched, bit for bit.
  ASSERT_EQ(a.imu.size(), b.imu.size());
  for (std::size_t k = 0; k < a.imu.size(); ++k) {
    ASSERT_EQ(a.imu[k].dtheta_b_rad, b.imu[k].dtheta_b_rad);
    ASSERT_EQ(a.imu[k].dvel_b_mps, b.imu[k].dvel_b_mps);
  }
  // LDV (mode zero): each row is the clean row, or exactly (0, 0) where the pattern lost it.
  const std::vector<bool> lost =
      LdvDropoutPattern(faulty.ldv.dropouts, faulty.imu.rate_hz, a.ldv.samples.size(), 31);
  ASSERT_EQ(a.ldv.samples.size(), b.ldv.samples.size());
  std::size_t zeroed = 0;
  for (std::size_t k = 0; k < a.ldv.samples.size(); ++k) {
    ASSERT_EQ(a.ldv.samples[k].time_s, b.ldv.samples[k].time_s);
    if (lost[k]) {
      ++zeroed;
      ASSERT_EQ(b.ldv.samples[k].f1_hz, 0.0);
      ASSERT_EQ(b.ldv.samples[k].f2_hz, 0.0);
    } else {
      ASSERT_EQ(a.ldv.samples[k].f1_hz, b.ldv.samples[k].f1_hz) << k;
      ASSERT_EQ(a.ldv.samples[k].f2_hz, b.ldv.samples[k].f2_hz) << k;
    }
  }
  EXPECT_EQ(report.ldv_dropped_samples, zeroed);
  EXPECT_GT(zeroed, 0u);

  // DGPS: outage epochs gone; every other epoch is the clean one, bit for bit, unless it is an
  // outlier, which is the clean epoch displaced by 5-50 m.
  const std::set<std::size_t> outliers(report.gnss_outlier_indices.begin(), report.gnss_outlier_indices.end());
  EXPECT_FALSE(outliers.empty());
  std::size_t j = 0, outage_epochs = 0;
  for (const GnssSample& g : a.gnss) {
    if (InGnssOutage(faulty.gnss.outages, g.time_s)) {
      ++outage_epochs;
      continue;
    }
    ASSERT_LT(j, b.gnss.size());
    const GnssSample& f = b.gnss[j];
    ASSERT_EQ(f.time_s, g.time_s);
    if (outliers.count(j)) {
      const double d = EnuFrom(g, f).norm();
      EXPECT_GE(d, 5.0 - 1e-6);
      EXPECT_LE(d, 50.0 + 1e-6);
    } else {
      ASSERT_EQ(f.lat_rad, g.lat_rad) << j;
      ASSERT_EQ(f.lon_rad, g.lon_rad) << j;
      ASSERT_EQ(f.height_m, g.height_m) << j;
    }
    ++j;
  }
  EXPECT_EQ(j, b.gnss.size());
  // 12.5 s and 3 s at 10 Hz: epochs 40.1 ... 52.4 (and 40.0) and 90.0 ... 92.9.
  EXPECT_EQ(outage_epochs, 125u + 30u);
  EXPECT_EQ(report.gnss_outage_epochs, outage_epochs);
  EXPECT_EQ(b.truth_values.at("gnss_outage_epochs"), static_cast<double>(outage_epochs));
  EXPECT_EQ(b.truth_values.at("gnss_outlier_epochs"), static_cast<double>(outliers.size()));
  EXPECT_EQ(b.truth_values.at("ldv_dropped_samples"), static_cast<double>(zeroed));
  EXPECT_EQ(a.truth_values.count("gnss_outlier_epochs"), 0u);  // no fault, no key
}

TEST(Faults, PerfectSensorsPutInNoFault) {
  Scenario s = WithAllFaults(testing::ShortScenario());
  s.perfect_sensors = true;
  SimulationReport report;
  const Dataset perfect = Simulate(s, 3, {}, &report);
  const Dataset reference = Simulate(WithPerfectSensors(testing::ShortScenario()), 3);
  EXPECT_TRUE(report.gnss_outlier_indices.empty());
  EXPECT_EQ(report.gnss_outage_epochs, 0u);
  EXPECT_EQ(report.ldv_dropped_samples, 0u);
  EXPECT_EQ(perfect.gnss.size(), reference.gnss.size());
  EXPECT_EQ(perfect.ldv.samples.size(), reference.ldv.samples.size());
  const Scenario cleared = WithPerfectSensors(WithAllFaults(testing::ShortScenario()));
  EXPECT_EQ(cleared.gnss.outliers.fraction, 0.0);
  EXPECT_TRUE(cleared.gnss.outages.empty());
  EXPECT_EQ(cleared.ldv.dropouts.fraction, 0.0);
}

TEST(Faults, OutlierShareMagnitudeAndDirectionHaveTheirDistributions) {
  // 2000 s standing still at 10 Hz: 20 000 epochs, noise off so that the displacement is exact.
  Scenario s;
  s.drive.segments = {testing::StopFor(2000.0)};
  const RoadTrajectory trajectory(s.drive, s.misalignment.C_b_m());
  GnssScenario gnss = s.gnss;
  gnss.outliers = {0.1, 5.0, 50.0};
  std::vector<std::size_t> indices;
  const std::vector<GnssSample> faulty = SimulateGnss(trajectory, gnss, Eigen::Vector3d::Zero(), 11, true, &indices);
  const std::vector<GnssSample> clean = SimulateGnss(trajectory, gnss, Eigen::Vector3d::Zero(), 11, false);
  ASSERT_EQ(faulty.size(), 20000u);
  const double n = static_cast<double>(faulty.size()), p = gnss.outliers.fraction;
  // Binomial count.
  EXPECT_NEAR(static_cast<double>(indices.size()), n * p, kStandardErrors * std::sqrt(n * p * (1 - p)));
  std::vector<double> magnitude, z, z2;
  Eigen::Vector3d mean_direction = Eigen::Vector3d::Zero();
  std::set<std::size_t> is_outlier(indices.begin(), indices.end());
  for (std::size_t i = 0; i < faulty.size(); ++i) {
    const Eigen::Vector3d d = EnuFrom(clean[i], faulty[i]);
    if (!is_outlier.count(i)) {
      ASSERT_EQ(d.norm(), 0.0) << i;
      continue;
    }
    magnitude.push_back(d.norm());
    mean_direction += d.normalized();
    z.push_back(d.normalized().z());
    z2.push_back(d.normalized().z() * d.normalized().z());
  }
  const double m = static_cast<double>(magnitude.size());
  mean_direction /= m;
  EXPECT_GE(*std::min_element(magnitude.begin(), magnitude.end()), 5.0 - 1e-6);
  EXPECT_LE(*std::max_element(magnitude.begin(), magnitude.end()), 50.0 + 1e-6);
  // Uniform on [5, 50]: mean 27.5, sd 45 / sqrt(12).
  EXPECT_NEAR(testing::MomentsOf(magnitude).mean, 27.5, kStandardErrors * 45.0 / std::sqrt(12.0 * m));
  // Uniform on the sphere: each component of the unit vector has mean 0 and variance 1/3;
  // z^2 has mean 1/3 and variance 1/5 - 1/9 = 4/45.
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(mean_direction[i], 0.0, kStandardErrors * std::sqrt(1.0 / (3.0 * m)));
  EXPECT_NEAR(testing::MomentsOf(z2).mean, 1.0 / 3.0, kStandardErrors * std::sqrt(4.0 / 45.0 / m));
  // Fraction 0 and 1: none, all.
  gnss.outliers.fraction = 0.0;
  SimulateGnss(trajectory, gnss, Eigen::Vector3d::Zero(), 11, true, &indices);
  EXPECT_TRUE(indices.empty());
  gnss.outliers.fraction = 1.0;
  SimulateGnss(trajectory, gnss, Eigen::Vector3d::Zero(), 11, true, &indices);
  EXPECT_EQ(indices.size(), faulty.size());
}

TEST(Faults, OutageWindowsHaveNoEpochsAndOnlyThem) {
  Scenario s;
  s.drive.segments = {testing::StopFor(600.0)};
  const RoadTrajectory trajectory(s.drive, s.misalignment.C_b_m());
  GnssScenario gnss = s.gnss;
  gnss.outages = {{100.0, 300.0}, {450.05, 0.1}};
  const std::vector<GnssSample> all = SimulateGnss(trajectory, gnss, gnss.sigma_enu_m, 5, false);
  const std::vector<GnssSample> cut = SimulateGnss(trajectory, gnss, gnss.sigma_enu_m, 5, true);
  // 300 s at 10 Hz: 3000 epochs (100.0 in, 400.0 out); (450.05, 450.15): only 450.1.
  EXPECT_EQ(all.size() - cut.size(), 3000u + 1u);
  for (const GnssSample& g : cut) {
    EXPECT_FALSE(g.time_s >= 100.0 && g.time_s < 400.0) << g.time_s;
    EXPECT_NE(g.time_s, all[4500].time_s);  // 450.1 s
  }
  EXPECT_TRUE(std::any_of(cut.begin(), cut.end(), [](const GnssSample& g) { return std::abs(g.time_s - 400.0) < 1e-9; }));
}

// Lengths of the runs of `true` in a pattern.
std::vector<double> BurstLengths(const std::vector<bool>& lost) {
  std::vector<double> lengths;
  std::size_t run = 0;
  for (const bool l : lost) {
    if (l) {
      ++run;
    } else if (run > 0) {
      lengths.push_back(static_cast<double>(run));
      run = 0;
    }
  }
  return lengths;
}

TEST(Faults, IndependentLdvDropoutsHaveTheirShare) {
  LdvDropouts d;
  d.fraction = 0.1;
  const std::size_t n = 1000000;
  const std::vector<bool> lost = LdvDropoutPattern(d, 100.0, n, 17);
  const double share = static_cast<double>(std::count(lost.begin(), lost.end(), true)) / static_cast<double>(n);
  EXPECT_NEAR(share, 0.1, kStandardErrors * std::sqrt(0.1 * 0.9 / static_cast<double>(n)));
  // Independent: runs are geometric with mean 1 / (1 - p).
  EXPECT_NEAR(testing::MomentsOf(BurstLengths(lost)).mean, 1.0 / 0.9, 0.01);
  d.fraction = 0.0;
  const std::vector<bool> none = LdvDropoutPattern(d, 100.0, n, 17);
  EXPECT_EQ(std::count(none.begin(), none.end(), true), 0);
}

TEST(Faults, BurstLdvDropoutsHaveTheirShareAndMeanLength) {
  LdvDropouts d;
  d.fraction = 0.1;
  d.mean_burst_s = 0.2;  // 20 samples at 100 Hz
  const std::size_t n = 1000000;
  const std::vector<bool> lost = LdvDropoutPattern(d, 100.0, n, 23);
  const double share = static_cast<double>(std::count(lost.begin(), lost.end(), true)) / static_cast<double>(n);
  // A two-state chain's mean has variance p (1 - p) / n * (1 + lambda) / (1 - lambda), with
  // lambda = 1 - q - r its second eigenvalue (Gilbert 1960): bursts make it ~35 times larger.
  const double q = 1.0 / 20.0, r = q * 0.1 / 0.9, lambda = 1.0 - q - r;
  const double se = std::sqrt(0.1 * 0.9 / static_cast<double>(n) * (1 + lambda) / (1 - lambda));
  EXPECT_NEAR(share, 0.1, kStandardErrors * se);
  const std::vector<double> bursts = BurstLengths(lost);
  // Geometric burst lengths with mean 20 have sd sqrt(20 * 19).
  EXPECT_NEAR(testing::MomentsOf(bursts).mean, 20.0,
              kStandardErrors * std::sqrt(20.0 * 19.0 / static_cast<double>(bursts.size())));
}

TEST(Faults, MissingLdvSamplesAreReallyAbsent) {
  Scenario s = testing::ShortScenario();
  const Dataset clean = Simulate(s, 8);
  s.ldv.dropouts = {0.1, 0.05, LdvDropoutMode::kMissing};
  SimulationReport report;
  const Dataset faulty = Simulate(s, 8, {}, &report);
  const std::vector<bool> lost = LdvDropoutPattern(s.ldv.dropouts, s.imu.rate_hz, clean.ldv.samples.size(), 8);
  const auto n_lost = static_cast<std::size_t>(std::count(lost.begin(), lost.end(), true));
  EXPECT_EQ(report.ldv_dropped_samples, n_lost);
  ASSERT_EQ(faulty.ldv.samples.size(), clean.ldv.samples.size() - n_lost);
  std::size_t j = 0;
  for (std::size_t k = 0; k < clean.ldv.samples.size(); ++k) {
    if (lost[k]) continue;
    ASSERT_EQ(faulty.ldv.samples[j].time_s, clean.ldv.samples[k].time_s);
    ASSERT_EQ(faulty.ldv.samples[j].f1_hz, clean.ldv.samples[k].f1_hz);
    ++j;
  }
  EXPECT_EQ(j, faulty.ldv.samples.size());
  // Of ~11 000 samples some 10 % are gone: bursts of 5 samples (q = 0.2, lambda = 0.78)
  // inflate the variance of the share 8-fold, so four standard errors are +-3 %.
  EXPECT_NEAR(static_cast<double>(n_lost) / static_cast<double>(clean.ldv.samples.size()), 0.1, 0.035);
}

TEST(Faults, YamlKeysRoundTripAndBadValuesAreErrorsAtTheirLine) {
  Scenario s = WithAllFaults(PaperSimScenario());
  const std::string yaml = ScenarioToYaml(s);
  const Scenario back = ParseScenarioYaml(yaml, "round-trip");
  EXPECT_EQ(ScenarioToYaml(back), yaml);
  EXPECT_EQ(back.gnss.outliers.fraction, 0.05);
  EXPECT_EQ(back.gnss.outliers.max_m, 50.0);
  ASSERT_EQ(back.gnss.outages.size(), 2u);
  EXPECT_EQ(back.gnss.outages[0].duration_s, 12.5);
  EXPECT_EQ(back.ldv.dropouts.mode, LdvDropoutMode::kZero);
  EXPECT_EQ(back.ldv.dropouts.mean_burst_s, 0.1);
  const auto error = [](const std::string& text) {
    try {
      ParseScenarioYaml(text, "bad.yaml");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string profile = "profile:\n  - {type: stop, duration_s: 10}\n";
  EXPECT_EQ(error(profile + "ldv:\n  dropouts: {fraction: 0.1, mode: gone}\n"),
            "bad.yaml:4: ldv.dropouts.mode: expected missing or zero, got 'gone'");
  EXPECT_EQ(error(profile + "gnss:\n  outliers: {min_m: 20, max_m: 10}\n"),
            "bad.yaml:4: gnss.outliers: max_m below min_m");
  EXPECT_EQ(error(profile + "gnss:\n  outages:\n    - {start_s: 5}\n"),
            "bad.yaml:5: gnss.outages[0]: start_s and duration_s are required");
  EXPECT_EQ(error(profile + "gnss:\n  outages:\n    - {start_s: 5, duration_s: -1}\n"),
            "bad.yaml:5: gnss.outages[0].duration_s: must be positive");
  EXPECT_EQ(error(profile + "gnss:\n  outliers: {fraction: 0.1, size_m: 3}\n"),
            "bad.yaml:4: gnss.outliers.size_m: unknown key");
  EXPECT_EQ(error(profile + "ldv:\n  dropouts: {fraction: 1}\n"), "bad.yaml: ldv.dropouts.fraction must be in [0, 1)");
}

TEST(Faults, IsValidChecksTheFaults) {
  std::string why;
  Scenario s = PaperSimScenario();
  s.gnss.outliers.fraction = 1.5;
  EXPECT_FALSE(s.IsValid(&why));
  EXPECT_EQ(why, "gnss.outliers.fraction must be in [0, 1]");
  s = PaperSimScenario();
  s.gnss.outliers.max_m = 1.0;
  EXPECT_FALSE(s.IsValid(&why));
  s = PaperSimScenario();
  s.gnss.outages = {{10.0, 0.0}};
  EXPECT_FALSE(s.IsValid(&why));
  EXPECT_EQ(why, "gnss.outages[0]: need start_s >= 0 and duration_s > 0, finite");
  s = PaperSimScenario();
  s.ldv.dropouts = {0.1, 0.001, LdvDropoutMode::kMissing};  // a tenth of a sample
  EXPECT_FALSE(s.IsValid(&why));
  s.ldv.dropouts = {0.9, 0.05, LdvDropoutMode::kMissing};  // 90 % lost in bursts of 5: r > 1
  EXPECT_FALSE(s.IsValid(&why));
  s.ldv.dropouts = {0.5, 0.05, LdvDropoutMode::kMissing};
  EXPECT_TRUE(s.IsValid(&why)) << why;
}

// ---------------------------------------------------------------- shipped scenario files

TEST(ScenarioFiles, EveryShippedFileLoadsAndIsValid) {
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(LDVCAL_SCENARIO_DIR)) {
    if (entry.path().extension() != ".yaml") continue;
    ++files;
    SCOPED_TRACE(entry.path().string());
    Scenario s;
    ASSERT_NO_THROW(s = LoadScenario(entry.path().string()));
    std::string why;
    EXPECT_TRUE(s.IsValid(&why)) << why;
    EXPECT_EQ(s.name, entry.path().stem().string());
    EXPECT_FALSE(s.description.empty());
  }
  // paper-sim, paper-drive, the six fault stress scenarios, realistic, realistic-declared,
  // the five error-process stress scenarios and stress-stops.
  EXPECT_GE(files, 16u);
}

// The stress scenario as paper-sim with `change` applied, name and description aside.
void ExpectPaperSimExcept(const std::string& name, const std::function<void(Scenario&)>& change) {
  SCOPED_TRACE(name);
  Scenario expected = PaperSimScenario();
  change(expected);
  Scenario loaded = LoadScenario(std::string(LDVCAL_SCENARIO_DIR) + "/" + name + ".yaml");
  loaded.description = expected.description;
  EXPECT_EQ(loaded.name, name);
  expected.name = name;
  EXPECT_EQ(ScenarioToYaml(loaded), ScenarioToYaml(expected));
}

// The same with realistic (paper-sim with the error processes) as the base.
void ExpectRealisticExcept(const std::string& name, const std::function<void(Scenario&)>& change) {
  SCOPED_TRACE(name);
  Scenario expected = RealisticScenario();
  change(expected);
  Scenario loaded = LoadScenario(std::string(LDVCAL_SCENARIO_DIR) + "/" + name + ".yaml");
  loaded.description = expected.description;
  EXPECT_EQ(loaded.name, name);
  expected.name = name;
  EXPECT_EQ(ScenarioToYaml(loaded), ScenarioToYaml(expected));
}

TEST(ScenarioFiles, StressScenariosArePaperSimWithOneThingChanged) {
  ExpectPaperSimExcept("stress-large-misalignment", [](Scenario& s) {
    s.misalignment.heading_rad = 5.0 * kDegToRad;
    s.ldv.tilt_error_beam1_rad = s.ldv.tilt_error_beam2_rad = 3.0 * kDegToRad;
  });
  ExpectPaperSimExcept("stress-gnss-outliers", [](Scenario& s) { s.gnss.outliers = {0.02, 5.0, 50.0}; });
  ExpectPaperSimExcept("stress-gnss-outage", [](Scenario& s) { s.gnss.outages = {{1700.0, 300.0}}; });
  ExpectPaperSimExcept("stress-ldv-dropouts",
                       [](Scenario& s) { s.ldv.dropouts = {0.10, 0.2, LdvDropoutMode::kMissing}; });
  ExpectPaperSimExcept("stress-ldv-time-offset", [](Scenario& s) { s.ldv.time_offset_s = 0.020; });
  ExpectPaperSimExcept("stress-lever-arms", [](Scenario& s) {
    s.ldv.lever_arm_b_m = Eigen::Vector3d(0.3, 1.0, -0.5);
    s.gnss.lever_arm_b_m = Eigen::Vector3d(0.4, -0.6, 0.8);
  });
  ExpectPaperSimExcept("stress-unequal-tilts", [](Scenario& s) {
    s.ldv.tilt_error_beam1_rad = 0.8 * kDegToRad;
    s.ldv.tilt_error_beam2_rad = 0.6 * kDegToRad;
    s.misalignment.pitch_rad = -0.4 * kDegToRad;
  });
  // Six traffic-light stops mid-drive (issue #14), built from paper-sim's own segments.
  ExpectPaperSimExcept("stress-stops", [](Scenario& s) {
    const std::vector<DriveSegment> paper = s.drive.segments;  // stop, go, cruise, right, cruise, left, cruise
    auto stop = [&](double duration_s) {
      DriveSegment g = paper[0];
      g.duration_s = duration_s;
      return g;
    };
    auto cruise = [&](double duration_s) {
      DriveSegment g = paper[2];
      g.duration_s = duration_s;
      return g;
    };
    DriveSegment brake = paper[1];
    brake.speed_mps = 0.0;
    brake.accel_mps2 = 1.5;
    const DriveSegment go = paper[1], right = paper[3], left = paper[5];
    s.drive.segments = {paper[0],    go,         cruise(300), brake,       stop(30),    go,          cruise(300),
                        brake,       stop(45),   go,          cruise(300), right,       cruise(300), brake,
                        stop(20),    go,         cruise(600), left,        cruise(500), brake,       stop(60),
                        go,          cruise(500), brake,      stop(25),    go,          cruise(500), brake,
                        stop(40),    go,         cruise(400)};
  });
  // The error-process stress scenarios: realistic with one process made hard.
  ExpectRealisticExcept("stress-gnss-markov-short", [](Scenario& s) { s.gnss.markov_tau_s = 10.0; });
  ExpectRealisticExcept("stress-gnss-markov-long", [](Scenario& s) { s.gnss.markov_tau_s = 300.0; });
  ExpectRealisticExcept("stress-gnss-rtk", [](Scenario& s) {
    s.gnss.sigma_enu_m = Eigen::Vector3d(0.01, 0.01, 0.02);
    s.gnss.markov_sigma_enu_m = Eigen::Vector3d(0.02, 0.02, 0.04);
  });
  ExpectRealisticExcept("stress-bias-instability", [](Scenario& s) {
    s.imu.gyro_bias_instability_radps = 0.01 * kDphToRadps;
    s.imu.accel_bias_instability_mps2 = 50.0 * kMicroGToMps2;
    s.imu.bias_correlation_s = 1800.0;
  });
  ExpectRealisticExcept("stress-ldv-scale-wander", [](Scenario& s) {
    s.ldv.scale_wander_sigma = 5e-6;
    s.ldv.scale_wander_tau_s = 1200.0;
  });
  // The outage lies while driving, through the first turn (paper-sim: 802-1802 s cruise, turn
  // to 1835 s).
  const Scenario outage = LoadScenario(std::string(LDVCAL_SCENARIO_DIR) + "/stress-gnss-outage.yaml");
  EXPECT_GT(outage.gnss.outages[0].start_s, outage.drive.StaticDuration_s());
}

}  // namespace
}  // namespace ldvcal::sim
