#pragma once
// The short drive with traffic-light stops of the smoother's and the filter's stop tests.

#include "ldvcal/core/units.h"
#include "ldvcal/sim/scenario.h"

namespace ldvcal::testing {

inline sim::DriveSegment Segment(sim::SegmentType type, double duration_s, double to_mps = 0.0, double accel_mps2 = 1.0,
                          double angle_deg = 0.0) {
  sim::DriveSegment g;
  g.type = type;
  g.duration_s = duration_s;
  g.speed_mps = to_mps;
  g.accel_mps2 = accel_mps2;
  g.angle_rad = angle_deg * kDegToRad;
  g.ramp_s = type == sim::SegmentType::kTurn ? 3.0 : 2.0;
  return g;
}

/// paper-sim's manoeuvres, shortened (2 min static, 60-s straights), with a 30-s and a 20-s stop
/// after the two turns: about 9.5 minutes.
inline sim::Scenario ShortDriveWithStops() {
  using sim::SegmentType;
  sim::Scenario s = sim::PaperSimScenario();
  s.drive.segments = {
      Segment(SegmentType::kStop, 120),         Segment(SegmentType::kSpeed, 0, 20),
      Segment(SegmentType::kCruise, 60),        Segment(SegmentType::kTurn, 0, 0, 1, -90),
      Segment(SegmentType::kCruise, 30),        Segment(SegmentType::kSpeed, 0, 0, 1.5),
      Segment(SegmentType::kStop, 30),          Segment(SegmentType::kSpeed, 0, 20),
      Segment(SegmentType::kCruise, 60),        Segment(SegmentType::kTurn, 0, 0, 1, 90),
      Segment(SegmentType::kCruise, 30),        Segment(SegmentType::kSpeed, 0, 0, 1.5),
      Segment(SegmentType::kStop, 20),          Segment(SegmentType::kSpeed, 0, 20),
      Segment(SegmentType::kCruise, 60)};
  for (auto& g : s.drive.segments) {
    if (g.type == SegmentType::kTurn) g.yaw_rate_radps = 3.0 * kDegToRad;
  }
  return s;
}

}  // namespace ldvcal::testing
