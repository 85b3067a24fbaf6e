#pragma once
/// \file
/// The LDV factor of the smoother (docs/smoother.md §4): the mean, over one node interval, of a
/// beam's measured Doppler frequency (or of the combined speed) against its prediction from the
/// node state, the IMU increments inside the interval and the LDV calibration.
///
/// Between nodes the body velocity is exactly (inertial frame i_k, preintegration.h)
///   v_b(tau) = Delta R^T [ (I - tau [w_b]x) v_bk + tau g_bk + tau^2/(2T) dG_bk + Delta v - w_b x Delta p ]
/// with v_bk = C_e_b,k^T v_k, w_b = C_e_b,k^T omega_ie, g_bk = C_e_b,k^T g_e(r_k) (gravity with the
/// centrifugal term) and dG_bk the gravitation change over the interval. It is affine in v_bk,
/// w_b, g_bk and the biases, so its mean over the valid LDV epochs is exact from the sums of
/// Delta R^T, tau Delta R^T, ... collected at those epochs (LdvBeamSums). The LDV origin moves at
/// v_b + omega_eb_b x l_b; the m-frame velocity is v_m = C_b_m^T (.), C_b_m = Rz(psi) Rx(theta) Ry(phi)
/// (SPEC §2), and the beam frequencies are linear in v_m (paper eqs. 8-9):
///   f1 = (2/lambda)(v_y cos th1 - v_z sin th1),  f2 = (2/lambda)(v_y cos th2 + v_z sin th2),
///   th1 = th_d + dth + dd,  th2 = th_d + dth - dd  (mean tilt error dth, half difference dd),
/// so the mean frequency is the frequency of the mean velocity, with no approximation.
/// The beams see only the Y-Z plane of m; the heading misalignment is observed through the
/// vehicle's travel along Y_m (no side-slip, SPEC §2; the zero lateral component of the paper's
/// eq. 13 V_L^m = [0, v, 0]): a third residual, the mean X_m velocity of the vehicle's reference
/// point over the same epochs, against zero with 1-sigma side_slip_sigma_mps / sqrt(N). The
/// reference point is the IMU origin, as in the simulator (road_trajectory.h: the IMU origin
/// moves along the road); the LDV origin ahead of it slips by yaw rate x lever arm in turns.
/// Neglected: the gyro-bias dependence of Delta R^T acting on v_bk, |v| |d_R_d_bg db_g| < 1e-6 m/s.
/// Optionally an LDV time offset tau_L (the sample stamped t measures the velocity at t - tau_L):
/// applied to first order through LdvBeamSums::rate, error bound in docs/smoother.md §4.4.
///
/// Jacobians (LdvFrequencyFactor, LdvSpeedFactor; docs/smoother.md §4.5). Every residual row is
/// r = const + h_m . v_m (beam i: h_m = -(2/lambda)(0, cos th_i, -+sin th_i) / sigma; speed:
/// -(0, cos th1 + cos th2, sin th2 - sin th1) / (2 cos th_d sigma)), or the lateral row
/// r = -C_b_m.col(0) . v_imu / sigma. With V = (S(mean) - tau_L S(rate)) / N the chain rule is
///   d r = V^T dC_b_m h_m (misalignment: dRz/dpsi = [e_z]x Rz, likewise Rx, Ry)
///       + v_m . dh_m/dth (tilt, th_1,2 = th_d + tilt[0] +- tilt[1])
///       + h_b^T dS,  h_b = C_b_m h_m / N,  S linear in the sums (mean weight 1, rate weight -tau_L),
/// and d r / d tau_L = -h_b . S(rate) (zero without use_time_offset).
/// S = A v_bk - B (w_b x v_bk) + B g_b + B2 dG_b / 2T + D_g db_g + D_a db_a + P w_b + c
///     + (omega_ib - W b_g - A w_b) x l_b
/// (A, B, B2, P, D_g, D_a, W the sums of LdvAffineSums) is linear in the body vectors v_bk, w_b,
/// g_b, dG_b, in the biases and in l_b (d/dl = [omega_eb]x), and w_b x v_bk is bilinear. The
/// attitude enters only through these body vectors x_b = C_k^T x_e: with the right perturbation
/// C_e_b -> C_e_b Exp(delta), C_k^T x -> Exp(-delta) C_k^T x, so d x_b / d delta = [x_b]x
/// (Forster et al. 2017, eq. 9 and its first-order expansion), and a gradient row p on x_b adds
/// (p x x_b)^T to the tangent-space attitude row; v_k's row is p^T C_k^T for p on v_bk. The
/// tangent rows go to Ceres' 4 ambient coordinates through AmbientFromTangentJacobian.
///
/// Optional IMU scale-factor errors s_g, s_a (with_scale_factors; preintegration.h, first order at
/// s = 0): Delta R(s) = Delta R Exp(J_sg s_g) turns the whole bracket, so to first order
///   d v_b = [v_b]x J_sg s_g + Delta R^T (d_v_d_sg s_g + d_v_d_sa s_a),
/// and with v_b = Delta R^T (v_bk + tau g_bk + Delta v + ...) this is the constant
/// D_sg s_g + D_sa s_a (D_sg = sum [Delta R^T Delta v]x J_sg + Delta R^T d_v_d_sg, as D_g) plus the
/// bilinear sum_i s_g,i (A_i v_bk + B_i g_b), A_i = sum dDelta R^T/ds_g,i = -sum [J_sg e_i]x Delta R^T,
/// B_i the same weighted by tau. Left out: the turn of the Earth-rate and gravitation-change
/// terms (< |omega_ie| T |v| |J_sg s_g| ~ 1e-8 m/s). The gyro rate of the lever-arm term is
/// omega_ib - diag(omega_ib) s_g (sum: -diag(sum omega_ib) s_g, exact to first order; its size is
/// |omega| |s_g| |l_b| ~ 0.3 rad/s * 1e-5 * 1 m = 3e-6 m/s). Blocks s_g [3], s_a [3] follow the
/// time offset.

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <vector>

