#pragma once
/// \file
/// A simulation scenario: every parameter of a simulated drive — the route and the vehicle's
/// motion, the IMU mount, and each sensor's errors — in SI units and radians. Scenario files
/// (YAML, docs/scenarios.md) use the units their keys name (`_deg`, `_dph`, `_ug`...) and are
/// converted once on load. Four scenarios are built in: `paper-sim` (Wang et al. 2019, §3.1),
/// `paper-drive` (a drive shaped like §3.2), `realistic` and `realistic-declared` (paper-sim
/// with realistic error processes); scenarios/*.yaml ships them as files.
///
/// Defaults of the sensor sections are the paper's §3.1 values (= the SPEC's dataset.yaml
/// defaults); the drive has no default segments, no misalignment, no tilt error and no jolts.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "ldvcal/core/units.h"
#include "ldvcal/math/rotation.h"
#include "ldvcal/sensors/sensor_config.h"
#include "ldvcal/sim/road_trajectory.h"

namespace ldvcal::sim {

/// The IMU mount: C_b_m = Rz(heading) Rx(pitch) Ry(roll), the attitude of the LDV frame m in
/// the IMU frame b (SPEC §2 "C_m^b"). heading > 0: the LDV's forward axis points to the left of
/// the IMU's.
struct Misalignment {
  double heading_rad = 0.0;
  double pitch_rad = 0.0;
  double roll_rad = 0.0;
  Eigen::Matrix3d C_b_m() const { return DcmFromEuler({roll_rad, pitch_rad, heading_rad}); }
};

struct ImuScenario {
  double rate_hz = 100.0;  ///< output rate, Hz
  /// 1-sigma turn-on gyro bias, rad/s (file: gyro_bias_dph; paper §3.1: 0.01 deg/h).
  double gyro_bias_sigma_radps = 0.01 * kDphToRadps;
  /// The true gyro bias, rad/s (file: gyro_bias_true_dph). Empty: drawn N(0, sigma) per axis
  /// from the simulation seed.
  std::optional<Eigen::Vector3d> gyro_bias_radps;
  /// Angle random walk, rad/sqrt(s) (file: gyro_arw_dpsh; paper: 0.0005 deg/sqrt(h)).
  double gyro_arw_radpsqrts = 0.0005 * kDpshToRadpss;
  /// 1-sigma turn-on accelerometer bias, m/s^2 (file: accel_bias_ug; paper: 50 micro-g).
  double accel_bias_sigma_mps2 = 50.0 * kMicroGToMps2;
  /// The true accelerometer bias, m/s^2 (file: accel_bias_true_ug); empty: drawn per seed.
  std::optional<Eigen::Vector3d> accel_bias_mps2;
  /// Velocity random walk, m/s/sqrt(s) (file: accel_vrw_ugpsHz; paper: 20 micro-g/sqrt(Hz)).
  double accel_vrw_mpspsqrts = 20.0 * kUgpsHzToMpsps;
  /// Bias instability: 1-sigma of a first-order Gauss-Markov wander added to the turn-on bias,
  /// per axis, rad/s (file: gyro_bias_instability_dph; stream RandomStream::kGyroBiasWander).
  double gyro_bias_instability_radps = 0.0;
  /// The same for the accelerometers, m/s^2 (file: accel_bias_instability_ug; stream
  /// RandomStream::kAccelBiasWander).
  double accel_bias_instability_mps2 = 0.0;
  /// Correlation time of both bias wanders, s (file: bias_correlation_s); > 0 where a wander is.
  double bias_correlation_s = 0.0;
  /// 1-sigma of the gyro scale-factor errors, dimensionless (file: gyro_scale_factor_ppm):
  /// measured increment = (1 + s_i) * true increment on axis i.
  double gyro_scale_factor_sigma = 0.0;
  /// The true gyro scale-factor errors (file: gyro_scale_factor_true_ppm). Empty: drawn
  /// N(0, sigma) per axis from the stream RandomStream::kImuScaleFactor.
  std::optional<Eigen::Vector3d> gyro_scale_factor;
  /// The same for the accelerometers (file: accel_scale_factor_ppm, accel_scale_factor_true_ppm).
  double accel_scale_factor_sigma = 0.0;
  std::optional<Eigen::Vector3d> accel_scale_factor;
};

/// How a lost LDV sample appears in ldv.csv.
enum class LdvDropoutMode {
  kMissing,  ///< the row is absent (a logger that drops samples without a signal)
  kZero,     ///< the row is there with f1 = f2 = 0, SPEC §3's "no Doppler signal"
};

/// LDV samples lost to a lack of signal while moving (wet or specular ground, dirt on the
/// window): a two-state Markov chain per sample (Gilbert 1960's burst-loss channel) whose
/// stationary share of lost samples is `fraction` and whose losses last `mean_burst_s` on
/// average (geometric lengths); mean_burst_s = 0: every sample is lost independently.
struct LdvDropouts {
  double fraction = 0.0;      ///< long-run share of samples lost, in [0, 1)
  double mean_burst_s = 0.0;  ///< mean length of one loss, s; 0: independent samples
  LdvDropoutMode mode = LdvDropoutMode::kMissing;
};

/// The Janus LDV (SPEC §2). It samples at the IMU epochs.
struct LdvScenario {
  double wavelength_m = 532.0e-9;             ///< paper §1.2: 532 nm green laser
  double design_tilt_rad = 70.0 * kDegToRad;  ///< theta_d, both beams (paper §2.1)
  double tilt_error_beam1_rad = 0.0;          ///< true tilt of the fore beam minus theta_d
  double tilt_error_beam2_rad = 0.0;          ///< true tilt of the aft beam minus theta_d
  double velocity_noise_mps = 0.02;           ///< 1-sigma of the combined eq. 11 speed, m/s
  Eigen::Vector3d lever_arm_b_m = Eigen::Vector3d::Zero();  ///< LDV origin in b, m
  /// Below this ground speed of the LDV origin in the beams' plane there is no trackable
  /// Doppler signal and the LDV outputs f1 = f2 = 0 (SPEC §3), m/s.
  double min_trackable_speed_mps = 0.05;
  /// The sample stamped t measures the velocity at t - time_offset_s (latency), s.
  double time_offset_s = 0.0;
  /// Samples lost while moving (stream RandomStream::kLdvDropouts); none by default.
  LdvDropouts dropouts;
  /// Per-beam noise proportional to the frequency, a fraction: f_i += rel f_i N(0, 1) on top of
  /// the white noise (file: velocity_noise_rel; stream RandomStream::kLdvRelativeNoise).
  double velocity_noise_rel = 0.0;
  /// A slowly wandering scale (the wavelength with temperature): both beams f_i *= 1 + s(t),
  /// s a first-order Gauss-Markov process of this 1-sigma, dimensionless (file:
  /// scale_wander_ppm; stream RandomStream::kLdvScaleWander) ...
  double scale_wander_sigma = 0.0;
  /// ... and this correlation time, s (file: scale_wander_tau_s); > 0 where s is.
  double scale_wander_tau_s = 0.0;
};

/// DGPS epochs with a gross error (a wrong ambiguity fix, multipath off a building): each
/// epoch independently with probability `fraction`, displaced by a magnitude uniform in
/// [min_m, max_m] in a direction uniform on the sphere, on top of the white noise.
struct GnssOutliers {
  double fraction = 0.0;  ///< probability per epoch, in [0, 1]
  double min_m = 5.0;     ///< smallest displacement, m
  double max_m = 50.0;    ///< largest displacement, m
};

/// A span without any DGPS fix (tunnel, underpass): epochs t with start_s <= t < start_s +
/// duration_s are not output.
struct GnssOutage {
  double start_s = 0.0;     ///< drive time, s
  double duration_s = 0.0;  ///< s, > 0
};

/// DGPS antenna positions.
struct GnssScenario {
  double rate_hz = 10.0;  ///< Hz
  /// 1-sigma white noise per ENU axis, m (paper §3.1: 0.5 m); with markov_sigma_enu_m it makes
  /// the total that gnss.csv's sigma columns and dataset.yaml's gnss.sigma_enu_m hold.
  Eigen::Vector3d sigma_enu_m = Eigen::Vector3d::Constant(0.5);
  Eigen::Vector3d lever_arm_b_m = Eigen::Vector3d::Zero();  ///< antenna in b, m
  /// Gross errors (stream RandomStream::kGnssOutliers); none by default.
  GnssOutliers outliers;
  /// Spans without fixes; none by default.
  std::vector<GnssOutage> outages;
  /// The time-correlated part of the DGPS error (multipath, atmosphere, orbit): a first-order
  /// Gauss-Markov process per ENU axis of this 1-sigma, m (file: markov_sigma_enu_m; stream
  /// RandomStream::kGnssMarkov), on top of the white noise ...
  Eigen::Vector3d markov_sigma_enu_m = Eigen::Vector3d::Zero();
  /// ... and this correlation time, s (file: markov_tau_s); > 0 where the process is.
  double markov_tau_s = 0.0;

