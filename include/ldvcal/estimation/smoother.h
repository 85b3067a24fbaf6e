#pragma once
/// \file
/// The batch smoother (SPEC §1): the whole drive as one nonlinear least-squares problem, solved
/// by Ceres, with the LDV calibration as static parameters and its covariance from the
/// solution's Jacobian. Nodes every `node_interval_s` carry the IMU state in the Earth-fixed
/// frame e (attitude on SO(3), velocity, position); IMU factors (preintegration between nodes),
/// LDV factors (interval-mean Doppler frequencies), DGPS factors (robust, with an outlier
/// pass) and zero-velocity / zero-rotation factors while standing still tie them together.
/// The math of every factor, with sources: docs/smoother.md. The library prints nothing.

#include <Eigen/Core>
#include <future>
#include <string>
#include <vector>

#include "ldvcal/core/progress.h"
#include "ldvcal/estimation/beam_tilt_check.h"
#include "ldvcal/estimation/calibration_result.h"
#include "ldvcal/ins/nav_state.h"
#include "ldvcal/ins/stop_detection.h"
#include "ldvcal/io/dataset.h"

namespace ldvcal {

/// How the IMU biases evolve over the drive.
enum class SmootherBiasModel {
  kConstant,    ///< one gyro and one accelerometer bias for the whole drive (turn-on bias)
  kRandomWalk,  ///< a bias per node, tied by a random walk between nodes
  /// the turn-on bias plus a first-order Gauss-Markov wander per node (bias instability), with
  /// dataset.yaml's imu.gyro_bias_instability_dph / accel_bias_instability_ug (declared 0: a
  /// constant bias) and imu.bias_correlation_s (else bias_wander_default_tau_s); a sensor whose
  /// instability is not declared has its sigma estimated from the drive
  kGaussMarkov,
  /// kGaussMarkov for the sensors whose bias instability dataset.yaml declares; where it does
  /// not, the wander with its sigma estimated where the DGPS model is estimated too (its rounds
  /// run anyway), else only where the constant-bias solution shows one
  /// (bias_wander_test_level), a constant bias otherwise
  kAuto,
};

/// Robust loss on the DGPS residuals (normalised by their sigma).
enum class RobustLoss { kNone, kHuber, kCauchy };

/// How the covariance of the static parameters is computed from the solution's Jacobian.
enum class SmootherCovarianceAlgorithm {
  /// Eliminate the nodes in time order (chain_covariance.h): linear in the drive's length.
  kChainElimination,
  /// ceres::Covariance with SPARSE_QR on the needed blocks: the reference the first is tested
  /// against; a problem that is not a chain falls back to it.
  kCeresSparseQr,
};

/// How the DGPS position error is modelled (docs/smoother.md §5.3).
enum class SmootherGnssModel {
  kWhite,        ///< independent per fix with the sigma of gnss.csv (the total)
  /// white plus a first-order Gauss-Markov part per ENU axis, carried by error states at the
  /// nodes; its sigma and correlation time from dataset.yaml (gnss.markov_sigma_enu_m,
  /// gnss.markov_tau_s) or, where unknown, estimated from the drive with the states in the model
  kGaussMarkov,
  /// kGaussMarkov where dataset.yaml declares the correlated part, or where the white model's
  /// DGPS residuals fail the whiteness test (residual_whiteness.h); kWhite otherwise
  kAuto,
};

/// Where the initial trajectory, biases and calibration come from.
enum class SmootherInitialization {
  kKalmanFilter,       ///< the paper's filter (method A, RunKalmanCalibration)
  kDgpsMechanization,  ///< static coarse alignment + attitude from the gyros + DGPS positions
};

/// The loose scale-factor prior for SmootherOptions::unknown_scale_factor_prior_ppm (ppm).
inline constexpr double kLooseScaleFactorPriorPpm = 1000.0;

struct SmootherOptions {
  /// Spacing of the state nodes, s (rounded to whole IMU intervals). 2 s: on paper-sim the
  /// sigmas equal those at 1 s (heading 0.00148 vs 0.00147 deg, tilt 3.36e-5 vs 3.34e-5 deg)
  /// at 2/3 of the CPU time; at 10 s they grow by 1-16 % and the IMU residuals by 2-6x
  /// (docs/results.md "Batch smoother").
  double node_interval_s = 2.0;

