// Faulty data that must still calibrate (issue #8 item 4), at test scale: a 21-minute drive
// with paper-sim's sensors, simulated clean and with one fault from the SAME seed (each fault
// has its own random stream, so every other number in the data is identical), calibrated by the
// batch smoother. The whole-drive numbers over many seeds, and the filter beside the smoother,
// are benchmarks/robustness/fault_table's (docs/results.md "Robustness").

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "ldvcal/core/units.h"
#include "ldvcal/estimation/smoother.h"
#include "ldvcal/sim/gnss_simulation.h"
#include "ldvcal/sim/scenario.h"
#include "ldvcal/sim/simulate.h"

namespace ldvcal {
namespace {

constexpr std::uint64_t kSeed = 4;

sim::DriveSegment Segment(sim::SegmentType type, double duration_s = 0.0) {
  sim::DriveSegment s;
  s.type = type;
  s.duration_s = duration_s;
  return s;
}

// paper-sim's sensors, mount, jolts and lever arms on a shorter drive: 300 s standing still,
// 20 m/s, 300 s, right turn, 400 s, left turn, 200 s (1 288 s, 19.5 km; the right turn is at
// 622-655 s, the left at 1055-1088 s).
sim::Scenario ShortPaperSim() {
  sim::Scenario s = sim::PaperSimScenario();
  s.name = "short-paper-sim";
  sim::DriveSegment speed = Segment(sim::SegmentType::kSpeed);
  speed.speed_mps = 20.0;
  speed.accel_mps2 = 1.0;
  speed.ramp_s = 2.0;
  sim::DriveSegment right = Segment(sim::SegmentType::kTurn), left = Segment(sim::SegmentType::kTurn);
  right.angle_rad = -90.0 * kDegToRad;
  left.angle_rad = 90.0 * kDegToRad;
  right.yaw_rate_radps = left.yaw_rate_radps = 3.0 * kDegToRad;
  right.ramp_s = left.ramp_s = 3.0;
  s.drive.segments = {Segment(sim::SegmentType::kStop, 300.0), speed,
                      Segment(sim::SegmentType::kCruise, 300.0), right,
                      Segment(sim::SegmentType::kCruise, 400.0), left,
                      Segment(sim::SegmentType::kCruise, 200.0)};
  return s;
}

struct Estimate {
  double heading_deg = 0.0, heading_sigma_deg = 0.0, tilt_deg = 0.0, tilt_sigma_deg = 0.0;
  double heading_error_deg = 0.0, tilt_error_deg = 0.0;  // estimate - truth
  SmootherSummary summary;
};

// The smoother's options for bridging a DGPS outage: the defaults. Through an outage the DGPS
// initial positions cut the corner of a turn by up to ~900 m, and the LDV factors' gravity is
// evaluated at those positions; the smoother rebuilds the problem at the solved positions when a
// node moved more than relinearize_position_m (5 m). Before that rebuild existed, the noise-free
// outage case below came out 1.1 sigma off in tilt (found by these tests, issue #8).
SmootherOptions OutageOptions() {
  SmootherOptions o;
  return o;
}

Estimate Calibrate(const sim::Scenario& scenario, sim::SimulationReport* report = nullptr,
                   const SmootherOptions& options = {}) {
  sim::SimulationOptions sim_options;
  sim_options.threads = 2;
  const Dataset data = sim::Simulate(scenario, kSeed, {}, report, sim_options);
  const SmootherRun run = RunSmoother(data, options);
  Estimate e;
  const CalibrationParameter* h = run.result.Find("heading_misalignment_deg");
  const CalibrationParameter* t = run.result.Find("tilt_error_deg");
  e.heading_deg = h->value;
  e.heading_sigma_deg = h->sigma;
  e.tilt_deg = t->value;
  e.tilt_sigma_deg = t->sigma;
  e.heading_error_deg = h->value - data.truth_values.at("heading_misalignment_deg");
  e.tilt_error_deg = t->value - data.truth_values.at("tilt_error_deg");
  e.summary = run.summary;
  return e;
}

// The faulty estimate's error minus the clean one's, against the clean 1-sigma: the issue's
// criterion "within 1 sigma of the clean-data estimate". With the same noise in both data sets
// this is the fault's own effect (for a fault that only removes data it has variance
// sigma_faulty^2 - sigma_clean^2, a fraction of sigma_clean^2).
void ExpectWithinCleanSigma(const Estimate& faulty, const Estimate& clean) {
  EXPECT_LT(std::abs(faulty.heading_error_deg - clean.heading_error_deg), clean.heading_sigma_deg)
      << "heading " << faulty.heading_deg << " vs clean " << clean.heading_deg << " +- " << clean.heading_sigma_deg;
  EXPECT_LT(std::abs(faulty.tilt_error_deg - clean.tilt_error_deg), clean.tilt_sigma_deg)
      << "tilt " << faulty.tilt_deg << " vs clean " << clean.tilt_deg << " +- " << clean.tilt_sigma_deg;
  EXPECT_TRUE(faulty.summary.converged);
}

// For a fault that removes data (an outage), the 1-sigma criterion is not the right
// one: on the same noise, estimates from all the data and from a subset differ by a zero-mean
// amount of variance sigma_subset^2 - sigma_all^2 (Hausman 1978: the efficient estimator is
// uncorrelated with its difference from any other consistent one). An outage of a third of
// the drive makes that ~0.7 sigma_clean, so 1 sigma_clean fails for one seed in six by chance.
void ExpectConsistentWithLessData(const Estimate& subset, const Estimate& all) {
  const double heading_sd = std::sqrt(std::max(0.0, subset.heading_sigma_deg * subset.heading_sigma_deg -
                                                        all.heading_sigma_deg * all.heading_sigma_deg));
  const double tilt_sd = std::sqrt(std::max(0.0, subset.tilt_sigma_deg * subset.tilt_sigma_deg -
                                                     all.tilt_sigma_deg * all.tilt_sigma_deg));
  EXPECT_GT(subset.tilt_sigma_deg, all.tilt_sigma_deg);  // the data removed carried information
  EXPECT_LT(std::abs(subset.heading_error_deg - all.heading_error_deg), 4.0 * heading_sd)
      << "heading " << subset.heading_deg << " +- " << subset.heading_sigma_deg << " vs " << all.heading_deg << " +- "
      << all.heading_sigma_deg;
  EXPECT_LT(std::abs(subset.tilt_error_deg - all.tilt_error_deg), 4.0 * tilt_sd)
      << "tilt " << subset.tilt_deg << " +- " << subset.tilt_sigma_deg << " vs " << all.tilt_deg << " +- "
      << all.tilt_sigma_deg;
  EXPECT_TRUE(subset.summary.converged);
}

TEST(FaultyData, SmootherRejectsTwoPercentGnssOutliersAndStaysWithinOneSigma) {
  const sim::Scenario clean_scenario = ShortPaperSim();
  sim::Scenario faulty = clean_scenario;
  faulty.gnss.outliers = {0.02, 5.0, 50.0};
  sim::SimulationReport report;
  const Estimate clean = Calibrate(clean_scenario);
  const Estimate outliers = Calibrate(faulty, &report);
  ExpectWithinCleanSigma(outliers, clean);
  // 2 % of 12 880 epochs (binomial: 258 +- 16); every one is at least 10 sigma off (5 m
  // against 0.5 m), so the smoother must report them all, and only them beyond the clean
  // data's own rejections.
  const int injected = static_cast<int>(report.gnss_outlier_indices.size());
  EXPECT_GT(injected, 200);
  EXPECT_GE(outliers.summary.rejected_gnss_epochs, injected);
  EXPECT_LE(outliers.summary.rejected_gnss_epochs, injected + clean.summary.rejected_gnss_epochs + 2);
}

TEST(FaultyData, LdvDropoutsAreSkippedNotReadAsZeroSpeed) {
  const sim::Scenario clean_scenario = ShortPaperSim();
  sim::Scenario missing = clean_scenario;
  missing.ldv.dropouts = {0.10, 0.2, sim::LdvDropoutMode::kMissing};
  sim::Scenario zero = missing;
  zero.ldv.dropouts.mode = sim::LdvDropoutMode::kZero;
  const Estimate clean = Calibrate(clean_scenario);
  sim::SimulationReport report;
  const Estimate absent = Calibrate(missing, &report);
  const Estimate flagged = Calibrate(zero);
  ExpectWithinCleanSigma(absent, clean);
  // Rows with f1 = f2 = 0 are "no Doppler signal" (SPEC §3): the estimate is the one without
  // those rows. Read as zero speed they would pull the tilt error (the speed scale) by ~10 %
  // of tan(theta_d) = 15 deg-equivalents, 10^5 sigma.
  EXPECT_NEAR(flagged.heading_deg, absent.heading_deg, 1e-6 * absent.heading_sigma_deg);
  EXPECT_NEAR(flagged.tilt_deg, absent.tilt_deg, 1e-6 * absent.tilt_sigma_deg);
  EXPECT_EQ(flagged.summary.ldv_epochs_used, absent.summary.ldv_epochs_used);
  // The lost samples are really not used: the LDV epochs drop by what was lost while moving
  // (the static ones are (0, 0) anyway): some 10 % of the 98 800 samples while moving.
  const int fewer = clean.summary.ldv_epochs_used - absent.summary.ldv_epochs_used;
  EXPECT_GT(fewer, 7000);
  EXPECT_LE(fewer, static_cast<int>(report.ldv_dropped_samples));
}

TEST(FaultyData, SmootherBridgesAFiveMinuteGnssOutage) {
  const sim::Scenario clean_scenario = ShortPaperSim();
  sim::Scenario faulty = clean_scenario;
  faulty.gnss.outages = {{600.0, 300.0}};  // 5 min at 20 m/s, through the right turn
  const Estimate clean = Calibrate(clean_scenario, nullptr, OutageOptions());
  const Estimate outage = Calibrate(faulty, nullptr, OutageOptions());
  ExpectConsistentWithLessData(outage, clean);
  // Against the truth, in its own sigma.
  EXPECT_LT(std::abs(outage.heading_error_deg), 4.0 * outage.heading_sigma_deg);
  EXPECT_LT(std::abs(outage.tilt_error_deg), 4.0 * outage.tilt_sigma_deg);
}

// Noise-free data with the outage through the turn: whatever the DGPS coverage, a smoother
// consistent with the simulator must give the truth (to the 1e-6 deg its model approximations
// leave with all the DGPS), not merely something within its sigma.
TEST(FaultyData, PerfectDataWithAnOutageThroughATurnGiveTheTruth) {
  sim::Scenario s = sim::WithPerfectSensors(ShortPaperSim());
  s.misalignment = sim::PaperSimScenario().misalignment;
  s.ldv.tilt_error_beam1_rad = s.ldv.tilt_error_beam2_rad = 1.0 * kDegToRad;
  // Perfect sensors put in no fault, so the outage is cut out of the data here.
  const Dataset all = sim::Simulate(s, kSeed);
  Dataset cut = all;
  cut.gnss.clear();
  for (const GnssSample& g : all.gnss) {
    if (!sim::InGnssOutage({{600.0, 300.0}}, g.time_s)) cut.gnss.push_back(g);
  }
  ASSERT_EQ(all.gnss.size() - cut.gnss.size(), 3000u);
  const SmootherRun run = RunSmoother(cut, OutageOptions());
  EXPECT_NEAR(run.result.Find("tilt_error_deg")->value, 1.0, 1e-5);
  EXPECT_NEAR(run.result.Find("heading_misalignment_deg")->value, 1.0, 1e-4);
}

TEST(FaultyData, LargeMisalignmentStillConverges) {
  const sim::Scenario clean_scenario = ShortPaperSim();
  sim::Scenario large = clean_scenario;
  large.misalignment.heading_rad = 5.0 * kDegToRad;
  large.ldv.tilt_error_beam1_rad = large.ldv.tilt_error_beam2_rad = 3.0 * kDegToRad;
  const Estimate clean = Calibrate(clean_scenario);
  const Estimate e = Calibrate(large);
  EXPECT_TRUE(e.summary.converged);
  EXPECT_NEAR(e.heading_deg, 5.0, 4.0 * e.heading_sigma_deg);
  EXPECT_NEAR(e.tilt_deg, 3.0, 4.0 * e.tilt_sigma_deg);
  // Same noise, different truth: the error is the clean drive's error (the problem is solved
  // to the same optimum from 5 deg away as from 1 deg).
  ExpectWithinCleanSigma(e, clean);
}

}  // namespace
}  // namespace ldvcal
