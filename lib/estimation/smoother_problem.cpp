#include "smoother_problem.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <thread>
#include <utility>

#include "ldvcal/core/units.h"
#include "ldvcal/estimation/bias_factor.h"
#include "ldvcal/estimation/ecef_earth.h"
#include "ldvcal/estimation/gauss_markov.h"
#include "ldvcal/estimation/static_factor.h"
#include "ldvcal/geodesy/coordinates.h"

namespace ldvcal::smoother {

namespace {

ImuIncrement Increment(const std::vector<ImuSample>& imu, size_t i, double nominal_dt_s) {
  ImuIncrement inc;
  inc.dtheta_rad = imu[i].dtheta_b_rad.cast<double>();
  inc.dvel_mps = imu[i].dvel_b_mps.cast<double>();
  inc.dt_s = i > 0 ? imu[i].time_s - imu[i - 1].time_s : nominal_dt_s;  // SPEC §3: first row one period
  return inc;
}

bool LdvValue(const LdvSeries& ldv, size_t j, int beam, double* value) {
  const LdvSample& s = ldv.samples[j];
  if (ldv.mode == LdvMode::kCombinedSpeed) {
    if (beam != 0) return false;
    *value = static_cast<double>(s.speed_mps);
    return std::isfinite(*value) && *value > 0.0;
  }
  *value = static_cast<double>(beam == 0 ? s.f1_hz : s.f2_hz);
  return std::isfinite(*value) && *value > 0.0;  // 0: no Doppler signal (SPEC §3)
}

/// What the preintegration of one interval gives its IMU and LDV factors (IntervalData's
/// shared parts), one element per interval of PreintegrateAll's block.
struct IntervalSums {
  PreintegratedImu imu;
  LdvBeamSums beam[2];
};

/// The fixes of interval k, [first, end) in Dataset::gnss (sorted by time): from node k to the
/// next, the last node's at its own epoch only.
std::pair<size_t, size_t> FixRange(const NodeLayout& layout, const SensorTimes& times, size_t k) {
  const std::vector<double>& g = times.gnss_s;
  const double t_k = layout.time_s[k];
  const size_t first = std::lower_bound(g.begin(), g.end(), t_k - kSameTime_s) - g.begin();
  const double end_s = k + 1 < layout.time_s.size() ? layout.time_s[k + 1] - kSameTime_s : t_k + kSameTime_s;
  const auto end = k + 1 < layout.time_s.size() ? std::lower_bound(g.begin(), g.end(), end_s)
                                                : std::upper_bound(g.begin(), g.end(), end_s);
  return {first, std::max(first, static_cast<size_t>(end - g.begin()))};
}

/// Where interval k's fix displacements go: slots of the drive's block (allocated once, on the
/// calling thread, and filled in place by the workers), as many as FixRange gives.
struct FixSlots {
  GnssDisplacement* at = nullptr;
  GnssScaleDisplacement* scale = nullptr;  // nullptr without the scale factors
  size_t count = 0;
};

/// Preintegrates interval k into *sums and `fixes`; returns the number of fixes it found (the
/// caller checks it against fixes.count: none is written beyond).
size_t PreintegrateInterval(const Dataset& d, const NodeLayout& layout, const SensorTimes& times, size_t k,
                          const Eigen::Vector3d& bg, const Eigen::Vector3d& ba,
                          const ImuNoiseDensities& noise, bool coning_sculling, bool scale_factors,
                          IntervalSums* sums, const FixSlots& fixes) {
  const size_t n_nodes = layout.time_s.size();
  const double t_k = layout.time_s[k];
  size_t filled = 0;
  auto add_fix = [&](const GnssResidual& r) {
    if (filled < fixes.count) {
      fixes.at[filled] = r;
      if (fixes.scale != nullptr) fixes.scale[filled] = r;
    }
    ++filled;
  };
  auto [jg, jg_end] = FixRange(layout, times, k);
  if (k + 1 == n_nodes) {  // the last node: only fixes at its own epoch
    const Eigen::Matrix3d I = Eigen::Matrix3d::Identity(), Z = Eigen::Matrix3d::Zero();
    for (; jg < jg_end; ++jg) {
      add_fix(GnssResidual::Displacement(0.0, I, Eigen::Vector3d::Zero(), Z, Z, Z, bg, ba, d.config.gnss.lever_arm_b_m));
    }
    return filled;
  }
  const double t_k1 = layout.time_s[k + 1];
  // The LDV times are read from the samples themselves (no copy of 8 bytes a row: 29 MB at 10 h).
  const std::vector<LdvSample>& ldv = d.ldv.samples;
  auto ldv_time_s = [&ldv](size_t j) { return ldv[j].time_s; };
  auto first_ldv_after = [&ldv](double t) {
    return static_cast<size_t>(
        std::upper_bound(ldv.begin(), ldv.end(), t, [](double x, const LdvSample& s) { return x < s.time_s; }) -
        ldv.begin());
  };
  size_t jl = first_ldv_after(t_k + kSameTime_s);
  const size_t jl_end = first_ldv_after(t_k1 + kSameTime_s);
  const bool static_interval = InStatic(d.config.alignment, t_k) && InStatic(d.config.alignment, t_k1);

  ImuPreintegrator integ(bg, ba, noise, coning_sculling, true);
  // The fixes' B_sg, B_sa only where they are kept (GnssScaleTermsModelled).
  const bool fix_scale_terms = fixes.scale != nullptr;
  const Eigen::Matrix3d Z = Eigen::Matrix3d::Zero();
  auto add_ldv = [&](size_t j, double tau, const Eigen::Matrix3d& dR, const Eigen::Vector3d& dv,
                     const Eigen::Vector3d& dp, const Eigen::Vector3d& omega) {
    if (static_interval) return;
    // A lost sample (f = 0, SPEC §3) or a missing row ends a run of consecutive epochs (the
    // time-offset rate term, LdvBeamSums); it is never used as a zero speed.
    const bool next_row = j > 0 && ldv_time_s(j) - ldv_time_s(j - 1) < 1.5 * times.ldv_nominal_dt_s;
    double value[2] = {0.0, 0.0};
    const bool valid[2] = {LdvValue(d.ldv, j, 0, &value[0]), LdvValue(d.ldv, j, 1, &value[1])};
    if (!valid[0] && !valid[1]) return;
    LdvEpoch e;
    e.tau_s = tau;
    e.delta_R = dR;
    e.delta_v_mps = dv;
    e.delta_p_m = dp;
    e.d_R_d_bg = integ.d_R_d_bg();
    e.d_v_d_bg = integ.d_v_d_bg();
    e.d_v_d_ba = integ.d_v_d_ba();
    if (scale_factors) {  // read by the sums only then (a few 3x3 products per epoch)
      e.d_R_d_sg = integ.d_R_d_sg();
      e.d_v_d_sg = integ.d_v_d_sg();
      e.d_v_d_sa = integ.d_v_d_sa();
    }
    e.omega_ib_radps = omega;
    const LdvEpochTerms terms(e);  // shared by both beams
    for (int beam = 0; beam < 2; ++beam) {
      if (!valid[beam]) continue;
      double previous = 0.0;
      const bool continues = next_row && LdvValue(d.ldv, j - 1, beam, &previous);
      sums->beam[beam].Add(value[beam], terms, continues);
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
      add_fix(GnssResidual::Displacement(tau, dR, dp, integ.d_R_d_bg(), integ.d_p_d_bg(), integ.d_p_d_ba(),
                                         integ.gyro_bias_lin_radps(), integ.accel_bias_lin_mps2(),
                                         d.config.gnss.lever_arm_b_m, fix_scale_terms ? integ.d_R_d_sg() : Z,
                                         fix_scale_terms ? integ.d_p_d_sg() : Z,
                                         fix_scale_terms ? integ.d_p_d_sa() : Z));
    }
    for (; jl < jl_end && ldv_time_s(jl) < t1 - kSameTime_s; ++jl) {
      const double alpha = std::max(0.0, (ldv_time_s(jl) - t0) / inc.dt_s);
      Eigen::Matrix3d dR;
      Eigen::Vector3d dv, dp;
      integ.PartialDeltas(inc, alpha, &dR, &dv, &dp);
      add_ldv(jl, ldv_time_s(jl) - t_k, dR, dv, dp, omega);
    }
    integ.Integrate(inc, i >= 1 ? &prev : nullptr);
    if (jl < jl_end && ldv_time_s(jl) <= t1 + kSameTime_s) {
      // The body rate at the epoch t1 itself: the mean of the two IMU intervals around it
      // (second-order accurate; one interval's rate is the rate half an interval earlier).
      Eigen::Vector3d omega_t1 = omega;
      if (i + 1 < d.imu.size()) {
        const ImuIncrement after = Increment(d.imu, i + 1, layout.nominal_dt_s);
        omega_t1 = (inc.dtheta_rad + after.dtheta_rad) / (inc.dt_s + after.dt_s);
      }
      for (; jl < jl_end && ldv_time_s(jl) <= t1 + kSameTime_s; ++jl) {
        add_ldv(jl, ldv_time_s(jl) - t_k, integ.delta_R(), integ.delta_v_mps(), integ.delta_p_m(), omega_t1);
      }
    }
  }
  sums->beam[0].Finish();
  sums->beam[1].Finish();
  sums->imu = integ.Result();
  return filled;
}

}  // namespace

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

SensorTimes MakeSensorTimes(const Dataset& d) {
  SensorTimes times;
  // Sized up front (push_back rounds the capacity up to a power of two). The LDV times are not
  // copied: PreintegrateInterval reads them from the samples (docs/results.md, "Memory on long
  // drives (session 6)": the copy held 33.5 MB on a 10-h drive).
  times.gnss_s.reserve(d.gnss.size());
  for (const auto& g : d.gnss) times.gnss_s.push_back(g.time_s);
  const std::vector<LdvSample>& ldv = d.ldv.samples;
  if (ldv.size() > 2) {
    std::vector<double> dts;
    for (size_t i = 1; i < std::min<size_t>(ldv.size(), 1001); ++i) dts.push_back(ldv[i].time_s - ldv[i - 1].time_s);
    std::nth_element(dts.begin(), dts.begin() + dts.size() / 2, dts.end());
    times.ldv_nominal_dt_s = dts[dts.size() / 2];
  }
  return times;
}

std::vector<Eigen::Vector3d> FixPositionsEcef(const Dataset& d) {
  std::vector<Eigen::Vector3d> fixes_e;
  fixes_e.reserve(d.gnss.size());
  for (const auto& g : d.gnss) fixes_e.push_back(geodesy::EcefFromGeodetic({g.lat_rad, g.lon_rad, g.height_m}));
  return fixes_e;
}

bool ScaleFactorsModelled(const SmootherOptions& o, const ImuConfig& imu) {
  // Unknown (not declared) counts as modelled where the options give a loose prior for it
  // (smoother_scale_factors.h); declared 0 is known to be 0.
  const bool unknown_modelled = o.unknown_scale_factor_prior_ppm > 0.0 &&
                                (!imu.gyro_scale_factor.has_value() || !imu.accel_scale_factor.has_value());
  return o.estimate_scale_factors &&
         (imu.gyro_scale_factor.value_or(0.0) > 0.0 || imu.accel_scale_factor.value_or(0.0) > 0.0 || unknown_modelled);
}

bool GnssScaleTermsModelled(const Dataset& d, const NodeLayout& layout, const SmootherOptions& o) {
  if (!ScaleFactorsModelled(o, d.config.imu) || d.gnss.empty()) return false;
  // The prior 1-sigma: declared, or the loose one of an unknown sensor (as InitialParameters).
  const double loose = o.unknown_scale_factor_prior_ppm * kPpm;
  const double gyro_scale = d.config.imu.gyro_scale_factor.value_or(loose);
  const double accel_scale = d.config.imu.accel_scale_factor.value_or(loose);
  double f_max_mps2 = 0.0, omega_max_radps = 0.0;
  for (size_t i = 0; i < d.imu.size(); ++i) {
    const double dt = i > 0 ? d.imu[i].time_s - d.imu[i - 1].time_s : layout.nominal_dt_s;
    if (!(dt > 0.0)) continue;
    f_max_mps2 = std::max(f_max_mps2, d.imu[i].dvel_b_mps.cast<double>().norm() / dt);
    omega_max_radps = std::max(omega_max_radps, d.imu[i].dtheta_b_rad.cast<double>().norm() / dt);
  }
  double interval_max_s = 0.0;
  for (size_t k = 0; k + 1 < layout.time_s.size(); ++k) {
    interval_max_s = std::max(interval_max_s, layout.time_s[k + 1] - layout.time_s[k]);
  }
  double sigma_min_m = std::numeric_limits<double>::infinity();
  for (const GnssSample& g : d.gnss) sigma_min_m = std::min(sigma_min_m, g.sigma_enu_m.minCoeff());
  const double bound_m = GnssScaleDisplacementBound_m(interval_max_s, f_max_mps2, omega_max_radps,
                                                      d.config.gnss.lever_arm_b_m.norm(), gyro_scale, accel_scale);
  return bound_m >= kGnssScaleTermFraction * sigma_min_m;
}

bool InStatic(const AlignmentConfig& a, double t) {
  return a.static_end_s > a.static_start_s && t >= a.static_start_s - kSameTime_s && t <= a.static_end_s + kSameTime_s;
}

namespace {
// Index of the stop holding t (to within kSameTime_s), -1 if none; stops sorted and disjoint.
long StopIndex(const std::vector<StopInterval>& stops, double t) {
  auto it = std::lower_bound(stops.begin(), stops.end(), t - kSameTime_s,
                             [](const StopInterval& s, double time) { return s.end_s < time; });
  return it != stops.end() && t >= it->start_s - kSameTime_s ? static_cast<long>(it - stops.begin()) : -1;
}
}  // namespace

bool InStops(const std::vector<StopInterval>& stops, double t) { return StopIndex(stops, t) >= 0; }

std::vector<StopInterval> DetectedStops(const Dataset& d, const SmootherOptions& options) {
  if (!options.use_detected_stops) return {};
  return DetectStops(d, options.stop_detection);
}

std::vector<IntervalData> PreintegrateAll(const Dataset& d, const NodeLayout& layout, const SensorTimes& times,
                                          const Eigen::Vector3d& bg, const Eigen::Vector3d& ba,
                                          const SmootherOptions& options) {
  const ImuNoiseDensities noise{d.config.imu.gyro_arw_radpsqrts, d.config.imu.accel_vrw_mpspsqrts};
  const bool scale_factors = ScaleFactorsModelled(options, d.config.imu);
  const bool gnss_scale_terms = GnssScaleTermsModelled(d, layout, options);
  const size_t n = layout.time_s.size();
  // One block for the drive's preintegrations, LDV sums and fix displacements (at 10 h: 49 MB,
  // 2.7 kB an interval, and 37 MB, 104 bytes a fix), allocated here, on the calling thread, and
  // filled in place by the workers: nothing of it in the workers' malloc arenas, where what is
  // freed stays resident (docs/results.md "Memory on long drives (session 7)"), and large
  // enough to be its own mapping, returned whole when a re-preintegration replaces it. The
  // time offset's rate sums only where it is estimated.
  struct Block {
    std::vector<IntervalSums> sums;
    std::vector<GnssDisplacement> at;
    std::vector<GnssScaleDisplacement> scale;  // empty without the scale factors
    std::vector<GnssNodeDisplacements> node;   // the views of each interval's fixes
  };
  auto block = std::make_shared<Block>();
  IntervalSums prototype;
  for (LdvBeamSums& b : prototype.beam) b = LdvBeamSums(options.estimate_ldv_time_offset);
  block->sums.assign(n, prototype);
  std::vector<IntervalData> intervals(n);
  std::vector<size_t> offset(n + 1, 0);
  for (size_t k = 0; k < n; ++k) {
    const auto [first, end] = FixRange(layout, times, k);
    intervals[k].gnss.first_fix = first;
    offset[k + 1] = offset[k] + (end - first);
  }
  block->at.resize(offset[n]);
  if (gnss_scale_terms) block->scale.resize(offset[n]);
  block->node.resize(n);
  for (size_t k = 0; k < n; ++k) {
    block->node[k] = {block->at.data() + offset[k], gnss_scale_terms ? block->scale.data() + offset[k] : nullptr,
                      offset[k + 1] - offset[k]};
  }
  // Intervals are independent (the two-sample terms read the raw sample before): split them
  // over the threads in contiguous chunks.
  const size_t threads = std::max<size_t>(1, std::min<size_t>(options.num_threads, n));
  std::vector<char> fixes_match(n, 0);  // FixRange and the preintegration agree on interval k's fixes
  auto work = [&](size_t begin, size_t end) {
    for (size_t k = begin; k < end; ++k) {
      const FixSlots slots{block->at.data() + offset[k], gnss_scale_terms ? block->scale.data() + offset[k] : nullptr,
                           offset[k + 1] - offset[k]};
      fixes_match[k] = PreintegrateInterval(d, layout, times, k, bg, ba, noise, options.coning_sculling,
                                            scale_factors, &block->sums[k], slots) == slots.count;
    }
  };
  std::vector<std::thread> pool;
  for (size_t t = 1; t < threads; ++t) pool.emplace_back(work, n * t / threads, n * (t + 1) / threads);
  work(0, n / threads);
  for (auto& th : pool) th.join();
  if (std::find(fixes_match.begin(), fixes_match.end(), 0) != fixes_match.end()) {
    throw std::logic_error("PreintegrateAll: an interval's fixes differ from FixRange's");
  }
  // Each interval's parts share the block's ownership (aliasing shared_ptr: one count for all).
  for (size_t k = 0; k < n; ++k) {
    IntervalSums& sums = block->sums[k];
    intervals[k].imu = std::shared_ptr<const PreintegratedImu>(block, &sums.imu);
    for (int b = 0; b < 2; ++b) intervals[k].beam[b] = std::shared_ptr<const LdvBeamSums>(block, &sums.beam[b]);
    intervals[k].gnss.displacements = std::shared_ptr<const GnssNodeDisplacements>(block, &block->node[k]);
  }
  return intervals;
}

EcefNavState NodeState(const Parameters& x, const Eigen::Vector3d& origin, size_t k, double t) {
  EcefNavState s;
  s.time_s = t;
  s.q_e_b = Eigen::Quaterniond(x.q[k][3], x.q[k][0], x.q[k][1], x.q[k][2]).normalized();
  s.v_e_mps = Vec(x.v[k]);
  s.r_e_m = origin + Vec(x.p[k]);
  return s;
}

namespace {

/// The correlated DGPS error states' priors (gauss_markov.h): the stationary N(0, sigma^2) on
/// the first node's and the exact discrete transition between consecutive nodes. Together they
/// are the process's exact joint density at the node epochs, so the chain stays a chain.
void AddGnssErrorPriors(const Context& c, Parameters* x, ceres::Problem* P) {
  if (!c.gnss_model.markov) return;
  const std::vector<double>& t = c.layout.time_s;
  const Eigen::Vector3d& sigma = c.gnss_model.markov_sigma_enu_m;
  for (size_t k = 0; k < t.size(); ++k) P->AddParameterBlock(x->gnss_error[k].data(), 3);
  P->AddResidualBlock(new GaussMarkovPriorFactor(sigma), nullptr, x->gnss_error[0].data());
  for (size_t k = 0; k + 1 < t.size(); ++k) {
    P->AddResidualBlock(new GaussMarkovStepFactor(sigma, c.gnss_model.markov_tau_s, t[k + 1] - t[k]), nullptr,
                        x->gnss_error[k].data(), x->gnss_error[k + 1].data());
  }
}

/// The bias instability (bias_factor.h): per sensor whose bias wanders, the stationary start of
/// the wander and its exact discrete step between nodes, about the turn-on bias, with the sigma
/// and tau in *x (dataset.yaml's, or the drive's estimate).
void AddBiasWander(const Context& c, Parameters* x, ceres::Problem* P) {
  const std::vector<double>& t = c.layout.time_s;
  struct Sensor {
    bool wander;
    double sigma;
    std::vector<std::array<double, 3>>* b;
    double* turn_on;
  };
  const Sensor sensors[2] = {{x->gyro_wander, x->gyro_wander_sigma, &x->bg, x->bg_turn_on.data()},
                             {x->accel_wander, x->accel_wander_sigma, &x->ba, x->ba_turn_on.data()}};
  for (const Sensor& s : sensors) {
    if (!s.wander) continue;
    P->AddResidualBlock(new BiasWanderPriorFactor(s.sigma), nullptr, (*s.b)[0].data(), s.turn_on);
    for (size_t k = 0; k + 1 < t.size(); ++k) {
      P->AddResidualBlock(new BiasWanderStepFactor(s.sigma, x->wander_tau_s, t[k + 1] - t[k]), nullptr,
                          (*s.b)[k].data(), (*s.b)[k + 1].data(), s.turn_on);
    }
  }
}

}  // namespace

void SetGnssWhitening(Context* c) {
  const Dataset& d = c->d;
  GnssNoiseModel& m = c->gnss_model;
  const std::vector<double>& t = c->layout.time_s;
  if (!m.markov) return;  // each fix is whitened with its own total sigma (AddGnssNodeFactor)
  auto white_sigma_enu_m = std::make_shared<std::vector<Eigen::Vector3d>>(d.gnss.size());
  for (size_t i = 0; i < d.gnss.size(); ++i) {
    const GnssSample& g = d.gnss[i];
    Eigen::Vector3d sigma;
    // The white part: the total less the correlated part (floored: a receiver's total below
    // the model's correlated sigma leaves kMinWhiteFraction of it), plus what the bridge
    // between the two nodes around the fix leaves of the correlated part.
    constexpr double kMinWhiteFraction = 0.1;
    const size_t k = std::min<size_t>(
        t.size() - 1, std::upper_bound(t.begin(), t.end(), g.time_s + kSameTime_s) - t.begin() - 1);
    const double T = k + 1 < t.size() ? t[k + 1] - t[k] : 0.0;
    const GaussMarkovBridge bridge = GaussMarkovBridge::At(g.time_s - t[k], T, m.markov_tau_s);
    for (int a = 0; a < 3; ++a) {
      const double total2 = g.sigma_enu_m(a) * g.sigma_enu_m(a);
      const double markov2 = m.markov_sigma_enu_m(a) * m.markov_sigma_enu_m(a);
      double white2 = std::max(total2 - markov2, kMinWhiteFraction * kMinWhiteFraction * total2);
      if (m.white_sigma_at_median_enu_m) {
        const double ratio = (*m.white_sigma_at_median_enu_m)(a) / m.median_total_sigma_enu_m(a);
        white2 = ratio * ratio * total2;
      }
      sigma(a) = std::sqrt(white2 + bridge.variance_fraction * markov2);
    }
    (*white_sigma_enu_m)[i] = sigma;
  }
  m.white_sigma_enu_m = std::move(white_sigma_enu_m);
}

namespace {

/// The static parameter blocks (calibration, turn-on biases, scale factors) with their
/// manifolds and priors, and the correlated-error and bias-wander chains.
void AddStaticBlocks(const Context& c, Parameters* x, ceres::Problem* problem,
                     std::vector<std::unique_ptr<ceres::Manifold>>* manifolds) {
  const SmootherOptions& o = c.options;
  ceres::Problem& P = *problem;
  // Calibration blocks; roll is never observable from beams in the Y-Z plane (SPEC §2).
  P.AddParameterBlock(x->Misalignment(), 3);
  std::vector<int> fixed_mis = {2};
  if (!o.estimate_pitch_misalignment) fixed_mis.push_back(1);
  manifolds->push_back(std::make_unique<ceres::SubsetManifold>(3, fixed_mis));
  P.SetManifold(x->Misalignment(), manifolds->back().get());
  P.AddParameterBlock(x->Tilt(), 2);
  if (!o.estimate_beam_tilts) {
    manifolds->push_back(std::make_unique<ceres::SubsetManifold>(2, std::vector<int>{1}));
    P.SetManifold(x->Tilt(), manifolds->back().get());
  }
  P.AddParameterBlock(x->Lever(), 3);
  if (!o.estimate_lever_arm) P.SetParameterBlockConstant(x->Lever());
  P.AddParameterBlock(x->TimeOffset(), 1);
  if (!o.estimate_ldv_time_offset) P.SetParameterBlockConstant(x->TimeOffset());
  AddGnssErrorPriors(c, x, &P);
  if (x->scale_factors) {
    // Zero-mean priors of the declared 1-sigma; a sensor without one keeps s = 0. An unknown
    // one has the loose prior, held at 0 while x->s*_held (smoother_scale_factors.h).
    P.AddParameterBlock(x->sg.data(), 3);
    P.AddParameterBlock(x->sa.data(), 3);
    const double sigma[2] = {x->sg_prior_sigma, x->sa_prior_sigma};
    const bool held[2] = {x->sg_held, x->sa_held};
    double* const block[2] = {x->sg.data(), x->sa.data()};
    for (int i = 0; i < 2; ++i) {
      if (sigma[i] > 0.0) P.AddResidualBlock(new BiasPriorFactor(Eigen::Vector3d::Zero(), sigma[i]), nullptr, block[i]);
      if (sigma[i] <= 0.0 || held[i]) P.SetParameterBlockConstant(block[i]);
    }
  }
  const ImuConfig& imu_cfg = c.d.config.imu;
  if (x->gyro_wander) P.AddParameterBlock(x->bg_turn_on.data(), 3);
  if (x->accel_wander) P.AddParameterBlock(x->ba_turn_on.data(), 3);
  if (o.use_bias_prior) {
    // On the turn-on bias: the only bias, the wander's turn-on, or the first node's under the
    // random walk.
    P.AddResidualBlock(new BiasPriorFactor(Eigen::Vector3d::Zero(), imu_cfg.gyro_bias_radps), nullptr,
                       x->gyro_wander ? x->bg_turn_on.data() : x->Bg(0));
    P.AddResidualBlock(new BiasPriorFactor(Eigen::Vector3d::Zero(), imu_cfg.accel_bias_mps2), nullptr,
                       x->accel_wander ? x->ba_turn_on.data() : x->Ba(0));
  }
  AddBiasWander(c, x, &P);
}

/// The LDV factor of interval k (interval means; none without a valid sample), into *b.
void AddLdvFactor(const Context& c, const IntervalData& iv, size_t k, const std::vector<GravitationLinearization>& grav,
                  Parameters* x, BuiltProblem* b) {
  const SmootherOptions& o = c.options;
  ceres::Problem& P = *b->problem;
  const Eigen::Vector3d w = EarthRate_e();
  const Eigen::Vector3d r_k = c.origin + Vec(x->p[k]);
  LdvIntervalContext ctx;
  ctx.interval_s = iv.imu->dt_s;
  ctx.gravity_e_mps2 = grav[k].G_lin_e_mps2 - w.cross(w.cross(r_k));
  ctx.gravitation_change_e_mps2 = grav[k + 1].G_lin_e_mps2 - grav[k].G_lin_e_mps2;
  ctx.gyro_bias_lin_radps = iv.imu->gyro_bias_lin_radps;
  ctx.accel_bias_lin_mps2 = iv.imu->accel_bias_lin_mps2;
  ctx.wavelength_m = c.d.config.ldv.wavelength_m;
  ctx.design_tilt_rad = c.d.config.ldv.design_tilt_rad;
  std::vector<double*> blocks = {x->q[k].data(),         x->v[k].data(),    x->Bg(k),
                                 x->Ba(k),               x->Misalignment(), x->Tilt(),
                                 x->Lever(),             x->TimeOffset()};
  const bool sf = x->scale_factors;
  if (sf) {
    blocks.push_back(x->sg.data());
    blocks.push_back(x->sa.data());
  }
  const double rel = c.d.config.ldv.velocity_noise_rel.value_or(0.0);
  const LdvBeamSums& beam0 = *iv.beam[0];
  const LdvBeamSums& beam1 = *iv.beam[1];
  if (c.d.ldv.mode == LdvMode::kFrequencies && (beam0.count > 0 || beam1.count > 0)) {
    LdvFrequencyResidual r;
    r.beam[0] = iv.beam[0];  // shared with the interval, not copied
    r.beam[1] = iv.beam[1];
    r.context = ctx;
    // Heteroscedastic beams (SPEC §3 ldv.velocity_noise_rel): sqrt(sigma_f^2 + (rel f)^2) at
    // the beam's mean frequency over the interval (the noise of a mean of N samples of
    // slowly varying sigma is that of the mean sigma to second order in its variation).
    for (int i = 0; i < 2; ++i) {
      const LdvBeamSums& beam = *iv.beam[i];
      const double f_mean = beam.count > 0 ? beam.sum_measured / beam.count : 0.0;
      r.sigma_f_hz[i] = std::hypot(c.sigma_f_hz, rel * f_mean);
    }
    r.side_slip_sigma_mps = o.side_slip_sigma_mps;
    r.use_time_offset = o.estimate_ldv_time_offset;
    r.with_scale_factors = sf;
    BuiltProblem::Ldv entry{P.AddResidualBlock(LdvFrequencyResidual::Create(r), nullptr, blocks), {0.0, 0.0, 0.0}, 3,
                            k};
    for (int i = 0; i < 2; ++i) {
      const int count = iv.beam[i]->count;
      entry.sigma_mean[i] = count > 0 ? r.sigma_f_hz[i] / std::sqrt(double(count)) : 0.0;
    }
    entry.sigma_mean[2] = beam0.count > 0 ? o.side_slip_sigma_mps / std::sqrt(double(beam0.count)) : 0.0;
    b->ldv.push_back(entry);
    b->ldv_epochs += std::max(beam0.count, beam1.count);
  } else if (c.d.ldv.mode == LdvMode::kCombinedSpeed && beam0.count > 0) {
    LdvSpeedResidual r;
    r.sums = iv.beam[0];
    r.context = ctx;
    // Each beam's proportional noise rel f gives the combined speed rel v / sqrt(2).
    r.sigma_speed_mps = std::hypot(c.d.config.ldv.velocity_noise_mps,
                                   rel * (beam0.sum_measured / beam0.count) / std::sqrt(2.0));
    r.side_slip_sigma_mps = o.side_slip_sigma_mps;
    r.use_time_offset = o.estimate_ldv_time_offset;
    r.with_scale_factors = sf;
    const double sqrt_n = std::sqrt(double(beam0.count));
    b->ldv.push_back({P.AddResidualBlock(LdvSpeedResidual::Create(r), nullptr, blocks),
                      {r.sigma_speed_mps / sqrt_n, o.side_slip_sigma_mps / sqrt_n, 0.0}, 2, k});
    b->ldv_epochs += beam0.count;
  }
}

/// The DGPS block of node k: its fixes (the rejected left out), with the correlated error
/// between the error states of k and k + 1 (GaussMarkovBridge) where modelled, into *b.
void AddGnssNodeFactor(const Context& c, const IntervalData& iv, size_t k,
                       const std::vector<GravitationLinearization>& grav, const std::vector<bool>& rejected,
                       ceres::LossFunction* gnss_loss, Parameters* x, BuiltProblem* b) {
  const size_t n = c.layout.time_s.size();
  const Eigen::Vector3d G_k = grav[k].G_lin_e_mps2;
  const Eigen::Vector3d dG = k + 1 < n ? Eigen::Vector3d(grav[k + 1].G_lin_e_mps2 - G_k) : Eigen::Vector3d::Zero();
  const double T = k + 1 < n ? iv.imu->dt_s : 1.0;
  BuiltProblem::Gnss node{nullptr, nullptr, {x->q[k].data(), x->v[k].data(), x->p[k].data(), x->Bg(k), x->Ba(k)},
                          {}};
  const bool markov = c.gnss_model.markov;
  if (markov) {
    node.blocks.push_back(x->gnss_error[k].data());
    if (k + 1 < n) node.blocks.push_back(x->gnss_error[k + 1].data());
  }
  // The factor refers to the interval's displacements and keeps per fix only what this build
  // adds (GnssFixTerms).
  const GnssDisplacement* const at = iv.gnss.displacements->at;
  const size_t count = iv.gnss.displacements->count;
  std::vector<uint32_t> index;
  std::vector<GnssFixTerms> terms;
  GnssErrorTerms error;
  index.reserve(count);
  terms.reserve(count);
  node.fixes.reserve(count);
  if (markov) {
    // The model's white sigma by displacement index (the interval's fixes are consecutive).
    error.white_sigma_enu_m = std::shared_ptr<const Eigen::Vector3d>(
        c.gnss_model.white_sigma_enu_m, c.gnss_model.white_sigma_enu_m->data() + iv.gnss.Fix(0));
    error.weights.reserve(count);
  }
  for (size_t j = 0; j < count; ++j) {
    const size_t fix = iv.gnss.Fix(j);
    if (rejected[fix]) continue;
    GnssFixTerms& t = terms.emplace_back();
    // The whitening diag(1 / sigma) C_n_e is recomputed here, not kept per fix for the drive
    // (72 bytes a fix, 26 MB at 10 h): four sines and cosines beside Set's own ExpSO3.
    const GnssSample& g = c.d.gnss[fix];
    const Eigen::Vector3d& white_sigma_enu_m = markov ? (*c.gnss_model.white_sigma_enu_m)[fix] : g.sigma_enu_m;
    t.Set(at[j].tau_s, c.origin, geodesy::EcefFromGeodetic({g.lat_rad, g.lon_rad, g.height_m}),
          GnssResidual::Whitening(g.lat_rad, g.lon_rad, white_sigma_enu_m),
          G_k, dG, T);
    if (markov) {
      const GaussMarkovBridge bridge =
          GaussMarkovBridge::At(at[j].tau_s, k + 1 < n ? T : 0.0, c.gnss_model.markov_tau_s);
      error.weights.push_back({bridge.w0, bridge.w1});
    }
    index.push_back(static_cast<uint32_t>(j));
    node.fixes.push_back(fix);
  }
  if (terms.empty()) return;
  const int error_blocks = static_cast<int>(node.blocks.size()) - 5;
  // The scale-factor blocks only where PreintegrateAll kept the fixes' terms for them
  // (GnssScaleTermsModelled).
  const bool scale_terms = x->scale_factors && iv.gnss.displacements->scale != nullptr;
  if (scale_terms) {
    node.blocks.push_back(x->sg.data());
    node.blocks.push_back(x->sa.data());
  }
  auto* factor = new GnssNodeFactor(iv.gnss.displacements, std::move(index), std::move(terms), gnss_loss, error_blocks,
                                    scale_terms, GnssNodeRows::kCompressed, std::move(error));
  node.factor = factor;
  node.id = b->problem->AddResidualBlock(factor, nullptr, node.blocks);
  b->gnss_fixes += static_cast<int>(node.fixes.size());
  b->gnss.push_back(std::move(node));
}

}  // namespace

std::shared_ptr<ceres::Problem> NewSmootherProblem() {
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.enable_fast_removal = false;
  return std::make_shared<ceres::Problem>(po);
}

BuiltProblem BuildProblem(const Context& c, const std::vector<IntervalData>& intervals,
                          const std::vector<bool>& rejected, Parameters* x, ceres::Manifold* so3,
                          ceres::LossFunction* gnss_loss, std::vector<std::unique_ptr<ceres::Manifold>>* manifolds,
                          std::shared_ptr<ceres::Problem> into) {
  const SmootherOptions& o = c.options;
  const size_t n = c.layout.time_s.size();
  BuiltProblem b;
  b.problem = into != nullptr ? std::move(into) : NewSmootherProblem();
  ceres::Problem& P = *b.problem;

  // Gravitation at each node's current position (re-linearised every build).
  std::vector<GravitationLinearization> grav(n);
  for (size_t k = 0; k < n; ++k) grav[k] = GravitationLinearization::At(c.origin, Vec(x->p[k]));

  for (size_t k = 0; k < n; ++k) {
    P.AddParameterBlock(x->q[k].data(), 4, so3);
    P.AddParameterBlock(x->v[k].data(), 3);
    P.AddParameterBlock(x->p[k].data(), 3);
  }
  AddStaticBlocks(c, x, &P, manifolds);

  // At most one IMU, one LDV and one DGPS entry a node: reserved, where push_back alone would
  // round each capacity up to a power of two (a third of them unused at 18 000 nodes).
  b.imu.reserve(n);
  b.ldv.reserve(n);
  b.gnss.reserve(n);
  for (size_t k = 0; k < n; ++k) {
    const IntervalData& iv = intervals[k];
    const double t_k = c.layout.time_s[k];
    if (k + 1 < n) {
      auto* f = new ImuFactor(iv.imu, c.origin, grav[k], grav[k + 1], x->scale_factors);
      std::vector<double*> blocks = {x->q[k].data(),     x->v[k].data(),     x->p[k].data(), x->q[k + 1].data(),
                                     x->v[k + 1].data(), x->p[k + 1].data(), x->Bg(k),       x->Ba(k)};
      if (x->scale_factors) {
        blocks.push_back(x->sg.data());
        blocks.push_back(x->sa.data());
      }
      b.imu.push_back({P.AddResidualBlock(f, nullptr, blocks), f, blocks});
      if (x->bg.size() > 1 && !x->gyro_wander && !x->accel_wander) {
        const double T = iv.imu->dt_s;
        P.AddResidualBlock(new BiasRandomWalkFactor(o.gyro_bias_random_walk_radpsps * std::sqrt(T)),
                           nullptr, x->Bg(k), x->Bg(k + 1));
        P.AddResidualBlock(new BiasRandomWalkFactor(o.accel_bias_random_walk_mpspsps * std::sqrt(T)),
                           nullptr, x->Ba(k), x->Ba(k + 1));
      }
      const double t_k1 = c.layout.time_s[k + 1];
      // Both nodes in the alignment period or in the same stop found in the data.
      const long stop_k = StopIndex(c.detected_stops, t_k);
      if ((InStatic(c.d.config.alignment, t_k) && InStatic(c.d.config.alignment, t_k1)) ||
          (stop_k >= 0 && stop_k == StopIndex(c.detected_stops, t_k1))) {
        P.AddResidualBlock(new ZeroRotationFactor(o.zero_rotation_sigma_rad), nullptr, x->q[k].data(),
                           x->q[k + 1].data());
        ++b.zero_rotation_factors;
      }
      AddLdvFactor(c, iv, k, grav, x, &b);
    }
    if (AtRest(c.d.config.alignment, c.detected_stops, t_k)) {
      P.AddResidualBlock(new ZeroVelocityFactor(o.zero_velocity_sigma_mps), nullptr, x->v[k].data());
      ++b.zero_velocity_factors;
    }
    AddGnssNodeFactor(c, iv, k, grav, rejected, gnss_loss, x, &b);
  }
  return b;
}

void DropRejectedFixes(const std::vector<bool>& rejected, ceres::LossFunction* gnss_loss, BuiltProblem* b) {
  std::vector<BuiltProblem::Gnss> kept;
  kept.reserve(b->gnss.size());
  for (BuiltProblem::Gnss& node : b->gnss) {
    const bool touched = std::any_of(node.fixes.begin(), node.fixes.end(), [&](size_t f) { return rejected[f]; });
    if (!touched) {
      kept.push_back(std::move(node));
      continue;
    }
    // The kept fixes' build terms, on the same (shared) displacements.
    std::vector<uint32_t> index;
    std::vector<GnssFixTerms> terms;
    GnssErrorTerms error;
    const bool with_error = node.factor->num_error_blocks() > 0;
    if (with_error) error.white_sigma_enu_m = node.factor->error_terms().white_sigma_enu_m;
    BuiltProblem::Gnss replacement{nullptr, nullptr, node.blocks, {}};
    for (size_t i = 0; i < node.fixes.size(); ++i) {
      if (rejected[node.fixes[i]]) continue;
      index.push_back(node.factor->displacement_index(i));
      terms.push_back(node.factor->fix_terms(i));
      if (with_error) error.weights.push_back(node.factor->error_weights(i));
      replacement.fixes.push_back(node.fixes[i]);
    }
    b->gnss_fixes -= static_cast<int>(node.fixes.size() - replacement.fixes.size());
    const int error_blocks = node.factor->num_error_blocks();
    const bool sf = node.factor->with_scale_factors();
    const std::shared_ptr<const GnssNodeDisplacements> displacements = node.factor->displacements();
    b->problem->RemoveResidualBlock(node.id);  // deletes node.factor
    if (terms.empty()) continue;
    auto* factor = new GnssNodeFactor(displacements, std::move(index), std::move(terms), gnss_loss, error_blocks, sf,
                                      GnssNodeRows::kCompressed, std::move(error));
    replacement.factor = factor;
    replacement.id = b->problem->AddResidualBlock(factor, nullptr, replacement.blocks);
    kept.push_back(std::move(replacement));
  }
  b->gnss = std::move(kept);
}

}  // namespace ldvcal::smoother