  /// Estimate the pitch misalignment of the LDV. It moves the two beams' frequencies in
  /// opposite directions, like a difference of the beam tilts; not estimating paper-sim's
  /// 0.5 deg biases the mean tilt by p^2/(2 tan th_d) = 8e-4 deg. On by default.
  bool estimate_pitch_misalignment = true;
  /// Estimate each beam's own tilt error (as mean and half difference h). The beams' directions
  /// in b depend on the pitch misalignment p and h only through p - h, exactly, however the
  /// vehicle jolts (m is rigid with b): the pair is then reported unobservable, the drive's
  /// information on them being the travel direction of beam_tilt_check (docs/smoother.md §8.2).
  /// Off (the default), h = 0 is assumed and pitch_misalignment_deg is p - h under that name
  /// (CalibrationResult::identified_as, assumptions); the check warns where h is not 0.
  bool estimate_beam_tilts = false;
  /// Estimate the LDV lever arm (starts from dataset.yaml ldv.lever_arm_b_m).
  bool estimate_lever_arm = false;
  /// Estimate the IMU scale-factor errors (gyro and accelerometer, per axis) as static
  /// parameters with a zero-mean prior of dataset.yaml's imu.gyro_scale_factor_ppm /
  /// accel_scale_factor_ppm, where it declares them (> 0); reported as gyro_scale_factor_*_ppm,
  /// accel_scale_factor_*_ppm. Declared 0: not modelled. Undeclared (unknown, SPEC §3): see
  /// unknown_scale_factor_prior_ppm.
  bool estimate_scale_factors = true;
  /// A sensor whose scale-factor sigma dataset.yaml does not declare (unknown, SPEC §3): where
  /// > 0, its scale factors are estimated with a loose zero-mean prior of this 1-sigma (ppm), so
  /// that the calibration's sigma includes what they may do (docs/smoother.md §3.4), and
  /// noise_model reports the drive's own estimate of their sigma. 1000 ppm (kLooseScaleFactorPriorPpm)
  /// is above the scale-factor errors of tactical-grade IMUs (a few hundred ppm; Groves 2013
  /// §4.4.2). The default since session 9: on `realistic` with nothing declared (7 / 45 ppm in
  /// the data) taking them as 0 made the tilt's NEES 1.96 over 20 runs, outside [0.48, 1.71],
  /// and this prior 0.81; on a drive without them it costs some sigma (docs/results.md
  /// "Unknown scale factors"). 0: an unknown scale factor is taken as 0, not modelled.
  double unknown_scale_factor_prior_ppm = kLooseScaleFactorPriorPpm;
  /// Estimate the LDV time offset tau_L (s; the sample stamped t measures the velocity at
  /// t - tau_L, as sim::LdvScenario::time_offset_s), reported as ldv_time_offset_s. It is seen
  /// only through the vehicle's accelerations (docs/smoother.md §4.4); starts at 0. Off by
  /// default: docs/smoother.md §4.4 gives what it costs and what leaving it out biases.
  bool estimate_ldv_time_offset = false;

  /// 1-sigma of the vehicle's (IMU origin's) velocity along X_m per LDV epoch (no side-slip,
  /// SPEC §2; paper eq. 13), treated as white like the LDV noise. The paper's filter gives the lateral
  /// component of V_L^m the LDV's own velocity noise; so does this default (m/s).
  double side_slip_sigma_mps = 0.02;

