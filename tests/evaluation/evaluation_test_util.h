#pragma once
// A short paper-sim drive for the evaluation tests: the paper's §3.1 sensors, mount, jolts and
// manoeuvres with the static period and the straights cut short (about 4 min in all), so that a
// smoother run takes well under a second.

#include "ldvcal/sim/scenario.h"

namespace ldvcal::evaluation::testing {

inline sim::Scenario ShortPaperSim(double static_s = 60.0, double straight_s = 30.0) {
  sim::Scenario s = sim::PaperSimScenario();
  s.name = "short-paper-sim";
  for (auto& segment : s.drive.segments) {
    if (segment.type == sim::SegmentType::kStop) segment.duration_s = static_s;
    if (segment.type == sim::SegmentType::kCruise) segment.duration_s = straight_s;
  }
  return s;
}

}  // namespace ldvcal::evaluation::testing
