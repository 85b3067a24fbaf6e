// ldvcal deadreckon: LDV + gyro dead reckoning from the end of the static alignment with a
// calibration.json applied, compared with DGPS (SPEC §4); prints and writes the error summary
// (deadreckon_summary.json) and the error time series (deadreckon_errors.csv). The initial
// attitude is the static alignment's (SPEC §4) or, with --initial-attitude trajectory, the
// smoother's own at the same epoch (docs/alignment.md §6).

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "commands.h"
#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/ins/dead_reckoning.h"
#include "ldvcal/io/atomic_file.h"
#include "ldvcal/io/calibration_json.h"
#include "ldvcal/io/dataset.h"
#include "ldvcal/math/rotation.h"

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
  std::string initial_attitude = "alignment";  // or "trajectory"
  std::string trajectory;  // empty: <calibration stem>_trajectory.csv beside it
  bool quiet = false;
};

// A trajectory's heading at the start further than this many of the alignment's heading sigmas
// from the alignment's is warned about: 5 sigma happens by chance once in ~2 million drives.
constexpr double kTrajectoryHeadingWarningSigmas = 5.0;

// Where `calibrate --method smoother --out FILE.json` writes its trajectory.
std::string DefaultTrajectoryPath(const std::string& calibration_path) {
  const std::filesystem::path path(calibration_path);
  return (path.parent_path() / (path.stem().string() + "_trajectory.csv")).string();
}

// How the dead reckoning started: which attitude, and with which gyro bias.
struct StartDescription {
  std::string attitude_source;  // "alignment" or "trajectory"
  std::string trajectory_file;  // with "trajectory"
  std::string gyro_bias_source; // "calibration" or "alignment"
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
                        bool gyro_bias_from_calibration, const StartDescription& start) {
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
  const EulerAngles e = EulerFromQuaternion(result.initial_q_n_b);
  nlohmann::ordered_json initial;
  initial["source"] = start.attitude_source;
  if (!start.trajectory_file.empty()) initial["trajectory_file"] = start.trajectory_file;
  initial["time_s"] = s.start_time_s;
  initial["roll_deg"] = e.roll_rad * kRadToDeg;
  initial["pitch_deg"] = e.pitch_rad * kRadToDeg;
  initial["yaw_deg"] = e.yaw_rad * kRadToDeg;
  // The alignment's sigma is its covariance's; the smoother's trajectory file carries no
  // covariance, so its sigma is not known here (null) rather than guessed.
  if (start.attitude_source == "alignment") {
    initial["heading_sigma_deg"] = result.alignment.heading_sigma_rad * kRadToDeg;
  } else {
    initial["heading_sigma_deg"] = nullptr;
  }
  // How far the alignment's heading is from the one used: the alignment's heading error when
  // the trajectory's is the better one (docs/alignment.md §6).
  const EulerAngles aligned = EulerFromQuaternion(result.alignment.state.q_n_b);
  initial["yaw_minus_alignment_deg"] = WrapToPi(e.yaw_rad - aligned.yaw_rad) * kRadToDeg;
  initial["gyro_bias_source"] = start.gyro_bias_source;
  initial["gyro_bias_dph"] = {result.gyro_bias_b_radps.x() / kDphToRadps, result.gyro_bias_b_radps.y() / kDphToRadps,
                              result.gyro_bias_b_radps.z() / kDphToRadps};
  j["initial_attitude"] = initial;
  return j.dump(2) + "\n";
}

