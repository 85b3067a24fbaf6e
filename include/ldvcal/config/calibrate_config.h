#pragma once
/// \file
/// The configuration of `ldvcal calibrate --config FILE.yaml` (docs/configuration.md): which
/// LDV parameters the smoother estimates, its node interval and robust loss, the filter's
/// settings, and overrides of dataset.yaml's noise figures and lever arms. Every key is optional;
/// a missing key keeps the default documented here (and in docs/configuration.md), which is what
/// `calibrate` runs without --config. Values in the file carry their unit in the key name
/// (`_s`, `_deg`, `_mps`, `_dph`, ...); in memory everything is SI and radians.
///
/// Reading is strict, like dataset.yaml's (io/dataset.h): an unknown section or key, a value of
/// the wrong type, out of range, or given twice throws InputError "FILE:LINE: problem" with the
/// line yaml-cpp's Mark gives. The library prints nothing: DescribeCalibrateConfig returns the
/// echo that the command line prints.

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ldvcal/estimation/joint_smoother.h"
#include "ldvcal/estimation/kalman_calibrator.h"
#include "ldvcal/estimation/smoother.h"
#include "ldvcal/io/dataset.h"
#include "ldvcal/sensors/measurements.h"
#include "ldvcal/sensors/sensor_config.h"

namespace ldvcal {

/// Overrides of dataset.yaml (SPEC §3) for one calibration; an unset field keeps the dataset's.
struct SensorOverrides {
  std::optional<double> gyro_bias_radps;           ///< noise.gyro_bias_dph, 1-sigma turn-on, rad/s
  std::optional<double> gyro_arw_radpsqrts;        ///< noise.gyro_arw_dpsh, rad/sqrt(s)
  std::optional<double> accel_bias_mps2;           ///< noise.accel_bias_ug, 1-sigma turn-on, m/s^2
  std::optional<double> accel_vrw_mpspsqrts;       ///< noise.accel_vrw_ugpsHz, m/s/sqrt(s)
  std::optional<double> ldv_velocity_noise_mps;    ///< noise.ldv_velocity_noise_mps, 1-sigma, m/s
  std::optional<Eigen::Vector3d> gnss_sigma_enu_m; ///< noise.gnss_sigma_enu_m, 1-sigma E, N, U, m
  /// noise.gnss_sigma_scale: every DGPS sigma (gnss.csv's per-row columns included) times this
  /// (a receiver's sigma is often optimistic; also the crude inflation of docs/results.md).
  std::optional<double> gnss_sigma_scale;
  /// noise.gnss_sigma_floor_enu_m: every DGPS sigma at least this, E, N, U, m (> 0), applied
  /// after the scale (a receiver that reports 1 cm while its fixes scatter by 10 cm).
  std::optional<Eigen::Vector3d> gnss_sigma_floor_enu_m;
  // The optional error processes of dataset.yaml (SPEC §3); an unset field keeps the dataset's,
  // which may itself be unknown (empty).
  /// noise.gnss_markov_sigma_enu_m, Gauss-Markov part of the DGPS error, E, N, U, m (>= 0)
  std::optional<Eigen::Vector3d> gnss_markov_sigma_enu_m;
  std::optional<double> gnss_markov_tau_s;            ///< noise.gnss_markov_tau_s, its correlation time, s (> 0)
  std::optional<double> gyro_bias_instability_radps;  ///< noise.gyro_bias_instability_dph, rad/s (>= 0)
  std::optional<double> accel_bias_instability_mps2;  ///< noise.accel_bias_instability_ug, m/s^2 (>= 0)
  std::optional<double> bias_correlation_s;           ///< noise.bias_correlation_s, s (> 0)
  std::optional<double> gyro_scale_factor;            ///< noise.gyro_scale_factor_ppm, fraction (>= 0)
  std::optional<double> accel_scale_factor;           ///< noise.accel_scale_factor_ppm, fraction (>= 0)
  std::optional<double> ldv_velocity_noise_rel;       ///< noise.ldv_velocity_noise_rel, fraction (>= 0)
  std::optional<Eigen::Vector3d> ldv_lever_arm_b_m;   ///< lever_arms.ldv_b_m, LDV origin in b, m
  std::optional<Eigen::Vector3d> gnss_lever_arm_b_m;  ///< lever_arms.gnss_b_m, antenna in b, m
};

/// The smoother options `calibrate` uses by default: SmootherOptions' defaults, except that the
/// initial values come from the paper's filter (SmootherInitialization::kKalmanFilter), which
/// starts the solve next to the solution on every drive tried (docs/smoother.md).
SmootherOptions CalibrateSmootherDefaults();

/// Everything `calibrate` can be told besides DIR, --method and the output paths.
struct CalibrateConfig {
  /// Smoother (method "smoother"): estimate flags (section `estimate`) and solver settings
  /// (section `smoother`).
  SmootherOptions smoother = CalibrateSmootherDefaults();
  /// Paper filter (methods "kf", "kf-veldiff"; section `kf`). `variant` is set by --method.
  KalmanOptions kalman;
  /// Joint calibration of several drives (`calibrate DIR1 DIR2 ...`; section `joint`): the LDV
  /// blocks each drive has its own of, and the agreement test's level.
  JointCalibrationOptions joint;
  /// Sections `noise` and `lever_arms`.
  SensorOverrides overrides;
  /// Where the configuration came from ("defaults" or the file path), for the echo.
  std::string source = "defaults";
  /// Keys set by the file, as "section.key", in file order (the echo marks them).
  std::vector<std::string> keys_from_file;

