#pragma once
/// \file
/// The simulator's entry point: a whole dataset (SPEC §3) from a scenario and a seed. The drive
/// (truth) depends on the scenario only; the seed fixes the sensor errors and noise, so runs
/// with different seeds are Monte Carlo repetitions over the same drive.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "ldvcal/core/progress.h"
#include "ldvcal/io/dataset.h"
#include "ldvcal/sim/scenario.h"

namespace ldvcal::sim {

/// Facts about a simulation run, for a summary line.
struct SimulationReport {
  double duration_s = 0.0;    ///< length of the drive
  double distance_m = 0.0;    ///< along-track distance driven
  double static_end_s = 0.0;  ///< end of the static alignment period
  std::size_t imu_samples = 0;
  std::size_t ldv_samples = 0;
  std::size_t gnss_samples = 0;
  /// The faults put in (none with perfect sensors): indices into Dataset::gnss of the outlier
  /// epochs, the DGPS epochs removed by outages, the LDV samples lost.
  std::vector<std::size_t> gnss_outlier_indices;
  std::size_t gnss_outage_epochs = 0;
  std::size_t ldv_dropped_samples = 0;
};

struct SimulationOptions {
  /// Threads sharing the trajectory evaluations (ideal IMU, truth, LDV); 0: one per hardware
  /// thread, at most 4. The data do not depend on it: the noise is added afterwards, in order.
  int threads = 0;
};

/// Simulates `scenario` with sensor errors drawn from `seed`:
/// - imu: ideal increments at imu.rate_hz plus AddImuErrors (scale factors, biases and their
///   wander, noise); the increments are
///   IdealImuIncrement over IdealImuIncrements' intervals (start + (k-1)/rate, start + k/rate],
///   computed in parallel chunks, equal to IdealImuIncrements bit for bit;
/// - ldv: SimulateLdv at the IMU epochs;
/// - ldv faults: ApplyLdvDropouts(ldv.dropouts) at imu.rate_hz, after the noise;
/// - gnss: SimulateGnss at gnss.rate_hz, with the outliers and outages of scenario.gnss;
/// - truth: the IMU's state at the IMU epochs (lat, lon, h, ENU velocity, roll/pitch/yaw of
///   C_n_b);
/// - truth_values: the true calibration under calibration.json's names (heading_, pitch_,
///   roll_misalignment_deg; tilt_error_deg (mean of the beams), tilt_error_beam1_deg,
///   tilt_error_beam2_deg; ldv_time_offset_s), the true IMU biases (gyro_bias_{x,y,z}_dph,
///   accel_bias_{x,y,z}_ug) and the lever arms (ldv_lever_arm_{x,y,z}_m, gnss_lever_arm_{x,y,z}_m);
///   where the scenario has faults, also what was put in: gnss_outlier_epochs,
///   gnss_outage_epochs, ldv_dropped_samples (counts); and the error processes put in, those
///   that are non-zero: gyro_/accel_scale_factor_{x,y,z}_ppm (drawn or given),
///   gyro_bias_instability_dph, accel_bias_instability_ug, bias_correlation_s,
///   gnss_markov_sigma_{e,n,u}_m, gnss_markov_tau_s, ldv_velocity_noise_rel,
///   ldv_scale_wander_ppm, ldv_scale_wander_tau_s (a correlation time only with its process);
/// - config: Scenario::DeclaredSensors().
/// With scenario.perfect_sensors no IMU error, LDV noise, DGPS noise, error process or fault is
/// added. Each
/// fault has its own random stream, so a seed gives the same noise with and without faults. `progress` gets
/// the fraction done. Throws InputError if !scenario.IsValid().
Dataset Simulate(const Scenario& scenario, std::uint64_t seed, const ProgressCallback& progress = {},
                 SimulationReport* report = nullptr, const SimulationOptions& options = {});

}  // namespace ldvcal::sim