#include "ldvcal/estimation/preintegration.h"
#include "ldvcal/geodesy/earth.h"

namespace ldvcal::smoother {

/// The inputs of one LDV epoch tau after the node: the preintegrated Delta R, Delta v, Delta p up
/// to it, their bias Jacobians, and the raw gyro rate of the IMU interval containing it.
struct LdvEpoch {
  double tau_s = 0.0;
  Eigen::Matrix3d delta_R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d delta_v_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d delta_p_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d d_R_d_bg = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d d_v_d_bg = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d d_v_d_ba = Eigen::Matrix3d::Zero();
  Eigen::Vector3d omega_ib_radps = Eigen::Vector3d::Zero();
  /// Scale-factor Jacobians of Delta R, Delta v there (PreintegratedImu; zero: none).
  Eigen::Matrix3d d_R_d_sg = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d d_v_d_sg = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d d_v_d_sa = Eigen::Matrix3d::Zero();
};

/// The products of one epoch that the sums add up (computed once, shared by both beams).
struct LdvEpochTerms {
  double tau_s = 0.0;
  Eigen::Matrix3d dRt = Eigen::Matrix3d::Zero();           ///< Delta R^T
  Eigen::Vector3d dRt_dv = Eigen::Vector3d::Zero();        ///< Delta R^T Delta v
  Eigen::Matrix3d dRt_skew_dp = Eigen::Matrix3d::Zero();   ///< Delta R^T [Delta p]x
  Eigen::Matrix3d d_dRtdv_d_bg = Eigen::Matrix3d::Zero();  ///< d(Delta R^T Delta v)/d b_g
  Eigen::Matrix3d d_dRtdv_d_ba = Eigen::Matrix3d::Zero();  ///< d(Delta R^T Delta v)/d b_a
  Eigen::Vector3d omega_ib = Eigen::Vector3d::Zero();      ///< raw gyro rate, rad/s
  Eigen::Matrix3d d_dRtdv_d_sg = Eigen::Matrix3d::Zero();  ///< d(Delta R^T Delta v)/d s_g, m/s
  Eigen::Matrix3d d_dRtdv_d_sa = Eigen::Matrix3d::Zero();  ///< d(Delta R^T Delta v)/d s_a, m/s
  Eigen::Matrix3d d_dRt_d_sg[3] = {Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Zero(),
                                   Eigen::Matrix3d::Zero()};  ///< d(Delta R^T)/d s_g,i
  /// Whether the epoch carried scale-factor Jacobians (any of LdvEpoch::d_R_d_sg, d_v_d_sg,
  /// d_v_d_sa non-zero): without them the three scale-factor terms above are exactly zero and
  /// the sums keep no scale-factor part (LdvAffineSums::scale_factor_terms).
  bool has_scale_factor_terms = false;
  LdvEpochTerms() = default;
  explicit LdvEpochTerms(const LdvEpoch& e);
};

/// The IMU scale-factor part of LdvAffineSums (file comment), kept only where an epoch carried
/// scale-factor Jacobians: 576 of the 1064 bytes of a sum, held per interval for the whole drive.
struct LdvScaleFactorSums {
  Eigen::Matrix3d d_dRtdv_d_sg = Eigen::Matrix3d::Zero();  ///< d(sum w Delta R^T Delta v)/d s_g, m/s
  Eigen::Matrix3d d_dRtdv_d_sa = Eigen::Matrix3d::Zero();  ///< d(sum w Delta R^T Delta v)/d s_a, m/s
  /// d(sum w Delta R^T)/d s_g,i and d(sum w tau Delta R^T)/d s_g,i (s), i = 0, 1, 2.
  Eigen::Matrix3d d_dRt_d_sg[3] = {Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Zero()};
  Eigen::Matrix3d d_tau_dRt_d_sg[3] = {Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Zero(), Eigen::Matrix3d::Zero()};
};

/// A weighted sum over epochs j of the terms of the affine body-velocity model (see the file
/// comment): with it, sum_j w_j v_b(tau_j) is affine in the node state and the biases
/// (AffineOriginVelocitySum_b). Weight 1 per epoch gives the interval sums; weights of zero
/// total give a sum of velocity differences (the time-offset rate term of LdvBeamSums).
struct LdvAffineSums {
  double weight = 0.0;                                          ///< sum w_j
  Eigen::Matrix3d dRt = Eigen::Matrix3d::Zero();                ///< sum w Delta R^T
  Eigen::Matrix3d tau_dRt = Eigen::Matrix3d::Zero();            ///< sum w tau Delta R^T, s
  Eigen::Matrix3d tau2_dRt = Eigen::Matrix3d::Zero();           ///< sum w tau^2 Delta R^T, s^2
  Eigen::Vector3d dRt_dv = Eigen::Vector3d::Zero();             ///< sum w Delta R^T Delta v, m/s
  Eigen::Matrix3d dRt_skew_dp = Eigen::Matrix3d::Zero();        ///< sum w Delta R^T [Delta p]x, m
  Eigen::Matrix3d d_dRtdv_d_bg = Eigen::Matrix3d::Zero();       ///< d(sum w Delta R^T Delta v)/d b_g
  Eigen::Matrix3d d_dRtdv_d_ba = Eigen::Matrix3d::Zero();       ///< d(sum w Delta R^T Delta v)/d b_a
  Eigen::Vector3d omega_ib = Eigen::Vector3d::Zero();           ///< sum w raw gyro rate, rad/s

