#include "ldvcal/estimation/smoother.h"

#include <ceres/ceres.h>

#include <Eigen/QR>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <thread>
#include <utility>

#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/estimation/bias_factor.h"
#include "ldvcal/estimation/chain_covariance.h"
#include "ldvcal/estimation/ecef_earth.h"
#include "ldvcal/estimation/ecef_state.h"
#include "ldvcal/estimation/gnss_factor.h"
#include "ldvcal/estimation/imu_factor.h"
#include "ldvcal/estimation/kalman_calibrator.h"
#include "ldvcal/estimation/ldv_factor.h"
#include "ldvcal/estimation/preintegration.h"
#include "ldvcal/estimation/smoother_initialization.h"
#include "ldvcal/estimation/so3_manifold.h"
#include "ldvcal/estimation/static_factor.h"
#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/math/rotation.h"
#include "ldvcal/sensors/janus_ldv.h"

namespace ldvcal {

bool SmootherOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  if (!(node_interval_s > 0.0 && node_interval_s <= 10.0)) return fail("node_interval_s must be in (0, 10] s");
  if (bias_model == SmootherBiasModel::kRandomWalk &&
      !(gyro_bias_random_walk_radpsps > 0.0 && accel_bias_random_walk_mpspsps > 0.0)) {
    return fail("bias random-walk densities must be > 0");
  }
  if (gnss_loss != RobustLoss::kNone && !(gnss_loss_scale > 0.0)) return fail("gnss_loss_scale must be > 0");
  if (!(gnss_outlier_threshold > 0.0)) return fail("gnss_outlier_threshold must be > 0");
  if (max_outlier_passes < 1) return fail("max_outlier_passes must be >= 1");
  if (!(side_slip_sigma_mps > 0.0)) return fail("side_slip_sigma_mps must be > 0");
  if (!(zero_velocity_sigma_mps > 0.0 && zero_rotation_sigma_rad > 0.0)) return fail("static-period sigmas must be > 0");
  if (!(relinearize_gyro_bias_radps > 0.0 && relinearize_accel_bias_mps2 > 0.0 && relinearize_position_m > 0.0)) {
    return fail("re-linearisation thresholds must be > 0");
  }
  if (max_iterations < 0) return fail("max_iterations must be >= 0");
  if (num_threads < 1) return fail("num_threads must be >= 1");
  if (!(max_observable_sigma_deg > 0.0 && max_observable_sigma_m > 0.0 && max_observable_sigma_s > 0.0)) {
    return fail("observability thresholds must be > 0");
  }
  if (!(max_abs_correlation > 0.0 && max_abs_correlation <= 1.0)) return fail("max_abs_correlation must be in (0, 1]");
  return true;
}

