// Whole-drive timing of the batch smoother on paper-sim (SPEC §3.1 drive, 80 min at 100 Hz):
// reading the dataset files, preintegration, initialisation, solve and covariance, with the
// estimates against the truth. Usage:
//   whole_drive_smoother [--dir DATASET_DIR] [--seed N] [--perfect] [--node-interval S]
//                        [--kf-init] [--beam-tilts] [--no-pitch] [--repeat N] [--compare-kf]
//                        [--latency S] [--time-offset] [--read-threads N] [--read-truth]
//                        [--ceres-covariance]
// Without --dir the drive is simulated (seed N, default 1) into a temporary directory first,
// so that the timing includes reading the files exactly as `ldvcal calibrate` does.
// --compare-kf also times files -> the paper's filter (method A) the same way and prints the
// ratio smoother / filter. Both read the files as `ldvcal calibrate` without --report does:
// without truth.csv (DatasetReadOptions::read_truth_trajectory = false), with truth.yaml for the
// truth columns. --read-threads N sets DatasetReadOptions::num_threads (default 2) and
// --read-truth reads truth.csv as well, to see what each part of the reading costs. Times are
// wall clock and process CPU (user + sys, all threads): the machine is shared, so the CPU time
// is the steadier measure (but a concurrent read shows as wall < CPU). --latency S simulates the LDV
// stamping S seconds late (sim ldv.time_offset_s); --time-offset estimates it
// (SmootherOptions::estimate_ldv_time_offset). --ceres-covariance computes the covariance with
// ceres::Covariance (SPARSE_QR) instead of the chain elimination (SmootherCovarianceAlgorithm).
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "ldvcal/core/allocator_tuning.h"
#include "ldvcal/core/units.h"
#include "ldvcal/estimation/kalman_calibrator.h"
#include "ldvcal/estimation/smoother.h"
#include "ldvcal/io/dataset.h"
#include "ldvcal/sim/scenario.h"
#include "ldvcal/sim/simulate.h"

namespace {

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Process CPU time, user + sys over all threads, s.
double CpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + 1e-6 * u.ru_utime.tv_usec + u.ru_stime.tv_sec + 1e-6 * u.ru_stime.tv_usec;
}

double TruthOr(const ldvcal::Dataset& d, const std::string& key, double fallback) {
  auto it = d.truth_values.find(key);
  return it == d.truth_values.end() ? fallback : it->second;
}

}  // namespace