  /// Adds epoch e with weight w.
  void Add(double w, const LdvEpochTerms& e);
  /// The scale-factor part; nullptr where no epoch added had scale-factor Jacobians (the part
  /// is then exactly zero and its terms are left out of the model, which changes nothing).
  const LdvScaleFactorSums* scale_factor_terms() const { return scale_.empty() ? nullptr : &scale_.front(); }
  /// The same, created (zero) where absent: for tests that edit it.
  LdvScaleFactorSums& mutable_scale_factor_terms();

 private:
  /// Empty or one element: the part lives on the heap only where it is used (an empty vector
  /// is 24 bytes against 576), and copies of the sums copy it.
  std::vector<LdvScaleFactorSums> scale_;
};

/// Sums over the valid LDV epochs of one beam (or of the combined speed) in one node interval.
///
/// `rate` carries the LDV time offset (docs/smoother.md §4.4): the sample stamped t measures
/// the velocity at t - tau_L (sim::LdvScenario::time_offset_s), and to first order
///   mean_j v(t_j - tau_L) = mean_j v(t_j) - tau_L mean_j dv/dt(t_j).
/// Over a run of N_r consecutive valid epochs (no lost or missing sample between them) the sum
/// of the derivatives is N_r (v_last - v_first) / (t_last - t_first) (exact for a constant
/// acceleration); `rate` is the sum of these over the runs, a difference of two single-epoch
/// velocity models, hence affine like the mean. A run of one epoch adds nothing.
///
/// The rate sum is kept only where it is asked for (`with_rate`, the smoother: where it estimates
/// the time offset): a finished LdvBeamSums without it and without scale-factor terms is the
/// count, the measured sum and the mean's 488 bytes of sums (docs/smoother.md §4.4).
struct LdvBeamSums {
  int count = 0;
  double sum_measured = 0.0;  ///< sum of f (Hz) or of the speed (m/s)
  LdvAffineSums mean;         ///< weight 1 per epoch

