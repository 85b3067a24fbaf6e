// Time of the plausibility checks on a whole drive (issue #14: "well under a calibration's
// time"; target < 1 s for the 80-min 100 Hz paper-sim after the files are read). A program,
// not a Google Benchmark: inspect_drive DIR [REPEATS] reads the dataset once and prints the
// median wall time of InspectDataset with and without the stop detector.
//   build/benchmarks/inspection/inspect_drive /tmp/x/paper-sim 5

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "ldvcal/inspection/inspect.h"
#include "ldvcal/io/dataset.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: inspect_drive DIR [REPEATS]\n");
    return 1;
  }
  const int repeats = argc > 2 ? std::max(1, std::atoi(argv[2])) : 5;
  ldvcal::DatasetReadOptions read;
  read.read_truth_trajectory = false;
  const auto t0 = std::chrono::steady_clock::now();
  const ldvcal::Dataset dataset = ldvcal::ReadDataset(argv[1], read);
  const double read_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%s: %zu IMU rows, read in %.3f s\n", argv[1], dataset.imu.size(), read_s);
  for (const bool stops : {true, false}) {
    ldvcal::InspectionOptions options;
    options.detect_stops = stops;
    std::vector<double> times;
    for (int i = 0; i < repeats; ++i) times.push_back(ldvcal::InspectDataset(dataset, options).runtime_s);
    std::sort(times.begin(), times.end());
    std::printf("InspectDataset %s the stop detector: median %.3f s of %d (min %.3f, max %.3f)\n",
                stops ? "with" : "without", times[times.size() / 2], repeats, times.front(), times.back());
  }
  return 0;
}
