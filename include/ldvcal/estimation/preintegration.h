#pragma once
/// \file
/// IMU preintegration between two smoother nodes, in the inertial frame i_k that coincides with
/// the Earth-fixed frame e at the first node's time t_k (derivation: docs/smoother.md §2).
///
/// With tau = t - t_k, the gyro's inertial rate integrates to Delta R(tau) = C_{b_k b(t)}, so the
/// attitude is exactly C_e_b(t) = Exp(-[omega_ie] tau) C_e_b(t_k) Delta R(tau): the Earth rotation
/// enters only through the known Exp(-[omega_ie] tau), never through the integrated increments.
/// The specific force integrates, in i_k and resolved in b_k, to
///   Delta v(tau) = int_0^tau Delta R f ds,  Delta p(tau) = int_0^tau int_0^s Delta R f ds' ds,
/// (Forster et al. 2017 eqs. 33-35 with the inertial frame i_k for their world frame), so that the
/// Coriolis and centrifugal terms of the e-frame equations become exact frame rotations in the
/// factor instead of approximations inside the integral. Per sample the increments carry Savage's
/// two-sample coning and sculling corrections (Savage 1998, eqs. 7.1.1.1-11 and 7.2.2.2-22) as the
/// strapdown mechanization does, the first-order bias Jacobians (Forster 2017 appendix A), the
/// first-order scale-factor Jacobians (the same recursion with d theta_j / d s_g = -diag(theta_j)
/// for d theta_j / d b_g = -I dt_j, likewise for the accelerometers) and the covariance from angle
/// and velocity random walk (Forster 2017 eq. 63).

#include <Eigen/Core>

namespace ldvcal::smoother {

/// White-noise densities of the IMU (dataset.yaml imu.gyro_arw_dpsh, accel_vrw_ugpsHz, in SI).
struct ImuNoiseDensities {
  double gyro_arw_radpsqrts = 0.0;   ///< angle random walk, rad/sqrt(s)
  double accel_vrw_mpspsqrts = 0.0;  ///< velocity random walk, m/s/sqrt(s)
};

/// One IMU output interval: angle and velocity increments over dt_s (ImuSample minus the time).
struct ImuIncrement {
  Eigen::Vector3d dtheta_rad = Eigen::Vector3d::Zero();
  Eigen::Vector3d dvel_mps = Eigen::Vector3d::Zero();
  double dt_s = 0.0;
};

/// The preintegrated measurement over (t_k, t_k + dt_s] at the bias linearisation point.
struct PreintegratedImu {
  double dt_s = 0.0;  ///< tau, s
  int num_samples = 0;
  Eigen::Matrix3d delta_R = Eigen::Matrix3d::Identity();  ///< C_{b_k b(t)}
  Eigen::Vector3d delta_v_mps = Eigen::Vector3d::Zero();  ///< resolved in b_k
  Eigen::Vector3d delta_p_m = Eigen::Vector3d::Zero();    ///< resolved in b_k
  /// First-order bias Jacobians: Delta R(b) = Delta R Exp(d_R_d_bg (b_g - b_g_lin)), and
  /// Delta v(b) = Delta v + d_v_d_bg (b_g - b_g_lin) + d_v_d_ba (b_a - b_a_lin), likewise Delta p.
  Eigen::Matrix3d d_R_d_bg = Eigen::Matrix3d::Zero();  ///< rad per rad/s
  Eigen::Matrix3d d_v_d_bg = Eigen::Matrix3d::Zero();  ///< m/s per rad/s
  Eigen::Matrix3d d_v_d_ba = Eigen::Matrix3d::Zero();  ///< m/s per m/s^2
  Eigen::Matrix3d d_p_d_bg = Eigen::Matrix3d::Zero();  ///< m per rad/s
  Eigen::Matrix3d d_p_d_ba = Eigen::Matrix3d::Zero();  ///< m per m/s^2
  /// First-order scale-factor Jacobians at s = 0 (measured increment = (I + diag(s)) true
  /// increment + bias dt + noise, s_g, s_a dimensionless per body axis): Delta R(s) = Delta R
  /// Exp(d_R_d_bg db_g + d_R_d_sg s_g), Delta v(s) = Delta v(b) + d_v_d_sg s_g + d_v_d_sa s_a,
  /// likewise Delta p. Zero unless computed with_jacobians_and_covariance.
  Eigen::Matrix3d d_R_d_sg = Eigen::Matrix3d::Zero();  ///< rad per unit scale factor
  Eigen::Matrix3d d_v_d_sg = Eigen::Matrix3d::Zero();  ///< m/s per unit scale factor
  Eigen::Matrix3d d_v_d_sa = Eigen::Matrix3d::Zero();  ///< m/s per unit scale factor
  Eigen::Matrix3d d_p_d_sg = Eigen::Matrix3d::Zero();  ///< m per unit scale factor
  Eigen::Matrix3d d_p_d_sa = Eigen::Matrix3d::Zero();  ///< m per unit scale factor
  /// Covariance of [delta phi (right perturbation of Delta R), delta v, delta p], SI.
  Eigen::Matrix<double, 9, 9> covariance = Eigen::Matrix<double, 9, 9>::Zero();
  Eigen::Vector3d gyro_bias_lin_radps = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias_lin_mps2 = Eigen::Vector3d::Zero();