  /// `with_rate`: collect the time offset's rate sum (runs of consecutive epochs) as well.
  explicit LdvBeamSums(bool with_rate = true);
  /// Sum over closed runs of N_r/(t_last - t_first) (S_last - S_first), 1/s; nullptr where
  /// built without the rate.
  const LdvAffineSums* rate() const { return rate_.empty() ? nullptr : &rate_.front(); }
  /// The same, for tests that edit it (nullptr without the rate).
  LdvAffineSums* mutable_rate() { return rate_.empty() ? nullptr : &rate_.front(); }

  /// Adds one valid epoch. `continues_run`: the previous LDV sample of this beam was valid and
  /// one nominal LDV period before (false at the first epoch of an interval).
  void Add(double measured, const LdvEpochTerms& epoch, bool continues_run);
  /// The pre-existing form (a new run unless continues_run): kept for tests and benchmarks.
  void Add(double measured, double tau_s, const Eigen::Matrix3d& delta_R, const Eigen::Vector3d& delta_v_mps,
           const Eigen::Vector3d& delta_p_m, const Eigen::Matrix3d& d_R_d_bg, const Eigen::Matrix3d& d_v_d_bg,
           const Eigen::Matrix3d& d_v_d_ba, const Eigen::Vector3d& omega_ib_radps, bool continues_run = false);
  /// Closes the open run into `rate` and frees the run's state; call once after the interval's
  /// last Add (idempotent; a later Add starts a new run).
  void Finish();

