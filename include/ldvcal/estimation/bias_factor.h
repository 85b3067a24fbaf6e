#pragma once
/// \file
/// IMU bias factors of the smoother: a prior from the sensor's 1-sigma turn-on bias
/// (dataset.yaml imu.gyro_bias_dph / accel_bias_ug); for the random-walk bias model, the
/// random walk between consecutive nodes, (b_k+1 - b_k) / (q sqrt(T)) (Groves 2013 §14.2.6);
/// for the Gauss-Markov model (bias instability, SPEC §3 imu.*_bias_instability_*), the exact
/// discrete first-order Gauss-Markov wander of the per-node bias b_k about the turn-on bias c
/// (gauss_markov.h): b_0 - c ~ N(0, sigma^2), (b_k+1 - c) - phi (b_k - c) ~ N(0, sigma^2 (1 - phi^2)).

#include <ceres/sized_cost_function.h>

#include <Eigen/Core>

namespace ldvcal::smoother {

/// r = (b - mean) / sigma per axis. Block: bias [3].
class BiasPriorFactor final : public ceres::SizedCostFunction<3, 3> {
 public:
  BiasPriorFactor(const Eigen::Vector3d& mean, double sigma) : mean_(mean), inv_sigma_(1.0 / sigma) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  Eigen::Vector3d mean_;
  double inv_sigma_;
};

/// r = (b_k+1 - b_k) / sigma with sigma = random-walk density * sqrt(T). Blocks: b_k, b_k+1.
class BiasRandomWalkFactor final : public ceres::SizedCostFunction<3, 3, 3> {
 public:
  explicit BiasRandomWalkFactor(double sigma) : inv_sigma_(1.0 / sigma) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  double inv_sigma_;
};

/// r = (b_0 - c) / sigma: the stationary start of the wander. Blocks: b_0 [3], c [3].
class BiasWanderPriorFactor final : public ceres::SizedCostFunction<3, 3, 3> {
 public:
  explicit BiasWanderPriorFactor(double sigma) : inv_sigma_(1.0 / sigma) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  double inv_sigma_;
};

/// r = ((b_k+1 - c) - phi (b_k - c)) / (sigma sqrt(1 - phi^2)), phi = exp(-T / tau).
/// Blocks: b_k [3], b_k+1 [3], c [3].
class BiasWanderStepFactor final : public ceres::SizedCostFunction<3, 3, 3, 3> {
 public:
  BiasWanderStepFactor(double sigma, double tau_s, double interval_s);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  double phi_;
  double inv_sigma_;
};

}  // namespace ldvcal::smoother