namespace {

using smoother::EcefNavState;
using smoother::GravitationLinearization;
using smoother::ImuIncrement;
using smoother::ImuPreintegrator;
using smoother::LdvBeamSums;
using smoother::PreintegratedImu;

using Clock = std::chrono::steady_clock;
double SecondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Times closer than this are the same instant (data are on a common time base, us resolution).
constexpr double kSameTime_s = 1e-7;

/// Which IMU samples are nodes.
struct NodeLayout {
  std::vector<size_t> imu_index;
  std::vector<double> time_s;
  double nominal_dt_s = 0.01;
};

NodeLayout MakeLayout(const std::vector<ImuSample>& imu, double interval_s) {
  NodeLayout layout;
  std::vector<double> dts;
  for (size_t i = 1; i < std::min<size_t>(imu.size(), 1001); ++i) dts.push_back(imu[i].time_s - imu[i - 1].time_s);
  std::nth_element(dts.begin(), dts.begin() + dts.size() / 2, dts.end());
  layout.nominal_dt_s = dts[dts.size() / 2];
  // Nodes at IMU epochs every interval_s (by time, so gaps in the data do not shift them).
  double next = imu.front().time_s;
  for (size_t i = 0; i < imu.size(); ++i) {
    if (imu[i].time_s >= next - 0.5 * layout.nominal_dt_s) {
      layout.imu_index.push_back(i);
      layout.time_s.push_back(imu[i].time_s);
      next = imu[i].time_s + interval_s;
    }
  }
  // The last IMU epoch closes the drive: replace a last node less than half an interval before
  // it, append otherwise.
  const size_t last = imu.size() - 1;
  if (layout.imu_index.back() != last) {
    if (imu[last].time_s - layout.time_s.back() < 0.5 * interval_s && layout.imu_index.size() > 1) {
      layout.imu_index.back() = last;
      layout.time_s.back() = imu[last].time_s;
    } else {
      layout.imu_index.push_back(last);
      layout.time_s.push_back(imu[last].time_s);
    }
  }
  return layout;
}

ImuIncrement Increment(const std::vector<ImuSample>& imu, size_t i, double nominal_dt_s) {
  ImuIncrement inc;
  inc.dtheta_rad = imu[i].dtheta_b_rad;
  inc.dvel_mps = imu[i].dvel_b_mps;
  inc.dt_s = i > 0 ? imu[i].time_s - imu[i - 1].time_s : nominal_dt_s;  // SPEC §3: first row one period
  return inc;
}

/// Everything the factors of one node interval need from the sensor data.
struct IntervalData {
  PreintegratedImu imu;  // node k -> k+1 (absent for the last node)
  LdvBeamSums beam[2];   // frequency mode: beams 1, 2; speed mode: beam[0]
  // Fix index and GnssResidual::Displacement at it (what the preintegration to it gives).
  std::vector<std::pair<size_t, smoother::GnssResidual>> gnss;
};

struct SensorTimes {
  std::vector<double> ldv_s, gnss_s;
  double ldv_nominal_dt_s = 0.01;  // median spacing of the LDV rows
};

bool LdvValue(const LdvSeries& ldv, size_t j, int beam, double* value) {
  const LdvSample& s = ldv.samples[j];
  if (ldv.mode == LdvMode::kCombinedSpeed) {
    if (beam != 0) return false;
    *value = s.speed_mps;
    return std::isfinite(s.speed_mps) && s.speed_mps > 0.0;
  }
  *value = beam == 0 ? s.f1_hz : s.f2_hz;
  return std::isfinite(*value) && *value > 0.0;  // 0: no Doppler signal (SPEC §3)
}

bool InStatic(const AlignmentConfig& a, double t) {
  return a.static_end_s > a.static_start_s && t >= a.static_start_s - kSameTime_s && t <= a.static_end_s + kSameTime_s;
}

void PreintegrateInterval(const Dataset& d, const NodeLayout& layout, const SensorTimes& times, size_t k,
                          const Eigen::Vector3d& bg, const Eigen::Vector3d& ba,
                          const smoother::ImuNoiseDensities& noise, bool coning_sculling, IntervalData* out) {
  const size_t n_nodes = layout.time_s.size();
  const double t_k = layout.time_s[k];
  *out = IntervalData{};
  if (k + 1 == n_nodes) {  // the last node: only fixes at its own epoch
    auto lo = std::lower_bound(times.gnss_s.begin(), times.gnss_s.end(), t_k - kSameTime_s);
    const Eigen::Matrix3d I = Eigen::Matrix3d::Identity(), Z = Eigen::Matrix3d::Zero();
    for (; lo != times.gnss_s.end() && *lo <= t_k + kSameTime_s; ++lo) {
      out->gnss.emplace_back(static_cast<size_t>(lo - times.gnss_s.begin()),
                             smoother::GnssResidual::Displacement(0.0, I, Eigen::Vector3d::Zero(), Z, Z, Z, bg, ba,
                                                                  d.config.gnss.lever_arm_b_m));
    }
    return;
  }
  const double t_k1 = layout.time_s[k + 1];
  size_t jg = std::lower_bound(times.gnss_s.begin(), times.gnss_s.end(), t_k - kSameTime_s) - times.gnss_s.begin();
  const size_t jg_end =
      std::lower_bound(times.gnss_s.begin(), times.gnss_s.end(), t_k1 - kSameTime_s) - times.gnss_s.begin();
  size_t jl = std::upper_bound(times.ldv_s.begin(), times.ldv_s.end(), t_k + kSameTime_s) - times.ldv_s.begin();
  const size_t jl_end =
      std::upper_bound(times.ldv_s.begin(), times.ldv_s.end(), t_k1 + kSameTime_s) - times.ldv_s.begin();
  const bool static_interval = InStatic(d.config.alignment, t_k) && InStatic(d.config.alignment, t_k1);

  ImuPreintegrator integ(bg, ba, noise, coning_sculling, true);
  auto add_ldv = [&](size_t j, double tau, const Eigen::Matrix3d& dR, const Eigen::Vector3d& dv,
                     const Eigen::Vector3d& dp, const Eigen::Vector3d& omega) {
    if (static_interval) return;
    // A lost sample (f = 0, SPEC §3) or a missing row ends a run of consecutive epochs (the
    // time-offset rate term, LdvBeamSums); it is never used as a zero speed.
    const bool next_row = j > 0 && times.ldv_s[j] - times.ldv_s[j - 1] < 1.5 * times.ldv_nominal_dt_s;
    double value[2] = {0.0, 0.0};
    const bool valid[2] = {LdvValue(d.ldv, j, 0, &value[0]), LdvValue(d.ldv, j, 1, &value[1])};
    if (!valid[0] && !valid[1]) return;
    smoother::LdvEpoch e;
    e.tau_s = tau;
    e.delta_R = dR;
    e.delta_v_mps = dv;
    e.delta_p_m = dp;
    e.d_R_d_bg = integ.d_R_d_bg();
    e.d_v_d_bg = integ.d_v_d_bg();
    e.d_v_d_ba = integ.d_v_d_ba();
    e.omega_ib_radps = omega;
    const smoother::LdvEpochTerms terms(e);  // shared by both beams
    for (int beam = 0; beam < 2; ++beam) {
      if (!valid[beam]) continue;
      double previous = 0.0;
      const bool continues = next_row && LdvValue(d.ldv, j - 1, beam, &previous);
      out->beam[beam].Add(value[beam], terms, continues);
    }
  };
  for (size_t i = layout.imu_index[k] + 1; i <= layout.imu_index[k + 1]; ++i) {
    const ImuIncrement inc = Increment(d.imu, i, layout.nominal_dt_s);
    const ImuIncrement prev = Increment(d.imu, i - 1, layout.nominal_dt_s);
    const double t0 = d.imu[i - 1].time_s, t1 = d.imu[i].time_s;
    const Eigen::Vector3d omega = inc.dtheta_rad / inc.dt_s;
    for (; jg < jg_end && times.gnss_s[jg] < t1 - kSameTime_s; ++jg) {
      const double alpha = std::max(0.0, (times.gnss_s[jg] - t0) / inc.dt_s);
      // The preintegration a fraction alpha into this IMU interval, and its bias Jacobians.
      Eigen::Matrix3d dR;
      Eigen::Vector3d dv, dp;
      const double tau = integ.dt_s() + (alpha > 0.0 ? alpha * inc.dt_s : 0.0);
      if (alpha > 0.0) {
        integ.PartialDeltas(inc, alpha, &dR, &dv, &dp);
      } else {
        dR = integ.delta_R();
        dp = integ.delta_p_m();
      }
      out->gnss.emplace_back(jg, smoother::GnssResidual::Displacement(
                                     tau, dR, dp, integ.d_R_d_bg(), integ.d_p_d_bg(), integ.d_p_d_ba(),
                                     integ.gyro_bias_lin_radps(), integ.accel_bias_lin_mps2(),
                                     d.config.gnss.lever_arm_b_m));
    }
    for (; jl < jl_end && times.ldv_s[jl] < t1 - kSameTime_s; ++jl) {
      const double alpha = std::max(0.0, (times.ldv_s[jl] - t0) / inc.dt_s);
      Eigen::Matrix3d dR;
      Eigen::Vector3d dv, dp;
      integ.PartialDeltas(inc, alpha, &dR, &dv, &dp);
      add_ldv(jl, times.ldv_s[jl] - t_k, dR, dv, dp, omega);
    }
    integ.Integrate(inc, i >= 1 ? &prev : nullptr);
    if (jl < jl_end && times.ldv_s[jl] <= t1 + kSameTime_s) {
      // The body rate at the epoch t1 itself: the mean of the two IMU intervals around it
      // (second-order accurate; one interval's rate is the rate half an interval earlier).
      Eigen::Vector3d omega_t1 = omega;
      if (i + 1 < d.imu.size()) {
        const ImuIncrement after = Increment(d.imu, i + 1, layout.nominal_dt_s);
        omega_t1 = (inc.dtheta_rad + after.dtheta_rad) / (inc.dt_s + after.dt_s);
      }
      for (; jl < jl_end && times.ldv_s[jl] <= t1 + kSameTime_s; ++jl) {
        add_ldv(jl, times.ldv_s[jl] - t_k, integ.delta_R(), integ.delta_v_mps(), integ.delta_p_m(), omega_t1);
      }
    }
  }
  out->beam[0].Finish();
  out->beam[1].Finish();
  out->imu = integ.Result();
}

std::vector<IntervalData> PreintegrateAll(const Dataset& d, const NodeLayout& layout, const SensorTimes& times,
                                          const Eigen::Vector3d& bg, const Eigen::Vector3d& ba,
                                          const SmootherOptions& options) {
  const smoother::ImuNoiseDensities noise{d.config.imu.gyro_arw_radpsqrts, d.config.imu.accel_vrw_mpspsqrts};
  std::vector<IntervalData> intervals(layout.time_s.size());
  // Intervals are independent (the two-sample terms read the raw sample before): split them
  // over the threads in contiguous chunks.
  const size_t n = intervals.size();
  const size_t threads = std::max<size_t>(1, std::min<size_t>(options.num_threads, n));
  auto work = [&](size_t begin, size_t end) {
    for (size_t k = begin; k < end; ++k) {
      PreintegrateInterval(d, layout, times, k, bg, ba, noise, options.coning_sculling, &intervals[k]);
    }
  };
  std::vector<std::thread> pool;
  for (size_t t = 1; t < threads; ++t) pool.emplace_back(work, n * t / threads, n * (t + 1) / threads);
  work(0, n / threads);
  for (auto& th : pool) th.join();
  return intervals;
}

/// The values Ceres estimates.
struct Parameters {
  std::vector<std::array<double, 4>> q;  // q_e_b [x, y, z, w]
  std::vector<std::array<double, 3>> v, p;
  std::vector<std::array<double, 3>> bg, ba;  // one entry (constant) or one per node
  std::array<double, 3> misalignment{};       // heading, pitch, roll (rad)
  std::array<double, 2> tilt{};               // mean error, half difference (rad)
  std::array<double, 3> lever{};              // LDV lever arm in b (m)
  std::array<double, 1> time_offset{};        // LDV time offset tau_L (s)
  double* Bg(size_t k) { return bg.size() == 1 ? bg[0].data() : bg[k].data(); }
  double* Ba(size_t k) { return ba.size() == 1 ? ba[0].data() : ba[k].data(); }
};

Eigen::Vector3d Vec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

EcefNavState NodeState(const Parameters& x, const Eigen::Vector3d& origin, size_t k, double t) {
  EcefNavState s;
  s.time_s = t;
  s.q_e_b = Eigen::Quaterniond(x.q[k][3], x.q[k][0], x.q[k][1], x.q[k][2]).normalized();
  s.v_e_mps = Vec(x.v[k]);
  s.r_e_m = origin + Vec(x.p[k]);
  return s;
}

/// One assembled problem and what is needed to read its residuals back.
struct BuiltProblem {
  std::unique_ptr<ceres::Problem> problem;
  struct Imu { ceres::ResidualBlockId id; const smoother::ImuFactor* factor; std::vector<double*> blocks; };
  struct Ldv { ceres::ResidualBlockId id; double sigma_mean[3]; int n_res; };  // sigma 0: unused
  // One residual block per node with all its fixes (GnssNodeFactor, 3 rows per fix).
  struct Gnss {
    ceres::ResidualBlockId id;
    const smoother::GnssNodeFactor* factor;
    std::array<double*, 5> blocks;
    std::vector<size_t> fixes;             // indices into Dataset::gnss, in the factor's order
    std::vector<Eigen::Vector3d> sigma_enu;
  };
  std::vector<Imu> imu;
  std::vector<Ldv> ldv;
  std::vector<Gnss> gnss;
  int gnss_fixes = 0;
  int ldv_epochs = 0;
};

struct Context {
  const Dataset& d;
  const SmootherOptions& options;
  const NodeLayout& layout;
  Eigen::Vector3d origin;
  std::vector<Eigen::Vector3d> fixes_e;  // DGPS antenna positions, ECEF
  std::vector<Eigen::Matrix3d> gnss_whitening;  // GnssResidual::Whitening of each fix
  double sigma_f_hz = 1.0;
};

BuiltProblem BuildProblem(const Context& c, const std::vector<IntervalData>& intervals,
                          const std::vector<bool>& rejected, Parameters* x, ceres::Manifold* so3,
                          ceres::LossFunction* gnss_loss, std::vector<std::unique_ptr<ceres::Manifold>>* manifolds) {
  const SmootherOptions& o = c.options;
  const size_t n = c.layout.time_s.size();
  BuiltProblem b;
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.enable_fast_removal = false;
  b.problem = std::make_unique<ceres::Problem>(po);
  ceres::Problem& P = *b.problem;

  // Gravitation at each node's current position (re-linearised every build).
  std::vector<GravitationLinearization> grav(n);
  for (size_t k = 0; k < n; ++k) grav[k] = GravitationLinearization::At(c.origin, Vec(x->p[k]));

  for (size_t k = 0; k < n; ++k) {
    P.AddParameterBlock(x->q[k].data(), 4, so3);
    P.AddParameterBlock(x->v[k].data(), 3);
    P.AddParameterBlock(x->p[k].data(), 3);
  }
  // Calibration blocks; roll is never observable from beams in the Y-Z plane (SPEC §2).
  P.AddParameterBlock(x->misalignment.data(), 3);
  std::vector<int> fixed_mis = {2};
  if (!o.estimate_pitch_misalignment) fixed_mis.push_back(1);
  manifolds->push_back(std::make_unique<ceres::SubsetManifold>(3, fixed_mis));
  P.SetManifold(x->misalignment.data(), manifolds->back().get());
  P.AddParameterBlock(x->tilt.data(), 2);
  if (!o.estimate_beam_tilts) {
    manifolds->push_back(std::make_unique<ceres::SubsetManifold>(2, std::vector<int>{1}));
    P.SetManifold(x->tilt.data(), manifolds->back().get());
  }
  P.AddParameterBlock(x->lever.data(), 3);
  if (!o.estimate_lever_arm) P.SetParameterBlockConstant(x->lever.data());
  P.AddParameterBlock(x->time_offset.data(), 1);
  if (!o.estimate_ldv_time_offset) P.SetParameterBlockConstant(x->time_offset.data());

  const ImuConfig& imu_cfg = c.d.config.imu;
  if (o.use_bias_prior) {
    // On the turn-on bias: the only bias, or the first node's under the random walk.
    P.AddResidualBlock(new smoother::BiasPriorFactor(Eigen::Vector3d::Zero(), imu_cfg.gyro_bias_radps), nullptr,
                       x->Bg(0));
    P.AddResidualBlock(new smoother::BiasPriorFactor(Eigen::Vector3d::Zero(), imu_cfg.accel_bias_mps2), nullptr,
                       x->Ba(0));
  }

  for (size_t k = 0; k < n; ++k) {
    const IntervalData& iv = intervals[k];
    const double t_k = c.layout.time_s[k];
    if (k + 1 < n) {
      auto* f = new smoother::ImuFactor(iv.imu, c.origin, grav[k], grav[k + 1]);
      std::vector<double*> blocks = {x->q[k].data(),     x->v[k].data(),     x->p[k].data(), x->q[k + 1].data(),
                                     x->v[k + 1].data(), x->p[k + 1].data(), x->Bg(k),       x->Ba(k)};
      b.imu.push_back({P.AddResidualBlock(f, nullptr, blocks), f, blocks});
      if (x->bg.size() > 1) {
        const double T = iv.imu.dt_s;
        P.AddResidualBlock(new smoother::BiasRandomWalkFactor(o.gyro_bias_random_walk_radpsps * std::sqrt(T)),
                           nullptr, x->Bg(k), x->Bg(k + 1));
        P.AddResidualBlock(new smoother::BiasRandomWalkFactor(o.accel_bias_random_walk_mpspsps * std::sqrt(T)),
                           nullptr, x->Ba(k), x->Ba(k + 1));
      }
      const double t_k1 = c.layout.time_s[k + 1];
      if (InStatic(c.d.config.alignment, t_k) && InStatic(c.d.config.alignment, t_k1)) {
        P.AddResidualBlock(new smoother::ZeroRotationFactor(o.zero_rotation_sigma_rad), nullptr, x->q[k].data(),
                           x->q[k + 1].data());
      }
      // LDV: interval means.
      const Eigen::Vector3d w = smoother::EarthRate_e();
      const Eigen::Vector3d r_k = c.origin + Vec(x->p[k]);
      smoother::LdvIntervalContext ctx;
      ctx.interval_s = iv.imu.dt_s;
      ctx.gravity_e_mps2 = grav[k].G_lin_e_mps2 - w.cross(w.cross(r_k));
      ctx.gravitation_change_e_mps2 = grav[k + 1].G_lin_e_mps2 - grav[k].G_lin_e_mps2;
      ctx.gyro_bias_lin_radps = iv.imu.gyro_bias_lin_radps;
      ctx.accel_bias_lin_mps2 = iv.imu.accel_bias_lin_mps2;
      ctx.wavelength_m = c.d.config.ldv.wavelength_m;
      ctx.design_tilt_rad = c.d.config.ldv.design_tilt_rad;
      std::vector<double*> ldv_blocks = {x->q[k].data(),         x->v[k].data(),    x->Bg(k),
                                         x->Ba(k),               x->misalignment.data(), x->tilt.data(),
                                         x->lever.data(),        x->time_offset.data()};
      if (c.d.ldv.mode == LdvMode::kFrequencies && (iv.beam[0].count > 0 || iv.beam[1].count > 0)) {
        smoother::LdvFrequencyResidual r;
        r.beam[0] = iv.beam[0];
        r.beam[1] = iv.beam[1];
        r.context = ctx;
        r.sigma_f_hz = c.sigma_f_hz;
        r.side_slip_sigma_mps = o.side_slip_sigma_mps;
        r.use_time_offset = o.estimate_ldv_time_offset;
        BuiltProblem::Ldv entry{P.AddResidualBlock(smoother::LdvFrequencyResidual::Create(r), nullptr, ldv_blocks),
                                {0.0, 0.0, 0.0}, 3};
        for (int i = 0; i < 2; ++i) {
          entry.sigma_mean[i] = iv.beam[i].count > 0 ? c.sigma_f_hz / std::sqrt(double(iv.beam[i].count)) : 0.0;
        }
        entry.sigma_mean[2] = iv.beam[0].count > 0 ? o.side_slip_sigma_mps / std::sqrt(double(iv.beam[0].count)) : 0.0;
        b.ldv.push_back(entry);
        b.ldv_epochs += std::max(iv.beam[0].count, iv.beam[1].count);
      } else if (c.d.ldv.mode == LdvMode::kCombinedSpeed && iv.beam[0].count > 0) {
        smoother::LdvSpeedResidual r;
        r.sums = iv.beam[0];
        r.context = ctx;
        r.sigma_speed_mps = c.d.config.ldv.velocity_noise_mps;
        r.side_slip_sigma_mps = o.side_slip_sigma_mps;
        r.use_time_offset = o.estimate_ldv_time_offset;
        const double sqrt_n = std::sqrt(double(iv.beam[0].count));
        b.ldv.push_back({P.AddResidualBlock(smoother::LdvSpeedResidual::Create(r), nullptr, ldv_blocks),
                         {r.sigma_speed_mps / sqrt_n, o.side_slip_sigma_mps / sqrt_n, 0.0}, 2});
        b.ldv_epochs += iv.beam[0].count;
      }
    }
    if (InStatic(c.d.config.alignment, t_k)) {
      P.AddResidualBlock(new smoother::ZeroVelocityFactor(o.zero_velocity_sigma_mps), nullptr, x->v[k].data());
    }
    // DGPS.
    const Eigen::Vector3d G_k = grav[k].G_lin_e_mps2;
    const Eigen::Vector3d dG = k + 1 < n ? Eigen::Vector3d(grav[k + 1].G_lin_e_mps2 - G_k) : Eigen::Vector3d::Zero();
    const double T = k + 1 < n ? iv.imu.dt_s : 1.0;
    BuiltProblem::Gnss node{nullptr, nullptr, {x->q[k].data(), x->v[k].data(), x->p[k].data(), x->Bg(k), x->Ba(k)},
                            {}, {}};
    std::vector<smoother::GnssResidual> residuals;
    residuals.reserve(iv.gnss.size());
    node.fixes.reserve(iv.gnss.size());
    node.sigma_enu.reserve(iv.gnss.size());
    for (const auto& [fix, displacement] : iv.gnss) {
      if (rejected[fix]) continue;
      const GnssSample& g = c.d.gnss[fix];
      residuals.push_back(displacement);
      residuals.back().SetFix(c.origin, c.fixes_e[fix], c.gnss_whitening[fix], G_k, dG, T);
      node.fixes.push_back(fix);
      node.sigma_enu.push_back(g.sigma_enu_m);
    }
    if (residuals.empty()) continue;
    auto* factor = new smoother::GnssNodeFactor(std::move(residuals), gnss_loss);
    node.factor = factor;
    node.id = P.AddResidualBlock(factor, nullptr, node.blocks.data(), 5);
    b.gnss_fixes += static_cast<int>(node.fixes.size());
    b.gnss.push_back(std::move(node));
  }
  return b;
}

/// Removes newly rejected DGPS fixes from an assembled problem: each node block that lost a fix
/// is replaced by one without it (dropped if none is left). The other factors, their
/// linearisation and the problem's structure stay, so only the outlier pass is redone.
void DropRejectedFixes(const std::vector<bool>& rejected, ceres::LossFunction* gnss_loss, BuiltProblem* b) {
  std::vector<BuiltProblem::Gnss> kept;
  kept.reserve(b->gnss.size());
  for (BuiltProblem::Gnss& node : b->gnss) {
    const bool touched = std::any_of(node.fixes.begin(), node.fixes.end(), [&](size_t f) { return rejected[f]; });
    if (!touched) {
      kept.push_back(std::move(node));
      continue;
    }
    std::vector<smoother::GnssResidual> residuals;
    BuiltProblem::Gnss replacement{nullptr, nullptr, node.blocks, {}, {}};
    for (size_t i = 0; i < node.fixes.size(); ++i) {
      if (rejected[node.fixes[i]]) continue;
      residuals.push_back(node.factor->fixes()[i]);
      replacement.fixes.push_back(node.fixes[i]);
      replacement.sigma_enu.push_back(node.sigma_enu[i]);
    }
    b->gnss_fixes -= static_cast<int>(node.fixes.size() - replacement.fixes.size());
    b->problem->RemoveResidualBlock(node.id);  // deletes node.factor
    if (residuals.empty()) continue;
    auto* factor = new smoother::GnssNodeFactor(std::move(residuals), gnss_loss);
    replacement.factor = factor;
    replacement.id = b->problem->AddResidualBlock(factor, nullptr, replacement.blocks.data(), 5);
    kept.push_back(std::move(replacement));
  }
  b->gnss = std::move(kept);
}

/// A linearised factor: residual R (x [-] x0) over [attitude, v, p, b_g, b_a] of one node, with
/// R from the QR of stacked Jacobians. At x = x0 its Jacobian is R: it carries exactly the
/// information (J^T J) of the factors it replaces, which is all ceres::Covariance uses.
class LinearizedNodeFactor final : public ceres::SizedCostFunction<15, 4, 3, 3, 3, 3> {
 public:
  LinearizedNodeFactor(const Eigen::Matrix<double, 15, 15>& R, const double* const* x0) : R_(R) {
    for (int i = 0; i < 4; ++i) q0_[i] = x0[0][i];
    for (int b = 0; b < 4; ++b) {
      for (int i = 0; i < 3; ++i) e0_[3 * b + i] = x0[b + 1][i];
    }
  }
  bool Evaluate(double const* const* x, double* residuals, double** jacobians) const override {
    Eigen::Matrix<double, 15, 1> d;
    const Eigen::Map<const Eigen::Quaterniond> q(x[0]), q0(q0_);
    d.head<3>() = LogQuaternion(q0.conjugate() * q);
    for (int b = 0; b < 4; ++b) {
      for (int i = 0; i < 3; ++i) d(3 + 3 * b + i) = x[b + 1][i] - e0_[3 * b + i];
    }
    Eigen::Map<Eigen::Matrix<double, 15, 1>>{residuals} = R_ * d;
    if (jacobians == nullptr) return true;
    using RowMajor154 = Eigen::Matrix<double, 15, 4, Eigen::RowMajor>;
    using RowMajor153 = Eigen::Matrix<double, 15, 3, Eigen::RowMajor>;
    if (jacobians[0] != nullptr) {
      const Eigen::Matrix<double, 15, 3> J = R_.leftCols<3>() * RightJacobianInverseSO3(d.head<3>());
      Eigen::Map<RowMajor154>{jacobians[0]} = smoother::AmbientFromTangentJacobian<15>(J, x[0]);
    }
    for (int b = 0; b < 4; ++b) {
      if (jacobians[b + 1] != nullptr) Eigen::Map<RowMajor153>{jacobians[b + 1]} = R_.middleCols<3>(3 + 3 * b);
    }
    return true;
  }