 private:
  /// Adds the open run to `rate` and empties it (keeps run_ends_' storage for the next run).
  void CloseRun();
  /// The rate sum (one element) or nothing: as LdvAffineSums' scale-factor part, on the heap
  /// only where it is used.
  std::vector<LdvAffineSums> rate_;
  /// The open run's first and last epoch ([0], [1]) while the sums are being built (with the
  /// rate only), empty once finished: two LdvEpochTerms are 1424 bytes, more than the finished
  /// sums, which the smoother keeps for every interval of the drive (docs/smoother.md §4.4).
  std::vector<LdvEpochTerms> run_ends_;
  int run_count_ = 0;
};

/// What one interval's LDV factor needs besides the sums.
struct LdvIntervalContext {
  double interval_s = 1.0;                                  ///< T = t_k+1 - t_k
  Eigen::Vector3d gravity_e_mps2 = Eigen::Vector3d::Zero();  ///< g_e at node k (with centrifugal)
  Eigen::Vector3d gravitation_change_e_mps2 = Eigen::Vector3d::Zero();  ///< G_k+1 - G_k
  Eigen::Vector3d gyro_bias_lin_radps = Eigen::Vector3d::Zero();  ///< of the sums' Delta's
  Eigen::Vector3d accel_bias_lin_mps2 = Eigen::Vector3d::Zero();
  double wavelength_m = 532e-9;
  double design_tilt_rad = 70.0 * 3.14159265358979323846 / 180.0;
};

/// C_b_m = Rz(heading) Rx(pitch) Ry(roll) (SPEC §2), for any scalar type.
template <typename T>
Eigen::Matrix<T, 3, 3> MisalignmentDcm(const T& heading, const T& pitch, const T& roll) {
  using std::cos;
  using std::sin;
  Eigen::Matrix<T, 3, 3> Rz, Rx, Ry;
  const T cz = cos(heading), sz = sin(heading), cx = cos(pitch), sx = sin(pitch), cy = cos(roll), sy = sin(roll);
  const T z(0), o(1);
  Rz << cz, -sz, z, sz, cz, z, z, z, o;
  Rx << o, z, z, z, cx, -sx, z, sx, cx;
  Ry << cy, z, sy, z, o, z, -sy, z, cy;
  return Rz * Rx * Ry;
}

/// The node-state terms every beam's mean needs (computed once per evaluation).
template <typename T>
struct LdvNodeTerms {
  Eigen::Matrix<T, 3, 1> v_bk, w_b, g_b, dG_b, dbg, dba, bg;
  Eigen::Matrix<T, 3, 1> sg, sa;    ///< scale-factor errors (zero without them)
  bool with_scale_factors = false;
  /// `s_g`, `s_a`: the scale-factor blocks, nullptr without them.
  LdvNodeTerms(const LdvIntervalContext& c, const Eigen::Matrix<T, 3, 3>& C_k_T, const Eigen::Matrix<T, 3, 1>& v_k,
               const Eigen::Matrix<T, 3, 1>& b_g, const Eigen::Matrix<T, 3, 1>& b_a, const T* s_g = nullptr,
               const T* s_a = nullptr) {
    // Constant vectors multiply the Jets as doubles (Ceres' ScalarBinaryOpTraits).
    v_bk = C_k_T * v_k;
    w_b = C_k_T * Eigen::Vector3d(0.0, 0.0, geodesy::kEarthRate_radps);
    g_b = C_k_T * c.gravity_e_mps2;
    dG_b = C_k_T * c.gravitation_change_e_mps2;
    dbg = b_g - c.gyro_bias_lin_radps;
    dba = b_a - c.accel_bias_lin_mps2;
    bg = b_g;
    with_scale_factors = s_g != nullptr && s_a != nullptr;
    if (with_scale_factors) {
      sg = Eigen::Map<const Eigen::Matrix<T, 3, 1>>(s_g);
      sa = Eigen::Map<const Eigen::Matrix<T, 3, 1>>(s_a);
    } else {
      sg.setZero();
      sa.setZero();
    }
  }
};

/// What both LDV residuals first evaluate from their parameter blocks (the same layout):
/// the node terms of the IMU state at t_k, the mount C_b_m, and the beams' true tilts
/// th_1,2 = th_d + mean tilt error +- half the difference (tilt = [mean, half difference]).
template <typename T>
struct LdvBlockValues {
  LdvNodeTerms<T> terms;
  Eigen::Matrix<T, 3, 3> C_b_m;
  T th1, th2;
  LdvBlockValues(const LdvIntervalContext& context, const T* q, const T* v, const T* bg, const T* ba, const T* mis,
                 const T* tilt, const T* sg = nullptr, const T* sa = nullptr)
      : terms(context, Eigen::Map<const Eigen::Quaternion<T>>(q).toRotationMatrix().transpose(),
              Eigen::Map<const Eigen::Matrix<T, 3, 1>>(v), Eigen::Map<const Eigen::Matrix<T, 3, 1>>(bg),
              Eigen::Map<const Eigen::Matrix<T, 3, 1>>(ba), sg, sa),
        C_b_m(MisalignmentDcm(mis[0], mis[1], mis[2])),
        th1(T(context.design_tilt_rad) + tilt[0] + tilt[1]),
        th2(T(context.design_tilt_rad) + tilt[0] - tilt[1]) {}
};

/// The IMU scale-factor terms of AffineOriginVelocitySum_b (file comment): added to the IMU-origin
/// sum *sum, and the gyro-rate correction -diag(sum omega_ib) s_g to *omega_eb. Out of line, so
/// that the factors without the scale factors keep their inlined hot path.
template <typename T>
[[gnu::noinline]] void AddScaleFactorVelocityTerms(const LdvAffineSums& s, const LdvNodeTerms<T>& n,
                                                   Eigen::Matrix<T, 3, 1>* sum, Eigen::Matrix<T, 3, 1>* omega_eb) {
  if (const LdvScaleFactorSums* f = s.scale_factor_terms()) {  // absent: zero
    *sum += f->d_dRtdv_d_sg * n.sg + f->d_dRtdv_d_sa * n.sa;
    for (int i = 0; i < 3; ++i) *sum += n.sg[i] * (f->d_dRt_d_sg[i] * n.v_bk + f->d_tau_dRt_d_sg[i] * n.g_b);
  }
  *omega_eb -= n.sg.cwiseProduct(s.omega_ib.cast<T>());
}

/// sum_j w_j of the body velocities at the epochs of `s` (m/s, resolved in b): of the IMU
/// origin in *imu_origin, and the return value, of the LDV origin at lever_b.
template <typename T>
Eigen::Matrix<T, 3, 1> AffineOriginVelocitySum_b(const LdvAffineSums& s, const LdvIntervalContext& c,
                                                 const LdvNodeTerms<T>& n, const Eigen::Matrix<T, 3, 1>& lever_b,
                                                 Eigen::Matrix<T, 3, 1>* imu_origin) {
  Eigen::Matrix<T, 3, 1> sum = s.dRt * n.v_bk - s.tau_dRt * n.w_b.cross(n.v_bk) + s.tau_dRt * n.g_b +
                               (0.5 / c.interval_s) * (s.tau2_dRt * n.dG_b) + s.d_dRtdv_d_bg * n.dbg +
                               s.d_dRtdv_d_ba * n.dba + s.dRt_skew_dp * n.w_b + s.dRt_dv;
  // omega_eb_b = omega_ib_b - b_g - C_b_e omega_ie, and C_b_e(t) omega_ie = Delta R^T w_b.
  Eigen::Matrix<T, 3, 1> omega_eb = s.omega_ib - s.weight * n.bg - s.dRt * n.w_b;
  // First order in s (file comment): the turn of Delta R^T on v_bk and tau g_b, the Delta v
  // terms, and the scale factor of the gyro rate, omega_ib -> omega_ib - diag(omega_ib) s_g.
  if (n.with_scale_factors) AddScaleFactorVelocityTerms<T>(s, n, &sum, &omega_eb);
  *imu_origin = sum;
  return sum + omega_eb.cross(lever_b);
}

/// The mean LDV-origin velocity the beams saw over the epochs of `s` (m/s, in b), with the
/// time offset tau_L (s) applied to first order (LdvBeamSums::rate, which `s` must then have);
/// *imu_origin: the mean velocity of the IMU origin at the stamped epochs (the side-slip
/// reference, no offset).
template <typename T>
Eigen::Matrix<T, 3, 1> MeanLdvOriginVelocity_b(const LdvBeamSums& s, const LdvIntervalContext& c,
                                               const LdvNodeTerms<T>& n, const Eigen::Matrix<T, 3, 1>& lever_b,
                                               const T* time_offset_s, Eigen::Matrix<T, 3, 1>* imu_origin) {
  const double inv_n = 1.0 / s.count;
  Eigen::Matrix<T, 3, 1> v = AffineOriginVelocitySum_b<T>(s.mean, c, n, lever_b, imu_origin);
  *imu_origin *= T(inv_n);
  if (time_offset_s != nullptr) {
    Eigen::Matrix<T, 3, 1> unused;
    v -= *time_offset_s * AffineOriginVelocitySum_b<T>(*s.rate(), c, n, lever_b, &unused);
  }
  return inv_n * v;
}

/// The residual of one interval in frequency mode: 3 residuals (beam 1, beam 2, lateral), the
/// first two (mean measured - predicted) / (sigma_f / sqrt(N)), a beam without valid epochs
/// giving 0; the lateral one -v_x,m / (side_slip_sigma / sqrt(N_1)) over beam 1's epochs.
/// Blocks: q_e_b,k [4], v_k [3], gyro bias [3], accel bias [3], misalignment [heading, pitch,
/// roll] (rad) [3], tilt [mean error, half difference] (rad) [2], LDV lever arm in b (m) [3],
/// LDV time offset tau_L (s) [1] (ignored unless use_time_offset), and with with_scale_factors the
/// IMU scale-factor errors s_g [3], s_a [3] (dimensionless; the sums must carry their Jacobians,
/// LdvEpoch::d_R_d_sg, ...).
///
/// The sums are shared, not copied: the smoother keeps one LdvBeamSums per beam and interval for
/// the drive (PreintegrateAll), and the interval's factor (and every rebuild's) refers to it.
/// Both must be set (a beam without valid epochs: count 0), with the rate where use_time_offset.
struct LdvFrequencyResidual {
  std::shared_ptr<const LdvBeamSums> beam[2];
  LdvIntervalContext context;
  /// Per-sample 1-sigma frequency noise of beams 1 and 2: sqrt(sigma_f^2 + (rel f)^2) with the
  /// proportional part (ldv.velocity_noise_rel) at the interval's mean frequency of the beam.
  double sigma_f_hz[2] = {1.0, 1.0};
  double side_slip_sigma_mps = 0.02;  ///< per-sample 1-sigma of the lateral velocity in m
  /// Apply the time-offset block (off: the prediction is that of tau_L = 0 and costs nothing).
  bool use_time_offset = false;
  /// Append the blocks s_g [3], s_a [3] (Create and CreateAutoDiff; off: the 8-block factor).
  bool with_scale_factors = false;

