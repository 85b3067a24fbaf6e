#include "ldvcal/sim/imu_errors.h"

#include <array>
#include <cmath>

#include "ldvcal/sim/random.h"

namespace ldvcal::sim {
namespace {

// The bias wander of one sensor type: a GaussMarkov per axis on its own stream.
class BiasWander {
 public:
  BiasWander(double sigma, double tau_s, std::uint64_t seed, RandomStream stream)
      : on_(sigma > 0.0), random_(seed, stream), axes_{{{sigma, tau_s}, {sigma, tau_s}, {sigma, tau_s}}} {}
  bool on() const { return on_; }
  /// The wander at the next sample, `dt_s` after the previous one (the first: stationary start).
  Eigen::Vector3d Next(double dt_s) {
    Eigen::Vector3d b;
    for (int i = 0; i < 3; ++i) b[i] = started_ ? axes_[i].Step(dt_s, random_) : axes_[i].Start(random_);
    started_ = true;
    return b;
  }

 private:
  bool on_;
  bool started_ = false;
  RandomSource random_;
  std::array<GaussMarkov, 3> axes_;
};

}  // namespace

ImuErrors DrawImuErrors(const ImuScenario& imu, std::uint64_t seed) {
  RandomSource random(seed, RandomStream::kImuBias);
  ImuErrors errors;
  Eigen::Vector3d gyro, accel;
  for (int i = 0; i < 3; ++i) gyro[i] = imu.gyro_bias_sigma_radps * random.Normal();
  for (int i = 0; i < 3; ++i) accel[i] = imu.accel_bias_sigma_mps2 * random.Normal();
  errors.gyro_bias_radps = imu.gyro_bias_radps ? *imu.gyro_bias_radps : gyro;
  errors.accel_bias_mps2 = imu.accel_bias_mps2 ? *imu.accel_bias_mps2 : accel;
  errors.gyro_arw_radpsqrts = imu.gyro_arw_radpsqrts;
  errors.accel_vrw_mpspsqrts = imu.accel_vrw_mpspsqrts;
  RandomSource scale(seed, RandomStream::kImuScaleFactor);
  Eigen::Vector3d gyro_scale, accel_scale;
  for (int i = 0; i < 3; ++i) gyro_scale[i] = imu.gyro_scale_factor_sigma * scale.Normal();
  for (int i = 0; i < 3; ++i) accel_scale[i] = imu.accel_scale_factor_sigma * scale.Normal();
  errors.gyro_scale_factor = imu.gyro_scale_factor ? *imu.gyro_scale_factor : gyro_scale;
  errors.accel_scale_factor = imu.accel_scale_factor ? *imu.accel_scale_factor : accel_scale;
  errors.gyro_bias_instability_radps = imu.gyro_bias_instability_radps;
  errors.accel_bias_instability_mps2 = imu.accel_bias_instability_mps2;
  errors.bias_correlation_s = imu.bias_correlation_s;
  return errors;
}

void AddImuErrors(const ImuErrors& errors, double nominal_period_s, std::uint64_t seed,
                  std::vector<ImuSampleDouble>* samples) {
  RandomSource gyro_noise(seed, RandomStream::kGyroNoise);
  RandomSource accel_noise(seed, RandomStream::kAccelNoise);
  BiasWander gyro_wander(errors.gyro_bias_instability_radps, errors.bias_correlation_s, seed,
                         RandomStream::kGyroBiasWander);
  BiasWander accel_wander(errors.accel_bias_instability_mps2, errors.bias_correlation_s, seed,
                          RandomStream::kAccelBiasWander);
  const bool gyro_scaled = !errors.gyro_scale_factor.isZero(0.0);
  const bool accel_scaled = !errors.accel_scale_factor.isZero(0.0);
  double previous_time = samples->empty() ? 0.0 : samples->front().time_s - nominal_period_s;
  for (ImuSampleDouble& sample : *samples) {
    const double dt = sample.time_s - previous_time;
    previous_time = sample.time_s;
    // (I + diag(s)) * true increment, before the additive errors.
    if (gyro_scaled) sample.dtheta_b_rad += errors.gyro_scale_factor.cwiseProduct(sample.dtheta_b_rad);
    if (accel_scaled) sample.dvel_b_mps += errors.accel_scale_factor.cwiseProduct(sample.dvel_b_mps);
    Eigen::Vector3d gyro_bias = errors.gyro_bias_radps;
    Eigen::Vector3d accel_bias = errors.accel_bias_mps2;
    if (gyro_wander.on()) gyro_bias += gyro_wander.Next(dt);
    if (accel_wander.on()) accel_bias += accel_wander.Next(dt);
    const double sigma_angle = errors.gyro_arw_radpsqrts * std::sqrt(dt);
    const double sigma_velocity = errors.accel_vrw_mpspsqrts * std::sqrt(dt);
    for (int i = 0; i < 3; ++i) {
      sample.dtheta_b_rad[i] += gyro_bias[i] * dt + sigma_angle * gyro_noise.Normal();
      sample.dvel_b_mps[i] += accel_bias[i] * dt + sigma_velocity * accel_noise.Normal();
    }
  }
}

}  // namespace ldvcal::sim
