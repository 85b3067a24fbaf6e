#pragma once
/// \file
/// IMU sensor errors of the simulation: turn-on biases, a Gauss-Markov bias wander (bias
/// instability), scale-factor errors and white noise on the increments (angle and velocity
/// random walk). A random walk of density N (rad/sqrt(s) or m/s/sqrt(s)) integrated over an
/// interval dt has standard deviation N sqrt(dt), independent between intervals (Groves 2013
/// §4.4.3), so each increment gets one normal draw of that size.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "ldvcal/sensors/measurements.h"
#include "ldvcal/sim/scenario.h"

namespace ldvcal::sim {

/// The true errors of one simulated IMU, in b.
struct ImuErrors {
  Eigen::Vector3d gyro_bias_radps = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias_mps2 = Eigen::Vector3d::Zero();
  double gyro_arw_radpsqrts = 0.0;   ///< angle random walk, rad/sqrt(s)
  double accel_vrw_mpspsqrts = 0.0;  ///< velocity random walk, m/s/sqrt(s)
  /// Scale-factor errors s per axis, dimensionless: measured = (1 + s_i) * true increment.
  Eigen::Vector3d gyro_scale_factor = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_scale_factor = Eigen::Vector3d::Zero();
  /// 1-sigma of the Gauss-Markov bias wanders, rad/s and m/s^2, and their correlation time, s.
  double gyro_bias_instability_radps = 0.0;
  double accel_bias_instability_mps2 = 0.0;
  double bias_correlation_s = 0.0;
};

/// The errors of the IMU described by `imu` for simulation `seed`: the fixed biases where the
/// scenario gives them, otherwise N(0, sigma) per axis from the stream RandomStream::kImuBias
/// (six draws, gyro x, y, z then accelerometer x, y, z, always made so that fixing one sensor's
/// bias leaves the other's draw unchanged); the scale factors likewise, given or N(0, sigma)
/// from the stream RandomStream::kImuScaleFactor (six draws in the same order); the noise
/// densities and bias instabilities as given.
ImuErrors DrawImuErrors(const ImuScenario& imu, std::uint64_t seed);

/// Turns every increment into (1 + s) * increment + (bias + wander) * dt + white noise
/// N(0, (density sqrt(dt))^2), per axis, in place. dt is each sample's interval (time minus
/// the previous time; the first sample's is `nominal_period_s`). Gyro and accelerometer noise
/// come from their own streams (RandomStream::kGyroNoise, kAccelNoise), three draws per sample,
/// x, y, z. The wander of each sensor type (where its instability is > 0) is a GaussMarkov per
/// axis, stationary start at the first sample and one exact step per sample after it, from the
/// streams RandomStream::kGyroBiasWander and kAccelBiasWander (three draws per sample, x, y, z);
/// it is held over each sample's interval. An error that is zero changes nothing, bit for bit.
void AddImuErrors(const ImuErrors& errors, double nominal_period_s, std::uint64_t seed,
                  std::vector<ImuSampleDouble>* samples);

}  // namespace ldvcal::sim