  template <typename T>
  bool operator()(const T* q, const T* v, const T* bg, const T* ba, const T* mis, const T* tilt, const T* lever,
                  const T* time_offset, T* residual) const {
    return operator()(q, v, bg, ba, mis, tilt, lever, time_offset, static_cast<const T*>(nullptr),
                      static_cast<const T*>(nullptr), residual);
  }
  /// With the scale-factor blocks (nullptr: without them).
  template <typename T>
  bool operator()(const T* q, const T* v, const T* bg, const T* ba, const T* mis, const T* tilt, const T* lever,
                  const T* time_offset, const T* sg, const T* sa, T* residual) const {
    using std::cos;
    using std::sin;
    const LdvBlockValues<T> b(context, q, v, bg, ba, mis, tilt, sg, sa);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> l_b(lever);
    const T k = T(2.0 / context.wavelength_m);
    residual[2] = T(0);
    for (int i = 0; i < 2; ++i) {
      const LdvBeamSums& s = *beam[i];
      if (s.count == 0) {
        residual[i] = T(0);
        continue;
      }
      Eigen::Matrix<T, 3, 1> v_imu_b;
      const Eigen::Matrix<T, 3, 1> v_m =
          b.C_b_m.transpose() *
          MeanLdvOriginVelocity_b<T>(s, context, b.terms, l_b, use_time_offset ? time_offset : nullptr, &v_imu_b);
      const T f = i == 0 ? k * (v_m.y() * cos(b.th1) - v_m.z() * sin(b.th1))
                         : k * (v_m.y() * cos(b.th2) + v_m.z() * sin(b.th2));
      const double sqrt_n = std::sqrt(static_cast<double>(s.count));
      residual[i] = (T(s.sum_measured / s.count) - f) / T(sigma_f_hz[i] / sqrt_n);
      if (i == 0) residual[2] = -(b.C_b_m.col(0).dot(v_imu_b)) / T(side_slip_sigma_mps / sqrt_n);
    }
    return true;
  }

