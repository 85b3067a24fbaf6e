// ldvcal deadreckon: LDV + gyro dead reckoning from the end of the static alignment with a
// calibration.json applied, compared with DGPS (SPEC §4); prints and writes the error summary
// (deadreckon_summary.json) and the error time series (deadreckon_errors.csv).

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
#include "ldvcal/ins/dead_reckoning.h"
#include "ldvcal/io/atomic_file.h"
#include "ldvcal/io/calibration_json.h"
#include "ldvcal/io/dataset.h"

namespace ldvcal::cli {
namespace {

struct DeadreckonOptions {
  std::string directory;
  std::string calibration;
  std::string out;
  bool single_beam = false;
  bool beam_plane = false;
  bool dgps_height = false;
  bool no_calibrated_gyro_bias = false;
  bool quiet = false;
};

std::string Number(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.10g", value);
  return buffer;
}

std::string ErrorsCsv(const DeadReckoningResult& result) {
  std::string csv =
      "# ldvcal deadreckon: dead-reckoned antenna position minus DGPS, East/North metres, at DGPS "
      "epochs; distance_m is the dead-reckoned path length since the start\n"
      "time_s,distance_m,error_e_m,error_n_m,horizontal_error_m\n";
  for (const DeadReckoningErrorRow& r : result.errors) {
    csv += Number(r.time_s) + "," + Number(r.distance_m) + "," + Number(r.error_en_m.x()) + "," +
           Number(r.error_en_m.y()) + "," + Number(r.horizontal_error_m) + "\n";
  }
  return csv;
}

std::string SummaryJson(const DeadReckoningResult& result, const CalibrationResult& calibration,
                        const LdvCalibration& applied, const std::string& calibration_path, bool dgps_height,
                        bool gyro_bias_from_calibration) {
  const DeadReckoningSummary& s = result.summary;
  nlohmann::ordered_json j;
  j["calibration_file"] = calibration_path;
  j["calibration_method"] = calibration.method;
  j["applied"] = {{"heading_misalignment_deg", applied.heading_misalignment_rad * kRadToDeg},
                  {"pitch_misalignment_deg", applied.pitch_misalignment_rad * kRadToDeg},
                  {"roll_misalignment_deg", applied.roll_misalignment_rad * kRadToDeg},
                  {"tilt_error_beam1_deg", applied.tilt_error_beam1_rad * kRadToDeg},
                  {"tilt_error_beam2_deg", applied.tilt_error_beam2_rad * kRadToDeg},
                  {"ldv_lever_arm_b_m", {applied.lever_arm_b_m.x(), applied.lever_arm_b_m.y(), applied.lever_arm_b_m.z()}},
                  {"ldv_time_offset_s", applied.time_offset_s}};
  j["velocity_model"] = LdvVelocityModelName(s.velocity_model);
  j["height_source"] = dgps_height ? "dgps" : "dead-reckoned";
  j["start_time_s"] = s.start_time_s;
  j["end_time_s"] = s.end_time_s;
  j["distance_m"] = s.distance_m;
  j["max_horizontal_error_m"] = s.max_horizontal_error_m;
  j["max_error_time_s"] = s.max_error_time_s;
  j["final_horizontal_error_m"] = s.final_horizontal_error_m;
  j["max_error_percent_of_distance"] = s.max_error_percent;
  j["final_error_percent_of_distance"] = s.final_error_percent;
  j["ldv_samples_used"] = s.ldv_samples_used;
  j["ldv_dropouts"] = s.ldv_dropouts;
  j["dgps_epochs"] = s.dgps_epochs;
  j["alignment_heading_sigma_deg"] = result.alignment.heading_sigma_rad * kRadToDeg;
  j["alignment_gyro_bias_source"] = gyro_bias_from_calibration ? "calibration" : "alignment";
  return j.dump(2) + "\n";
}

int RunDeadreckon(const DeadreckonOptions& options) {
  if (options.single_beam && options.beam_plane) {
    throw InputError("--single-beam and --beam-plane exclude each other");
  }
  const Dataset dataset = ReadDataset(options.directory);
  const CalibrationResult calibration = ReadCalibrationJson(options.calibration);
  DeadReckoningOptions dr_options;
  if (options.single_beam) dr_options.velocity_model = LdvVelocityModel::kSingleBeam;
  if (options.beam_plane) dr_options.velocity_model = LdvVelocityModel::kJanusBeamPlane;
  if (options.dgps_height) dr_options.height_source = HeightSource::kDgps;
  // The lever arm is the calibration's only if it estimated one (calibration.json names it).
  LdvCalibration applied = calibration.calibration;
  if (calibration.Find("ldv_lever_arm_x_m")) {
    dr_options.lever_arm_source = LeverArmSource::kCalibration;
  } else {
    applied.lever_arm_b_m = dataset.config.ldv.lever_arm_b_m;
  }
  // A gyro bias estimated over the drive (the smoother's) replaces the static alignment's own:
  // at rest the East bias is indistinguishable from a heading error eps_E / (Omega cos L)
  // (0.043 deg for 0.01 deg/h at 28 deg N), which would dominate the dead-reckoning error.
  const bool gyro_bias_from_calibration =
      !options.no_calibrated_gyro_bias && UseCalibratedGyroBias(calibration, &dr_options);
  const DeadReckoningResult result = DeadReckon(dataset, applied, dr_options);

  std::error_code error;
  std::filesystem::create_directories(options.out, error);
  if (error) throw InputError::In(options.out, "cannot create directory: " + error.message());
  const std::string summary_path = (std::filesystem::path(options.out) / "deadreckon_summary.json").string();
  const std::string errors_path = (std::filesystem::path(options.out) / "deadreckon_errors.csv").string();
  AtomicFile summary_file(summary_path), errors_file(errors_path);
  summary_file.Write(SummaryJson(result, calibration, applied, options.calibration, options.dgps_height,
                                 gyro_bias_from_calibration));
  errors_file.Write(ErrorsCsv(result));
  summary_file.Commit();
  errors_file.Commit();

  if (!options.quiet) {
    const DeadReckoningSummary& s = result.summary;
    std::printf("dead reckoning (%s, calibration %s from %s): %.1f km in %.2f h\n",
                LdvVelocityModelName(s.velocity_model), calibration.method.c_str(), options.calibration.c_str(),
                s.distance_m / 1000.0, (s.end_time_s - s.start_time_s) / kSecondsPerHour);
    std::printf("  alignment: gyro bias from the %s, heading sigma %.4f deg\n",
                gyro_bias_from_calibration ? "calibration" : "static alignment",
                result.alignment.heading_sigma_rad * kRadToDeg);
    std::printf("  max horizontal error   %10.2f m  (%.4f %% of distance, at %.0f s)\n", s.max_horizontal_error_m,
                s.max_error_percent, s.max_error_time_s);
    std::printf("  final horizontal error %10.2f m  (%.4f %% of distance)\n", s.final_horizontal_error_m,
                s.final_error_percent);
    std::printf("wrote %s and %s\n", summary_path.c_str(), errors_path.c_str());
  }
  return 0;
}

}  // namespace

void AddDeadreckonCommand(CLI::App& app, int* exit_code) {
  auto options = std::make_shared<DeadreckonOptions>();
  CLI::App* sub = app.add_subcommand(
      "deadreckon", "Dead-reckon with the LDV (calibration applied) and the gyros from the end of the "
                    "static alignment and compare with DGPS");
  sub->add_option("DIR", options->directory, "dataset directory")->required()->check(CLI::ExistingDirectory);
  sub->add_option("--calibration", options->calibration, "calibration.json (ldvcal calibrate --out)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--out", options->out,
                  "output directory (created if missing): deadreckon_summary.json, deadreckon_errors.csv")
      ->required();
  sub->add_flag("--single-beam", options->single_beam,
                "beam 1 alone (paper eq. 3, the 'LDV subsystem' of Fig. 11) instead of the Janus pair");
  sub->add_flag("--beam-plane", options->beam_plane,
                "both beam-plane velocity components from eqs. 8-9 instead of the eq. 11 speed along Y_m");
  sub->add_flag("--dgps-height", options->dgps_height,
                "take the height (which only scales metres to degrees) from DGPS instead of the LDV's "
                "vertical velocity");
  sub->add_flag("--no-calibrated-gyro-bias", options->no_calibrated_gyro_bias,
                "align with the static period's own gyro bias estimate even if the calibration holds "
                "gyro_bias_*_dph (by default they are removed before the alignment)");
  sub->add_flag("--quiet", options->quiet, "print nothing");
  sub->callback([options, exit_code] { *exit_code = RunDeadreckon(*options); });
}

}  // namespace ldvcal::cli
