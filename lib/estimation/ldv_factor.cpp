#include "ldvcal/estimation/ldv_factor.h"

#include "ldvcal/math/rotation.h"

namespace ldvcal::smoother {

LdvEpochTerms::LdvEpochTerms(const LdvEpoch& e) : tau_s(e.tau_s), omega_ib(e.omega_ib_radps) {
  dRt = e.delta_R.transpose();
  dRt_dv = dRt * e.delta_v_mps;
  dRt_skew_dp = dRt * Skew(e.delta_p_m);
  // d(Exp(-J db) Delta R^T Delta v)/d b_g = [Delta R^T Delta v]x J + Delta R^T d_v_d_bg.
  d_dRtdv_d_bg = Skew(dRt_dv) * e.d_R_d_bg + dRt * e.d_v_d_bg;
  d_dRtdv_d_ba = dRt * e.d_v_d_ba;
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
}

void LdvBeamSums::Add(double measured, const LdvEpochTerms& epoch, bool continues_run) {
  if (!continues_run || run_count_ == 0) {
    Finish();
    run_first_ = epoch;
  }
  run_last_ = epoch;
  ++run_count_;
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

void LdvBeamSums::Finish() {
  // sum over the run of dv/dt(t_j) = N_r (v_last - v_first) / (t_last - t_first) (docs/smoother.md §4.4).
  const double span = run_last_.tau_s - run_first_.tau_s;
  if (run_count_ >= 2 && span > 0.0) {
    const double w = run_count_ / span;
    rate.Add(w, run_last_);
    rate.Add(-w, run_first_);
  }
  run_count_ = 0;
}

}  // namespace ldvcal::smoother