  /// Ceres cost function with analytic Jacobians (LdvFrequencyFactor; the templated operator()
  /// above is the reference it is tested against).
  static ceres::CostFunction* Create(const LdvFrequencyResidual& r);
  /// The same residual with automatic differentiation (tests, benchmark).
  static ceres::CostFunction* CreateAutoDiff(const LdvFrequencyResidual& r) {
    r.CheckSums();
    if (r.with_scale_factors) {
      return new ceres::AutoDiffCostFunction<LdvFrequencyResidual, 3, 4, 3, 3, 3, 3, 2, 3, 1, 3, 3>(
          new LdvFrequencyResidual(r));
    }
    return new ceres::AutoDiffCostFunction<LdvFrequencyResidual, 3, 4, 3, 3, 3, 3, 2, 3, 1>(
        new LdvFrequencyResidual(r));
  }
  /// Throws std::invalid_argument unless both beams are set, with the rate where use_time_offset.
  void CheckSums() const;
};

/// Combined-speed mode (ldv.csv with v_mps): the mean Janus speed of eq. 11 predicted as
/// lambda (f1 + f2) / (4 cos th_d) from the frequency model above, i.e. the speed along Y_m with
/// the tilt errors applied; the 1/cos(Delta theta') of eq. 11 differs from 1 by < 1e-6 for the
/// pitch changes of a road vehicle and is left out. Blocks as LdvFrequencyResidual; 2 residuals
/// (speed, lateral velocity as in LdvFrequencyResidual). The sums are shared as there, and must
/// be set, with the rate where use_time_offset.
struct LdvSpeedResidual {
  std::shared_ptr<const LdvBeamSums> sums;
  LdvIntervalContext context;
  double sigma_speed_mps = 0.02;  ///< per-sample 1-sigma
  double side_slip_sigma_mps = 0.02;  ///< per-sample 1-sigma of the lateral velocity in m
  bool use_time_offset = false;  ///< as LdvFrequencyResidual::use_time_offset
  bool with_scale_factors = false;  ///< as LdvFrequencyResidual::with_scale_factors