  /// Delta R, Delta v, Delta p corrected to first order to other biases (Forster 2017 eq. 44).
  Eigen::Matrix3d CorrectedDeltaR(const Eigen::Vector3d& gyro_bias_radps) const;
  Eigen::Vector3d CorrectedDeltaV(const Eigen::Vector3d& gyro_bias_radps,
                                  const Eigen::Vector3d& accel_bias_mps2) const;
  Eigen::Vector3d CorrectedDeltaP(const Eigen::Vector3d& gyro_bias_radps,
                                  const Eigen::Vector3d& accel_bias_mps2) const;
};

/// Accumulates PreintegratedImu sample by sample.
class ImuPreintegrator {
 public:
  /// `with_jacobians_and_covariance` = false integrates Delta R, v, p only (for cheap look-ups).
  ImuPreintegrator(const Eigen::Vector3d& gyro_bias_lin_radps, const Eigen::Vector3d& accel_bias_lin_mps2,
                   const ImuNoiseDensities& noise, bool coning_sculling = true,
                   bool with_jacobians_and_covariance = true);

  /// Adds one IMU interval. `previous` is the interval before it (nullptr if none), used by the
  /// two-sample coning and sculling terms exactly as the strapdown mechanization uses it.
  void Integrate(const ImuIncrement& current, const ImuIncrement* previous);

  /// Delta R, Delta v, Delta p as they are a fraction alpha in [0, 1] into `current` (constant
  /// rates within one IMU interval; without the two-sample terms, which are ~1e-5 m/s and
  /// ~1e-10 rad here). The bias and scale-factor Jacobians there are those at the start of
  /// `current` (the accessors below).
  void PartialDeltas(const ImuIncrement& current, double alpha, Eigen::Matrix3d* delta_R,
                     Eigen::Vector3d* delta_v_mps, Eigen::Vector3d* delta_p_m) const;

  /// The result so far, covariance assembled from its blocks.
  PreintegratedImu Result() const;
  const Eigen::Matrix3d& delta_R() const { return r_.delta_R; }
  const Eigen::Vector3d& delta_v_mps() const { return r_.delta_v_mps; }
  const Eigen::Vector3d& delta_p_m() const { return r_.delta_p_m; }
  double dt_s() const { return r_.dt_s; }
  const Eigen::Matrix3d& d_R_d_bg() const { return r_.d_R_d_bg; }
  const Eigen::Matrix3d& d_v_d_bg() const { return r_.d_v_d_bg; }
  const Eigen::Matrix3d& d_v_d_ba() const { return r_.d_v_d_ba; }
  const Eigen::Matrix3d& d_p_d_bg() const { return r_.d_p_d_bg; }
  const Eigen::Matrix3d& d_p_d_ba() const { return r_.d_p_d_ba; }
  const Eigen::Matrix3d& d_R_d_sg() const { return r_.d_R_d_sg; }
  const Eigen::Matrix3d& d_v_d_sg() const { return r_.d_v_d_sg; }
  const Eigen::Matrix3d& d_v_d_sa() const { return r_.d_v_d_sa; }
  const Eigen::Matrix3d& d_p_d_sg() const { return r_.d_p_d_sg; }
  const Eigen::Matrix3d& d_p_d_sa() const { return r_.d_p_d_sa; }
  const Eigen::Vector3d& gyro_bias_lin_radps() const { return r_.gyro_bias_lin_radps; }
  const Eigen::Vector3d& accel_bias_lin_mps2() const { return r_.accel_bias_lin_mps2; }

 private:
  PreintegratedImu r_;  // covariance field unused until Result()
  ImuNoiseDensities noise_;
  bool coning_sculling_;
  bool full_;
  // Covariance blocks (symmetric 9x9 as 3x3 blocks), order [phi, v, p].
  Eigen::Matrix3d s_RR_ = Eigen::Matrix3d::Zero(), s_Rv_ = Eigen::Matrix3d::Zero(),
                  s_Rp_ = Eigen::Matrix3d::Zero(), s_vv_ = Eigen::Matrix3d::Zero(),
                  s_vp_ = Eigen::Matrix3d::Zero(), s_pp_ = Eigen::Matrix3d::Zero();
};

}  // namespace ldvcal::smoother
