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
/// accel bias [3]; GnssNodeFactor optionally appends the IMU scale-factor errors s_g [3], s_a [3].

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <vector>

#include "ldvcal/estimation/ecef_earth.h"
#include "ldvcal/estimation/preintegration.h"

namespace ldvcal::smoother {

/// The parts of one fix's residual (GnssResidual): what the preintegration to the fix gives,
/// x_b = x_b0 + B_g b_g + B_a b_a (fixed per preintegration, shared between builds) ...
struct GnssDisplacement {
  double tau_s = 0.0;                              ///< t - t_k, s
  Eigen::Vector3d x_b0 = Eigen::Vector3d::Zero();  ///< x_b at zero biases, m
  // B_g, B_a in single precision (104 bytes a fix instead of 176, 26 MB less at 10 h): float's
  // rounding moves B b by < 1e-8 m at biases up to 10 deg/h and 1 mg (docs/smoother.md §5).
  Eigen::Matrix3f B_g = Eigen::Matrix3f::Zero();   ///< d x_b / d b_g, m per rad/s
  Eigen::Matrix3f B_a = Eigen::Matrix3f::Zero();   ///< d x_b / d b_a, m per m/s^2
};
/// ... its scale-factor terms x_b += B_sg s_g + B_sa s_a (kept only where those are estimated) ...
struct GnssScaleDisplacement {
  Eigen::Matrix3d B_sg = Eigen::Matrix3d::Zero();  ///< d x_b / d s_g, m per unit scale factor
  Eigen::Matrix3d B_sa = Eigen::Matrix3d::Zero();  ///< d x_b / d s_a, m per unit scale factor
};
/// A bound on a fix's scale-factor terms, from the preintegration's recursions (preintegration.h;
/// |J_r| <= 1, so |d_R_d_sg s_g| <= omega_max tau |s_g|_inf, and Delta v, Delta p integrate it):
///   |B_sg s_g + B_sa s_a| <= tau^2/2 f_max |s_a|_inf + (tau^3/6 f_max + |l_b| tau) omega_max |s_g|_inf,
/// with f_max (m/s^2, the reaction to gravity included) and omega_max (rad/s) the largest measured
/// specific force and rotation rate up to tau (s) and |l_b| the antenna lever arm (m). The
/// smoother leaves the terms out where this is far below the DGPS sigma (docs/smoother.md §5.4).
double GnssScaleDisplacementBound_m(double tau_s, double specific_force_max_mps2, double rate_max_radps,
                                    double lever_arm_m, double gyro_scale_max, double accel_scale_max);

/// ... and what depends on the fix and on the build (GnssResidual::SetFix): the whitening and
/// the constant terms (the correlated error's terms, where modelled, are GnssErrorTerms').
struct GnssFixTerms {
  Eigen::Matrix3d SC = Eigen::Matrix3d::Identity();  ///< diag(1/sigma_enu) C_n_e C_e_i(tau), 1/m
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  ///< whitened constant terms (see Make), -

  /// Sets SC and offset for a fix tau_s after its node (GnssResidual::SetFix).
  void Set(double tau_s, const Eigen::Vector3d& origin_e_m, const Eigen::Vector3d& fix_e_m,
           const Eigen::Matrix3d& whitening, const Eigen::Vector3d& gravitation_k_e,
           const Eigen::Vector3d& gravitation_change_e, double interval_s);
};

/// One fix's residual in the form the factors evaluate: with the antenna's displacement from
/// node k in b_k, affine in the biases to first order (Forster 2017 eq. 44 for Delta p, and
/// Delta R(b_g) l = Delta R (l + (d_R_d_bg db_g) x l)),
///   x_b = Delta p + Delta R l_b + B_g (b_g - b_g,lin) + B_a (b_a - b_a,lin) = x_b0 + B_g b_g + B_a b_a,
///   B_g = d_p_d_bg - Delta R [l_b]x d_R_d_bg,  B_a = d_p_d_ba,
/// and, with the IMU scale-factor errors (preintegration.h, first order at s = 0),
///   x_b += B_sg s_g + B_sa s_a,  B_sg = d_p_d_sg - Delta R [l_b]x d_R_d_sg,  B_sa = d_p_d_sa
/// (used only by a GnssNodeFactor built with_scale_factors),
/// the whitened residual is  SC (p_k + (v_k + omega_ie x p_k) tau + C_e_b,k x_b) + offset  with
/// SC = diag(1/sigma_enu) C_n_e C_e_i(tau) and `offset` every constant term (origin, gravity,
/// the fix). 22 numbers per fix from the preintegration (B_g, B_a in single precision; + 18 with
/// the scale factors) and 12 per build (+ 2 weights with the correlated error), instead of the
/// whole preintegration: the 48 700 fixes of paper-sim are evaluated
/// ~10 times per solve.
struct GnssResidual : GnssDisplacement, GnssScaleDisplacement, GnssFixTerms {
  /// The one way a fix is built is Displacement (while preintegrating) then SetFix (per build).
  /// This convenience does both from a whole preintegration (tests and benchmarks): a fix at ECEF
  /// `fix_e_m` with ENU 1-sigma `sigma_enu_m`, tau = at.dt_s after node k, with gravitation G_k
  /// (at node k, linearisation) and its change dG over the interval T.
  static GnssResidual Make(const PreintegratedImu& at, const Eigen::Vector3d& lever_arm_b_m,
                           const Eigen::Vector3d& origin_e_m, const Eigen::Vector3d& fix_e_m,
                           const Eigen::Vector3d& sigma_enu_m, const Eigen::Vector3d& gravitation_k_e,
                           const Eigen::Vector3d& gravitation_change_e, double interval_s);
  /// diag(1/sigma_enu) C_n_e at the fix's latitude and longitude (rad): ECEF to whitened ENU.
  static Eigen::Matrix3d Whitening(double lat_rad, double lon_rad, const Eigen::Vector3d& sigma_enu_m);