  SmootherBiasModel bias_model = SmootherBiasModel::kAuto;
  /// kAuto, a sensor whose bias instability dataset.yaml does not declare (unknown, SPEC §3), on
  /// a drive whose DGPS white model stands (or whose DGPS process is declared): the
  /// constant-bias solution's per-node accelerometer bias scores are tested for a wander (KPSS,
  /// level_stationarity.h) at this family-wise level over the three axes; where one is found,
  /// both sensors' wander is modelled with its sigma estimated from the drive (the evidence
  /// update in the estimation rounds; docs/smoother.md §3.3). Where the DGPS model is estimated,
  /// and with kGaussMarkov, the wander goes into the rounds without the test. 0.05: a white-noise
  /// drive gets the wander (and the rounds' cost) in ~5 % of drives, with a sigma near 0 (none
  /// in paper-sim's 50 runs).
  double bias_wander_test_level = 0.05;
  /// The wander's correlation time where dataset.yaml does not declare imu.bias_correlation_s, s.
  /// An 80-min drive cannot tell a tau of an hour or more from a random walk: over the drive the
  /// wander's variance grows as 2 sigma^2 t / tau, so the data fix sigma^2 / tau and the estimated
  /// sigma scales with sqrt(tau). A tau shorter than the true one would let the model's wander
  /// saturate too early and its sigmas be optimistic between distant parts of the drive; a longer
  /// one only errs on the side of more wander. 1 h is at the long end of navigation-grade IMUs'
  /// correlation times and about the drive's length (docs/smoother.md §3.3).
  double bias_wander_default_tau_s = 3600.0;
  /// Where the drive estimated a wander's sigma (an instability dataset.yaml leaves unknown), the
  /// static covariance is evaluated at the posterior mean of the wander's variance, sigma^2
  /// exp(1 / gamma) (at most the turn-on sigma), rather than at the estimate: the drive sees a
  /// navigation-grade gyro wander so little (gamma ~0.1-8 degrees of freedom) that the
  /// calibration's sigma at the estimate is optimistic where the estimate comes out low
  /// (realistic, 50 seeds, nothing declared: gyro bias NEES 1.3-1.9, pitch 1.23; with this 0.4-0.7
  /// and 1.11). The estimates are the solve's either way (docs/smoother.md §3.3 item 4).
  bool wander_sigma_uncertainty = true;
  /// Random-walk densities for kRandomWalk: rad/s/sqrt(s) and m/s^2/sqrt(s). The defaults let a
  /// navigation-grade bias wander ~0.001 deg/h and ~1 micro-g over an hour.
  double gyro_bias_random_walk_radpsps = 1e-10;
  double accel_bias_random_walk_mpspsps = 1e-7;
  /// Zero-mean prior on the biases with the dataset's turn-on 1-sigma (imu.gyro_bias_dph,
  /// imu.accel_bias_ug).
  bool use_bias_prior = true;

  RobustLoss gnss_loss = RobustLoss::kHuber;
  /// Scale of the robust loss in units of the normalised residual (1 = one sigma).
  double gnss_loss_scale = 3.0;
  /// A DGPS epoch whose normalised residual norm |diag(1/sigma) r_enu| exceeds this after a solve
  /// is rejected and the problem solved again; 5 is P < 2e-5 per epoch for a true 3-D Gaussian.
  double gnss_outlier_threshold = 5.0;
  /// Solve / reject / re-solve passes at most.
  int max_outlier_passes = 3;

  SmootherGnssModel gnss_model = SmootherGnssModel::kAuto;
  /// kAuto: the white model's DGPS residuals are taken as correlated when the whiteness test's
  /// sigma_optimism_factor of an axis exceeds this (1.2: its sigmas would be >= 20 % optimistic).
  double gnss_whiteness_threshold = 1.2;
  /// Estimation of what the drive must tell (an unknown DGPS correlated part, an unknown bias
  /// wander's sigma): solve, update the values from the solution (gauss_markov.h), solve again,
  /// until they change by less than gnss_model_tolerance (relative; a wander sigma also by less
  /// than half its own 1-sigma) or after gnss_model_max_rounds solves. 6: realistic settles in 3,
  /// the 300-s DGPS drive in 4, a bias wander estimated from the turn-on sigma in 4-6
  /// (docs/results.md "Undeclared bias instability (session 7)").
  int gnss_model_max_rounds = 6;
  double gnss_model_tolerance = 0.03;
  /// The first round's tau (s) and correlated share of the total variance, where unknown.
  double gnss_markov_initial_tau_s = 60.0;
  double gnss_markov_initial_variance_share = 0.5;
  /// The fitted tau is kept in [min, max] (s): node states 2 s apart cannot tell a shorter tau
  /// from white noise, and a drive of an hour cannot tell a longer one from a constant.
  double gnss_markov_min_tau_s = 4.0;
  double gnss_markov_max_tau_s = 3600.0;

  /// 1-sigma of the zero-velocity (m/s) and zero-rotation-between-nodes (rad) factors while the
  /// vehicle stands still (dataset.yaml alignment.static_start_s..static_end_s, and the stops
  /// found in the data with use_detected_stops).
  double zero_velocity_sigma_mps = 1e-3;
  double zero_rotation_sigma_rad = 1e-6;
  /// Also put the zero-velocity and zero-rotation factors in the stops found in the data
  /// (ins/stop_detection.h: traffic lights, junctions), not only in dataset.yaml's alignment
  /// period. A node at rest pins the velocity and, with its neighbour at rest, the attitude
  /// change, so each stop re-levels the attitude against the accelerometers and lets the gyros
  /// see the Earth rate again (docs/smoother.md §6.1). On by default: on a drive with six
  /// traffic-light stops (stress-stops) sigma(heading misalignment) is 9 % smaller, the errors
  /// stay within it (docs/results.md "Stops found in the data"); on a drive whose only stop is
  /// the alignment period nothing changes (paper-sim: bit for bit).
  bool use_detected_stops = true;
  /// The detector's thresholds (used with use_detected_stops).
  StopDetectionOptions stop_detection;