int main(int argc, char** argv) {
  ldvcal::UseTransparentHugePages(argv);  // as the ldvcal CLI does (allocator_tuning.h)
  ldvcal::TuneAllocatorForLargeBatches();
  std::string dir;
  std::uint64_t seed = 1;
  bool perfect = false;
  int repeat = 1;
  bool compare_kf = false;
  double latency_s = 0.0;
  ldvcal::SmootherOptions options;
  ldvcal::DatasetReadOptions read_options;  // as `ldvcal calibrate` without --report
  read_options.read_truth_trajectory = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--dir") dir = next();
    else if (a == "--seed") seed = std::stoull(next());
    else if (a == "--perfect") perfect = true;
    else if (a == "--node-interval") options.node_interval_s = std::stod(next());
    else if (a == "--kf-init") options.initialization = ldvcal::SmootherInitialization::kKalmanFilter;
    else if (a == "--beam-tilts") options.estimate_beam_tilts = true;
    else if (a == "--no-pitch") options.estimate_pitch_misalignment = false;
    else if (a == "--ceres-covariance") options.covariance_algorithm = ldvcal::SmootherCovarianceAlgorithm::kCeresSparseQr;
    else if (a == "--repeat") repeat = std::stoi(next());
    else if (a == "--compare-kf") compare_kf = true;
    else if (a == "--latency") latency_s = std::stod(next());
    else if (a == "--time-offset") options.estimate_ldv_time_offset = true;
    else if (a == "--read-threads") read_options.num_threads = std::stoi(next());
    else if (a == "--read-truth") read_options.read_truth_trajectory = true;
    else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  if (dir.empty()) {
    ldvcal::sim::Scenario scenario = ldvcal::sim::LoadScenario("paper-sim");
    if (perfect) {
      const ldvcal::sim::Scenario noisy = scenario;
      scenario = ldvcal::sim::WithPerfectSensors(scenario);
      scenario.misalignment = noisy.misalignment;  // the calibration is what is estimated
      scenario.ldv.tilt_error_beam1_rad = noisy.ldv.tilt_error_beam1_rad;
      scenario.ldv.tilt_error_beam2_rad = noisy.ldv.tilt_error_beam2_rad;
    }
    scenario.ldv.time_offset_s = latency_s;
    const auto t0 = std::chrono::steady_clock::now();
    const ldvcal::Dataset simulated = ldvcal::sim::Simulate(scenario, seed);
    dir = (std::filesystem::temp_directory_path() /
           ("ldvcal_smoother_bench_" + std::to_string(seed) + (perfect ? "_perfect" : "") +
            (latency_s != 0.0 ? "_latency" + std::to_string(latency_s) : "")))
              .string();
    ldvcal::WriteDataset(dir, simulated);
    std::printf("simulated paper-sim seed %llu%s into %s in %.2f s\n", static_cast<unsigned long long>(seed),
                perfect ? " (perfect sensors)" : "", dir.c_str(), Seconds(t0));
  }
  for (int r = 0; r < repeat; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = CpuSeconds();
    const ldvcal::Dataset d = ldvcal::ReadDataset(dir, read_options);
    const double t_read = Seconds(t0), c_read = CpuSeconds() - c0;
    const ldvcal::SmootherRun run = ldvcal::RunSmoother(d, options);
    const double t_total = Seconds(t0), c_total = CpuSeconds() - c0;
    const auto& s = run.summary;
    std::printf("read %.3f s | preintegration %.3f s | init %.3f s | solve %.3f s (%d iterations, %d solves) | "
                "covariance %.3f s | smoother %.3f s | files->covariance %.3f s\n",
                t_read, s.time_preintegration_s, s.time_initialization_s, s.time_solve_s, s.iterations, s.solves,
                s.time_covariance_s, s.time_total_s, t_total);
    std::printf("cpu (user+sys): read %.3f s | files->covariance %.3f s\n", c_read, c_total);
    std::printf("nodes %d, gnss used %d rejected %d, ldv epochs %d, cost %.6g -> %.6g, %s\n", s.num_nodes,
                s.gnss_epochs_used, s.rejected_gnss_epochs, s.ldv_epochs_used, s.initial_cost, s.final_cost,
                s.converged ? "converged" : "NOT converged");
    if (compare_kf) {
      const auto t1 = std::chrono::steady_clock::now();
      const double c1 = CpuSeconds();
      const ldvcal::Dataset dk = ldvcal::ReadDataset(dir, read_options);
      const ldvcal::KalmanRun kf = ldvcal::RunKalmanCalibration(dk);
      const double t_kf = Seconds(t1), c_kf = CpuSeconds() - c1;
      std::printf("filter (method A) files->result %.3f s (cpu %.3f s); smoother / filter = %.2f wall, %.2f cpu\n",
                  t_kf, c_kf, t_total / t_kf, c_total / c_kf);
    }
    if (r + 1 < repeat) continue;
    for (const auto& p : run.result.parameters) {
      const double truth = TruthOr(d, p.name, std::nan(""));
      std::printf("  %-28s %14.8f +- %-12.3g truth %14.8f  err/sigma %7.2f%s\n", p.name.c_str(), p.value, p.sigma, truth,
                  (p.value - truth) / p.sigma, p.observable ? "" : "  (unobservable)");
    }
    for (const auto& st : run.residuals) {
      std::printf("  residual %-13s n=%6d rms %.4g %s, normalised rms %.3f max %.2f\n", st.sensor.c_str(), st.count,
                  st.rms_raw, st.unit.c_str(), st.rms_normalised, st.max_abs_normalised);
    }
    for (const auto& w : run.result.warnings) std::printf("  warning: %s\n", w.c_str());
  }
  return 0;
}