 private:
  Eigen::Matrix<double, 15, 15> R_;
  double q0_[4];
  double e0_[12];
};

/// The problem ceres::Covariance works on: the solved problem's blocks, factors and manifolds,
/// with each node's DGPS block (3 rows per fix, twenty fixes a node at 10 Hz) replaced by one
/// LinearizedNodeFactor carrying the same loss-corrected information. The covariance is the
/// same (the test SmootherCovariance.CompressedDgpsGivesTheSameSigmas checks it); the QR has 4x
/// fewer rows. The linearised factors are owned by *owned.
std::unique_ptr<ceres::Problem> CovarianceProblem(const BuiltProblem& built, bool compress_gnss,
                                                  std::vector<std::unique_ptr<ceres::CostFunction>>* owned) {
  ceres::Problem& P = *built.problem;
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  auto cp = std::make_unique<ceres::Problem>(po);
  std::vector<double*> params;
  P.GetParameterBlocks(&params);
  for (double* b : params) {
    cp->AddParameterBlock(b, P.ParameterBlockSize(b), const_cast<ceres::Manifold*>(P.GetManifold(b)));
    if (P.IsParameterBlockConstant(b)) cp->SetParameterBlockConstant(b);
  }
  std::vector<ceres::ResidualBlockId> ids;
  P.GetResidualBlocks(&ids);
  std::vector<ceres::ResidualBlockId> gnss_ids;
  for (const auto& g : built.gnss) gnss_ids.push_back(g.id);
  std::sort(gnss_ids.begin(), gnss_ids.end());
  for (ceres::ResidualBlockId id : ids) {
    if (compress_gnss && std::binary_search(gnss_ids.begin(), gnss_ids.end(), id)) continue;
    std::vector<double*> blocks;
    P.GetParameterBlocksForResidualBlock(id, &blocks);
    cp->AddResidualBlock(const_cast<ceres::CostFunction*>(P.GetCostFunctionForResidualBlock(id)),
                         const_cast<ceres::LossFunction*>(P.GetLossFunctionForResidualBlock(id)), blocks);
  }
  if (!compress_gnss) return cp;
  for (const auto& node : built.gnss) {
    const Eigen::Index rows = static_cast<Eigen::Index>(3 * node.fixes.size());
    // The block's Jacobian (the per-fix loss is inside GnssNodeFactor), in the tangent space.
    using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    RowMajor Jq(rows, 4), J[4] = {RowMajor(rows, 3), RowMajor(rows, 3), RowMajor(rows, 3), RowMajor(rows, 3)};
    Eigen::VectorXd r(rows);
    double* jac[5] = {Jq.data(), J[0].data(), J[1].data(), J[2].data(), J[3].data()};
    node.factor->Evaluate(node.blocks.data(), r.data(), jac);
    Eigen::MatrixXd A(rows, 15);
    A.leftCols<3>() = Jq * smoother::QuaternionPlusJacobian(node.blocks[0]);
    for (int b = 0; b < 4; ++b) A.middleCols<3>(3 + 3 * b) = J[b];
    Eigen::Matrix<double, 15, 15> R = Eigen::Matrix<double, 15, 15>::Zero();
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
    const Eigen::Index kept = std::min<Eigen::Index>(15, rows);
    R.topRows(kept) = qr.matrixQR().topRows(kept).triangularView<Eigen::Upper>();
    owned->push_back(std::make_unique<LinearizedNodeFactor>(R, node.blocks.data()));
    std::vector<double*> blocks(node.blocks.begin(), node.blocks.end());
    cp->AddResidualBlock(owned->back().get(), nullptr, blocks);
  }
  return cp;
}

struct SolveOutcome {
  int iterations = 0;
  double initial_cost = 0.0, final_cost = 0.0;
  bool converged = false;
  std::string report;
};

/// A solve that will be followed by another one anyway (a DGPS fix is beyond the outlier
/// threshold, so the outlier pass rejects it and solves again) need not prove its convergence:
/// once an iteration lowered the cost by less than kOutlierCheckCostRatio of it, the callback
/// looks at the fixes and, if one is an outlier, ends the solve there. Ceres would otherwise
/// spend one more linear solve only to find the next decrease below function_tolerance (1e-10)
/// and keep the same point; at 1e-8 that next decrease is ~1e-12 on paper-sim (the decreases
/// fall by 1e-3 to 1e-4 per iteration), so the re-solve starts from the point it started from
/// before. Without an outlier the callback changes nothing.
constexpr double kOutlierCheckCostRatio = 1e-8;

class OutlierCheck final : public ceres::IterationCallback {
 public:
  OutlierCheck(const std::vector<BuiltProblem::Gnss>& gnss, double threshold) : gnss_(gnss), threshold_(threshold) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (s.iteration == 0 || !s.step_is_successful || !(std::abs(s.cost_change) < kOutlierCheckCostRatio * s.cost)) {
      return ceres::SOLVER_CONTINUE;
    }
    for (const auto& g : gnss_) {
      for (size_t i = 0; i < g.fixes.size(); ++i) {
        if (g.factor->RawResidual(i, g.blocks.data()).norm() > threshold_) return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
      }
    }
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const std::vector<BuiltProblem::Gnss>& gnss_;
  double threshold_;
};

SolveOutcome Solve(ceres::Problem* problem, const SmootherOptions& o, ceres::IterationCallback* outlier_check) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.sparse_linear_algebra_library_type = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)
                                              ? ceres::SUITE_SPARSE
                                              : ceres::EIGEN_SPARSE;
  so.num_threads = o.num_threads;
  so.max_num_iterations = o.max_iterations;
  so.minimizer_progress_to_stdout = false;
  so.logging_type = ceres::SILENT;
  // The problem is nearly linear once the attitude is right: start close to Gauss-Newton.
  so.initial_trust_region_radius = 1e8;
  so.function_tolerance = 1e-10;
  so.gradient_tolerance = 1e-14;
  so.parameter_tolerance = 1e-12;
  if (outlier_check != nullptr) {
    so.callbacks.push_back(outlier_check);
    so.update_state_every_iteration = true;  // the callback reads the parameter blocks
  }
  ceres::Solver::Summary summary;
  ceres::Solve(so, problem, &summary);
  SolveOutcome out;
  out.iterations = static_cast<int>(summary.iterations.size()) - 1;
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  out.report = summary.BriefReport();
  return out;
}