  SmootherInitialization initialization = SmootherInitialization::kDgpsMechanization;
  /// Two-sample coning and sculling in the preintegration (as the strapdown mechanization).
  bool coning_sculling = true;
  /// The preintegration is redone at the new bias when the estimate moved further than this
  /// from its linearisation point (first-order bias Jacobians, Forster 2017 §VI.C).
  /// Delta v and Delta p are linear in the accelerometer bias but for the rotation
  /// compensation and sculling terms 1/2 theta x (db_a dt) the first-order Jacobians leave out:
  /// at 1e-3 m/s^2 (100 micro-g) and 3 deg/s that is 5e-7 m/s per 2-s interval, 0.2 % of the
  /// IMU factor's velocity sigma. (1e-4 re-integrated paper-sim's 50 micro-g bias for nothing.)
  double relinearize_gyro_bias_radps = 1e-6;
  double relinearize_accel_bias_mps2 = 1e-3;
  /// The problem is rebuilt at the solution and solved again when a node moved further than
  /// this (m) from the position its gravitation was evaluated at. The IMU factor carries the
  /// gravitation's gradient, but the LDV and DGPS factors hold g_e of the build position
  /// constant over the interval: d metres off, it errs by up to the free-air gradient times d,
  /// 2 g / R * d = 3.1e-6 d m/s^2, so 1.5e-5 m/s^2 (3e-5 m/s over a 2-s interval) at 5 m.
  /// With DGPS the first solve moves the nodes by its noise (a simulated paper-sim drive with
  /// 0.5-m DGPS: 2.1 m at most, never rebuilt); through an outage the initial positions are
  /// the chord between the fixes around it (InitializeFromDgps), 900 m off the road through a
  /// 90-degree turn after 5 min without DGPS, and without the rebuild the converged solve
  /// biased the tilt by 1 sigma there (tests/estimation/smoother_test.cpp).
  double relinearize_position_m = 5.0;

  int max_iterations = 50;  ///< per solve; 0 evaluates at the initial values only
  int num_threads = 2;      ///< Ceres evaluation, linear solver, covariance, preintegration

  /// kChainElimination: the same covariance as ceres::Covariance (tests: within 1.4e-10 of each
  /// sigma) in 0.057 s instead of 0.421 s on paper-sim (docs/smoother.md §8, docs/results.md).
  SmootherCovarianceAlgorithm covariance_algorithm = SmootherCovarianceAlgorithm::kChainElimination;
  /// kCeresSparseQr only: replace each node's DGPS factors by one linearised factor with the same
  /// information (ceres::Covariance uses only the Jacobian at the solution); 4x fewer rows for
  /// its sparse QR at 10 Hz DGPS, 3x faster; the sigmas agree with the uncompressed ones to 3e-4
  /// of themselves (the two QRs' rounding).
  bool compress_gnss_for_covariance = true;

  /// A parameter with a larger 1-sigma is reported observable = false (deg; m for lever arms).
  /// 0.01 deg is 5x the paper's heading target (~0.002 deg): a straight drive without turns
  /// leaves the heading misalignment at the gyro bias's gyrocompassing limit, sigma_bg /
  /// (omega_ie cos lat) = 0.043 deg for a 0.01 deg/h gyro, and is flagged (paper-sim: 0.0015 deg).
  double max_observable_sigma_deg = 0.01;
  double max_observable_sigma_m = 0.5;
  /// ... and for the LDV time offset (s): beyond 5 ms the drive does not pin the offset to a
  /// useful fraction of a typical 10-50 ms latency.
  double max_observable_sigma_s = 0.005;
  /// Two estimated LDV parameters correlated beyond this are both reported observable = false.
  double max_abs_correlation = 0.999;
  /// The equal-beam-tilt check on the LDV frequencies (beam_tilt_check.h): where it finds the
  /// tilts unequal, a warning, and pitch_misalignment_deg (then the beams' bisector pitch, not
  /// the LDV's) is reported observable = false.
  BeamTiltCheckOptions beam_tilt_check;

