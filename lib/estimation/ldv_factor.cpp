#include "ldvcal/estimation/ldv_factor.h"

#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "ldvcal/estimation/so3_manifold.h"
#include "ldvcal/math/rotation.h"

namespace ldvcal::smoother {

LdvEpochTerms::LdvEpochTerms(const LdvEpoch& e) : tau_s(e.tau_s), omega_ib(e.omega_ib_radps) {
  dRt = e.delta_R.transpose();
  dRt_dv = dRt * e.delta_v_mps;
  dRt_skew_dp = dRt * Skew(e.delta_p_m);
  // d(Exp(-J db) Delta R^T Delta v)/d b_g = [Delta R^T Delta v]x J + Delta R^T d_v_d_bg.
  d_dRtdv_d_bg = Skew(dRt_dv) * e.d_R_d_bg + dRt * e.d_v_d_bg;
  d_dRtdv_d_ba = dRt * e.d_v_d_ba;
  // The same for the scale factors, and d(Exp(-J s) Delta R^T)/d s_i = -[J e_i]x Delta R^T.
  d_dRtdv_d_sg = Skew(dRt_dv) * e.d_R_d_sg + dRt * e.d_v_d_sg;
  d_dRtdv_d_sa = dRt * e.d_v_d_sa;
  for (int i = 0; i < 3; ++i) d_dRt_d_sg[i] = -Skew(e.d_R_d_sg.col(i)) * dRt;
  // Exactly zero Jacobians give exactly zero terms: nothing for the sums to keep.
  has_scale_factor_terms = !(e.d_R_d_sg.isZero(0.0) && e.d_v_d_sg.isZero(0.0) && e.d_v_d_sa.isZero(0.0));
}

LdvScaleFactorSums& LdvAffineSums::mutable_scale_factor_terms() {
  if (scale_.empty()) scale_.resize(1);
  return scale_.front();
}

void LdvAffineSums::Add(double w, const LdvEpochTerms& e) {
  weight += w;
  dRt += w * e.dRt;
  tau_dRt += (w * e.tau_s) * e.dRt;
  tau2_dRt += (w * e.tau_s * e.tau_s) * e.dRt;
  dRt_dv += w * e.dRt_dv;
  dRt_skew_dp += w * e.dRt_skew_dp;
  d_dRtdv_d_bg += w * e.d_dRtdv_d_bg;
  d_dRtdv_d_ba += w * e.d_dRtdv_d_ba;
  omega_ib += w * e.omega_ib;
  if (!e.has_scale_factor_terms) return;  // adds zero
  LdvScaleFactorSums& f = mutable_scale_factor_terms();
  f.d_dRtdv_d_sg += w * e.d_dRtdv_d_sg;
  f.d_dRtdv_d_sa += w * e.d_dRtdv_d_sa;
  for (int i = 0; i < 3; ++i) {
    f.d_dRt_d_sg[i] += w * e.d_dRt_d_sg[i];
    f.d_tau_dRt_d_sg[i] += (w * e.tau_s) * e.d_dRt_d_sg[i];
  }
}

LdvBeamSums::LdvBeamSums(bool with_rate) {
  if (with_rate) rate_.resize(1);
}

void LdvBeamSums::Add(double measured, const LdvEpochTerms& epoch, bool continues_run) {
  if (!rate_.empty()) {  // the runs matter only to the rate
    if (!continues_run || run_count_ == 0) {
      CloseRun();
      if (run_ends_.empty()) run_ends_.resize(2);
      run_ends_[0] = epoch;
    }
    run_ends_[1] = epoch;
    ++run_count_;
  }
  ++count;
  sum_measured += measured;
  mean.Add(1.0, epoch);
}

void LdvBeamSums::Add(double measured, double tau_s, const Eigen::Matrix3d& delta_R, const Eigen::Vector3d& delta_v_mps,
                      const Eigen::Vector3d& delta_p_m, const Eigen::Matrix3d& d_R_d_bg,
                      const Eigen::Matrix3d& d_v_d_bg, const Eigen::Matrix3d& d_v_d_ba,
                      const Eigen::Vector3d& omega_ib_radps, bool continues_run) {
  LdvEpoch e;
  e.tau_s = tau_s;
  e.delta_R = delta_R;
  e.delta_v_mps = delta_v_mps;
  e.delta_p_m = delta_p_m;
  e.d_R_d_bg = d_R_d_bg;
  e.d_v_d_bg = d_v_d_bg;
  e.d_v_d_ba = d_v_d_ba;
  e.omega_ib_radps = omega_ib_radps;
  Add(measured, LdvEpochTerms(e), continues_run);
}

void LdvBeamSums::CloseRun() {
  // sum over the run of dv/dt(t_j) = N_r (v_last - v_first) / (t_last - t_first) (docs/smoother.md §4.4).
  if (run_count_ >= 2) {
    const LdvEpochTerms& first = run_ends_[0];
    const LdvEpochTerms& last = run_ends_[1];
    const double span = last.tau_s - first.tau_s;
    if (span > 0.0) {
      const double w = run_count_ / span;
      rate_.front().Add(w, last);
      rate_.front().Add(-w, first);
    }
  }
  run_count_ = 0;
}

void LdvBeamSums::Finish() {
  CloseRun();
  std::vector<LdvEpochTerms>().swap(run_ends_);
}

namespace {

/// The gradient (as column vectors) of one residual row with respect to each block, in the
/// attitude's tangent space; the node part first with respect to the body-frame vectors of
/// LdvNodeTerms, which MapToBlocks takes to the blocks (file comment, "Jacobians").
struct RowGradient {
  Eigen::Vector3d v_bk = Eigen::Vector3d::Zero(), w_b = Eigen::Vector3d::Zero(), g_b = Eigen::Vector3d::Zero();
  Eigen::Vector3d dG_b = Eigen::Vector3d::Zero(), bg = Eigen::Vector3d::Zero(), ba = Eigen::Vector3d::Zero();
  Eigen::Vector3d mis = Eigen::Vector3d::Zero(), lever = Eigen::Vector3d::Zero();
  Eigen::Vector3d sg = Eigen::Vector3d::Zero(), sa = Eigen::Vector3d::Zero();
  Eigen::Vector2d tilt = Eigen::Vector2d::Zero();
  double offset = 0.0;
};

/// The scale-factor part of AddAffineGradient (out of line: the factors without the scale
/// factors keep their inlined hot path). hw = weight * h, hl = hw x l_b (nullptr: IMU origin).
[[gnu::noinline]] void AddScaleFactorGradient(const LdvAffineSums& s, const Eigen::Vector3d& hw,
                                              const LdvNodeTerms<double>& n, const Eigen::Vector3d* hl,
                                              RowGradient* g) {
  // D_sg s_g + D_sa s_a + sum_i s_g,i (A_i v_bk + B_i g_b) (ldv_factor.h, scale factors); zero
  // where the sums have no scale-factor part.
  if (const LdvScaleFactorSums* f = s.scale_factor_terms()) {
    g->sg += f->d_dRtdv_d_sg.transpose() * hw;
    g->sa += f->d_dRtdv_d_sa.transpose() * hw;
    for (int i = 0; i < 3; ++i) {
      g->sg[i] += hw.dot(f->d_dRt_d_sg[i] * n.v_bk + f->d_tau_dRt_d_sg[i] * n.g_b);
      g->v_bk += n.sg[i] * (f->d_dRt_d_sg[i].transpose() * hw);
      g->g_b += n.sg[i] * (f->d_tau_dRt_d_sg[i].transpose() * hw);
    }
  }
  // omega_eb has - diag(sum omega_ib) s_g: h . (-(omega_ib o s_g) x l) = s_g . (omega_ib o (h x l)).
  if (hl != nullptr) g->sg += s.omega_ib.cwiseProduct(*hl);
}

/// Adds to *g the gradient of weight * h . S(s), S = AffineOriginVelocitySum_b (with the lever
/// term when lever_b != nullptr, else the IMU origin's sum). h: 3-vector in b. The lever arm's own
/// gradient (h x omega_eb) only when want_lever. S is linear in s, so the mean and the rate sums
/// of the time offset add up with weights 1 and -tau_L.
void AddAffineGradient(const LdvAffineSums& s, double weight, const Eigen::Vector3d& h, const LdvIntervalContext& c,
                       const LdvNodeTerms<double>& n, const Eigen::Vector3d* lever_b, bool want_lever,
                       RowGradient* g) {
  const Eigen::Vector3d hw = weight * h;
  const Eigen::Vector3d hA = s.dRt.transpose() * hw;      // d/d v_bk of A v_bk
  const Eigen::Vector3d hB = s.tau_dRt.transpose() * hw;  // d/d g_b of B g_b
  // - B (w_b x v_bk): d/d v_bk = -hB^T [w_b]x = -(hB x w_b)^T, d/d w_b = hB^T [v_bk]x = (hB x v_bk)^T.
  g->v_bk += hA - hB.cross(n.w_b);
  g->w_b += hB.cross(n.v_bk) + s.dRt_skew_dp.transpose() * hw;
  g->g_b += hB;
  g->dG_b += (0.5 / c.interval_s) * (s.tau2_dRt.transpose() * hw);
  g->bg += s.d_dRtdv_d_bg.transpose() * hw;
  g->ba += s.d_dRtdv_d_ba.transpose() * hw;
  if (lever_b == nullptr) {
    if (n.with_scale_factors) AddScaleFactorGradient(s, hw, n, nullptr, g);
    return;
  }
  // omega_eb x l = -[l]x omega_eb, omega_eb = omega_ib - W b_g - A w_b: h^T [l]x = (h x l)^T.
  const Eigen::Vector3d hl = hw.cross(*lever_b);
  g->w_b += s.dRt.transpose() * hl;
  g->bg += s.weight * hl;
  if (n.with_scale_factors) AddScaleFactorGradient(s, hw, n, &hl, g);
  if (want_lever) {
    Eigen::Vector3d omega_eb = s.omega_ib - s.weight * n.bg - s.dRt * n.w_b;
    if (n.with_scale_factors) omega_eb -= n.sg.cwiseProduct(s.omega_ib);
    g->lever += hw.cross(omega_eb);  // d(h . omega_eb x l)/dl = (h x omega_eb)^T
  }
}

/// What both factors evaluate once per call: the block values of the templated model in double,
/// the mount's partial derivatives (only for a misalignment Jacobian) and the lever arm.
struct FactorState {
  const LdvIntervalContext& context;
  LdvBlockValues<double> b;
  Eigen::Map<const Eigen::Vector3d> lever_b;
  const double* time_offset;  // nullptr unless use_time_offset
  Eigen::Matrix3d dC_b_m[3];  // d C_b_m / d [heading, pitch, roll]
  bool want_mis, want_lever;

