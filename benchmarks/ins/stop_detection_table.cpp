// Stops found in the data against the truth (issue #14 item 3): for each scenario, simulate it
// with seed S, run DetectStops and compare with truth.csv's standing time, and print per scenario
//   - the true stops (runs of truth samples at rest) and their total duration;
//   - the stops found, the standing time they cover (total, and the worst single true stop);
//   - the time found while the vehicle moves (false stop), and the largest true speed in it;
//   - the time DetectStops took.
// A program, not a benchmark (the table of docs/stop-detection.md): usage
//   stop_detection_table [--seed S] [--window S] [--edge-guard S] [--noise-multiple K]
//                        [--scenario-dir DIR] [NAME|FILE.yaml ...]
// (the options of StopDetectionOptions; defaults as there)
// Without names: the built-in scenarios and every scenarios/stress-*.yaml of DIR (default: the
// source tree's scenarios/).

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "ldvcal/ins/stop_detection.h"
#include "ldvcal/sim/scenario.h"
#include "ldvcal/sim/simulate.h"

namespace {

// The limit of this machine's share: 2 threads.
constexpr int kThreads = 2;
// Truth speed below which a sample counts as standing, m/s: the simulator's stops are exactly at
// rest (speed 0, jolts vanish with the speed), so this only absorbs rounding.
constexpr double kStandingSpeed_mps = 1e-6;

struct Row {
  std::string name;
  int true_stops = 0;
  double standing_s = 0.0;
  int found_stops = 0;
  double found_s = 0.0;
  double worst_stop_fraction = 1.0;
  double false_s = 0.0;
  double max_speed_in_stops_mps = 0.0;
};

// Length of [a0, a1] within the union of the disjoint, sorted stops.
double Overlap_s(double a0, double a1, const std::vector<ldvcal::StopInterval>& stops) {
  double total = 0.0;
  for (const ldvcal::StopInterval& s : stops) {
    if (s.end_s <= a0) continue;
    if (s.start_s >= a1) break;
    total += std::min(a1, s.end_s) - std::max(a0, s.start_s);
  }
  return total;
}

Row Evaluate(const std::string& name, const ldvcal::Dataset& data, const std::vector<ldvcal::StopInterval>& stops) {
  Row row;
  row.name = name;
  row.found_stops = static_cast<int>(stops.size());
  const std::vector<ldvcal::TruthSample>& truth = data.truth;
  bool in_stop = false;
  double stop_total = 0.0, stop_found = 0.0;
  auto close_stop = [&] {
    if (in_stop && stop_total > 0.0) row.worst_stop_fraction = std::min(row.worst_stop_fraction, stop_found / stop_total);
    in_stop = false;
    stop_total = stop_found = 0.0;
  };
  for (std::size_t i = 1; i < truth.size(); ++i) {
    // Sample i stands for the interval (t_{i-1}, t_i]; standing only if both ends are at rest.
    const double a0 = truth[i - 1].time_s, a1 = truth[i].time_s;
    const double speed = std::max(truth[i - 1].v_n_mps.norm(), truth[i].v_n_mps.norm());
    const double found = Overlap_s(a0, a1, stops);
    if (speed < kStandingSpeed_mps) {
      if (!in_stop) ++row.true_stops;
      in_stop = true;
      stop_total += a1 - a0;
      stop_found += found;
      row.standing_s += a1 - a0;
      row.found_s += found;
    } else {
      close_stop();
      row.false_s += found;
      if (found > 0.0) row.max_speed_in_stops_mps = std::max(row.max_speed_in_stops_mps, speed);
    }
  }
  close_stop();
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t seed = 1;
  std::string dir = LDVCAL_SCENARIO_DIR;
  std::vector<std::string> names;
  ldvcal::StopDetectionOptions options;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--seed" && i + 1 < argc) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (arg == "--window" && i + 1 < argc) {
      options.window_s = std::strtod(argv[++i], nullptr);
    } else if (arg == "--edge-guard" && i + 1 < argc) {
      options.edge_guard_s = std::strtod(argv[++i], nullptr);
    } else if (arg == "--noise-multiple" && i + 1 < argc) {
      options.noise_multiple = std::strtod(argv[++i], nullptr);
    } else if (arg == "--scenario-dir" && i + 1 < argc) {
      dir = argv[++i];
    } else {
      names.push_back(arg);
    }
  }
  if (names.empty()) {
    names = ldvcal::sim::BuiltInScenarioNames();
    std::vector<std::string> files;
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
      const std::string file = entry.path().filename().string();
      if (file.rfind("stress-", 0) == 0 && entry.path().extension() == ".yaml") files.push_back(entry.path().string());
    }
    std::sort(files.begin(), files.end());
    names.insert(names.end(), files.begin(), files.end());
  }
  std::printf("| scenario | true stops | standing s | stops found | found s | found %% | worst stop %% | false stop s | max speed in stops m/s | detection s |\n");
  std::printf("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  ldvcal::sim::SimulationOptions sim_options;
  sim_options.threads = kThreads;
  for (const std::string& name : names) {
    const ldvcal::sim::Scenario scenario = ldvcal::sim::LoadScenario(name);
    const ldvcal::Dataset data = ldvcal::sim::Simulate(scenario, seed, {}, nullptr, sim_options);
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<ldvcal::StopInterval> stops = ldvcal::DetectStops(data, options);
    const double detect_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const Row r = Evaluate(scenario.name, data, stops);
    std::printf("| %s | %d | %.2f | %d | %.2f | %.3f | %.2f | %.2f | %.3g | %.3f |\n", r.name.c_str(), r.true_stops,
                r.standing_s, r.found_stops, r.found_s, 100.0 * r.found_s / std::max(r.standing_s, 1e-12),
                100.0 * r.worst_stop_fraction, r.false_s, r.max_speed_in_stops_mps, detect_s);
    std::fflush(stdout);
  }
  return 0;
}