  /// True when the options can be used; otherwise says why in *why (if not null).
  bool IsValid(std::string* why) const;
};

/// Residual statistics of one sensor at the solution.
struct SensorResidualStatistics {
  /// "imu_rotation", "imu_velocity", "imu_position", "ldv" (frequencies or speed),
  /// "ldv_lateral" (no side-slip), "gnss"
  std::string sensor;
  std::string unit;    ///< unit of rms_raw
  int count = 0;       ///< residual blocks
  double rms_raw = 0.0;          ///< RMS of the residual components, `unit`
  double rms_normalised = 0.0;   ///< RMS of the whitened components (1 if the noise model fits)
  double max_abs_normalised = 0.0;
};

struct SmootherSummary {
  int num_nodes = 0;
  bool gnss_markov = false;   ///< the correlated DGPS error was modelled
  int gnss_model_rounds = 0;  ///< solves with the error states (estimation rounds)
  int iterations = 0;         ///< Ceres iterations over all passes
  int solves = 0;             ///< passes (outlier rejection and bias re-linearisation)
  int relinearizations = 0;   ///< preintegrations redone at a new bias
  int gravity_relinearizations = 0;  ///< rebuilds because nodes moved > relinearize_position_m
  double max_node_move_m = 0.0;      ///< largest node move in the last solve, m
  double initial_cost = 0.0;  ///< Ceres cost of the first solve's initial values
  double final_cost = 0.0;
  bool converged = false;
  int gnss_epochs_used = 0;
  int rejected_gnss_epochs = 0;
  int ldv_epochs_used = 0;
  /// Stops found in the data that carry static factors (SmootherOptions::use_detected_stops),
  /// and the factors of the last build in the static periods (declared and found).
  std::vector<StopInterval> detected_stops;
  int zero_velocity_factors = 0;
  int zero_rotation_factors = 0;
  std::string solver_report;  ///< Ceres BriefReport of the last solve
  // Runtime split, s.
  double time_preintegration_s = 0.0;
  double time_initialization_s = 0.0;
  double time_solve_s = 0.0;
  double time_covariance_s = 0.0;
  double time_total_s = 0.0;
};

struct SmootherRun {
  /// method "smoother"; SPEC §5 parameters in degrees with sigma, their covariance, the
  /// calibration in SI, and the summary numbers under flat names.
  CalibrationResult result;
  std::vector<NavState> trajectory;  ///< the IMU state at each node, ENU/geodetic
  Eigen::Vector3d gyro_bias_b_radps = Eigen::Vector3d::Zero();   ///< at the drive's start
  Eigen::Vector3d accel_bias_b_mps2 = Eigen::Vector3d::Zero();
  std::vector<SensorResidualStatistics> residuals;
  SmootherSummary summary;
};

/// Initial values from the caller instead of options.initialization: a trajectory from another
/// solution (the filter, a post-processed INS/GNSS track) or, in tests, the truth.
struct SmootherInitialGuess {
  /// IMU states at increasing epochs covering the drive; interpolated to the node times
  /// (linear in position and velocity, slerp in attitude; clamped at the ends).
  std::vector<NavState> trajectory;
  Eigen::Vector3d gyro_bias_b_radps = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias_b_mps2 = Eigen::Vector3d::Zero();
  /// lever_arm_b_m is ignored (dataset.yaml's is used); time_offset_s (s) starts the LDV time
  /// offset (used only with estimate_ldv_time_offset).
  LdvCalibration calibration;
};

/// Calibrates the LDV over the whole drive. Throws InputError for invalid options or a dataset
/// without IMU or DGPS data; reports everything else in the returned run.
SmootherRun RunSmoother(const Dataset& dataset, const SmootherOptions& options = {},
                        ProgressCallback progress = {});
/// As above from the caller's initial values. With options.max_iterations = 0 nothing is
/// solved: the run reports the residuals and covariance at the given values.
SmootherRun RunSmoother(const Dataset& dataset, const SmootherOptions& options, const SmootherInitialGuess& guess,
                        ProgressCallback progress = {});

/// The start SmootherInitialization::kKalmanFilter takes: the paper's filter (method A,
/// RunKalmanCalibration with the default KalmanOptions) on `dataset`, its closed-loop trajectory,
/// biases and calibration. `progress` goes to the filter (a callback that throws abandons it).
SmootherInitialGuess KalmanFilterStart(const Dataset& dataset, ProgressCallback progress = {});
/// RunSmoother(dataset, options) with options.initialization = kKalmanFilter and
/// options.num_threads > 1, the filter started by the caller: `filter_start` yields
/// KalmanFilterStart(dataset) (std::async, e.g. beside the dataset's checks, so that it ends
/// sooner); the same run as that call. What the filter threw is rethrown.
SmootherRun RunSmoother(const Dataset& dataset, const SmootherOptions& options,
                        std::future<SmootherInitialGuess> filter_start, ProgressCallback progress = {});

}  // namespace ldvcal
