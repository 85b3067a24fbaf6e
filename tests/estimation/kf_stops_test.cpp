// The paper's filter with zero-velocity updates in the stops found in the data
// (KalmanOptions::zupt_at_detected_stops, docs/kalman-filter.md §7): off by default (the
// paper's method), one ZUPT per update interval in every stop after the alignment when on, the
// INS held at rest there, and nothing changed on a drive without stops after the alignment.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "kf_test_scenarios.h"
#include "ldvcal/estimation/kalman_calibrator.h"
#include "ldvcal/sim/simulate.h"
#include "stops_test_scenario.h"

namespace ldvcal {
namespace {

bool InAny(const std::vector<StopInterval>& stops, double t) {
  for (const StopInterval& s : stops) {
    if (t >= s.start_s && t <= s.end_s) return true;
  }
  return false;
}

// Mean horizontal INS speed over the trajectory epochs after the alignment that lie in `stops`.
double MeanSpeedInStops(const KalmanRun& run, const std::vector<StopInterval>& stops, double after_s, int* epochs) {
  double sum = 0.0;
  *epochs = 0;
  for (const NavState& s : run.trajectory) {
    if (s.time_s <= after_s || !InAny(stops, s.time_s)) continue;
    sum += s.v_n_mps.head<2>().norm();
    ++*epochs;
  }
  return *epochs > 0 ? sum / *epochs : 0.0;
}

TEST(KalmanStops, ZuptInEveryStopHoldsTheInsAtRestAndIsOffByDefault) {
  const Dataset d = sim::Simulate(testing::ShortDriveWithStops(), 2);
  const KalmanRun paper = RunKalmanCalibration(d);
  EXPECT_EQ(paper.zupt_updates, 0);
  EXPECT_TRUE(paper.detected_stops.empty());
  EXPECT_EQ(paper.result.summary.count("zupt_updates"), 0u);

  KalmanOptions o;
  o.zupt_at_detected_stops = true;
  const KalmanRun zupt = RunKalmanCalibration(d, o);
  ASSERT_EQ(zupt.detected_stops.size(), 3u);  // the alignment period and the two stops
  // One ZUPT at every update epoch in a stop after the alignment (the trajectory holds one
  // state per update epoch, the last epoch of the data aside).
  const double filter_start_s = paper.alignment.state.time_s;
  int epochs = 0;
  const double speed_zupt = MeanSpeedInStops(zupt, zupt.detected_stops, filter_start_s, &epochs);
  EXPECT_EQ(zupt.zupt_updates, epochs);
  EXPECT_GT(epochs, 400);  // 50 s of stops less the guards, at 10 Hz
  EXPECT_EQ(zupt.result.summary.at("zupt_updates"), epochs);
  // The INS velocity in the stops: the ZUPT's 5 mm/s against what the DGPS windows leave.
  int epochs_paper = 0;
  const double speed_paper = MeanSpeedInStops(paper, zupt.detected_stops, filter_start_s, &epochs_paper);
  EXPECT_EQ(epochs_paper, epochs);
  std::printf("mean INS speed in the stops: %.3g m/s with ZUPT, %.3g m/s without (%d epochs)\n", speed_zupt,
              speed_paper, epochs);
  EXPECT_LT(speed_zupt, 0.005);
  EXPECT_LT(speed_zupt, 0.5 * speed_paper);
  // The calibration stays where the paper's filter puts it, to a fraction of its sigma.
  for (const char* name : {"heading_misalignment_deg", "tilt_error_deg"}) {
    SCOPED_TRACE(name);
    const CalibrationParameter* a = paper.result.Find(name);
    const CalibrationParameter* b = zupt.result.Find(name);
    EXPECT_LT(std::abs(a->value - b->value), a->sigma);
    EXPECT_LE(b->sigma, a->sigma * 1.001);
  }
}

TEST(KalmanStops, NoStopAfterTheAlignmentChangesNothing) {
  // The filter's short test drive stands still only in its alignment period.
  const Dataset d = sim::Simulate(testing::ShortScenario(), 1);
  KalmanOptions o;
  o.zupt_at_detected_stops = true;
  const KalmanRun zupt = RunKalmanCalibration(d, o);
  const KalmanRun paper = RunKalmanCalibration(d);
  ASSERT_EQ(zupt.detected_stops.size(), 1u);
  EXPECT_EQ(zupt.zupt_updates, 0);
  for (const char* name : {"heading_misalignment_deg", "tilt_error_deg"}) {
    EXPECT_EQ(zupt.result.Find(name)->value, paper.result.Find(name)->value) << name;
    EXPECT_EQ(zupt.result.Find(name)->sigma, paper.result.Find(name)->sigma) << name;
  }
}

TEST(KalmanStops, BadZuptOptionsAreRejected) {
  KalmanOptions o;
  o.zupt_at_detected_stops = true;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.zupt_sigma_mps = 0.0;
  EXPECT_FALSE(o.IsValid(&why));
  o.zupt_sigma_mps = 0.005;
  o.stop_detection.window_s = -1.0;
  EXPECT_FALSE(o.IsValid(&why));
  o.zupt_at_detected_stops = false;  // unused options are not checked
  EXPECT_TRUE(o.IsValid(&why)) << why;
}

}  // namespace
}  // namespace ldvcal
