#include "ldvcal/estimation/bias_factor.h"

#include "ldvcal/estimation/gauss_markov.h"

namespace ldvcal::smoother {

using RowMajor33 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

bool BiasPriorFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  Eigen::Map<Eigen::Vector3d>{residuals} = inv_sigma_ * (Eigen::Map<const Eigen::Vector3d>(x[0]) - mean_);
  if (jacobians != nullptr && jacobians[0] != nullptr) {
    Eigen::Map<RowMajor33>{jacobians[0]} = inv_sigma_ * Eigen::Matrix3d::Identity();
  }
  return true;
}

bool BiasRandomWalkFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  Eigen::Map<Eigen::Vector3d>{residuals} =
      inv_sigma_ * (Eigen::Map<const Eigen::Vector3d>(x[1]) - Eigen::Map<const Eigen::Vector3d>(x[0]));
  if (jacobians == nullptr) return true;
  if (jacobians[0] != nullptr) Eigen::Map<RowMajor33>{jacobians[0]} = -inv_sigma_ * Eigen::Matrix3d::Identity();
  if (jacobians[1] != nullptr) Eigen::Map<RowMajor33>{jacobians[1]} = inv_sigma_ * Eigen::Matrix3d::Identity();
  return true;
}

bool BiasWanderPriorFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  const Eigen::Map<const Eigen::Vector3d> b0(x[0]), c(x[1]);
  Eigen::Map<Eigen::Vector3d>{residuals} = inv_sigma_ * (b0 - c);
  if (jacobians == nullptr) return true;
  if (jacobians[0] != nullptr) Eigen::Map<RowMajor33>{jacobians[0]} = inv_sigma_ * Eigen::Matrix3d::Identity();
  if (jacobians[1] != nullptr) Eigen::Map<RowMajor33>{jacobians[1]} = -inv_sigma_ * Eigen::Matrix3d::Identity();
  return true;
}

BiasWanderStepFactor::BiasWanderStepFactor(double sigma, double tau_s, double interval_s) {
  const GaussMarkovStep step = GaussMarkovStep::Over(interval_s, tau_s);
  phi_ = step.phi;
  inv_sigma_ = 1.0 / (sigma * step.noise_factor);
}

bool BiasWanderStepFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  const Eigen::Map<const Eigen::Vector3d> b0(x[0]), b1(x[1]), c(x[2]);
  Eigen::Map<Eigen::Vector3d>{residuals} = inv_sigma_ * ((b1 - c) - phi_ * (b0 - c));
  if (jacobians == nullptr) return true;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  if (jacobians[0] != nullptr) Eigen::Map<RowMajor33>{jacobians[0]} = -inv_sigma_ * phi_ * I;
  if (jacobians[1] != nullptr) Eigen::Map<RowMajor33>{jacobians[1]} = inv_sigma_ * I;
  if (jacobians[2] != nullptr) Eigen::Map<RowMajor33>{jacobians[2]} = -inv_sigma_ * (1.0 - phi_) * I;
  return true;
}

}  // namespace ldvcal::smoother
