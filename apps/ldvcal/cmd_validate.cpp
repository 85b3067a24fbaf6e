// ldvcal validate: dead reckoning of another drive with a given calibration, its error against
// DGPS beside the error the calibration's covariance (and the drive's declared sensor errors)
// predict (SPEC §4; ldvcal/evaluation/validation.h, docs/validation.md). Writes
// validation_summary.json, validation_track.csv and the figure validation.png (gnuplot script
// validation.gp beside it) in --out.

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <system_error>

#include "commands.h"
#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/evaluation/validation.h"
#include "ldvcal/io/atomic_file.h"
#include "ldvcal/io/calibration_json.h"
#include "ldvcal/io/dataset.h"
#include "ldvcal/report/gnuplot.h"
#include "progress_bar.h"

namespace ldvcal::cli {
namespace {

struct ValidateCliOptions {
  std::string directory;
  std::string calibration;
  std::string out;
  bool single_beam = false;
  bool beam_plane = false;
  bool dgps_height = false;
  bool calibration_only = false;
  bool no_figure = false;
  std::string gnuplot = "gnuplot";
  bool quiet = false;
};

using Json = nlohmann::ordered_json;

std::string Number(double value) {
  if (!std::isfinite(value)) return "nan";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.10g", value);
  return buffer;
}

Json JsonNumber(double value) { return std::isfinite(value) ? Json(value) : Json(nullptr); }

std::string TrackCsv(const evaluation::ValidationResult& v) {
  std::string csv =
      "# ldvcal validate: dead-reckoned antenna minus DGPS (East/North m) at DGPS epochs, beside the predicted "
      "error: sigma_h = sqrt(trace P) (the RMS of the horizontal error), r95 = radius holding it with "
      "probability 0.95; total = calibration + sensors (IMU biases, ARW, LDV noise) + DGPS fix; "
      "calibration_error = DR with this calibration minus DR with the true one (simulated drives; nan "
      "otherwise). docs/validation.md\n"
      "time_s,distance_m,error_e_m,error_n_m,horizontal_error_m,sigma_h_m,r95_m,sigma_h_calibration_m,"
      "r95_calibration_m,sigma_h_sensors_m,sigma_h_dgps_m,calibration_error_e_m,calibration_error_n_m,"
      "calibration_error_m\n";
  for (const evaluation::ValidationRow& r : v.rows) {
    csv += Number(r.time_s) + "," + Number(r.distance_m) + "," + Number(r.error_en_m.x()) + "," +
           Number(r.error_en_m.y()) + "," + Number(r.horizontal_error_m) + "," + Number(r.total.sigma_h_m) + "," +
           Number(r.total.r95_m) + "," + Number(r.calibration.sigma_h_m) + "," + Number(r.calibration.r95_m) + "," +
           Number(r.sigma_h_sensors_m) + "," + Number(r.sigma_h_dgps_m) + "," + Number(r.calibration_error_en_m.x()) +
           "," + Number(r.calibration_error_en_m.y()) + "," + Number(r.calibration_error_en_m.norm()) + "\n";
  }
  return csv;
}

std::string SummaryJson(const evaluation::ValidationResult& v, const CalibrationResult& calibration,
                        const ValidateCliOptions& o, bool figure) {
  const DeadReckoningSummary& s = v.dead_reckoning.summary;
  const evaluation::ValidationRow& last = v.rows.back();
  // The predicted error at the epoch of the largest actual one.
  const evaluation::ValidationRow* at_max = &v.rows.front();
  for (const evaluation::ValidationRow& r : v.rows) {
    if (r.horizontal_error_m > at_max->horizontal_error_m) at_max = &r;
  }
  Json j;
  j["dataset"] = o.directory;
  j["calibration_file"] = o.calibration;
  j["calibration_method"] = calibration.method;
  const LdvCalibration& a = v.applied;
  j["applied"] = {{"heading_misalignment_deg", a.heading_misalignment_rad * kRadToDeg},
                  {"pitch_misalignment_deg", a.pitch_misalignment_rad * kRadToDeg},
                  {"roll_misalignment_deg", a.roll_misalignment_rad * kRadToDeg},
                  {"tilt_error_beam1_deg", a.tilt_error_beam1_rad * kRadToDeg},
                  {"tilt_error_beam2_deg", a.tilt_error_beam2_rad * kRadToDeg},
                  {"ldv_lever_arm_b_m", {a.lever_arm_b_m.x(), a.lever_arm_b_m.y(), a.lever_arm_b_m.z()}},
                  {"ldv_time_offset_s", a.time_offset_s}};
  j["velocity_model"] = LdvVelocityModelName(s.velocity_model);
  j["height_source"] = o.dgps_height ? "dgps" : "dead-reckoned";
  j["alignment_gyro_bias_source"] = "alignment";
  j["actual"] = {{"start_time_s", s.start_time_s},
                 {"end_time_s", s.end_time_s},
                 {"distance_m", s.distance_m},
                 {"max_horizontal_error_m", s.max_horizontal_error_m},
                 {"max_error_time_s", s.max_error_time_s},
                 {"final_horizontal_error_m", s.final_horizontal_error_m},
                 {"max_error_percent_of_distance", s.max_error_percent},
                 {"final_error_percent_of_distance", s.final_error_percent}};
  const double percent = last.distance_m > 0.0 ? 100.0 / last.distance_m : std::nan("");
  j["predicted"] = {{"sensor_errors_included", !o.calibration_only},
                    {"final_time_s", last.time_s},
                    {"final_sigma_h_m", last.total.sigma_h_m},
                    {"final_r95_m", last.total.r95_m},
                    {"final_sigma_h_percent_of_distance", JsonNumber(last.total.sigma_h_m * percent)},
                    {"final_sigma_h_calibration_m", last.calibration.sigma_h_m},
                    {"final_r95_calibration_m", last.calibration.r95_m},
                    {"final_sigma_h_sensors_m", last.sigma_h_sensors_m},
                    {"final_sigma_h_dgps_m", last.sigma_h_dgps_m},
                    {"at_max_error_time_s", at_max->time_s},
                    {"at_max_error_sigma_h_m", at_max->total.sigma_h_m},
                    {"at_max_error_r95_m", at_max->total.r95_m},
                    {"within_r95", JsonNumber(v.within_r95)}};
  const evaluation::ValidationComparison& c = v.final_epoch;
  j["comparison"] = {{"time_s", c.time_s},
                     {"horizontal_error_m", c.horizontal_error_m},
                     {"normalized_error", JsonNumber(c.normalized_error)},
                     {"nees", JsonNumber(c.nees)}};
  if (v.has_truth) {
    j["calibration_part"] = {{"error_m", JsonNumber(c.calibration_error_m)},
                             {"sigma_h_m", last.calibration.sigma_h_m},
                             {"normalized_error", JsonNumber(c.calibration_normalized_error)},
                             {"nees", JsonNumber(c.calibration_nees)}};
  } else {
    j["calibration_part"] = nullptr;
  }
  Json params = Json::array();
  for (const evaluation::PropagatedParameter& p : v.parameters) {
    params.push_back({{"name", p.name},
                      {"sigma", p.sigma},
                      {"final_sensitivity_e_m", p.final_sensitivity_en_m.x()},
                      {"final_sensitivity_n_m", p.final_sensitivity_en_m.y()}});
  }
  j["propagated_parameters"] = params;
  j["ignored_parameters"] = v.ignored_parameters;
  j["dead_reckoning_runs"] = v.dead_reckoning_runs;
  j["figure"] = figure ? Json("validation.png") : Json(nullptr);
  return j.dump(2) + "\n";
}

// gnuplot script of the figure (data: validation_track.csv), as the report draws its figures.
std::string FigureScript(bool has_truth) {
  std::string gp =
      "# Written by ldvcal validate (docs/validation.md); re-plot with: gnuplot validation.gp\n"
      "set datafile separator ','\n"
      "set terminal pngcairo size 1000,600 font 'DejaVu Sans,10'\n"
      "set output 'validation.png'\n"
      "set grid\n"
      "set title \"Dead-reckoning error against DGPS and the predicted error\"\n"
      "set xlabel 'time (s)'\n"
      "set ylabel 'horizontal error (m)'\n"
      "set logscale y\n"
      "set key bottom right noenhanced\n"
      "set format y '%g'\n"
      "set yrange [0.01:*]\n"
      "plot 'validation_track.csv' every ::1 using 1:($5 > 0 ? $5 : NaN) with lines lw 2 lc rgb '#000000' "
      "title 'actual |DR - DGPS|', \\\n"
      "     '' every ::1 using 1:7 with lines lw 2 lc rgb '#d62728' title 'predicted r95 (all)', \\\n"
      "     '' every ::1 using 1:6 with lines dt 2 lc rgb '#d62728' title 'predicted sigma_h (all)', \\\n"
      "     '' every ::1 using 1:9 with lines lw 2 lc rgb '#1f77b4' title 'predicted r95 (calibration)'";
  if (has_truth) {
    gp += ", \\\n     '' every ::1 using 1:($14 > 0 ? $14 : NaN) with lines lc rgb '#2ca02c' "
          "title '|DR(calibration) - DR(truth)|'";
  }
  return gp + "\n";
}

int RunValidate(const ValidateCliOptions& o) {
  if (o.single_beam && o.beam_plane) throw InputError("--single-beam and --beam-plane exclude each other");
  const Dataset dataset = ReadDataset(o.directory);
  const CalibrationResult calibration = ReadCalibrationJson(o.calibration);
  evaluation::ValidationOptions options;
  if (o.single_beam) options.dead_reckoning.velocity_model = LdvVelocityModel::kSingleBeam;
  if (o.beam_plane) options.dead_reckoning.velocity_model = LdvVelocityModel::kJanusBeamPlane;
  if (o.dgps_height) options.dead_reckoning.height_source = HeightSource::kDgps;
  options.include_sensor_errors = !o.calibration_only;

  evaluation::ValidationResult v;
  {
    ProgressBar bar("validate", o.quiet);
    v = evaluation::Validate(dataset, calibration, options, bar.Callback());
  }

  std::error_code error;
  std::filesystem::create_directories(o.out, error);
  if (error) throw InputError::In(o.out, "cannot create directory: " + error.message());
  const std::filesystem::path dir(o.out);
  const bool figure = !o.no_figure;
  AtomicFile summary((dir / "validation_summary.json").string());
  summary.Write(SummaryJson(v, calibration, o, figure));
  AtomicFile track((dir / "validation_track.csv").string());
  track.Write(TrackCsv(v));
  AtomicFile script((dir / "validation.gp").string());
  script.Write(FigureScript(v.has_truth));
  summary.Commit();
  track.Commit();
  script.Commit();

  if (!o.quiet) {
    const DeadReckoningSummary& s = v.dead_reckoning.summary;
    const evaluation::ValidationRow& last = v.rows.back();
    const evaluation::ValidationComparison& c = v.final_epoch;
    std::printf("validation of %s (%s) on %s: %.1f km in %.2f h, %s\n", o.calibration.c_str(),
                calibration.method.c_str(), o.directory.c_str(), s.distance_m / 1000.0,
                (s.end_time_s - s.start_time_s) / kSecondsPerHour, LdvVelocityModelName(s.velocity_model));
    std::printf("  actual:    max %.2f m (%.4f %% of distance, at %.0f s), final %.2f m (%.4f %%)\n",
                s.max_horizontal_error_m, s.max_error_percent, s.max_error_time_s, s.final_horizontal_error_m,
                s.final_error_percent);
    std::printf("  predicted: final sigma_h %.2f m, r95 %.2f m (calibration %.2f m, sensors %.2f m, DGPS %.2f m)%s\n",
                last.total.sigma_h_m, last.total.r95_m, last.calibration.sigma_h_m, last.sigma_h_sensors_m,
                last.sigma_h_dgps_m, o.calibration_only ? " [calibration and DGPS only]" : "");
    std::printf("  final error / sigma_h %.2f, NEES %.2f (2 dof); %.0f %% of the track within r95\n",
                c.normalized_error, c.nees, 100.0 * v.within_r95);
    if (v.has_truth) {
      std::printf("  calibration part (DR with the true calibration as reference): %.3f m, / sigma_h %.2f, NEES %.2f\n",
                  c.calibration_error_m, c.calibration_normalized_error, c.calibration_nees);
    }
  }

  if (figure) {
    std::error_code stale;
    std::filesystem::remove(dir / "validation.png", stale);  // an old figure must not pass for this one
    const report::GnuplotStatus status = report::RunGnuplot(o.gnuplot, o.out, "validation.gp");
    std::error_code size_error;
    const auto bytes = std::filesystem::file_size(dir / "validation.png", size_error);
    if (!status.ok || size_error || bytes == 0) {
      throw InputError::In(o.out, "figure not drawn: " +
                                      (status.ok ? std::string("validation.gp ran but wrote no validation.png")
                                                 : status.message) +
                                      " (validation_summary.json, validation_track.csv and validation.gp are "
                                      "written; --no-figure skips it)");
    }
  }
  if (!o.quiet) {
    std::printf("wrote validation_summary.json, validation_track.csv%s in %s\n",
                figure ? ", validation.png" : "", o.out.c_str());
  }
  return 0;
}

}  // namespace

void AddValidateCommand(CLI::App& app, int* exit_code) {
  auto options = std::make_shared<ValidateCliOptions>();
  CLI::App* sub = app.add_subcommand(
      "validate", "Dead-reckon another drive with a calibration and compare its error against DGPS with the "
                  "error the calibration's covariance and the drive's sensor errors predict");
  sub->add_option("DIR", options->directory, "dataset directory of the validation drive")
      ->required()
      ->check(CLI::ExistingDirectory);
  sub->add_option("--calibration", options->calibration, "calibration.json (ldvcal calibrate --out), with covariance")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--out", options->out,
                  "output directory (created if missing): validation_summary.json, validation_track.csv, "
                  "validation.png, validation.gp")
      ->required();
  sub->add_flag("--single-beam", options->single_beam, "beam 1 alone (as deadreckon --single-beam)");
  sub->add_flag("--beam-plane", options->beam_plane, "both beam-plane components (as deadreckon --beam-plane)");
  sub->add_flag("--dgps-height", options->dgps_height, "height from DGPS (as deadreckon --dgps-height)");
  sub->add_flag("--calibration-only", options->calibration_only,
                "predict only the calibration's part and the DGPS fix (leave out the drive's IMU biases, angle "
                "random walk and LDV noise)");
  sub->add_flag("--no-figure", options->no_figure, "do not run gnuplot (validation.gp is still written)");
  sub->add_option("--gnuplot", options->gnuplot, "gnuplot program (default gnuplot, looked up on PATH)");
  sub->add_flag("--quiet", options->quiet, "print nothing");
  sub->callback([options, exit_code] { *exit_code = RunValidate(*options); });
}

}  // namespace ldvcal::cli