  /// The total 1-sigma per ENU axis, sqrt(white^2 + markov^2), m: what a receiver reports, and
  /// what gnss.csv's sigma columns and dataset.yaml's gnss.sigma_enu_m hold.
  Eigen::Vector3d TotalSigma_enu_m() const;
};

struct Scenario {
  std::string name;
  std::string description;
  RoadDrive drive;  ///< default start: NUDT, Changsha (28.2 N, 113.0 E, 50 m), heading North
  Misalignment misalignment;
  ImuScenario imu;
  LdvScenario ldv;
  GnssScenario gnss;
  /// No sensor error is put into the data: no IMU bias or noise, no LDV or DGPS noise, none of
  /// the error processes (bias instability, scale factors, LDV relative noise and scale wander,
  /// DGPS Gauss-Markov error).
  /// dataset.yaml still declares the ratings above (the estimators need them as weights).
  /// Nor are the faults (DGPS outliers and outages, LDV dropouts) applied.
  /// WithPerfectSensors() also removes the misalignment, tilt errors and latency.
  bool perfect_sensors = false;
  /// dataset.yaml also declares the error processes (bias instability, scale factors, the LDV's
  /// relative noise, the DGPS Gauss-Markov part); false: those optional keys stay absent, i.e.
  /// unknown to the estimators (SPEC §3). File: declare_error_processes.
  bool declare_error_processes = false;

