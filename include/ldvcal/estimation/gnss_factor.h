#pragma once
/// \file
/// The DGPS factor (docs/smoother.md §5): the antenna position at any epoch t in [t_k, t_k+1),
/// propagated from node k with the preintegration up to t (tau = t - t_k), against the DGPS fix:
///   r_ant(t) = C_e_i(tau) [ r_k + v^i_k tau + C_e_b,k (Delta p(tau) + Delta R(tau) l_b) + int int G ]
/// with C_e_i(tau) = Exp(-tau [omega_ie]) and v^i_k = v_k + omega_ie x r_k (preintegration.h), l_b
/// the antenna lever arm. The residual is resolved in the fix's ENU axes and divided by its
/// per-axis sigma. At tau = 0 it is r_k + C_e_b,k l_b. The bias correction of Delta R acting on
/// the lever arm is taken to first order (|d_R_d_bg db_g| < 1e-7 rad, times |l_b| of metres).
///
/// Blocks: q_e_b,k [4], v_k [3], p_k [3] (offset from the smoother's origin), gyro bias [3],
/// accel bias [3].

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "ldvcal/estimation/ecef_earth.h"
#include "ldvcal/estimation/preintegration.h"

namespace ldvcal::smoother {

struct GnssResidual {
  PreintegratedImu at;            ///< preintegration from node k to the epoch (no covariance needed)
  Eigen::Vector3d lever_arm_b_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d C_e_i = Eigen::Matrix3d::Identity();  ///< Exp(-tau [omega_ie])
  Eigen::Vector3d constant_e_m = Eigen::Vector3d::Zero();  ///< origin and gravity terms (see Make)
  Eigen::Vector3d measured_rel_e_m = Eigen::Vector3d::Zero();  ///< fix minus origin, ECEF
  Eigen::Matrix3d whitening = Eigen::Matrix3d::Identity();  ///< diag(1/sigma_enu) C_n_e

  /// Builds the residual for a fix at ECEF `fix_e_m` with ENU 1-sigma `sigma_enu_m`, tau after
  /// node k, with gravitation G_k (at node k, linearisation) and its change dG over the
  /// interval T.
  static GnssResidual Make(const PreintegratedImu& at, const Eigen::Vector3d& lever_arm_b_m,
                           const Eigen::Vector3d& origin_e_m, const Eigen::Vector3d& fix_e_m,
                           const Eigen::Vector3d& sigma_enu_m, const Eigen::Vector3d& gravitation_k_e,
                           const Eigen::Vector3d& gravitation_change_e, double interval_s);

  template <typename T>
  bool operator()(const T* q, const T* v, const T* p, const T* bg, const T* ba, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q_e_b(q);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> v_k(v), p_k(p), b_g(bg), b_a(ba);
    const Eigen::Matrix<T, 3, 1> dbg = b_g - at.gyro_bias_lin_radps.cast<T>();
    const Eigen::Matrix<T, 3, 1> dba = b_a - at.accel_bias_lin_mps2.cast<T>();
    const Eigen::Matrix<T, 3, 1> dp = at.delta_p_m.cast<T>() + at.d_p_d_bg.cast<T>() * dbg + at.d_p_d_ba.cast<T>() * dba;
    const Eigen::Matrix<T, 3, 1> dphi = at.d_R_d_bg.cast<T>() * dbg;
    const Eigen::Matrix<T, 3, 1> l = lever_arm_b_m.cast<T>();
    const Eigen::Matrix<T, 3, 1> dR_l = at.delta_R.cast<T>() * (l + dphi.cross(l));
    const Eigen::Matrix<T, 3, 1> w(T(0), T(0), T(geodesy::kEarthRate_radps));
    const T tau = T(at.dt_s);
    const Eigen::Matrix<T, 3, 1> inner = p_k + (v_k + w.cross(p_k)) * tau + q_e_b.toRotationMatrix() * (dp + dR_l);
    const Eigen::Matrix<T, 3, 1> predicted = constant_e_m.cast<T>() + C_e_i.cast<T>() * inner;
    Eigen::Map<Eigen::Matrix<T, 3, 1>>{residual} = whitening.cast<T>() * (predicted - measured_rel_e_m.cast<T>());
    return true;
  }

  /// Ceres cost function with the analytic Jacobians of GnssFactor (the templated operator()
  /// above is the reference the tests differentiate automatically).
  static ceres::CostFunction* Create(const GnssResidual& r);
  /// The same residual with automatic differentiation (tests).
  static ceres::CostFunction* CreateAutoDiff(const GnssResidual& r) {
    return new ceres::AutoDiffCostFunction<GnssResidual, 3, 4, 3, 3, 3, 3>(new GnssResidual(r));
  }
};

/// GnssResidual with analytic Jacobians (right perturbation of the attitude, So3RightManifold):
/// with x = Delta p(b) + Delta R(b) l_b and S the whitening,
///   d/d phi = -S C_e_i C_e_b [x]x,  d/dv = S C_e_i tau,  d/dp = S C_e_i (I + tau [omega_ie]x),
///   d/db_g = S C_e_i C_e_b (d_p_d_bg - Delta R [l_b]x d_R_d_bg),  d/db_a = S C_e_i C_e_b d_p_d_ba.
class GnssFactor final : public ceres::SizedCostFunction<3, 4, 3, 3, 3, 3> {
 public:
  explicit GnssFactor(const GnssResidual& r) : r_(r) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  GnssResidual r_;
};

/// All DGPS fixes of one node interval as one residual block, 3 whitened rows per fix, blocks
/// as GnssResidual. One block per node instead of one per fix: at 10 Hz and 2-s nodes 20x fewer
/// residual blocks for Ceres' per-block work (evaluation, J^T J assembly), the same cost.
///
/// The robust loss stays per fix: each fix's whitened residual r (s = |r|^2) is returned as
/// g(s) r with g = sqrt(rho(s) / s), so that the block's cost 1/2 sum |g r|^2 = 1/2 sum rho(s)
/// is exactly what Ceres would give one block per fix with that loss; the Jacobian is the exact
/// derivative g J + 2 g'(s) r r^T J (for Huber inliers g = 1, g' = 0: the plain fix).
class GnssNodeFactor final : public ceres::CostFunction {
 public:
  /// `loss` (nullptr: none) is applied per fix and must outlive the factor (not owned).
  GnssNodeFactor(const std::vector<GnssResidual>& fixes, const ceres::LossFunction* loss);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  /// The whitened residual of fix i without the loss (outlier test, statistics).
  Eigen::Vector3d RawResidual(size_t i, double const* const* parameters) const;
  size_t num_fixes() const { return fixes_.size(); }

 private:
  std::vector<GnssResidual> fixes_;
  const ceres::LossFunction* loss_;
};

}  // namespace ldvcal::smoother
