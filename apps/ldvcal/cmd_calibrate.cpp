// ldvcal calibrate: estimates the LDV calibration of a dataset directory and writes
// calibration.json (SPEC §4, §5), and for the Kalman filters the time history of the estimates
// (the paper's Figs. 4 and 9) as CSV. --config FILE.yaml sets the estimation options
// (docs/configuration.md), echoed on start; --report DIR writes the calibration report
// (docs/report.md). A parameter the method finds poorly observable is always warned about on
// stderr with its sigma, --quiet or not.

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <future>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "commands.h"
#include "ldvcal/config/calibrate_config.h"
#include "ldvcal/core/allocator_tuning.h"
#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/estimation/fixed_point_calibrator.h"
#include "ldvcal/estimation/joint_smoother.h"
#include "ldvcal/estimation/kalman_calibrator.h"
#include "ldvcal/estimation/smoother.h"
#include "ldvcal/inspection/inspect.h"
#include "ldvcal/math/rotation.h"
#include "ldvcal/io/atomic_file.h"
#include "ldvcal/io/calibration_json.h"
#include "ldvcal/io/dataset.h"
#include "ldvcal/report/calibration_report.h"
#include "ldvcal/report/parameter_statistics.h"
#include "progress_bar.h"

namespace ldvcal::cli {
namespace {

struct CalibrateOptions {
  std::vector<std::string> directories;  // more than one: a joint calibration (smoother)
  std::string method;
  std::string out;
  std::string history;  // empty: <stem>_history.csv beside --out (Kalman filters only)
  std::string config;   // empty: the defaults
  std::string report;   // empty: no report
  bool quiet = false;
  bool no_inspect = false;  // skip the plausibility checks (docs/inspect.md)
};

std::string Number(double value);

// The smoothed IMU trajectory at the smoother's nodes as CSV (truth.csv's columns and units).
std::string TrajectoryCsv(const SmootherRun& run) {
  std::string csv =
      "# ldvcal calibrate --method smoother: the IMU state at each node (ENU velocity, SPEC Euler "
      "angles of C_n_b)\n"
      "time_s,lat_deg,lon_deg,height_m,vel_e_mps,vel_n_mps,vel_u_mps,roll_deg,pitch_deg,yaw_deg\n";
  char line[320];
  for (const NavState& s : run.trajectory) {
    const EulerAngles e = EulerFromQuaternion(s.q_n_b);
    std::snprintf(line, sizeof line, "%.6f,%.12f,%.12f,%.4f,%.6f,%.6f,%.6f,%.8f,%.8f,%.8f\n", s.time_s,
                  s.position.lat_rad * kRadToDeg, s.position.lon_rad * kRadToDeg, s.position.height_m,
                  s.v_n_mps.x(), s.v_n_mps.y(), s.v_n_mps.z(), e.roll_rad * kRadToDeg,
                  e.pitch_rad * kRadToDeg, e.yaw_rad * kRadToDeg);
    csv += line;
  }
  return csv;
}

void PrintResiduals(const SmootherRun& run) {
  std::printf("residuals at the solution (normalised RMS is 1 where the noise model fits):\n");
  for (const SensorResidualStatistics& r : run.residuals) {
    std::printf("  %-14s %7d blocks  RMS %.4g %s  normalised RMS %.3f  max |normalised| %.2f\n",
                r.sensor.c_str(), r.count, r.rms_raw, r.unit.c_str(), r.rms_normalised,
                r.max_abs_normalised);
  }
  std::printf("  DGPS epochs used %d, rejected as outliers %d; %d Ceres iterations in %d solves\n",
              run.summary.gnss_epochs_used, run.summary.rejected_gnss_epochs, run.summary.iterations,
              run.summary.solves);
}

std::string Number(double value) {
  if (!std::isfinite(value)) return "nan";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.10g", value);
  return buffer;
}

// The filter's history as CSV: one row per KalmanRun::history row, degrees and SPEC signs.
std::string HistoryCsv(const KalmanRun& run) {
  std::string csv =
      "# ldvcal calibrate --method " + run.result.method +
      ": time history of the estimates (paper Figs. 4, 9). heading_misalignment > 0: LDV forward "
      "axis counter-clockwise of the IMU's; tilt_error = true - design tilt; sigmas are 1-sigma "
      "from the filter covariance; ins_heading_sigma is the INS attitude error phi_U\n"
      "time_s,heading_misalignment_deg,heading_misalignment_sigma_deg,tilt_error_deg,tilt_error_sigma_deg,"
      "ins_heading_sigma_deg,position_sigma_e_m,position_sigma_n_m,gyro_bias_x_dph,gyro_bias_y_dph,"
      "gyro_bias_z_dph\n";
  for (const KalmanHistoryRow& h : run.history) {
    csv += Number(h.time_s) + "," + Number(h.heading_misalignment_rad * kRadToDeg) + "," +
           Number(h.heading_sigma_rad * kRadToDeg) + "," + Number(h.tilt_error_rad * kRadToDeg) + "," +
           Number(h.tilt_sigma_rad * kRadToDeg) + "," + Number(h.attitude_sigma_rad.z() * kRadToDeg) + "," +
           Number(h.position_sigma_m.x()) + "," + Number(h.position_sigma_m.y()) + "," +
           Number(h.gyro_bias_b_radps.x() / kDphToRadps) + "," + Number(h.gyro_bias_b_radps.y() / kDphToRadps) +
           "," + Number(h.gyro_bias_b_radps.z() / kDphToRadps) + "\n";
  }
  return csv;
}

std::string DefaultHistoryPath(const std::string& out) {
  const std::filesystem::path path(out);
  return (path.parent_path() / (path.stem().string() + "_history.csv")).string();
}

void PrintResult(const CalibrationResult& result) {
  std::printf("method %s (%.2f s)\n", result.method.c_str(), result.runtime_s);
  for (const CalibrationParameter& p : result.parameters) {
    std::printf("  %-26s %12.6f +- %.6f%s\n", p.name.c_str(), p.value, p.sigma,
                p.observable ? "" : "  (not observable on this drive)");
  }
  for (const std::string& w : result.warnings) std::fprintf(stderr, "ldvcal calibrate: warning: %s\n", w.c_str());
}

std::string CommandLine(const CalibrateOptions& o) {
  std::string line = "ldvcal calibrate";
  for (const std::string& d : o.directories) line += " " + d;
  line += " --method " + o.method + " --out " + o.out;
  if (!o.config.empty()) line += " --config " + o.config;
  if (!o.report.empty()) line += " --report " + o.report;
  return line;
}

// --report DIR: the calibration report of *inputs (its dataset, label and method-specific series
// set by the caller) with the run's command line, result and configuration echo.
void WriteReport(const CalibrateOptions& options, const CalibrateConfig& config, const CalibrationResult& result,
                 const std::string& echo, report::CalibrationReportInputs* inputs) {
  inputs->command_line = CommandLine(options);
  inputs->result = result;
  inputs->configuration_text = echo;
  report::ReportOptions report_options;
  report_options.filter = config.kalman;  // for the convergence curves of a smoother or fixed-point run
  ProgressBar bar("report", options.quiet);
  const report::ReportOutcome outcome = report::WriteCalibrationReport(options.report, *inputs, report_options, bar.Callback());
  bar.Finish();
  if (!outcome.figure_error.empty()) {
    throw InputError::In(options.report, "figures not drawn: " + outcome.figure_error +
                                             " (report.md, the figure data and the .gp scripts are written)");
  }
  if (!options.quiet) std::printf("wrote the report %s\n", outcome.report_path.c_str());
}

// The dataset of a directory as calibrate reads it, its reader's warnings printed.
Dataset ReadForCalibration(const std::string& directory, const CalibrateOptions& options) {
  // truth.csv, the simulated true trajectory, is used only by the report (the true speed in the
  // LDV speed figure); no estimator reads it, and it is the largest file of a simulated drive
  // (about half the reading time of paper-sim, issue #5). truth.yaml is read either way.
  DatasetReadOptions read_options;
  read_options.read_truth_trajectory = !options.report.empty();
  Dataset dataset = ReadDataset(directory, read_options);
  for (const std::string& w : dataset.warnings) {
    if (!options.quiet) std::fprintf(stderr, "ldvcal calibrate: warning: %s\n", w.c_str());
  }
  return dataset;
}

// The plausibility checks (issue #14, docs/inspect.md) of the dataset as read: an error stops the
// calibration with its one line before anything is written; warnings go to stderr (always, as
// the poor-observability ones, once the calibration has succeeded: a failure is one line) and
// into calibration.json's warnings and the report.
void CheckDataset(const Dataset& dataset, const std::string& directory, const CalibrateOptions& options,
                  std::vector<std::string>* warnings) {
  if (options.no_inspect) return;
  InspectionOptions inspection_options;
  inspection_options.files = FilesOf(directory);
  const InspectionReport inspection = InspectDataset(dataset, inspection_options);
  const std::vector<const CheckResult*> errors = inspection.WithStatus(CheckStatus::kError);
  if (!errors.empty()) {
    std::string more;
    if (errors.size() > 1) more = " (and " + std::to_string(errors.size() - 1) + " more: ldvcal inspect " + directory + ")";
    throw InputError(errors.front()->message + more);
  }
  for (const CheckResult* w : inspection.WithStatus(CheckStatus::kWarning)) warnings->push_back(w->message);
}

// The configuration's overrides applied to the dataset as read; the configuration echo returned,
// the keys that do not apply on this dataset into *warnings.
std::string ConfigureDataset(const CalibrateConfig& config, Dataset* dataset, std::vector<std::string>* warnings) {
  // The echo shows the dataset's own noise figures where the configuration overrides none.
  // ... and where the DGPS sigma keys apply on this dataset's fixes (issue #14 item 5).
  std::string echo = FormatConfigEcho(config, DescribeCalibrateConfig(config, *dataset));
  for (const std::string& w : NotAppliedConfigKeys(config, *dataset)) warnings->push_back(w);
  dataset->config = ApplySensorOverrides(config.overrides, dataset->config);
  ApplyDataOverrides(config.overrides, dataset);
  return echo;
}

// One dataset as calibrate uses it: read, checked, the configuration's overrides applied; its
// data and configuration warnings into *warnings, the configuration echo returned.
Dataset PrepareDataset(const std::string& directory, const CalibrateOptions& options, const CalibrateConfig& config,
                       std::vector<std::string>* warnings, std::string* echo) {
  Dataset dataset = ReadForCalibration(directory, options);
  CheckDataset(dataset, directory, options, warnings);
  *echo = ConfigureDataset(config, &dataset, warnings);
  return dataset;
}

// Thrown by the progress callback of a filter started beside the checks once they failed.
struct FilterAbandoned {};

std::string TrajectoryPath(const std::string& out, const std::string& suffix) {
  const std::filesystem::path out_path(out);
  return (out_path.parent_path() / (out_path.stem().string() + "_trajectory" + suffix + ".csv")).string();
}

void PrintJoint(const JointSmootherRun& run) {
  const JointCalibration& joint = *run.result.joint;
  std::printf("joint calibration of %zu drives: %d Ceres iterations%s\n", run.drives.size(), run.iterations,
              run.converged ? "" : " (not converged)");
  for (size_t i = 0; i < run.drives.size(); ++i) {
    const JointDriveSummary& d = joint.drives[i];
    std::printf("  drive %zu %s: %.1f km", i + 1, d.label.c_str(), d.distance_km);
    for (const char* name : {"heading_misalignment_deg", "tilt_error_deg"}) {
      if (const CalibrationParameter* p = run.drives[i].alone.result.Find(name)) {
        std::printf("  %s alone %.6f +- %.6f", name, p->value, p->sigma);
      }
    }
    std::printf("\n");
  }
  std::printf("agreement: %s\n", joint.agreement.verdict.c_str());
}

// A joint calibration of several drives (docs/joint-calibration.md): one problem, the LDV
// parameters shared; the files as for one drive, a trajectory per drive.
int RunJointCalibrate(const CalibrateOptions& options, const CalibrateConfig& config) {
  if (options.method != "smoother") {
    throw InputError("calibrate: several drives are calibrated jointly by --method smoother only (not " +
                     options.method + ")");
  }
  if (!options.history.empty()) throw InputError("--history: method smoother has no time history");
  std::vector<Dataset> datasets;
  datasets.reserve(options.directories.size());
  std::vector<std::string> data_warnings;
  std::string echo;
  for (const std::string& directory : options.directories) {
    std::vector<std::string> warnings;
    datasets.push_back(PrepareDataset(directory, options, config, &warnings, &echo));
    for (const std::string& w : warnings) data_warnings.push_back("drive " + directory + ": " + w);
  }
  if (!options.quiet) std::fprintf(stderr, "%s", echo.c_str());
  std::vector<const Dataset*> drives;
  for (const Dataset& d : datasets) drives.push_back(&d);
  ProgressBar bar("calibrate smoother (joint)", options.quiet);
  JointSmootherRun run = RunJointSmoother(drives, options.directories, config.smoother, config.joint, bar.Callback());
  bar.Finish();
  CalibrationResult& result = run.result;
  result.warnings.insert(result.warnings.begin(), data_warnings.begin(), data_warnings.end());

  AtomicFile json(options.out);
  json.Write(CalibrationToJson(result));
  std::vector<std::unique_ptr<AtomicFile>> trajectories;
  std::string trajectory_paths;
  for (size_t i = 0; i < run.drives.size(); ++i) {
    const std::string path = TrajectoryPath(options.out, "_" + std::to_string(i + 1));
    trajectories.push_back(std::make_unique<AtomicFile>(path));
    trajectories.back()->Write(TrajectoryCsv(run.drives[i].joint));
    trajectory_paths += (i == 0 ? "" : ", ") + path;
  }
  json.Commit();
  for (auto& t : trajectories) t->Commit();

  if (!options.quiet) {
    PrintResult(result);
    PrintJoint(run);
    std::printf("wrote %s and %s\n", options.out.c_str(), trajectory_paths.c_str());
  } else {
    for (const std::string& w : data_warnings) std::fprintf(stderr, "ldvcal calibrate: warning: %s\n", w.c_str());
    if (!result.joint->agreement.consistent) {
      std::fprintf(stderr, "ldvcal calibrate: warning: %s\n", result.joint->agreement.verdict.c_str());
    }
  }
  for (const std::string& w : report::PoorlyObservableWarnings(result)) {
    std::fprintf(stderr, "ldvcal calibrate: warning: %s\n", w.c_str());
  }
  if (!options.report.empty()) {
    // The report of the last drive (the mounting a per-drive block reports) with the joint
    // result and its §3.1.
    report::CalibrationReportInputs inputs;
    inputs.dataset = &datasets.back();
    inputs.dataset_label =
        options.directories.back() + " (the last of " + std::to_string(datasets.size()) + " drives calibrated jointly)";
    inputs.residuals = run.drives.back().joint.residuals;
    inputs.estimated_track = run.drives.back().joint.trajectory;
    WriteReport(options, config, result, echo, &inputs);
  }
  return 0;
}

int RunCalibrate(const CalibrateOptions& options) {
  const bool kalman = options.method == "kf" || options.method == "kf-veldiff";
  if (!kalman && !options.history.empty()) {
    throw InputError("--history: method " + options.method + " has no time history");
  }
  CalibrateConfig config;  // the defaults without --config
  if (!options.config.empty()) config = ReadCalibrateConfig(options.config);
  if (options.directories.size() > 1) return RunJointCalibrate(options, config);
  const std::string& directory = options.directories.front();
  std::vector<std::string> inspection_warnings;
  std::string echo;
  // The smoother's start from the filter (its critical path before the first solve,
  // docs/results.md "Speed, session 9") runs beside the checks: on a copy of the dataset as read
  // the checks see what they would see first, while the filter reads the configured dataset, as
  // RunSmoother would. A failed check abandons the filter and stops with the same line.
  const bool filter_beside_checks = options.method == "smoother" &&
                                    config.smoother.initialization == SmootherInitialization::kKalmanFilter &&
                                    config.smoother.num_threads > 1;
  Dataset dataset = ReadForCalibration(directory, options);
  std::atomic<bool> abandon_filter{false};
  std::future<SmootherInitialGuess> filter_start;  // destroyed (joined) before the dataset it reads
  if (filter_beside_checks) {
    std::optional<Dataset> as_read;
    if (!options.no_inspect) as_read = dataset;
    std::vector<std::string> config_warnings;
    echo = ConfigureDataset(config, &dataset, &config_warnings);
    filter_start = std::async(std::launch::async, [&dataset, &abandon_filter] {
      return KalmanFilterStart(dataset, [&abandon_filter](double) {
        if (abandon_filter.load()) throw FilterAbandoned{};
      });
    });
    try {
      if (as_read) CheckDataset(*as_read, directory, options, &inspection_warnings);
    } catch (...) {
      abandon_filter = true;
      throw;
    }
    inspection_warnings.insert(inspection_warnings.end(), config_warnings.begin(), config_warnings.end());
  } else {
    CheckDataset(dataset, directory, options, &inspection_warnings);
    echo = ConfigureDataset(config, &dataset, &inspection_warnings);
  }
  if (!options.quiet) std::fprintf(stderr, "%s", echo.c_str());

  CalibrationResult result;
  std::string history_csv;
  std::vector<KalmanHistoryRow> kalman_history;
  SmootherRun smoother_run;
  if (kalman) {
    KalmanOptions kalman_options = config.kalman;
    kalman_options.variant =
        options.method == "kf" ? KalmanVariant::kPaperA : KalmanVariant::kVelocityDifferenceC;
    ProgressBar bar("calibrate " + options.method, options.quiet);
    const KalmanRun run = RunKalmanCalibration(dataset, kalman_options, bar.Callback());
    bar.Finish();
    result = run.result;
    history_csv = HistoryCsv(run);
    kalman_history = run.history;
  } else if (options.method == "fixed-point") {
    result = CalibrateFixedPoint(dataset);
  } else {  // "smoother"
    const SmootherOptions& smoother_options = config.smoother;
    ProgressBar bar("calibrate smoother", options.quiet);
    // The program's allocator policy (allocator_tuning.h): long drives give back the solves'
    // free heap pages as they go, at the page faults' cost.
    const double drive_s = dataset.imu.empty() ? 0.0 : dataset.imu.back().time_s - dataset.imu.front().time_s;
    const PeriodicMallocTrim trim(drive_s >= kPeriodicTrimMinDrive_s);
    smoother_run = filter_start.valid()
                       ? RunSmoother(dataset, smoother_options, std::move(filter_start), bar.Callback())
                       : RunSmoother(dataset, smoother_options, bar.Callback());
    bar.Finish();
    result = smoother_run.result;
  }

  result.warnings.insert(result.warnings.begin(), inspection_warnings.begin(), inspection_warnings.end());

  // Everything is computed: write both files, committing only when both are complete.
  AtomicFile json(options.out);
  json.Write(CalibrationToJson(result));
  std::unique_ptr<AtomicFile> history;
  const std::string history_path = options.history.empty() ? DefaultHistoryPath(options.out) : options.history;
  if (kalman) {
    history = std::make_unique<AtomicFile>(history_path);
    history->Write(history_csv);
  }
  std::unique_ptr<AtomicFile> trajectory;
  const std::string trajectory_path = TrajectoryPath(options.out, "");
  if (options.method == "smoother") {
    trajectory = std::make_unique<AtomicFile>(trajectory_path);
    trajectory->Write(TrajectoryCsv(smoother_run));
  }
  json.Commit();
  if (history) history->Commit();
  if (trajectory) trajectory->Commit();

  if (!options.quiet) {
    PrintResult(result);
    if (options.method == "smoother") PrintResiduals(smoother_run);
    std::printf("wrote %s%s%s\n", options.out.c_str(), history ? (" and " + history_path).c_str() : "",
                trajectory ? (" and " + trajectory_path).c_str() : "");
  }
  if (options.quiet) {  // the data and configuration warnings, printed even with --quiet
    for (const std::string& w : inspection_warnings) std::fprintf(stderr, "ldvcal calibrate: warning: %s\n", w.c_str());
  }
  // Issue #8: never a silent number. Printed even with --quiet.
  for (const std::string& w : report::PoorlyObservableWarnings(result)) {
    std::fprintf(stderr, "ldvcal calibrate: warning: %s\n", w.c_str());
  }

  if (!options.report.empty()) {
    report::CalibrationReportInputs inputs;
    inputs.dataset = &dataset;
    inputs.dataset_label = directory;
    if (kalman) {
      inputs.filter_history = kalman_history;
      inputs.filter_method = options.method;
    } else if (options.method == "smoother") {
      inputs.residuals = smoother_run.residuals;
      inputs.estimated_track = smoother_run.trajectory;
    }
    WriteReport(options, config, result, echo, &inputs);
  }
  return 0;
}

}  // namespace

void AddCalibrateCommand(CLI::App& app, int* exit_code) {
  auto options = std::make_shared<CalibrateOptions>();
  CLI::App* sub = app.add_subcommand(
      "calibrate", "Estimate the LDV heading misalignment and beam tilt error of a dataset and write "
                   "calibration.json (kf: the paper's method A; kf-veldiff: method C; fixed-point: "
                   "method B; smoother: the batch least-squares solution)");
  sub->add_option("DIR", options->directories,
                  "dataset directory (imu.csv, ldv.csv, gnss.csv or *.pos, dataset.yaml); several: one joint "
                  "calibration of the drives of one vehicle (--method smoother; docs/joint-calibration.md)")
      ->required()
      ->check(CLI::ExistingDirectory);
  sub->add_option("--method", options->method, "smoother, kf, kf-veldiff or fixed-point")
      ->required()
      ->check(CLI::IsMember({"smoother", "kf", "kf-veldiff", "fixed-point"}));
  sub->add_option("--out", options->out, "calibration.json to write (SPEC §5)")->required();
  sub->add_option("--history", options->history,
                  "CSV of the filter's estimates and sigmas over time (kf, kf-veldiff; default "
                  "<out stem>_history.csv beside --out)");
  sub->add_option("--config", options->config,
                  "calibrate.yaml: what to estimate, node interval, noise overrides, robust loss, lever arms "
                  "(docs/configuration.md); echoed on start")
      ->check(CLI::ExistingFile);
  sub->add_option("--report", options->report,
                  "write the calibration report to this directory: report.md, PNG figures, their data and "
                  "gnuplot scripts (docs/report.md; needs gnuplot)");
  sub->add_flag("--no-inspect", options->no_inspect,
                "skip the plausibility checks of `ldvcal inspect` that run first (docs/inspect.md); an "
                "implausible dataset is then calibrated as it is");
  sub->add_flag("--quiet", options->quiet,
                "no progress bar, no configuration echo, no summary (poor-observability warnings still)");
  sub->callback([options, exit_code] { *exit_code = RunCalibrate(*options); });
}

}  // namespace ldvcal::cli
