#pragma once
/// \file
/// Stops found in the data: the intervals in which the vehicle stands still, detected from the
/// IMU (angular rate and specific force quiet at the levels of the sensor's declared noise, the
/// mean rate no larger than the Earth's, the mean specific force of normal gravity's size) and
/// the LDV (no Doppler signal: a moving vehicle's Doppler is MHz, at rest it is 0), with the
/// DGPS as a check that the antenna does not move. IMU quantities are in the body frame b (RFU,
/// SPEC §2); times on the dataset's time base, s. A zero-velocity detector in the sense of Skog
/// et al. 2010 ("Zero-velocity detection — an algorithm evaluation", IEEE TBME 57(11)), with
/// every threshold tied to a noise figure of dataset.yaml. Method, thresholds and the measured
/// detection on every built-in scenario: docs/stop-detection.md.

#include <string>
#include <vector>

#include "ldvcal/io/dataset.h"

namespace ldvcal {

/// Thresholds of DetectStops. Multiples of noise figures are dimensionless; each names the
/// figure of dataset.yaml (SensorConfig) it multiplies.
struct StopDetectionOptions {
  /// Length of the sliding test window, s. Long enough that the window means resolve the
  /// Earth's rate and a few hundred micro-g against white sensor noise (1 s of 100 Hz data
  /// averages the noise down tenfold), short enough to find 20-s stops at traffic lights
  /// with little lost at their ends.
  double window_s = 1.0;
  /// The variance of the specific force (the angular rate) about its window mean may be at most
  /// this multiple squared of the white-noise variance the declared velocity (angle) random walk
  /// gives at the sample rate, VRW^2/dt (ARW^2/dt). 3: a 1-s window of 100 samples at rest
  /// has its variance within a few per cent of the declared one (chi-square with ~300 degrees
  /// of freedom), so 9x is far outside it, while a moving car's jolts and its speed changes
  /// (>= 0.01 m/s^2) are orders of magnitude above it.
  double noise_multiple = 3.0;
  /// Floor of the per-sample noise used above, as a rate: an IMU's declared random walk may be
  /// smaller than its quantisation or its real noise; m/s^2 and rad/s per sqrt(sample rate).
  /// 1e-4 m/s^2 (10 micro-g) and 1e-6 rad/s (0.2 deg/h): below any automotive IMU's
  /// per-sample noise at 100 Hz, so they bind only for an implausibly quiet declaration.
  double min_accel_noise_mps2 = 1.0e-4;
  double min_gyro_noise_radps = 1.0e-6;
  /// Allowance for the turn-on biases in the window-mean tests, in multiples of the declared
  /// 1-sigma bias (imu.gyro_bias_dph, imu.accel_bias_ug) per axis: |mean rate| <= Earth rate +
  /// bias_multiple * sqrt(3) * sigma_bias + noise_multiple * sigma_mean, and likewise
  /// | |mean f| - normal gravity |. 5: a drawn bias exceeds 5 sigma with probability 6e-7.
  double bias_multiple = 5.0;
  /// LDV: a Janus combined speed (SPEC §2 eq. 11, from f1 + f2) above this, in any LDV sample
  /// of the window, means the vehicle moves, m/s. 0.05 m/s: the lowest speed a Doppler
  /// processor tracks (docs/scenarios.md §4; below it the LDV outputs 0, SPEC §3), so every
  /// non-zero sample is motion; a real LDV's noise at rest stays far below it.
  double ldv_max_speed_mps = 0.05;
  /// Stops shorter than this are not reported, s: a factor over a shorter stop is worth little,
  /// and a short run of quiet windows while moving (a smooth cruise in an LDV dropout) is the
  /// likeliest false stop.
  double min_duration_s = 3.0;
  /// DGPS: a stop is dropped when the antenna's median horizontal position over the last third
  /// of it lies further from that over the first third than this many times sqrt(2) times the
  /// fixes' 1-sigma (dimensionless). 5: a standing antenna passes with certainty, outliers and
  /// a time-correlated error included (medians, full sigma); a vehicle driving through an LDV
  /// dropout on a road so smooth that the IMU looks still moves far more (20 m/s: 40 m in 3 s).
  double gnss_motion_sigmas = 5.0;
  /// Each stop found is shortened by this much at both ends, s, so that the start and end of
  /// the motion, which the window tests see only once they have built up, stay outside it.
  double edge_guard_s = 0.2;

  bool IsValid(std::string* why) const;
};

/// A time interval [start_s, end_s] during which the vehicle stands still.
struct StopInterval {
  double start_s = 0.0;
  double end_s = 0.0;
};

/// The stops of a dataset, in time order, disjoint, each at least options.min_duration_s long.
/// Needs the IMU; uses the LDV and DGPS where present. Throws InputError for invalid options.
std::vector<StopInterval> DetectStops(const Dataset& dataset, const StopDetectionOptions& options = {});

}  // namespace ldvcal