int RunDeadreckon(const DeadreckonOptions& options) {
  if (options.single_beam && options.beam_plane) {
    throw InputError("--single-beam and --beam-plane exclude each other");
  }
  const bool from_trajectory = options.initial_attitude == "trajectory";
  if (!from_trajectory && !options.trajectory.empty()) {
    throw InputError("--trajectory is used only with --initial-attitude trajectory");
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
  StartDescription start{"alignment", "", gyro_bias_from_calibration ? "calibration" : "alignment"};
  if (from_trajectory) {
    // The smoother's attitude was solved with its own gyro bias: carry it on with that bias, not
    // the static alignment's re-estimate of it.
    start.attitude_source = "trajectory";
    start.trajectory_file = options.trajectory.empty() ? DefaultTrajectoryPath(options.calibration) : options.trajectory;
    if (!std::filesystem::is_regular_file(start.trajectory_file)) {
      throw InputError::In(start.trajectory_file,
                           "no trajectory file (--initial-attitude trajectory reads the one `ldvcal calibrate "
                           "--method smoother` writes beside calibration.json, or --trajectory FILE)");
    }
    std::vector<TruthSample> trajectory = ReadTruthCsv(start.trajectory_file);
    dr_options.initial_attitude = [trajectory = std::move(trajectory), source = start.trajectory_file](
                                      const NavState& aligned) {
      return AttitudeFromTrajectory(trajectory, aligned, source);
    };
    if (gyro_bias_from_calibration) dr_options.gyro_bias_b_radps = dr_options.alignment.known_gyro_bias_b_radps;
  }
  const DeadReckoningResult result = DeadReckon(dataset, applied, dr_options);
  const double yaw_difference_rad = WrapToPi(EulerFromQuaternion(result.initial_q_n_b).yaw_rad -
                                             EulerFromQuaternion(result.alignment.state.q_n_b).yaw_rad);
  if (from_trajectory) {
    // The position check (AttitudeFromTrajectory) cannot tell two drives from the same parking
    // place apart; their parked headings differ by far more than the alignment's sigma, which
    // this drive's own trajectory is within (session 10: at most 1.2 sigma over ten drives).
    const double sigmas = std::abs(yaw_difference_rad) / result.alignment.heading_sigma_rad;
    if (sigmas > kTrajectoryHeadingWarningSigmas) {
      std::fprintf(stderr,
                   "ldvcal deadreckon: warning: %s: its heading at the start is %.4f deg from the static "
                   "alignment's (%.0f sigma): not this drive's trajectory?\n",
                   start.trajectory_file.c_str(), yaw_difference_rad * kRadToDeg, sigmas);
    }
  }

  std::error_code error;
  std::filesystem::create_directories(options.out, error);
  if (error) throw InputError::In(options.out, "cannot create directory: " + error.message());
  const std::string summary_path = (std::filesystem::path(options.out) / "deadreckon_summary.json").string();
  const std::string errors_path = (std::filesystem::path(options.out) / "deadreckon_errors.csv").string();
  AtomicFile summary_file(summary_path), errors_file(errors_path);
  summary_file.Write(SummaryJson(result, calibration, applied, options.calibration, options.dgps_height,
                                 gyro_bias_from_calibration, start));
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
    if (from_trajectory) {
      std::printf("  initial attitude from %s (heading %+.4f deg from the alignment's), gyro bias from the %s\n",
                  start.trajectory_file.c_str(), yaw_difference_rad * kRadToDeg,
                  start.gyro_bias_source == "calibration" ? "calibration" : "static alignment");
    }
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
  sub->add_option("--initial-attitude", options->initial_attitude,
                  "where the initial attitude comes from: 'alignment' (default; the end of the static "
                  "alignment, SPEC §4) or 'trajectory' (the smoother's own attitude at that epoch, from its "
                  "trajectory file; the gyro bias then the calibration's): docs/alignment.md §6")
      ->check(CLI::IsMember({"alignment", "trajectory"}));
  sub->add_option("--trajectory", options->trajectory,
                  "trajectory CSV with truth.csv's columns for --initial-attitude trajectory (default: "
                  "<calibration stem>_trajectory.csv beside --calibration, as calibrate --method smoother "
                  "writes it; a simulation's truth.csv gives the true attitude)");
  sub->add_flag("--quiet", options->quiet, "print nothing");
  sub->callback([options, exit_code] { *exit_code = RunDeadreckon(*options); });
}

}  // namespace ldvcal::cli