void AddParameter(CalibrationResult* r, const std::string& name, double value) {
  CalibrationParameter p;
  p.name = name;
  p.value = value;
  p.sigma = std::numeric_limits<double>::quiet_NaN();
  r->parameters.push_back(p);
}

SmootherRun RunSmootherImpl(const Dataset& d, const SmootherOptions& o, const SmootherInitialGuess* guess,
                            ProgressCallback progress);

}  // namespace

SmootherRun RunSmoother(const Dataset& d, const SmootherOptions& o, ProgressCallback progress) {
  if (o.initialization == SmootherInitialization::kKalmanFilter) {
    // Method A's closed-loop trajectory, biases and calibration (paper §2.2).
    const Clock::time_point t0 = Clock::now();
    const KalmanRun kf = RunKalmanCalibration(d);
    SmootherInitialGuess guess;
    guess.trajectory = kf.trajectory;
    guess.gyro_bias_b_radps = kf.gyro_bias_b_radps;
    guess.accel_bias_b_mps2 = kf.accel_bias_b_mps2;
    guess.calibration = kf.result.calibration;
    const double t_kf = SecondsSince(t0);
    if (guess.trajectory.empty()) return RunSmootherImpl(d, o, nullptr, std::move(progress));
    SmootherRun run = RunSmootherImpl(d, o, &guess, std::move(progress));
    run.summary.time_initialization_s += t_kf;
    run.summary.time_total_s += t_kf;
    run.result.runtime_s = run.summary.time_total_s;
    run.result.summary["time_initialization_s"] = run.summary.time_initialization_s;
    return run;
  }
  return RunSmootherImpl(d, o, nullptr, std::move(progress));
}