  Scenario();
  /// True when the scenario can be simulated; otherwise says why in *why (if not null).
  bool IsValid(std::string* why) const;
  /// The sensor description for dataset.yaml: the ratings, lever arms and static period; the
  /// DGPS sigma is the total (GnssScenario::TotalSigma_enu_m). With declare_error_processes also
  /// the optional error-process fields (their 1-sigma figures, a correlation time where it is
  /// > 0); otherwise those stay empty.
  SensorConfig DeclaredSensors() const;
};

/// Paper §3.1 exactly where the paper says it, and a real road where it does not
/// (docs/scenarios.md gives every choice with its reason).
Scenario PaperSimScenario();
/// A drive shaped like paper §3.2: 2.1 h, 55.4 km out and back with U-turns, stops and speed
/// changes, 13 min static start, the paper's calibrated misalignment and tilt error.
Scenario PaperDriveScenario();
/// paper-sim's drive, mount and IMU class with realistic error processes on top (DGPS
/// Gauss-Markov error, bias instability, scale factors, proportional LDV noise); the errors are
/// not declared in dataset.yaml (docs/scenarios.md §7b).
Scenario RealisticScenario();
/// RealisticScenario with declare_error_processes.
Scenario RealisticDeclaredScenario();
/// Names accepted by LoadScenario besides file paths: "paper-sim", "paper-drive", "realistic",
/// "realistic-declared".
std::vector<std::string> BuiltInScenarioNames();

/// The same drive with every sensor error and noise switched off: perfect_sensors set (which
/// also switches off every error process: bias instability, scale factors, proportional LDV
/// noise and scale wander, the DGPS Gauss-Markov error), zero
/// misalignment, tilt errors and latency, no faults (DGPS outliers, outages, LDV dropouts)
/// and no low-speed dropout of the LDV, so the data are
/// exactly consistent with the truth. Tests may then put a known misalignment or tilt back in.
Scenario WithPerfectSensors(Scenario scenario);

/// A built-in scenario by name, or a scenario file (YAML). Keys not given take the defaults of
/// the structs above. Throws InputError "FILE:LINE: problem" for bad YAML, unknown keys, wrong
/// types and invalid values.
Scenario LoadScenario(const std::string& name_or_path);
/// Parses scenario YAML text; `source` names it in error messages.
Scenario ParseScenarioYaml(const std::string& text, const std::string& source);
/// The scenario as YAML in the file format, every field written (15 significant digits), so
/// that ParseScenarioYaml(ScenarioToYaml(s)) is s up to rounding of the unit conversions.
std::string ScenarioToYaml(const Scenario& scenario);

}  // namespace ldvcal::sim