  /// The displacement part (tau, x_b0, B_g, B_a, B_sg, B_sa) depends only on the
  /// preintegration to the epoch and the lever arm, so the smoother computes it while it
  /// preintegrates and keeps these numbers, not the preintegration; SetFix adds what depends
  /// on the fix and on the build (origin, gravitation at the node). Arguments as PreintegratedImu;
  /// the scale-factor Jacobians default to zero (B_sg = B_sa = 0: no scale-factor blocks).
  static GnssResidual Displacement(double tau_s, const Eigen::Matrix3d& delta_R, const Eigen::Vector3d& delta_p_m,
                                   const Eigen::Matrix3d& d_R_d_bg, const Eigen::Matrix3d& d_p_d_bg,
                                   const Eigen::Matrix3d& d_p_d_ba, const Eigen::Vector3d& gyro_bias_lin_radps,
                                   const Eigen::Vector3d& accel_bias_lin_mps2, const Eigen::Vector3d& lever_arm_b_m,
                                   const Eigen::Matrix3d& d_R_d_sg = Eigen::Matrix3d::Zero(),
                                   const Eigen::Matrix3d& d_p_d_sg = Eigen::Matrix3d::Zero(),
                                   const Eigen::Matrix3d& d_p_d_sa = Eigen::Matrix3d::Zero());
  /// Sets SC and offset on a Displacement: what depends on the fix and on the build.
  void SetFix(const Eigen::Vector3d& origin_e_m, const Eigen::Vector3d& fix_e_m, const Eigen::Matrix3d& whitening,
              const Eigen::Vector3d& gravitation_k_e, const Eigen::Vector3d& gravitation_change_e, double interval_s);

  template <typename T>
  bool operator()(const T* q, const T* v, const T* p, const T* bg, const T* ba, T* residual) const {
    return operator()(q, v, p, bg, ba, static_cast<const T*>(nullptr), static_cast<const T*>(nullptr), residual);
  }
  /// With the scale-factor errors s_g, s_a (nullptr: zero).
  template <typename T>
  bool operator()(const T* q, const T* v, const T* p, const T* bg, const T* ba, const T* sg, const T* sa,
                  T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q_e_b(q);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> v_k(v), p_k(p), b_g(bg), b_a(ba);
    Eigen::Matrix<T, 3, 1> x_b =
        x_b0.cast<T>() + B_g.cast<double>().cast<T>() * b_g + B_a.cast<double>().cast<T>() * b_a;
    if (sg != nullptr && sa != nullptr) {
      x_b += B_sg.cast<T>() * Eigen::Map<const Eigen::Matrix<T, 3, 1>>(sg) +
             B_sa.cast<T>() * Eigen::Map<const Eigen::Matrix<T, 3, 1>>(sa);
    }
    const Eigen::Matrix<T, 3, 1> w(T(0), T(0), T(geodesy::kEarthRate_radps));
    const T tau = T(tau_s);
    const Eigen::Matrix<T, 3, 1> inner = p_k + (v_k + w.cross(p_k)) * tau + q_e_b.toRotationMatrix() * x_b;
    Eigen::Map<Eigen::Matrix<T, 3, 1>>{residual} = SC.cast<T>() * inner + offset.cast<T>();
    return true;
  }