SmootherRun RunSmoother(const Dataset& d, const SmootherOptions& o, const SmootherInitialGuess& guess,
                        ProgressCallback progress) {
  if (guess.trajectory.empty()) throw InputError("smoother: the initial guess has no trajectory");
  return RunSmootherImpl(d, o, &guess, std::move(progress));
}

namespace {

SmootherRun RunSmootherImpl(const Dataset& d, const SmootherOptions& o, const SmootherInitialGuess* guess,
                            ProgressCallback progress) {
  const Clock::time_point t_start = Clock::now();
  auto report = [&progress](double f) {
    if (progress) progress(f);
  };
  std::string why;
  if (!o.IsValid(&why)) throw InputError("smoother options: " + why);
  if (d.imu.size() < 3) throw InputError("smoother: the dataset has no IMU data");
  if (d.gnss.empty()) throw InputError("smoother: the dataset has no DGPS data");

  SmootherRun run;
  run.result.method = "smoother";
  const NodeLayout layout = MakeLayout(d.imu, o.node_interval_s);
  const size_t n = layout.time_s.size();
  SensorTimes times;
  for (const auto& s : d.ldv.samples) times.ldv_s.push_back(s.time_s);
  for (const auto& g : d.gnss) times.gnss_s.push_back(g.time_s);
  if (times.ldv_s.size() > 2) {
    std::vector<double> dts;
    for (size_t i = 1; i < std::min<size_t>(times.ldv_s.size(), 1001); ++i) dts.push_back(times.ldv_s[i] - times.ldv_s[i - 1]);
    std::nth_element(dts.begin(), dts.begin() + dts.size() / 2, dts.end());
    times.ldv_nominal_dt_s = dts[dts.size() / 2];
  }

  Context c{d, o, layout, Eigen::Vector3d::Zero(), {}, {}, 1.0};
  c.fixes_e.reserve(d.gnss.size());
  c.gnss_whitening.reserve(d.gnss.size());
  for (const auto& g : d.gnss) {
    c.fixes_e.push_back(geodesy::EcefFromGeodetic({g.lat_rad, g.lon_rad, g.height_m}));
    c.gnss_whitening.push_back(smoother::GnssResidual::Whitening(g.lat_rad, g.lon_rad, g.sigma_enu_m));
  }
  c.sigma_f_hz = FrequencyNoise_hz(d.config.ldv.velocity_noise_mps, d.config.ldv.wavelength_m,
                                   d.config.ldv.design_tilt_rad);

  // Initial values.
  Clock::time_point t0 = Clock::now();
  smoother::InitialValues init;
  if (guess != nullptr) {
    init.gyro_bias_radps = guess->gyro_bias_b_radps;
    init.accel_bias_mps2 = guess->accel_bias_b_mps2;
    init.calibration = guess->calibration;
  }
  std::vector<IntervalData> intervals =
      PreintegrateAll(d, layout, times, init.gyro_bias_radps, init.accel_bias_mps2, o);
  run.summary.time_preintegration_s += SecondsSince(t0);
  report(0.1);
  t0 = Clock::now();
  if (guess != nullptr) {
    init.states = smoother::StatesFromTrajectory(guess->trajectory, layout.time_s);
  } else {
    std::vector<Eigen::Matrix3d> delta_R(n, Eigen::Matrix3d::Identity());
    for (size_t k = 0; k + 1 < n; ++k) delta_R[k] = intervals[k].imu.delta_R;
    init = smoother::InitializeFromDgps(d, layout.time_s, delta_R, c.fixes_e);
  }
  run.summary.time_initialization_s += SecondsSince(t0);
  if (!init.warning.empty()) run.result.warnings.push_back(init.warning);
  report(0.15);

  c.origin = init.states.front().r_e_m;
  Parameters x;
  x.q.resize(n);
  x.v.resize(n);
  x.p.resize(n);
  for (size_t k = 0; k < n; ++k) {
    const EcefNavState& s = init.states[k];
    x.q[k] = {s.q_e_b.x(), s.q_e_b.y(), s.q_e_b.z(), s.q_e_b.w()};
    const Eigen::Vector3d p = s.r_e_m - c.origin;
    x.v[k] = {s.v_e_mps.x(), s.v_e_mps.y(), s.v_e_mps.z()};
    x.p[k] = {p.x(), p.y(), p.z()};
  }
  const size_t n_bias = o.bias_model == SmootherBiasModel::kConstant ? 1 : n;
  x.bg.assign(n_bias, {init.gyro_bias_radps.x(), init.gyro_bias_radps.y(), init.gyro_bias_radps.z()});
  x.ba.assign(n_bias, {init.accel_bias_mps2.x(), init.accel_bias_mps2.y(), init.accel_bias_mps2.z()});
  x.misalignment = {init.calibration.heading_misalignment_rad, init.calibration.pitch_misalignment_rad,
                    init.calibration.roll_misalignment_rad};
  const double half_diff = 0.5 * (init.calibration.tilt_error_beam1_rad - init.calibration.tilt_error_beam2_rad);
  x.tilt = {init.calibration.mean_tilt_error_rad(), o.estimate_beam_tilts ? half_diff : 0.0};
  const Eigen::Vector3d lever0 = d.config.ldv.lever_arm_b_m;
  x.lever = {lever0.x(), lever0.y(), lever0.z()};
  // The caller's calibration may carry a time offset (0 from the DGPS or filter start); without
  // estimate_ldv_time_offset the block is constant and the LDV factors ignore it.
  x.time_offset = {init.calibration.time_offset_s};

  smoother::So3RightManifold so3;
  std::unique_ptr<ceres::LossFunction> loss;
  if (o.gnss_loss == RobustLoss::kHuber) loss = std::make_unique<ceres::HuberLoss>(o.gnss_loss_scale);
  if (o.gnss_loss == RobustLoss::kCauchy) loss = std::make_unique<ceres::CauchyLoss>(o.gnss_loss_scale);

  std::vector<bool> rejected(d.gnss.size(), false);
  std::vector<std::unique_ptr<ceres::Manifold>> manifolds;
  BuiltProblem built;
  // + at most kMaxRelinearizations bias and as many gravitation re-linearisations.
  constexpr int kMaxRelinearizations = 2;
  const int max_passes = o.max_outlier_passes + 2 * kMaxRelinearizations;
  bool rebuild = true;
  // BuildProblem evaluates the gravitation at these positions (GravitationLinearization, and
  // constant over each interval in the LDV and DGPS factors).
  std::vector<std::array<double, 3>> p_gravitation;
  for (int pass = 0; pass < max_passes; ++pass) {
    if (rebuild) {
      manifolds.clear();
      p_gravitation = x.p;
      built = BuildProblem(c, intervals, rejected, &x, &so3, loss.get(), &manifolds);
    } else {
      DropRejectedFixes(rejected, loss.get(), &built);  // only fixes went: the rest stands
    }
    t0 = Clock::now();
    // Armed only while a rejection would still be acted on (the outlier pass below).
    OutlierCheck outlier_check(built.gnss, o.gnss_outlier_threshold);
    const bool check = pass < o.max_outlier_passes && o.max_iterations > 0;
    const SolveOutcome s = Solve(built.problem.get(), o, check ? &outlier_check : nullptr);
    run.summary.time_solve_s += SecondsSince(t0);
    if (pass == 0) run.summary.initial_cost = s.initial_cost;
    run.summary.final_cost = s.final_cost;
    run.summary.iterations += s.iterations;
    run.summary.converged = s.converged;
    run.summary.solver_report = s.report;
    ++run.summary.solves;
    report(std::min(0.8, 0.2 + 0.15 * (pass + 1)));

    if (o.max_iterations == 0) break;  // evaluation at the given values only
    // Outliers: normalised DGPS residuals without the robust loss.
    int new_rejections = 0;
    if (pass < o.max_outlier_passes) {
      for (const auto& g : built.gnss) {
        for (size_t i = 0; i < g.fixes.size(); ++i) {
          if (g.factor->RawResidual(i, g.blocks.data()).norm() > o.gnss_outlier_threshold) {
            rejected[g.fixes[i]] = true;
            ++new_rejections;
          }
        }
      }
    }
    // Bias re-linearisation (first-order bias Jacobians, Forster 2017 §VI.C).
    const Eigen::Vector3d bg_lin = intervals.front().imu.gyro_bias_lin_radps;
    const Eigen::Vector3d ba_lin = intervals.front().imu.accel_bias_lin_mps2;
    bool relinearize = false;
    for (size_t k = 0; k < n_bias; ++k) {
      relinearize |= (Vec(x.bg[k]) - bg_lin).cwiseAbs().maxCoeff() > o.relinearize_gyro_bias_radps;
      relinearize |= (Vec(x.ba[k]) - ba_lin).cwiseAbs().maxCoeff() > o.relinearize_accel_bias_mps2;
    }
    if (relinearize && run.summary.relinearizations < kMaxRelinearizations) {
      t0 = Clock::now();
      // With per-node biases the preintegration is redone at the mean bias; the remaining
      // per-node differences are tiny and handled by the Jacobians.
      Eigen::Vector3d bg = Eigen::Vector3d::Zero(), ba = Eigen::Vector3d::Zero();
      for (size_t k = 0; k < n_bias; ++k) {
        bg += Vec(x.bg[k]) / double(n_bias);
        ba += Vec(x.ba[k]) / double(n_bias);
      }
      intervals = PreintegrateAll(d, layout, times, bg, ba, o);
      run.summary.time_preintegration_s += SecondsSince(t0);
      ++run.summary.relinearizations;
    } else {
      relinearize = false;
    }
    // Gravitation re-linearisation: through a DGPS outage the initial positions are the chord
    // between the fixes around it (InitializeFromDgps), up to ~1 km off the road through a
    // turn; a converged solve there is the optimum of a problem with the wrong gravity in its
    // LDV factors (options.relinearize_position_m). Rebuilding at the solved positions and
    // solving again removes it; with DGPS the nodes move by the DGPS noise and this never runs.
    double moved_m = 0.0;
    for (size_t k = 0; k < n; ++k) moved_m = std::max(moved_m, (Vec(x.p[k]) - Vec(p_gravitation[k])).norm());
    const bool regravitate =
        moved_m > o.relinearize_position_m && run.summary.gravity_relinearizations < kMaxRelinearizations;
    if (regravitate) ++run.summary.gravity_relinearizations;
    run.summary.max_node_move_m = moved_m;
    rebuild = relinearize || regravitate;
    if (new_rejections == 0 && !rebuild) break;
  }
  run.summary.rejected_gnss_epochs = static_cast<int>(std::count(rejected.begin(), rejected.end(), true));
  run.summary.gnss_epochs_used = built.gnss_fixes;
  run.summary.ldv_epochs_used = built.ldv_epochs;
  run.summary.num_nodes = static_cast<int>(n);
  report(0.85);

  // ---- Covariance of the static parameters (only the blocks needed). ----
  t0 = Clock::now();
  ceres::Problem& P = *built.problem;
  const bool const_bias = n_bias == 1;
  // Stacked ambient vector: misalignment(3) tilt(2) lever(3) tau(1) bg(3) ba(3).
  std::vector<std::pair<double*, int>> blocks = {{x.misalignment.data(), 3}, {x.tilt.data(), 2}};
  if (o.estimate_lever_arm) blocks.push_back({x.lever.data(), 3});
  if (o.estimate_ldv_time_offset) blocks.push_back({x.time_offset.data(), 1});
  if (const_bias) {
    blocks.push_back({x.bg[0].data(), 3});
    blocks.push_back({x.ba[0].data(), 3});
  }
  std::vector<int> offset(blocks.size(), 0);
  int dim = 0;
  for (size_t i = 0; i < blocks.size(); ++i) {
    offset[i] = dim;
    dim += blocks[i].second;
  }
  // The chain: node k's attitude, velocity, position (and biases under the random walk).
  smoother::ChainLayout chain;
  chain.nodes.resize(n);
  for (size_t k = 0; k < n; ++k) {
    chain.nodes[k] = {x.q[k].data(), x.v[k].data(), x.p[k].data()};
    if (!const_bias) {
      chain.nodes[k].push_back(x.bg[k].data());
      chain.nodes[k].push_back(x.ba[k].data());
    }
  }
  for (const auto& b : blocks) chain.statics.push_back(b.first);
  bool use_chain = o.covariance_algorithm == SmootherCovarianceAlgorithm::kChainElimination;
  std::vector<std::unique_ptr<ceres::CostFunction>> linearized_factors;
  std::unique_ptr<ceres::Problem> covariance_problem;  // ceres::Covariance's, built when needed
  std::string covariance_message = "ceres::Covariance::Compute failed";
  auto ceres_problem = [&]() -> ceres::Problem& {
    if (!covariance_problem) {
      covariance_problem = CovarianceProblem(built, o.compress_gnss_for_covariance, &linearized_factors);
    }
    return *covariance_problem;
  };
  auto compute_covariance = [&](Eigen::MatrixXd* cov) {
    if (use_chain) {
      smoother::ChainCovarianceOptions chain_options;
      chain_options.num_threads = o.num_threads;
      const smoother::ChainCovarianceResult r = smoother::ComputeChainMarginalCovariance(P, chain, chain_options);
      if (r.ok) {
        *cov = r.covariance;
        return true;
      }
      if (r.message.rfind("rank deficient", 0) == 0) {
        covariance_message = r.message;
        return false;
      }
      // Not a chain (a factor this elimination does not know): the general method.
      run.result.warnings.push_back("smoother: covariance by ceres::Covariance (" + r.message + ")");
      use_chain = false;
    }
    ceres::Problem& CP = ceres_problem();
    ceres::Covariance::Options co;
    co.num_threads = o.num_threads;
    co.algorithm_type = ceres::SPARSE_QR;
    co.sparse_linear_algebra_library_type = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)
                                                ? ceres::SUITE_SPARSE
                                                : ceres::EIGEN_SPARSE;
    ceres::Covariance covariance(co);
    std::vector<std::pair<const double*, const double*>> pairs;
    for (size_t i = 0; i < blocks.size(); ++i) {
      for (size_t j = i; j < blocks.size(); ++j) pairs.emplace_back(blocks[i].first, blocks[j].first);
    }
    covariance_message = "ceres::Covariance::Compute failed";
    if (!covariance.Compute(pairs, &CP)) return false;
    cov->setZero(dim, dim);
    for (size_t i = 0; i < blocks.size(); ++i) {
      for (size_t j = i; j < blocks.size(); ++j) {
        Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> blk(blocks[i].second, blocks[j].second);
        covariance.GetCovarianceBlock(blocks[i].first, blocks[j].first, blk.data());
        cov->block(offset[i], offset[j], blocks[i].second, blocks[j].second) = blk;
        cov->block(offset[j], offset[i], blocks[j].second, blocks[i].second) = blk.transpose();
      }
    }
    return true;
  };
  Eigen::MatrixXd cov;
  bool have_cov = compute_covariance(&cov);
  bool optional_dropped = false;
  if (!have_cov &&
      (o.estimate_pitch_misalignment || o.estimate_beam_tilts || o.estimate_lever_arm || o.estimate_ldv_time_offset)) {
    // Rank deficient with the optional LDV parameters: hold them for the covariance only, so
    // that the always-estimated ones still get a sigma; the optional ones are unobservable.
    // (The solve is over: P is only evaluated from here on.)
    ceres::Problem& Q = use_chain ? P : ceres_problem();
    manifolds.push_back(std::make_unique<ceres::SubsetManifold>(3, std::vector<int>{1, 2}));
    Q.SetManifold(x.misalignment.data(), manifolds.back().get());
    manifolds.push_back(std::make_unique<ceres::SubsetManifold>(2, std::vector<int>{1}));
    Q.SetManifold(x.tilt.data(), manifolds.back().get());
    if (o.estimate_lever_arm) Q.SetParameterBlockConstant(x.lever.data());
    if (o.estimate_ldv_time_offset) Q.SetParameterBlockConstant(x.time_offset.data());
    have_cov = compute_covariance(&cov);
    optional_dropped = true;
    run.result.warnings.push_back(
        "smoother: the covariance is rank deficient with the optional LDV parameters (pitch misalignment, "
        "beam tilts, lever arm, time offset): the drive does not make them observable");
  }
  run.summary.time_covariance_s = SecondsSince(t0);