  FactorState(const LdvIntervalContext& c, double const* const* x, bool use_time_offset, bool with_scale_factors,
              double** jacobians)
      : context(c),
        b(c, x[0], x[1], x[2], x[3], x[4], x[5], with_scale_factors ? x[8] : nullptr,
          with_scale_factors ? x[9] : nullptr),
        lever_b(x[6]),
        time_offset(use_time_offset ? x[7] : nullptr),
        want_mis(jacobians != nullptr && jacobians[4] != nullptr),
        want_lever(jacobians != nullptr && jacobians[6] != nullptr) {
    if (!want_mis) return;
    // C_b_m = Rz(psi) Rx(theta) Ry(phi); dR_a/dangle = [e_a]x R_a for a rotation about axis a.
    const double* mis = x[4];
    const Eigen::Matrix3d Rz = MisalignmentDcm(mis[0], 0.0, 0.0), Rx = MisalignmentDcm(0.0, mis[1], 0.0),
                          Ry = MisalignmentDcm(0.0, 0.0, mis[2]);
    dC_b_m[0] = Skew(Eigen::Vector3d::UnitZ()) * b.C_b_m;
    dC_b_m[1] = Rz * Skew(Eigen::Vector3d::UnitX()) * Rx * Ry;
    dC_b_m[2] = b.C_b_m * Skew(Eigen::Vector3d::UnitY());  // Ry commutes with [e_y]x
  }
};

/// One beam's (or the combined speed's) mean velocities, as MeanLdvOriginVelocity_b computes
/// them, keeping the rate sum's velocity for the time-offset Jacobian.
struct BeamVelocities {
  Eigen::Vector3d ldv_b;                                ///< mean LDV-origin velocity, with the offset
  Eigen::Vector3d imu_b;                                ///< mean IMU-origin velocity
  Eigen::Vector3d rate_sum_b = Eigen::Vector3d::Zero();  ///< S(rate), only with the offset
  Eigen::Vector3d v_m;                                  ///< C_b_m^T ldv_b
};

BeamVelocities Velocities(const FactorState& f, const LdvBeamSums& s) {
  // The operations of MeanLdvOriginVelocity_b<double>, in the same order (the same rounding).
  BeamVelocities out;
  const double inv_n = 1.0 / s.count;
  const Eigen::Vector3d lever = f.lever_b;
  Eigen::Vector3d v = AffineOriginVelocitySum_b<double>(s.mean, f.context, f.b.terms, lever, &out.imu_b);
  out.imu_b *= inv_n;
  if (f.time_offset != nullptr) {
    Eigen::Vector3d unused;
    out.rate_sum_b = AffineOriginVelocitySum_b<double>(*s.rate(), f.context, f.b.terms, lever, &unused);
    v -= *f.time_offset * out.rate_sum_b;
  }
  out.ldv_b = inv_n * v;
  out.v_m = f.b.C_b_m.transpose() * out.ldv_b;
  return out;
}

/// The gradient of a residual r = const + h_m . v_m over the sums s (h_m: d r / d v_m, in m),
/// except the tilt part, which the caller knows: v_m = C_b_m^T V, V = (S(mean) - tau_L S(rate))/N.
RowGradient VelocityRowGradient(const FactorState& f, const LdvBeamSums& s, const BeamVelocities& bv,
                                const Eigen::Vector3d& h_m) {
  RowGradient g;
  const Eigen::Vector3d h_b = f.b.C_b_m * h_m / s.count;  // d r / d S, S in b
  const Eigen::Vector3d lever = f.lever_b;
  AddAffineGradient(s.mean, 1.0, h_b, f.context, f.b.terms, &lever, f.want_lever, &g);
  if (f.time_offset != nullptr) {
    AddAffineGradient(*s.rate(), -*f.time_offset, h_b, f.context, f.b.terms, &lever, f.want_lever, &g);
    g.offset = -h_b.dot(bv.rate_sum_b);
  }
  if (f.want_mis) {
    for (int j = 0; j < 3; ++j) g.mis[j] = bv.ldv_b.dot(f.dC_b_m[j] * h_m);  // r = V^T C_b_m h_m
  }
  return g;
}

/// The gradient of the lateral residual r = -C_b_m.col(0) . imu_b / sigma (sigma: of the mean).
RowGradient LateralRowGradient(const FactorState& f, const LdvBeamSums& s, const BeamVelocities& bv, double sigma) {
  RowGradient g;
  const Eigen::Vector3d h_b = -f.b.C_b_m.col(0) / (sigma * s.count);
  AddAffineGradient(s.mean, 1.0, h_b, f.context, f.b.terms, nullptr, false, &g);
  if (f.want_mis) {
    for (int j = 0; j < 3; ++j) g.mis[j] = -f.dC_b_m[j].col(0).dot(bv.imu_b) / sigma;
  }
  return g;
}

/// Writes the rows' gradients into Ceres' row-major Jacobians, skipping nullptr blocks; the node
/// part by the chain rule through C_k^T: d(C_k^T x)/d delta = [C_k^T x]x, so a gradient row p on
/// the body vector x_b = C_k^T x adds (p x x_b)^T to the attitude row, and p^T C_k^T to v_k's.
template <int kRows>
void MapToBlocks(const FactorState& f, const RowGradient (&rows)[kRows], double const* const* x, double** jacobians) {
  using RowMajor3 = Eigen::Matrix<double, kRows, 3, Eigen::RowMajor>;
  using RowMajor4 = Eigen::Matrix<double, kRows, 4, Eigen::RowMajor>;
  using RowMajor2 = Eigen::Matrix<double, kRows, 2, Eigen::RowMajor>;
  const LdvNodeTerms<double>& n = f.b.terms;
  if (jacobians[0] != nullptr) {
    Eigen::Matrix<double, kRows, 3> J;
    for (int i = 0; i < kRows; ++i) {
      const RowGradient& g = rows[i];
      J.row(i) = (g.v_bk.cross(n.v_bk) + g.w_b.cross(n.w_b) + g.g_b.cross(n.g_b) + g.dG_b.cross(n.dG_b)).transpose();
    }
    Eigen::Map<RowMajor4>{jacobians[0]} = AmbientFromTangentJacobian<kRows>(J, x[0]);
  }
  if (jacobians[1] != nullptr) {
    // v_bk = C_k^T v_k: the v_k row is p^T C_k^T = (C_k p)^T.
    const Eigen::Matrix3d C_k = Eigen::Map<const Eigen::Quaterniond>(x[0]).toRotationMatrix();
    Eigen::Map<RowMajor3> J{jacobians[1]};
    for (int i = 0; i < kRows; ++i) J.row(i) = (C_k * rows[i].v_bk).transpose();
  }
  Eigen::Map<RowMajor3> J_bg{jacobians[2]}, J_ba{jacobians[3]}, J_mis{jacobians[4]}, J_lever{jacobians[6]};
  Eigen::Map<RowMajor2> J_tilt{jacobians[5]};
  for (int i = 0; i < kRows; ++i) {
    if (jacobians[2] != nullptr) J_bg.row(i) = rows[i].bg.transpose();
    if (jacobians[3] != nullptr) J_ba.row(i) = rows[i].ba.transpose();
    if (jacobians[4] != nullptr) J_mis.row(i) = rows[i].mis.transpose();
    if (jacobians[5] != nullptr) J_tilt.row(i) = rows[i].tilt.transpose();
    if (jacobians[6] != nullptr) J_lever.row(i) = rows[i].lever.transpose();
    if (jacobians[7] != nullptr) jacobians[7][i] = rows[i].offset;
  }
  if (!n.with_scale_factors) return;
  Eigen::Map<RowMajor3> J_sg{jacobians[8]}, J_sa{jacobians[9]};
  for (int i = 0; i < kRows; ++i) {
    if (jacobians[8] != nullptr) J_sg.row(i) = rows[i].sg.transpose();
    if (jacobians[9] != nullptr) J_sa.row(i) = rows[i].sa.transpose();
  }
}

/// The blocks of both factors: 8, then s_g [3], s_a [3] with the scale factors.
std::vector<int32_t> LdvBlockSizes(bool with_scale_factors) {
  std::vector<int32_t> sizes = {4, 3, 3, 3, 3, 2, 3, 1};
  if (with_scale_factors) sizes.insert(sizes.end(), {3, 3});
  return sizes;
}

/// Throws unless `s` is set, and has the rate where the time offset is applied.
void CheckBeamSums(const std::shared_ptr<const LdvBeamSums>& s, bool use_time_offset, const char* what) {
  if (s == nullptr) throw std::invalid_argument(std::string(what) + ": LDV sums not set");
  if (use_time_offset && s->count > 0 && s->rate() == nullptr) {
    throw std::invalid_argument(std::string(what) + ": use_time_offset needs sums built with the rate");
  }
}

}  // namespace

void LdvFrequencyResidual::CheckSums() const {
  for (const auto& b : beam) CheckBeamSums(b, use_time_offset, "LdvFrequencyResidual");
}

void LdvSpeedResidual::CheckSums() const { CheckBeamSums(sums, use_time_offset, "LdvSpeedResidual"); }

ceres::CostFunction* LdvFrequencyResidual::Create(const LdvFrequencyResidual& r) { return new LdvFrequencyFactor(r); }

LdvFrequencyFactor::LdvFrequencyFactor(const LdvFrequencyResidual& r) : r_(r) {
  r_.CheckSums();
  set_num_residuals(3);
  *mutable_parameter_block_sizes() = LdvBlockSizes(r_.with_scale_factors);
}

LdvSpeedFactor::LdvSpeedFactor(const LdvSpeedResidual& r) : r_(r) {
  r_.CheckSums();
  set_num_residuals(2);
  *mutable_parameter_block_sizes() = LdvBlockSizes(r_.with_scale_factors);
}

ceres::CostFunction* LdvSpeedResidual::Create(const LdvSpeedResidual& r) { return new LdvSpeedFactor(r); }

bool LdvFrequencyFactor::Evaluate(double const* const* x, double* residual, double** jacobians) const {
  const FactorState f(r_.context, x, r_.use_time_offset, r_.with_scale_factors, jacobians);
  const double k = 2.0 / r_.context.wavelength_m;
  RowGradient rows[3];  // zero: a beam without epochs has a zero residual and zero rows
  residual[2] = 0.0;
  for (int i = 0; i < 2; ++i) {
    const LdvBeamSums& s = *r_.beam[i];
    if (s.count == 0) {
      residual[i] = 0.0;
      continue;
    }
    const BeamVelocities bv = Velocities(f, s);
    const Eigen::Vector3d& v_m = bv.v_m;
    const double th = i == 0 ? f.b.th1 : f.b.th2;
    const double c = std::cos(th), sn = std::sin(th);
    // Paper eqs. 8-9 with the templated operator()'s operations.
    const double pred = i == 0 ? k * (v_m.y() * c - v_m.z() * sn) : k * (v_m.y() * c + v_m.z() * sn);
    const double sqrt_n = std::sqrt(static_cast<double>(s.count));
    const double sigma = r_.sigma_f_hz[i] / sqrt_n;
    residual[i] = (s.sum_measured / s.count - pred) / sigma;
    if (i == 0) residual[2] = -(f.b.C_b_m.col(0).dot(bv.imu_b)) / (r_.side_slip_sigma_mps / sqrt_n);
    if (jacobians == nullptr) continue;
    // r_i = mean - k a_i . v_m: d r/d v_m = -k a_i / sigma, a_1 = (0, cos th1, -sin th1), a_2 = (0, cos th2, sin th2).
    const double sign = i == 0 ? -1.0 : 1.0;
    rows[i] = VelocityRowGradient(f, s, bv, Eigen::Vector3d(0.0, -k * c / sigma, -sign * k * sn / sigma));
    // d r_i / d th_i = -k (-v_y sin th + sign v_z cos th) / sigma; th_1,2 = th_d + tilt[0] +- tilt[1].
    const double d_th = -k * (-v_m.y() * sn + sign * v_m.z() * c) / sigma;
    rows[i].tilt = Eigen::Vector2d(d_th, i == 0 ? d_th : -d_th);
    if (i == 0) rows[2] = LateralRowGradient(f, s, bv, r_.side_slip_sigma_mps / sqrt_n);
  }
  if (jacobians != nullptr) MapToBlocks<3>(f, rows, x, jacobians);
  return true;
}

bool LdvSpeedFactor::Evaluate(double const* const* x, double* residual, double** jacobians) const {
  const FactorState f(r_.context, x, r_.use_time_offset, r_.with_scale_factors, jacobians);
  const LdvBeamSums& s = *r_.sums;
  const BeamVelocities bv = Velocities(f, s);
  const Eigen::Vector3d& v_m = bv.v_m;
  const double c1 = std::cos(f.b.th1), c2 = std::cos(f.b.th2), s1 = std::sin(f.b.th1), s2 = std::sin(f.b.th2);
  const double denominator = 2.0 * std::cos(r_.context.design_tilt_rad);
  // lambda (f1 + f2) / (4 cos th_d), as the templated operator().
  const double speed = (v_m.y() * (c1 + c2) + v_m.z() * (s2 - s1)) / denominator;
  const double sqrt_n = std::sqrt(static_cast<double>(s.count));
  const double sigma = r_.sigma_speed_mps / sqrt_n;
  residual[0] = (s.sum_measured / s.count - speed) / sigma;
  residual[1] = -(f.b.C_b_m.col(0).dot(bv.imu_b)) / (r_.side_slip_sigma_mps / sqrt_n);
  if (jacobians == nullptr) return true;
  const double scale = -1.0 / (sigma * denominator);  // d r / d (denominator * speed)
  RowGradient rows[2];
  rows[0] = VelocityRowGradient(f, s, bv, Eigen::Vector3d(0.0, scale * (c1 + c2), scale * (s2 - s1)));
  // th1 = th_d + tilt[0] + tilt[1], th2 = th_d + tilt[0] - tilt[1].
  rows[0].tilt = Eigen::Vector2d(scale * (v_m.y() * (-s1 - s2) + v_m.z() * (c2 - c1)),
                                 scale * (v_m.y() * (s2 - s1) - v_m.z() * (c1 + c2)));
  rows[1] = LateralRowGradient(f, s, bv, r_.side_slip_sigma_mps / sqrt_n);
  MapToBlocks<2>(f, rows, x, jacobians);
  return true;
}

}  // namespace ldvcal::smoother