  /// Ceres cost function with the analytic Jacobians of GnssFactor (the templated operator()
  /// above is the reference the tests differentiate automatically).
  static ceres::CostFunction* Create(const GnssResidual& r);
  /// The same residual with automatic differentiation (tests).
  static ceres::CostFunction* CreateAutoDiff(const GnssResidual& r) {
    return new ceres::AutoDiffCostFunction<GnssResidual, 3, 4, 3, 3, 3, 3>(new GnssResidual(r));
  }
  /// The same with the blocks s_g [3], s_a [3] appended (tests).
  static ceres::CostFunction* CreateAutoDiffWithScaleFactors(const GnssResidual& r) {
    return new ceres::AutoDiffCostFunction<GnssResidual, 3, 4, 3, 3, 3, 3, 3, 3>(new GnssResidual(r));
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

/// The displacement parts of one node interval's fixes, in time order: computed once per
/// preintegration and shared (not copied) by the node's GnssNodeFactor and the factors that
/// replace it (outlier passes, rebuilds at new gravitation or noise model). A view: the numbers
/// live in a block whose owner the shared_ptr holding this view keeps alive (the smoother's: one
/// block for the drive, PreintegrateAll; Own: a block of their own).
struct GnssNodeDisplacements {
  const GnssDisplacement* at = nullptr;          ///< [count]
  const GnssScaleDisplacement* scale = nullptr;  ///< [count], parallel to `at`; nullptr without scale factors
  size_t count = 0;

  /// A view together with its own block of the given displacements (tests, benchmarks);
  /// `scale` empty or as long as `at`.
  static std::shared_ptr<const GnssNodeDisplacements> Own(std::vector<GnssDisplacement> at,
                                                          std::vector<GnssScaleDisplacement> scale = {});
};

/// The correlated DGPS error at one fix (gauss_markov.h), ENU: fix = truth + e(t) + white, with
/// e(t) = w_k e_k + w_k1 e_k+1 from the error states of nodes k, k + 1 (GaussMarkovBridge).
struct GnssErrorWeights {
  double w_k = 0.0, w_k1 = 0.0;
};
/// A GnssNodeFactor's correlated-error terms (with error blocks only): fix i's whitened residual
/// gains + diag(1 / white sigma) (w_k e_k + w_k1 e_k+1). The white sigma is the one its SC was
/// made with, read from the model's per-fix vector (shared, not copied: 24 bytes a fix less, and
/// 1/sigma recomputed per evaluation, three divisions, instead of kept: 24 more).
struct GnssErrorTerms {
  /// White 1-sigma (m, ENU) by displacement index, parallel to the factor's displacements (an
  /// aliasing pointer into the noise model's vector, which it keeps alive).
  std::shared_ptr<const Eigen::Vector3d> white_sigma_enu_m;
  std::vector<GnssErrorWeights> weights;  ///< per fix, parallel to the factor's terms
};

/// How a GnssNodeFactor presents its fixes to Ceres (docs/smoother.md §5, "Compressed rows").
enum class GnssNodeRows {
  /// 3 whitened, loss-corrected rows per fix: the residual whose Jacobian the tests check by
  /// numeric differences.
  kPerFix,
  /// The same cost, J^T J and J^T r in n_t + 1 rows, n_t the block's tangent dimension (15, + 3
  /// per error state, + 6 with the scale factors) instead of 3 per fix: ~3x less Jacobian for
  /// Ceres to store (and to copy: Ceres 2.1 appends the LM diagonal to it, AppendRows). Used only
  /// where it has fewer rows (3 n_fixes > n_t + 1), per fix otherwise.
  kCompressed,
};

/// All DGPS fixes of one node interval as one residual block, blocks as GnssResidual, then
/// (with the correlated error modelled) the error states e_k [3] and, but at the last node,
/// e_k+1 [3], then (with_scale_factors) the IMU scale-factor errors s_g [3], s_a [3] (blocks
/// 5 + num_error_blocks and 6 + num_error_blocks). One block per node instead of one per fix:
/// at 10 Hz and 2-s nodes 20x fewer residual blocks for Ceres' per-block work (evaluation,
/// J^T J assembly), the same cost.
///
/// The robust loss stays per fix: each fix's whitened residual r (s = |r|^2) is returned as
/// g(s) r with g = sqrt(rho(s) / s), so that the block's cost 1/2 sum |g r|^2 = 1/2 sum rho(s)
/// is exactly what Ceres would give one block per fix with that loss; the Jacobian is the exact
/// derivative g J + 2 g'(s) r r^T J (for Huber inliers g = 1, g' = 0: the plain fix).
///
/// kCompressed: with J (3 n_fixes x n_t, tangent, loss-corrected) and r the per-fix rows above,
/// the block returns the rows of the triangular factor instead: J^T J = R^T R (Cholesky, or the
/// Householder QR of [J r] where J^T J is singular to working precision), r_c = R^-T J^T r and
/// one last row rho = sqrt(|r|^2 - |r_c|^2) with a zero Jacobian (r_c and rho are Q^T r for the
/// orthogonal Q of J = Q R: an isometry of r), so that
///   cost 1/2 (|r_c|^2 + rho^2) = 1/2 |r|^2,  gradient R^T r_c = J^T r,  Gauss-Newton R^T R = J^T J,
/// which is all that Ceres' Levenberg-Marquardt (the step, the model's cost change, the Jacobi
/// scaling and LM diagonal from J^T J's diagonal), ceres::Covariance and the chain covariance
/// use: the solve and the sigmas are those of kPerFix. The quaternion's ambient Jacobian is
/// R_phi 4 PlusJacobian^T (so3_manifold.h), as per fix. Q depends on x, so these rows'
/// Jacobian is not their derivative: a per-row numeric-difference check does not apply (the
/// tests check the cost, J^T J and J^T r against kPerFix and the gradient against numeric
/// differences of the cost). A cost-only evaluation (no Jacobians) returns (|r|, 0, ..., 0),
/// another isometry of r.
class GnssNodeFactor final : public ceres::CostFunction {
 public:
  /// The smoother's: fix i is displacement index[i] of `displacements` (shared with the
  /// preintegration, not copied) with terms[i]. `loss` (nullptr: none) is applied per fix and
  /// must outlive the factor (not owned). `with_scale_factors`: x_b gains B_sg s_g + B_sa s_a
  /// (displacements->scale, which must then be filled), two blocks appended.
  /// `error`: the correlated error's terms, required (filled) where num_error_blocks > 0.
  GnssNodeFactor(std::shared_ptr<const GnssNodeDisplacements> displacements, std::vector<uint32_t> index,
                 std::vector<GnssFixTerms> terms, const ceres::LossFunction* loss, int num_error_blocks,
                 bool with_scale_factors, GnssNodeRows rows, GnssErrorTerms error = {});
  /// From whole residuals, fix i = fixes[i] (tests, benchmarks); with error blocks, `error`
  /// gives the white sigma by fix (fixes' order) and the weights.
  GnssNodeFactor(const std::vector<GnssResidual>& fixes, const ceres::LossFunction* loss, int num_error_blocks = 0,
                 bool with_scale_factors = false, GnssNodeRows rows = GnssNodeRows::kPerFix, GnssErrorTerms error = {});
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  /// The whitened residual of fix i without the loss (outlier test, statistics).
  Eigen::Vector3d RawResidual(size_t i, double const* const* parameters) const;
  size_t num_fixes() const { return terms_.size(); }
  /// Fix i's build terms (SC, offset, the correlated error's weights) and its displacement.
  const GnssFixTerms& fix_terms(size_t i) const { return terms_[i]; }
  uint32_t displacement_index(size_t i) const { return index_[i]; }
  /// Fix i's correlated-error weights and the white sigma its SC was made with (m, ENU); with
  /// error blocks only.
  const GnssErrorWeights& error_weights(size_t i) const { return error_.weights[i]; }
  const Eigen::Vector3d& white_sigma_enu_m(size_t i) const { return error_.white_sigma_enu_m.get()[index_[i]]; }
  /// The correlated-error terms (DropRejectedFixes: the kept fixes' on the same shared sigma).
  const GnssErrorTerms& error_terms() const { return error_; }
  const std::shared_ptr<const GnssNodeDisplacements>& displacements() const { return displacements_; }
  int num_error_blocks() const { return num_error_blocks_; }
  bool with_scale_factors() const { return with_scale_factors_; }
  /// Whether the rows are the compressed ones (kCompressed and fewer rows that way).
  bool compressed() const { return compressed_; }
  /// n_t: the tangent dimension of the blocks, 15 + 3 num_error_blocks (+ 6 with scale factors).
  int tangent_size() const { return tangent_size_; }

 private:
  /// Checks the fixes against the displacements, sets the blocks and the rows.
  void Configure(GnssNodeRows rows);

  std::shared_ptr<const GnssNodeDisplacements> displacements_;
  std::vector<uint32_t> index_;
  std::vector<GnssFixTerms> terms_;
  GnssErrorTerms error_;
  const ceres::LossFunction* loss_;
  int num_error_blocks_;
  bool with_scale_factors_;
  int tangent_size_ = 0;
  bool compressed_ = false;
};

}  // namespace ldvcal::smoother
