#pragma once
/// \file
/// The IMU factor between nodes k and k+1 of the smoother (docs/smoother.md §3): the residual of
/// the preintegrated increments against the two node states in the Earth-fixed frame e,
/// written in the inertial frame i_k that coincides with e at t_k. With T = t_{k+1} - t_k,
/// C_ie = Exp(T [omega_ie]) (e at t_{k+1} seen from i_k), inertial velocities
/// v^i = v_e + omega_ie x r_e and the gravitation G integrated along the interval (linear in time
/// between the nodes' values, first order in omega_ie T),
///   r_R = Log( Delta R(b_g)^T  C_e_b,k^T  C_ie  C_e_b,k+1 )
///   r_v = C_e_b,k^T ( C_ie v^i_{k+1} - v^i_k - int G ) - Delta v(b)
///   r_p = C_e_b,k^T ( C_ie r_{k+1} - r_k - v^i_k T - int int G ) - Delta p(b)
/// whitened by the preintegration covariance. Coriolis and centrifugal terms are exact here:
/// they are the rotation C_ie and the omega x r of the inertial velocity (Groves 2013 eq. 5.28).
/// The neglected second-order gravity term (omega T)^2 g T / 6 is < 1e-8 m/s for T <= 2 s.
///
/// Parameter blocks: q_e_b,k [4, So3RightManifold], v_k [3], p_k [3] (ECEF offset from the
/// smoother's origin), q_e_b,k+1, v_k+1, p_k+1, gyro bias [3], accel bias [3], and with
/// `with_scale_factors` the gyro and accelerometer scale-factor errors s_g [3], s_a [3]
/// (dimensionless; preintegration.h), which correct Delta R, v, p to first order exactly as the
/// biases do: Delta R Exp(d_R_d_bg db_g + d_R_d_sg s_g), Delta v + ... + d_v_d_sg s_g + d_v_d_sa s_a.
/// Analytic Jacobians (Forster et al. 2017 appendix B with the Earth terms added).

#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <memory>

#include "ldvcal/estimation/ecef_earth.h"
#include "ldvcal/estimation/ecef_state.h"
#include "ldvcal/estimation/preintegration.h"

namespace ldvcal::smoother {

class ImuFactor final : public ceres::CostFunction {
 public:
  static constexpr int kNumResiduals = 9;
  static constexpr int kNumBlocks = 8;                     ///< without the scale factors
  static constexpr int kNumBlocksWithScaleFactors = 10;    ///< ... s_g [3] (block 8), s_a [3] (block 9)

  /// `origin_e_m` is the ECEF point the position blocks are offsets from; gravitation is
  /// linearised at each node; the smoother rebuilds the problem when a node moved more than
  /// SmootherOptions::relinearize_position_m from where it was linearised (a DGPS outage).
  /// `with_scale_factors` appends the blocks s_g, s_a (the preintegration must have been computed
  /// with_jacobians_and_covariance); off, the factor is the 8-block one, operation for operation.
  /// The preintegration is shared, not copied: the smoother keeps one per interval for the drive
  /// (PreintegrateAll) and its factors, in every rebuild, refer to it.
  ImuFactor(std::shared_ptr<const PreintegratedImu> preintegrated, const Eigen::Vector3d& origin_e_m,
            const GravitationLinearization& gravitation_k, const GravitationLinearization& gravitation_k1,
            bool with_scale_factors = false);
  /// The same on a copy of `preintegrated` (tests, benchmarks).
  ImuFactor(const PreintegratedImu& preintegrated, const Eigen::Vector3d& origin_e_m,
            const GravitationLinearization& gravitation_k, const GravitationLinearization& gravitation_k1,
            bool with_scale_factors = false)
      : ImuFactor(std::make_shared<const PreintegratedImu>(preintegrated), origin_e_m, gravitation_k, gravitation_k1,
                  with_scale_factors) {}

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

  /// The unwhitened residual [r_R, r_v, r_p] (rad, m/s, m) for statistics.
  Eigen::Matrix<double, 9, 1> RawResidual(double const* const* parameters) const;

  /// Predicts node k+1 from node k by the same model (for chaining tests and initial values).
  /// Positions are absolute ECEF here; gravitation is evaluated at the predicted end point.
  static EcefNavState Predict(const EcefNavState& node_k, const PreintegratedImu& preintegrated,
                              const Eigen::Vector3d& gyro_bias_radps, const Eigen::Vector3d& accel_bias_mps2);

  const PreintegratedImu& preintegrated() const { return *pre_; }
  const Eigen::Matrix<double, 9, 9>& sqrt_information() const { return sqrt_info_; }
  bool with_scale_factors() const { return with_scale_factors_; }

 private:
  // What Evaluate needs besides the shared preintegration. The smoother keeps one factor per
  // interval for the whole drive, so what is cheap to recompute per evaluation is not kept: L
  // (RawResidual refactors the covariance), [omega_ie]x and the gravitation weights (a few
  // products of T and [omega_ie]x, recomputed with the same operations).
  std::shared_ptr<const PreintegratedImu> pre_;  // never null
  bool with_scale_factors_;
  Eigen::Vector3d origin_e_m_;
  GravitationLinearization grav_k_, grav_k1_;
  Eigen::Matrix<double, 9, 9> sqrt_info_;  // L^-1, covariance = L L^T
  Eigen::Matrix3d C_ie_;          // Exp(T [omega_ie])
  Eigen::Vector3d w_r0_;          // omega_ie x origin
  Eigen::Vector3d d_pos0_;        // (C_ie - I) origin
  Eigen::Vector3d d_vel0_;        // (C_ie - I) (omega_ie x origin)
};

}  // namespace ldvcal::smoother
