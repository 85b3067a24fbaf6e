// The batch smoother with the stops found in the data (SmootherOptions::use_detected_stops,
// docs/smoother.md §6.1): on a short drive with two traffic-light stops, a zero-velocity factor
// at every node in every stop and a zero-rotation factor between every two nodes of the same
// stop; error-free data still give the truth; the stops can only add information.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "ldvcal/core/units.h"
#include "ldvcal/estimation/smoother.h"
#include "ldvcal/sim/simulate.h"
#include "smoother_test_util.h"
#include "stops_test_scenario.h"

namespace ldvcal {
namespace {

using smoother::testing::PerfectWithCalibration;
using testing::ShortDriveWithStops;

double Value(const SmootherRun& run, const char* name) { return run.result.Find(name)->value; }
double Sigma(const SmootherRun& run, const char* name) { return run.result.Find(name)->sigma; }

bool InAny(const std::vector<StopInterval>& stops, double t) {
  for (const StopInterval& s : stops) {
    if (t >= s.start_s && t <= s.end_s) return true;
  }
  return false;
}

TEST(SmootherStops, EveryDetectedStopGetsItsFactorsAndPerfectDataGiveTheTruth) {
  const Dataset d = sim::Simulate(PerfectWithCalibration(ShortDriveWithStops(), 1.0 * kDegToRad, 0.5 * kDegToRad,
                                                         1.0 * kDegToRad),
                                  1);
  const SmootherRun run = RunSmoother(d);
  ASSERT_TRUE(run.summary.converged) << run.summary.solver_report;
  // The alignment period and the two stops.
  const std::vector<StopInterval>& stops = run.summary.detected_stops;
  ASSERT_EQ(stops.size(), 3u);
  // Static factors: one zero velocity per node at rest (alignment period or stop), one zero
  // rotation per pair of consecutive nodes in the same period.
  const AlignmentConfig& al = d.config.alignment;
  auto at_rest = [&](double t) { return (t >= al.static_start_s && t <= al.static_end_s) || InAny(stops, t); };
  int nodes_at_rest = 0, pairs_at_rest = 0;
  std::vector<int> nodes_per_stop(stops.size(), 0);
  for (std::size_t k = 0; k < run.trajectory.size(); ++k) {
    const double t = run.trajectory[k].time_s;
    if (at_rest(t)) ++nodes_at_rest;
    for (std::size_t i = 0; i < stops.size(); ++i) {
      if (t >= stops[i].start_s && t <= stops[i].end_s) ++nodes_per_stop[i];
    }
    if (k + 1 < run.trajectory.size() && at_rest(t) && at_rest(run.trajectory[k + 1].time_s)) ++pairs_at_rest;
  }
  for (std::size_t i = 0; i < stops.size(); ++i) EXPECT_GE(nodes_per_stop[i], 5) << "stop " << i;
  EXPECT_EQ(run.summary.zero_velocity_factors, nodes_at_rest);
  EXPECT_EQ(run.summary.zero_rotation_factors, pairs_at_rest);
  // The velocity solved at every node in a stop is zero to the factor's sigma (1 mm/s) and far
  // below it (the data are exactly consistent with rest).
  for (const NavState& s : run.trajectory) {
    if (InAny(stops, s.time_s)) {
      EXPECT_LT(s.v_n_mps.norm(), 1e-4) << s.time_s;
    }
  }
  // Error-free data: the truth (tolerances as Smoother.RecoversAKnownMisalignmentAndTilt...).
  EXPECT_NEAR(Value(run, "heading_misalignment_deg"), 1.0, 1e-4);
  EXPECT_NEAR(Value(run, "pitch_misalignment_deg"), 0.5, 1e-4);
  EXPECT_NEAR(Value(run, "tilt_error_deg"), 1.0, 1e-5);

  // Without: the factors of the alignment period only.
  SmootherOptions off;
  off.use_detected_stops = false;
  const SmootherRun without = RunSmoother(d, off);
  EXPECT_TRUE(without.summary.detected_stops.empty());
  int nodes_aligning = 0;
  for (const NavState& s : without.trajectory) nodes_aligning += s.time_s >= al.static_start_s && s.time_s <= al.static_end_s;
  EXPECT_EQ(without.summary.zero_velocity_factors, nodes_aligning);
  EXPECT_LT(without.summary.zero_velocity_factors, run.summary.zero_velocity_factors - 20);
}

TEST(SmootherStops, StopsAddInformationAndTheEstimateStaysWithinItsSigma) {
  const Dataset d = sim::Simulate(ShortDriveWithStops(), 3);
  SmootherOptions off;
  off.use_detected_stops = false;
  const SmootherRun with = RunSmoother(d);
  const SmootherRun without = RunSmoother(d, off);
  ASSERT_EQ(with.summary.detected_stops.size(), 3u);
  for (const char* name : {"heading_misalignment_deg", "pitch_misalignment_deg", "tilt_error_deg"}) {
    SCOPED_TRACE(name);
    std::printf("%s: sigma %.3g with the stops, %.3g without; error %.3g\n", name, Sigma(with, name),
                Sigma(without, name), Value(with, name) - d.truth_values.at(name));
    // More factors, the same unknowns: the covariance can only shrink (to the rounding of the
    // different linearisation points, a part in 1e3 at most).
    EXPECT_LE(Sigma(with, name), Sigma(without, name) * 1.001);
    EXPECT_LT(std::abs(Value(with, name) - d.truth_values.at(name)), 3.0 * Sigma(with, name));
  }
}

}  // namespace
}  // namespace ldvcal