  template <typename T>
  bool operator()(const T* q, const T* v, const T* bg, const T* ba, const T* mis, const T* tilt, const T* lever,
                  const T* time_offset, T* residual) const {
    return operator()(q, v, bg, ba, mis, tilt, lever, time_offset, static_cast<const T*>(nullptr),
                      static_cast<const T*>(nullptr), residual);
  }
  /// With the scale-factor blocks (nullptr: without them).
  template <typename T>
  bool operator()(const T* q, const T* v, const T* bg, const T* ba, const T* mis, const T* tilt, const T* lever,
                  const T* time_offset, const T* sg, const T* sa, T* residual) const {
    using std::cos;
    using std::sin;
    const LdvBlockValues<T> b(context, q, v, bg, ba, mis, tilt, sg, sa);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> l_b(lever);
    Eigen::Matrix<T, 3, 1> v_imu_b;
    const LdvBeamSums& s = *sums;
    const Eigen::Matrix<T, 3, 1> v_m =
        b.C_b_m.transpose() *
        MeanLdvOriginVelocity_b<T>(s, context, b.terms, l_b, use_time_offset ? time_offset : nullptr, &v_imu_b);
    // lambda (f1 + f2) / (4 cos th_d) with f from paper eqs. 8-9.
    const T speed = (v_m.y() * (cos(b.th1) + cos(b.th2)) + v_m.z() * (sin(b.th2) - sin(b.th1))) /
                    T(2.0 * std::cos(context.design_tilt_rad));
    const double sqrt_n = std::sqrt(static_cast<double>(s.count));
    residual[0] = (T(s.sum_measured / s.count) - speed) / T(sigma_speed_mps / sqrt_n);
    residual[1] = -(b.C_b_m.col(0).dot(v_imu_b)) / T(side_slip_sigma_mps / sqrt_n);
    return true;
  }

  /// Ceres cost function with analytic Jacobians (LdvSpeedFactor).
  static ceres::CostFunction* Create(const LdvSpeedResidual& r);
  /// The same residual with automatic differentiation (tests, benchmark).
  static ceres::CostFunction* CreateAutoDiff(const LdvSpeedResidual& r) {
    r.CheckSums();
    if (r.with_scale_factors) {
      return new ceres::AutoDiffCostFunction<LdvSpeedResidual, 2, 4, 3, 3, 3, 3, 2, 3, 1, 3, 3>(
          new LdvSpeedResidual(r));
    }
    return new ceres::AutoDiffCostFunction<LdvSpeedResidual, 2, 4, 3, 3, 3, 3, 2, 3, 1>(new LdvSpeedResidual(r));
  }
  /// Throws std::invalid_argument unless the sums are set, with the rate where use_time_offset.
  void CheckSums() const;
};

/// LdvFrequencyResidual with analytic Jacobians (the derivation is in the file comment; right
/// perturbation of the attitude, So3RightManifold). Residual values are those of the templated
/// operator() in double (the same formulas in the same order). A nullptr jacobians[i] (a
/// constant block: usually the lever arm and the time offset) is skipped; without
/// use_time_offset the time-offset Jacobian is zero. Blocks as LdvFrequencyResidual (8, or 10
/// with_scale_factors).
class LdvFrequencyFactor final : public ceres::CostFunction {
 public:
  explicit LdvFrequencyFactor(const LdvFrequencyResidual& r);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  LdvFrequencyResidual r_;
};

/// LdvSpeedResidual with analytic Jacobians, as LdvFrequencyFactor.
class LdvSpeedFactor final : public ceres::CostFunction {
 public:
  explicit LdvSpeedFactor(const LdvSpeedResidual& r);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  LdvSpeedResidual r_;
};

}  // namespace ldvcal::smoother
