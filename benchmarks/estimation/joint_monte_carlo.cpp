// Monte Carlo of the joint calibration (joint_smoother.h; docs/results.md "Joint calibration"):
// campaigns of up to four simulated drives of one vehicle (the same scenario, one seed per drive),
// each calibrated alone (N = 1, RunSmoother) and jointly over its first N = 2, 3, 4 drives, with
// `ldvcal calibrate`'s smoother defaults. Per N: the RMS error and mean sigma of the heading
// misalignment, mean tilt and pitch misalignment, RMS(error / sigma), the mean 3-dof NEES of the
// three with its 95 % band, and how often the agreement test rejected the campaign. With
// --remount-deg X the second drive's heading misalignment is X deg larger (the LDV remounted):
// the rejection rate is then the detection rate of that remount; with a --config declaring
// joint.per_drive: [misalignment] it is accepted, and the errors are about the last drive's truth.
// A program, not a benchmark.
//   joint_monte_carlo [--scenario NAME|FILE] [--campaigns R] [--max-drives N] [--remount-deg X]
//                     [--config FILE] [--first-seed S]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "ldvcal/config/calibrate_config.h"
#include "ldvcal/core/units.h"
#include "ldvcal/estimation/joint_smoother.h"
#include "ldvcal/estimation/smoother.h"
#include "ldvcal/evaluation/consistency.h"
#include "ldvcal/sim/scenario.h"
#include "ldvcal/sim/simulate.h"

namespace {

using namespace ldvcal;

const char* const kNames[3] = {"heading_misalignment_deg", "tilt_error_deg", "pitch_misalignment_deg"};

struct Tally {
  double sum_e2[3] = {0, 0, 0}, sum_sigma[3] = {0, 0, 0}, sum_z2[3] = {0, 0, 0}, sum_nees = 0.0;
  int runs = 0, rejected = 0;
};

// Adds one result's errors about the truth of `truth` (drive 0's; a remount changes drive 1's).
void Add(const CalibrationResult& r, const Dataset& truth, Tally* t) {
  Eigen::Vector3d e;
  Eigen::Matrix3d P;
  int index[3];
  for (int i = 0; i < 3; ++i) {
    const CalibrationParameter* p = r.Find(kNames[i]);
    e(i) = p->value - truth.truth_values.at(kNames[i]);
    t->sum_e2[i] += e(i) * e(i);
    t->sum_sigma[i] += p->sigma;
    t->sum_z2[i] += e(i) * e(i) / (p->sigma * p->sigma);
    index[i] = -1;
    for (size_t k = 0; k < r.covariance_names.size(); ++k) {
      if (r.covariance_names[k] == kNames[i]) index[i] = static_cast<int>(k);
    }
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) P(i, j) = r.covariance(index[i], index[j]);
  }
  t->sum_nees += e.dot(P.ldlt().solve(e));
  ++t->runs;
  if (r.joint && !r.joint->agreement.consistent) ++t->rejected;
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenario_name = "paper-sim", config_path;
  int campaigns = 10, max_drives = 4;
  double remount_deg = 0.0;
  std::uint64_t first_seed = 1000;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--scenario" && i + 1 < argc) scenario_name = argv[++i];
    else if (a == "--campaigns" && i + 1 < argc) campaigns = std::stoi(argv[++i]);
    else if (a == "--max-drives" && i + 1 < argc) max_drives = std::stoi(argv[++i]);
    else if (a == "--remount-deg" && i + 1 < argc) remount_deg = std::stod(argv[++i]);
    else if (a == "--config" && i + 1 < argc) config_path = argv[++i];
    else if (a == "--first-seed" && i + 1 < argc) first_seed = std::stoull(argv[++i]);
    else {
      std::fprintf(stderr,
                   "usage: joint_monte_carlo [--scenario NAME|FILE] [--campaigns R] [--max-drives N] "
                   "[--remount-deg X] [--config FILE] [--first-seed S]\n");
      return 2;
    }
  }
  if (max_drives < 2 || max_drives > 8 || campaigns < 1) {
    std::fprintf(stderr, "joint_monte_carlo: --max-drives in [2, 8], --campaigns >= 1\n");
    return 2;
  }
  CalibrateConfig config;
  if (!config_path.empty()) config = ReadCalibrateConfig(config_path);
  const sim::Scenario scenario = sim::LoadScenario(scenario_name);
  sim::Scenario remounted = scenario;
  remounted.misalignment.heading_rad += remount_deg * kDegToRad;
  std::vector<Tally> tally(static_cast<size_t>(max_drives) + 1);
  for (int c = 0; c < campaigns; ++c) {
    std::vector<Dataset> drives;
    for (int i = 0; i < max_drives; ++i) {
      drives.push_back(sim::Simulate(i == 1 ? remounted : scenario, first_seed + 10 * c + i));
      Dataset& d = drives.back();
      d.config = ApplySensorOverrides(config.overrides, d.config);
      ApplyDataOverrides(config.overrides, &d);
    }
    Add(RunSmoother(drives[0], config.smoother).result, drives[0], &tally[1]);
    for (int n = 2; n <= max_drives; ++n) {
      std::vector<const Dataset*> some;
      std::vector<std::string> labels;
      for (int i = 0; i < n; ++i) {
        some.push_back(&drives[i]);
        labels.push_back("seed " + std::to_string(first_seed + 10 * c + i));
      }
      const JointSmootherRun run = RunJointSmoother(some, labels, config.smoother, config.joint);
      // A per-drive misalignment is reported as the last drive's: its truth is that drive's.
      const bool own_misalignment = std::find(config.joint.per_drive.begin(), config.joint.per_drive.end(),
                                              JointBlock::kMisalignment) != config.joint.per_drive.end();
      Add(run.result, own_misalignment ? drives[n - 1] : drives[0], &tally[n]);
      std::fprintf(stderr, "campaign %d, %d drives: heading %+.5f (%.5f) p %.3g\n", c + 1, n,
                   run.result.Find(kNames[0])->value - drives[0].truth_values.at(kNames[0]),
                   run.result.Find(kNames[0])->sigma, run.result.joint->agreement.p_value);
    }
  }
  std::printf("%s, %d campaigns%s\n\n", scenario_name.c_str(), campaigns,
              remount_deg != 0.0 ? (", drive 2 remounted by " + std::to_string(remount_deg) + " deg").c_str() : "");
  std::printf("| drives | parameter | RMS error | mean σ | RMS(error/σ) | mean NEES (3 dof) [95 %%] | agreement rejected |\n");
  std::printf("| ---: | --- | ---: | ---: | ---: | ---: | ---: |\n");
  for (int n = 1; n <= max_drives; ++n) {
    const Tally& t = tally[static_cast<size_t>(n)];
    const evaluation::Interval band = evaluation::MeanNeesInterval(t.runs, 3);
    for (int i = 0; i < 3; ++i) {
      std::printf("| %d | %s | %.3g° | %.3g° | %.2f | %s | %s |\n", n, kNames[i], std::sqrt(t.sum_e2[i] / t.runs),
                  t.sum_sigma[i] / t.runs, std::sqrt(t.sum_z2[i] / t.runs),
                  i == 0 ? (std::to_string(t.sum_nees / t.runs).substr(0, 5) + " [" +
                            std::to_string(band.lower).substr(0, 4) + ", " + std::to_string(band.upper).substr(0, 4) +
                            "]")
                               .c_str()
                         : "",
                  i == 0 && n > 1 ? (std::to_string(t.rejected) + " of " + std::to_string(t.runs)).c_str() : "");
    }
  }
  return 0;
}