  /// True when smoother and kalman options are valid; otherwise says why in *why.
  bool IsValid(std::string* why) const;
};

/// One line of the echo: the effective value of an option with its unit and where it came from.
struct ConfigEntry {
  std::string key;     ///< "section.key" as in the YAML file, e.g. "smoother.node_interval_s"
  std::string value;   ///< in the file's unit, e.g. "2"
  std::string unit;    ///< e.g. "s", "deg", "-" for flags and names
  std::string origin;  ///< "default", "config" (the file) or "dataset.yaml"
};

/// Every key the file accepts with its unit, in the order of docs/configuration.md.
struct ConfigKey {
  const char* key;
  const char* unit;
};
const std::vector<ConfigKey>& CalibrateConfigKeys();

/// Reads FILE.yaml. An empty file is the defaults. Throws InputError "FILE:LINE: problem", also
/// when the file gives both noise.gnss_markov_sigma_enu_m and noise.gnss_sigma_enu_m and an axis
/// of the Gauss-Markov part exceeds the total.
CalibrateConfig ReadCalibrateConfig(const std::string& path);
/// As ReadCalibrateConfig, from text; `source` names it in error messages.
CalibrateConfig ParseCalibrateConfig(std::string_view text, const std::string& source);

/// The dataset's sensor description with the configuration's overrides applied.
SensorConfig ApplySensorOverrides(const SensorOverrides& overrides, SensorConfig sensors);
/// The overrides that act on the data themselves: noise.gnss_sigma_scale on every fix's sigma,
/// then noise.gnss_sigma_floor_enu_m as a lower bound per axis.
void ApplyDataOverrides(const SensorOverrides& overrides, std::vector<GnssSample>* gnss);
/// As above on a whole dataset, first noise.gnss_sigma_enu_m on every fix where the GNSS file
/// has no sigma columns (Dataset::gnss_sigma_per_fix false; where it has them the key does not
/// apply, and DescribeCalibrateConfig(config, dataset) says so).
void ApplyDataOverrides(const SensorOverrides& overrides, Dataset* dataset);

/// Where the DGPS sigma overrides act on a dataset's fixes (before they are applied).
struct GnssSigmaOverrideEffect {
  std::size_t fixes = 0;               ///< fixes in the dataset
  bool sigma_enu_applies = false;      ///< noise.gnss_sigma_enu_m replaces the fixes' sigma
  std::size_t raised_by_floor = 0;     ///< fixes of which the floor raises at least one axis
};
GnssSigmaOverrideEffect GnssSigmaOverrideEffectOn(const SensorOverrides& overrides, const Dataset& dataset);

/// Every option of CalibrateConfigKeys() with its effective value: the configuration's, and for
/// the `noise` and `lever_arms` keys the dataset's (`dataset`, before overrides) where the file
/// sets none. An optional error process (SPEC §3) that neither sets is echoed as "unknown".
std::vector<ConfigEntry> DescribeCalibrateConfig(const CalibrateConfig& config, const SensorConfig& dataset);
/// As above, and the DGPS sigma keys say where they apply on this dataset's fixes: origin
/// "config, NOT APPLIED: FILE has per-fix sigma columns (...)" for noise.gnss_sigma_enu_m on a
/// file with sigma columns, "config, applied to all N fixes" / "config, raised M of N fixes"
/// for the scale and the floor.
std::vector<ConfigEntry> DescribeCalibrateConfig(const CalibrateConfig& config, const Dataset& dataset);
/// The keys of `config` that do not apply to `dataset`, one line each, for warnings.
std::vector<std::string> NotAppliedConfigKeys(const CalibrateConfig& config, const Dataset& dataset);

/// The echo as text, one "  key = value unit  (origin)" line per entry under a title line.
std::string FormatConfigEcho(const CalibrateConfig& config, const std::vector<ConfigEntry>& entries);

}  // namespace ldvcal
