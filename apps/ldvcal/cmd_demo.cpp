// `ldvcal demo`: the whole job on the built-in simulated drive (SPEC §4). Simulates paper-sim,
// runs every calibration method, dead-reckons with each result, and prints the paper's Table 1
// beside ours, then the dead-reckoning errors before and after calibration. With --report DIR
// (and by default into OUT/report when --out OUT is given, unless --no-report) it also writes the
// calibration report of the batch smoother's result, with the other methods beside it
// (docs/report.md).

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "commands.h"
#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/estimation/fixed_point_calibrator.h"
#include "ldvcal/estimation/kalman_calibrator.h"
#include "ldvcal/estimation/smoother.h"
#include "ldvcal/ins/dead_reckoning.h"
#include "ldvcal/io/calibration_json.h"
#include "ldvcal/io/dataset.h"
#include "ldvcal/math/rotation.h"
#include "ldvcal/report/calibration_report.h"
#include "ldvcal/sim/scenario.h"
#include "ldvcal/sim/simulate.h"
#include "progress_bar.h"

namespace ldvcal::cli {
namespace {

struct DemoOptions {
  std::string scenario = "paper-sim";
  std::uint64_t seed = 1;
  std::string out_dir;  // empty: write nothing
  std::string report_dir;  // empty: OUT/report if --out is given, else none
  bool no_report = false;
  bool quiet = false;
};

// Where the report goes: --report, else OUT/report, else nowhere (empty).
std::string ReportDirectory(const DemoOptions& o) {
  if (o.no_report) return {};
  if (!o.report_dir.empty()) return o.report_dir;
  if (!o.out_dir.empty()) return (std::filesystem::path(o.out_dir) / "report").string();
  return {};
}

// The paper's Table 1 (Wang et al. 2019, §3.1): set value and final values of A, B, C, deg.
struct PaperRow {
  const char* label;
  double heading_deg;
  double tilt_deg;
};
constexpr PaperRow kPaperTable1[] = {
    {"paper A (filter, DGPS ref.)", 1.0033, 0.9998},
    {"paper B (fixed point)", 1.0389, 0.9988},
    {"paper C (velocity difference)", 1.0047, 0.9932},
};

std::string FormatEstimate(const CalibrationResult& r, const std::string& name, double truth) {
  const CalibrationParameter* p = r.Find(name);
  if (p == nullptr) return "-";
  char buf[96];
  if (std::isfinite(p->sigma)) {
    std::snprintf(buf, sizeof buf, "%9.5f ± %.5f (err %+.5f)%s", p->value, p->sigma,
                  p->value - truth, p->observable ? "" : " [unobservable]");
  } else {
    std::snprintf(buf, sizeof buf, "%9.5f (err %+.5f)", p->value, p->value - truth);
  }
  return buf;
}

void PrintDrRow(const char* label, const DeadReckoningSummary& s) {
  std::printf("  %-38s max %8.2f m (%.4f %%)   final %8.2f m (%.4f %%)\n", label,
              s.max_horizontal_error_m, s.max_error_percent, s.final_horizontal_error_m,
              s.final_error_percent);
}

int RunDemo(const DemoOptions& options) {
  const sim::Scenario scenario = sim::LoadScenario(options.scenario);
  Dataset dataset;
  {
    ProgressBar bar("simulate " + options.scenario, options.quiet);
    sim::SimulationReport report;
    dataset = sim::Simulate(scenario, options.seed, bar.Callback(), &report);
    bar.Finish();
    std::printf("ldvcal demo: scenario %s, seed %llu: %.0f s, %.1f km, %zu IMU / %zu LDV / %zu DGPS "
                "samples\n\n",
                options.scenario.c_str(), static_cast<unsigned long long>(options.seed),
                report.duration_s, report.distance_m / 1000.0, report.imu_samples,
                report.ldv_samples, report.gnss_samples);
  }
  if (!options.out_dir.empty()) WriteDataset(options.out_dir, dataset);

  const double true_heading_deg = dataset.truth_values.at("heading_misalignment_deg");
  const double true_tilt_deg = dataset.truth_values.at("tilt_error_deg");

  std::vector<CalibrationResult> results;
  KalmanRun method_a;  // its history draws the report's convergence figure
  {
    ProgressBar bar("method A (kf)", options.quiet);
    method_a = RunKalmanCalibration(dataset, KalmanOptions{}, bar.Callback());
    results.push_back(method_a.result);
  }
  results.push_back(CalibrateFixedPoint(dataset));
  {
    KalmanOptions c;
    c.variant = KalmanVariant::kVelocityDifferenceC;
    ProgressBar bar("method C (kf-veldiff)", options.quiet);
    results.push_back(RunKalmanCalibration(dataset, c, bar.Callback()).result);
  }
  SmootherRun smoother_run;
  {
    SmootherOptions s;
    s.initialization = SmootherInitialization::kKalmanFilter;
    ProgressBar bar("smoother", options.quiet);
    smoother_run = RunSmoother(dataset, s, bar.Callback());
    results.push_back(smoother_run.result);
  }

  std::printf("Table 1 (paper §3.1 beside ours): LDV calibration, degrees, estimate ± 1σ\n");
  std::printf("  %-38s %-40s %-40s\n", "", "heading misalignment", "tilt error");
  std::printf("  %-38s %9.5f %30s %9.5f\n", "set value (truth.yaml)", true_heading_deg, "",
              true_tilt_deg);
  for (const PaperRow& row : kPaperTable1) {
    std::printf("  %-38s %9.4f %30s %9.4f\n", row.label, row.heading_deg, "", row.tilt_deg);
  }
  const char* labels[] = {"ours A (kf)", "ours B (fixed-point)", "ours C (kf-veldiff)",
                          "ours: batch smoother"};
  for (std::size_t i = 0; i < results.size(); ++i) {
    std::printf("  %-38s %-40s %-40s\n", labels[i],
                FormatEstimate(results[i], "heading_misalignment_deg", true_heading_deg).c_str(),
                FormatEstimate(results[i], "tilt_error_deg", true_tilt_deg).c_str());
    for (const std::string& w : results[i].warnings) std::printf("    warning: %s\n", w.c_str());
  }
  std::printf("  runtime: kf %.2f s, fixed-point %.2f s, kf-veldiff %.2f s, smoother %.2f s\n\n",
              results[0].runtime_s, results[1].runtime_s, results[2].runtime_s,
              results[3].runtime_s);

  if (!options.out_dir.empty()) {
    for (const CalibrationResult& r : results) {
      WriteCalibrationJson((std::filesystem::path(options.out_dir) / ("calibration_" + r.method + ".json")).string(), r);
    }
  }

  std::printf("Dead reckoning (LDV + gyros from the end of the alignment) against DGPS, "
              "paper §3.2 reports 253 m before, 5.2 m after, 22 m single beam:\n");
  DeadReckoningOptions janus;
  PrintDrRow("before calibration (Janus)", DeadReckon(dataset, LdvCalibration{}, janus).summary);
  PrintDrRow("after: method A (kf)", DeadReckon(dataset, results[0].calibration, janus).summary);
  // The paper aligns with the static period's own gyro bias estimate, whose heading error
  // eps_E / (Omega cos L) dominates the dead reckoning; the smoother's bias removes it
  // (docs/alignment.md §5). Both rows are shown so that the calibration's share is visible.
  PrintDrRow("after: batch smoother", DeadReckon(dataset, results[3].calibration, janus).summary);
  DeadReckoningOptions smoother_bias = janus;
  if (UseCalibratedGyroBias(results[3], &smoother_bias)) {
    PrintDrRow("after: smoother, + its gyro bias", DeadReckon(dataset, results[3].calibration, smoother_bias).summary);
  }
  DeadReckoningOptions single = smoother_bias;
  single.velocity_model = LdvVelocityModel::kSingleBeam;
  PrintDrRow("after: smoother, single (fore) beam",
             DeadReckon(dataset, results[3].calibration, single).summary);
  // The rows above start from the 13-min static alignment, whose heading (angle random walk,
  // ~0.005 deg) limits them, as on any new drive. Started from the smoother's own attitude and
  // gyro bias instead (deadreckon --initial-attitude trajectory), what is left is the
  // calibration's share and the gyros' drift during the drive; that attitude has seen this
  // drive's DGPS, so the row measures the calibration, not a navigation system
  // (docs/alignment.md §6).
  std::vector<TruthSample> smoothed;
  for (const NavState& state : smoother_run.trajectory) {
    const EulerAngles e = EulerFromQuaternion(state.q_n_b);
    TruthSample sample;
    sample.time_s = state.time_s;
    sample.lat_rad = state.position.lat_rad;
    sample.lon_rad = state.position.lon_rad;
    sample.height_m = state.position.height_m;
    sample.roll_rad = e.roll_rad;
    sample.pitch_rad = e.pitch_rad;
    sample.yaw_rad = e.yaw_rad;
    smoothed.push_back(sample);
  }
  DeadReckoningOptions own_attitude = smoother_bias;
  own_attitude.initial_attitude = [&smoothed](const NavState& aligned) {
    return AttitudeFromTrajectory(smoothed, aligned, "the smoother's trajectory");
  };
  own_attitude.gyro_bias_b_radps = smoother_bias.alignment.known_gyro_bias_b_radps;
  if (own_attitude.gyro_bias_b_radps) {
    PrintDrRow("after: smoother, from its own attitude",
               DeadReckon(dataset, results[3].calibration, own_attitude).summary);
    std::printf("  (the last row starts from the smoother's attitude, which has seen this drive's DGPS: what the\n"
                "   calibration leaves; the rows above start from the 13-min static alignment, docs/alignment.md §6)\n");
  }

  const std::string report_dir = ReportDirectory(options);
  if (!report_dir.empty()) {
    report::CalibrationReportInputs inputs;
    inputs.dataset = &dataset;
    inputs.dataset_label = "scenario " + options.scenario + ", seed " + std::to_string(options.seed) + " (simulated)";
    inputs.command_line = "ldvcal demo --scenario " + options.scenario + " --seed " + std::to_string(options.seed) +
                          " --report " + report_dir;
    inputs.result = smoother_run.result;
    inputs.residuals = smoother_run.residuals;
    inputs.estimated_track = smoother_run.trajectory;
    inputs.filter_history = method_a.history;
    inputs.filter_method = method_a.result.method;
    inputs.other_results = {results[0], results[1], results[2]};
    ProgressBar bar("report", options.quiet);
    const report::ReportOutcome outcome = report::WriteCalibrationReport(report_dir, inputs, {}, bar.Callback());
    bar.Finish();
    if (!outcome.figure_error.empty()) {
      throw InputError::In(report_dir, "figures not drawn: " + outcome.figure_error +
                                           " (report.md, the figure data and the .gp scripts are written)");
    }
    std::printf("\nwrote the calibration report %s\n", outcome.report_path.c_str());
  }
  return 0;
}

}  // namespace

void AddDemoCommand(CLI::App& app, int* exit_code) {
  auto options = std::make_shared<DemoOptions>();
  CLI::App* sub = app.add_subcommand(
      "demo", "simulate the paper's drive, run every method, dead-reckon, print Table 1");
  sub->add_option("--scenario", options->scenario, "built-in scenario name or scenario YAML file")
      ->capture_default_str();
  sub->add_option("--seed", options->seed, "random seed of the sensor errors")->capture_default_str();
  sub->add_option("--out", options->out_dir,
                  "also write the dataset and each method's calibration.json to this directory");
  sub->add_option("--report", options->report_dir,
                  "write the smoother's calibration report (report.md, PNG figures, data, gnuplot scripts) to "
                  "this directory; default OUT/report when --out is given (docs/report.md)");
  sub->add_flag("--no-report", options->no_report, "write no report, even with --out");
  sub->add_flag("--quiet", options->quiet, "no progress bars");
  sub->callback([options, exit_code] { *exit_code = RunDemo(*options); });
}

}  // namespace ldvcal::cli