  // ---- Output parameters (SPEC §5 names, degrees) and their covariance. ----
  CalibrationResult& res = run.result;
  std::vector<Eigen::RowVectorXd> rows;  // d(output)/d(stacked ambient vector)
  std::vector<std::string> kinds;        // "angle", "length", "bias"
  auto add = [&](const std::string& name, double value, const Eigen::RowVectorXd& row, const std::string& kind) {
    AddParameter(&res, name, value);
    rows.push_back(row);
    kinds.push_back(kind);
  };
  auto unit_row = [&](int index, double scale) {
    Eigen::RowVectorXd r = Eigen::RowVectorXd::Zero(dim);
    r(index) = scale;
    return r;
  };
  add("heading_misalignment_deg", x.misalignment[0] * kRadToDeg, unit_row(0, kRadToDeg), "angle");
  add("tilt_error_deg", x.tilt[0] * kRadToDeg, unit_row(3, kRadToDeg), "angle");
  if (o.estimate_pitch_misalignment) {
    add("pitch_misalignment_deg", x.misalignment[1] * kRadToDeg, unit_row(1, kRadToDeg), "angle");
  }
  if (o.estimate_beam_tilts) {
    add("tilt_error_beam1_deg", (x.tilt[0] + x.tilt[1]) * kRadToDeg, unit_row(3, kRadToDeg) + unit_row(4, kRadToDeg),
        "angle");
    add("tilt_error_beam2_deg", (x.tilt[0] - x.tilt[1]) * kRadToDeg, unit_row(3, kRadToDeg) - unit_row(4, kRadToDeg),
        "angle");
  }
  int next = 5;
  if (o.estimate_lever_arm) {
    const char* axes[3] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) {
      add(std::string("ldv_lever_arm_") + axes[i] + "_m", x.lever[i], unit_row(next + i, 1.0), "length");
    }
    next += 3;
  }
  if (o.estimate_ldv_time_offset) {
    add("ldv_time_offset_s", x.time_offset[0], unit_row(next, 1.0), "time");
    next += 1;
  }
  const size_t num_ldv_params = res.parameters.size();
  if (const_bias) {
    const char* axes[3] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) {
      add(std::string("gyro_bias_") + axes[i] + "_dph", x.bg[0][i] / kDphToRadps, unit_row(next + i, 1.0 / kDphToRadps),
          "bias");
    }
    for (int i = 0; i < 3; ++i) {
      add(std::string("accel_bias_") + axes[i] + "_ug", x.ba[0][i] / kMicroGToMps2,
          unit_row(next + 3 + i, 1.0 / kMicroGToMps2), "bias");
    }
  }
  const size_t m = res.parameters.size();
  Eigen::MatrixXd A(m, dim);
  for (size_t i = 0; i < m; ++i) A.row(i) = rows[i];
  for (const auto& p : res.parameters) res.covariance_names.push_back(p.name);
  if (have_cov) {
    res.covariance = A * cov * A.transpose();
    for (size_t i = 0; i < m; ++i) res.parameters[i].sigma = std::sqrt(std::max(0.0, res.covariance(i, i)));
    if (optional_dropped) {
      // Held for the covariance only: they have no sigma (not the 0 of a constant block).
      for (size_t i = 0; i < m; ++i) {
        const std::string& name = res.parameters[i].name;
        if (name == "heading_misalignment_deg" || name == "tilt_error_deg" || kinds[i] == "bias") continue;
        res.parameters[i].sigma = std::numeric_limits<double>::quiet_NaN();
        res.covariance.row(i).setConstant(std::numeric_limits<double>::quiet_NaN());
        res.covariance.col(i).setConstant(std::numeric_limits<double>::quiet_NaN());
      }
    }
  } else {
    res.covariance = Eigen::MatrixXd::Constant(m, m, std::numeric_limits<double>::quiet_NaN());
    res.warnings.push_back("smoother: the covariance is rank deficient (" + covariance_message + "); no sigma is reported");
  }
  // Observability: no covariance, sigma above the threshold, or an LDV pair correlated to ~1.
  // The warning names the parameter, the reason and its sigma, for the CLI to print as it is.
  auto unit_of = [](const std::string& kind) {
    return kind == "angle" ? std::string("deg") : kind == "length" ? std::string("m") : kind == "time" ? std::string("s") : std::string();
  };
  char buf[256];
  for (size_t i = 0; i < m; ++i) {
    CalibrationParameter& p = res.parameters[i];
    const bool optional = p.name != "heading_misalignment_deg" && p.name != "tilt_error_deg" && kinds[i] != "bias";
    std::string reason;
    if (have_cov && optional && optional_dropped) {
      reason = "the covariance is rank deficient with it: no sigma";
    } else if (!have_cov || !std::isfinite(p.sigma)) {
      reason = "no covariance (rank deficient)";
    } else if (kinds[i] == "angle" && p.sigma > o.max_observable_sigma_deg) {
      std::snprintf(buf, sizeof(buf), "sigma %.3g deg > max_observable_sigma_deg %.3g", p.sigma, o.max_observable_sigma_deg);
      reason = buf;
    } else if (kinds[i] == "length" && p.sigma > o.max_observable_sigma_m) {
      std::snprintf(buf, sizeof(buf), "sigma %.3g m > max_observable_sigma_m %.3g", p.sigma, o.max_observable_sigma_m);
      reason = buf;
    } else if (kinds[i] == "time" && p.sigma > o.max_observable_sigma_s) {
      std::snprintf(buf, sizeof(buf), "sigma %.3g s > max_observable_sigma_s %.3g", p.sigma, o.max_observable_sigma_s);
      reason = buf;
    }
    if (reason.empty() && i < num_ldv_params) {
      for (size_t j = 0; j < num_ldv_params; ++j) {
        if (j == i) continue;
        // beam1/beam2 share the mean tilt by construction; compare only independent parameters.
        const bool beams = (p.name.rfind("tilt_error", 0) == 0) && (res.parameters[j].name.rfind("tilt_error", 0) == 0);
        if (beams) continue;
        const double rho = res.covariance(i, j) / (p.sigma * res.parameters[j].sigma);
        if (std::abs(rho) > o.max_abs_correlation) {
          std::snprintf(buf, sizeof(buf), "correlation %.5f with %s beyond max_abs_correlation %.4g", rho,
                        res.parameters[j].name.c_str(), o.max_abs_correlation);
          reason = buf;
          break;
        }
      }
    }
    if (!reason.empty()) {
      p.observable = false;
      std::snprintf(buf, sizeof(buf), "; sigma %.3g %s", p.sigma, unit_of(kinds[i]).c_str());
      res.warnings.push_back("smoother: " + p.name + " is not observable from this drive (" + reason +
                             (std::isfinite(p.sigma) && reason.rfind("sigma", 0) != 0 ? std::string(buf) : std::string()) +
                             ")");
    }
  }

  res.calibration.heading_misalignment_rad = x.misalignment[0];
  res.calibration.pitch_misalignment_rad = x.misalignment[1];
  res.calibration.roll_misalignment_rad = x.misalignment[2];
  res.calibration.tilt_error_beam1_rad = x.tilt[0] + x.tilt[1];
  res.calibration.tilt_error_beam2_rad = x.tilt[0] - x.tilt[1];
  res.calibration.lever_arm_b_m = Vec(x.lever);
  res.calibration.time_offset_s = x.time_offset[0];
  run.gyro_bias_b_radps = Vec(x.bg[0]);
  run.accel_bias_b_mps2 = Vec(x.ba[0]);

  // ---- Trajectory and residual statistics. ----
  run.trajectory.reserve(n);
  for (size_t k = 0; k < n; ++k) run.trajectory.push_back(smoother::NavFromEcef(NodeState(x, c.origin, k, layout.time_s[k])));

  auto accumulate = [](SensorResidualStatistics* s, double raw, double normalised) {
    s->rms_raw += raw * raw;
    s->rms_normalised += normalised * normalised;
    s->max_abs_normalised = std::max(s->max_abs_normalised, std::abs(normalised));
  };
  SensorResidualStatistics imu_rot{"imu_rotation", "rad"}, imu_vel{"imu_velocity", "m/s"}, imu_pos{"imu_position", "m"};
  std::vector<int> comp_counts(3, 0);
  for (const auto& f : built.imu) {
    double white[9];
    double cost = 0.0;
    P.EvaluateResidualBlock(f.id, false, &cost, white, nullptr);
    const Eigen::Matrix<double, 9, 1> raw = f.factor->RawResidual(f.blocks.data());
    for (int i = 0; i < 9; ++i) {
      SensorResidualStatistics* s = i < 3 ? &imu_rot : (i < 6 ? &imu_vel : &imu_pos);
      accumulate(s, raw(i), white[i]);
    }
  }
  for (auto* s : {&imu_rot, &imu_vel, &imu_pos}) s->count = static_cast<int>(built.imu.size());
  SensorResidualStatistics ldv_stats{"ldv", d.ldv.mode == LdvMode::kFrequencies ? "Hz" : "m/s"};
  SensorResidualStatistics lateral_stats{"ldv_lateral", "m/s"};
  int ldv_components = 0;
  for (const auto& l : built.ldv) {
    double white[3] = {0.0, 0.0, 0.0};
    double cost = 0.0;
    P.EvaluateResidualBlock(l.id, false, &cost, white, nullptr);
    for (int i = 0; i < l.n_res; ++i) {
      // Only the measured quantities; the lateral pseudo-measurement goes to ldv_lateral.
      if (l.sigma_mean[i] <= 0.0 || i == l.n_res - 1) continue;
      accumulate(&ldv_stats, white[i] * l.sigma_mean[i], white[i]);
      ++ldv_components;
    }
    const int lat = l.n_res - 1;
    if (l.sigma_mean[lat] > 0.0) accumulate(&lateral_stats, white[lat] * l.sigma_mean[lat], white[lat]);
  }
  lateral_stats.count = static_cast<int>(built.ldv.size());
  ldv_stats.count = static_cast<int>(built.ldv.size());
  SensorResidualStatistics gnss_stats{"gnss", "m"};
  for (const auto& g : built.gnss) {
    for (size_t f = 0; f < g.fixes.size(); ++f) {
      const Eigen::Vector3d white = g.factor->RawResidual(f, g.blocks.data());
      for (int i = 0; i < 3; ++i) accumulate(&gnss_stats, white(i) * g.sigma_enu[f](i), white(i));
    }
  }
  gnss_stats.count = built.gnss_fixes;
  auto finish = [](SensorResidualStatistics* s, int components) {
    if (components == 0) return;
    s->rms_raw = std::sqrt(s->rms_raw / components);
    s->rms_normalised = std::sqrt(s->rms_normalised / components);
  };
  for (auto* s : {&imu_rot, &imu_vel, &imu_pos}) finish(s, 3 * s->count);
  finish(&ldv_stats, ldv_components);
  finish(&lateral_stats, lateral_stats.count);
  finish(&gnss_stats, 3 * gnss_stats.count);
  run.residuals = {imu_rot, imu_vel, imu_pos, ldv_stats, lateral_stats, gnss_stats};

  run.summary.time_total_s = SecondsSince(t_start);
  res.runtime_s = run.summary.time_total_s;
  res.summary = {{"nodes", run.summary.num_nodes},
                 {"iterations", run.summary.iterations},
                 {"solves", run.summary.solves},
                 {"relinearizations", run.summary.relinearizations},
                 {"gravity_relinearizations", run.summary.gravity_relinearizations},
                 {"max_node_move_m", run.summary.max_node_move_m},
                 {"initial_cost", run.summary.initial_cost},
                 {"final_cost", run.summary.final_cost},
                 {"converged", run.summary.converged ? 1.0 : 0.0},
                 {"gnss_epochs_used", run.summary.gnss_epochs_used},
                 {"rejected_gnss_epochs", run.summary.rejected_gnss_epochs},
                 {"ldv_epochs_used", run.summary.ldv_epochs_used},
                 {"time_preintegration_s", run.summary.time_preintegration_s},
                 {"time_initialization_s", run.summary.time_initialization_s},
                 {"time_solve_s", run.summary.time_solve_s},
                 {"time_covariance_s", run.summary.time_covariance_s}};
  if (!run.summary.converged) res.warnings.push_back("smoother: Ceres did not report convergence: " + run.summary.solver_report);
  report(1.0);
  return run;
}

}  // namespace
}  // namespace ldvcal
