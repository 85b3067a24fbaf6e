#include "ldvcal/estimation/smoother.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <future>
#include <limits>
#include <memory>
#include <utility>

#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/estimation/gauss_markov.h"
#include "ldvcal/estimation/kalman_calibrator.h"
#include "ldvcal/estimation/residual_whiteness.h"
#include "ldvcal/estimation/smoother_initialization.h"
#include "ldvcal/estimation/so3_manifold.h"
#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/sensors/janus_ldv.h"
#include "smoother_covariance.h"
#include "smoother_drive.h"
#include "smoother_outputs.h"
#include "smoother_problem.h"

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
  if (use_detected_stops && !stop_detection.IsValid(why)) return false;
  if (!(relinearize_gyro_bias_radps > 0.0 && relinearize_accel_bias_mps2 > 0.0 && relinearize_position_m > 0.0)) {
    return fail("re-linearisation thresholds must be > 0");
  }
  if (max_iterations < 0) return fail("max_iterations must be >= 0");
  if (num_threads < 1) return fail("num_threads must be >= 1");
  if (!(max_observable_sigma_deg > 0.0 && max_observable_sigma_m > 0.0 && max_observable_sigma_s > 0.0)) {
    return fail("observability thresholds must be > 0");
  }
  if (!(max_abs_correlation > 0.0 && max_abs_correlation <= 1.0)) return fail("max_abs_correlation must be in (0, 1]");
  if (!beam_tilt_check.IsValid(why)) return false;
  if (!(gnss_whiteness_threshold >= 1.0)) return fail("gnss_whiteness_threshold must be >= 1");
  if (gnss_model_max_rounds < 1) return fail("gnss_model_max_rounds must be >= 1");
  if (!(gnss_model_tolerance > 0.0)) return fail("gnss_model_tolerance must be > 0");
  if (!(gnss_markov_initial_tau_s > 0.0 && gnss_markov_min_tau_s > 0.0 &&
        gnss_markov_max_tau_s >= gnss_markov_min_tau_s)) {
    return fail("Gauss-Markov correlation times must be > 0 with min <= max");
  }
  if (!(gnss_markov_initial_variance_share > 0.0 && gnss_markov_initial_variance_share < 1.0)) {
    return fail("gnss_markov_initial_variance_share must be in (0, 1)");
  }
  return true;
}

namespace {

using namespace smoother;  // the internal stages (smoother_problem.h, ..._covariance.h, ..._outputs.h)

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

/// Ceres' function_tolerance of a solve whose result is the answer: it ends when an iteration
/// lowers the cost by less than 1e-10 of it (~1e-5 on the 80-min drives, where moving any
/// parameter by 1 sigma costs 0.5).
constexpr double kFinalFunctionTolerance = 1e-10;
/// ... and of a Gauss-Markov round whose solution only feeds the maximum-likelihood fit of the
/// DGPS error (the first round, from the generic initial sigma and tau; never the last): it ends
/// once an iteration lowers the cost by less than 1e-5 of it (~0.8 on realistic). On realistic
/// seed 1 that saves 3 of 15 iterations (~0.1 s each) and moves the fit's tau and sigma by
/// ~2.5 %, inside the rounds' settling tolerance (gnss_model_tolerance, 3 %): the next round
/// solves fully and fits again (docs/smoother.md §5.3).
constexpr double kFitRoundFunctionTolerance = 1e-5;

SolveOutcome Solve(ceres::Problem* problem, const SmootherOptions& o, ceres::IterationCallback* outlier_check,
                   double function_tolerance) {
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
  so.function_tolerance = function_tolerance;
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

/// Where the initial values come from: the DGPS start (both null), a guess at hand, or the
/// filter's guess still being computed on another thread (RunSmoother with
/// SmootherInitialization::kKalmanFilter).
struct GuessSource {
  const SmootherInitialGuess* ready = nullptr;
  std::future<SmootherInitialGuess>* pending = nullptr;
};

void SolveDriveImpl(DriveSolve* ds, GuessSource guess);

}  // namespace

SmootherRun RunSmoother(const Dataset& d, const SmootherOptions& o, ProgressCallback progress) {
  const std::unique_ptr<DriveSolve> ds = SolveDrive(d, o, nullptr, std::move(progress));
  FinishDrive(ds.get());
  return std::move(ds->run);
}

SmootherRun RunSmoother(const Dataset& d, const SmootherOptions& o, const SmootherInitialGuess& guess,
                        ProgressCallback progress) {
  if (guess.trajectory.empty()) throw InputError("smoother: the initial guess has no trajectory");
  const std::unique_ptr<DriveSolve> ds = SolveDrive(d, o, &guess, std::move(progress));
  FinishDrive(ds.get());
  return std::move(ds->run);
}

namespace smoother {

DriveSolve::DriveSolve(const Dataset& dataset, const SmootherOptions& o, ProgressCallback progress)
    : d(dataset),
      options(o),
      layout(MakeLayout(dataset.imu, o.node_interval_s)),
      times(MakeSensorTimes(dataset)),
      c{dataset, options, layout, Eigen::Vector3d::Zero(), {}, {}, {}, 1.0},
      t_start(Clock::now()),
      report([progress = std::move(progress)](double f) {
        if (progress) progress(f);
      }) {}

std::unique_ptr<DriveSolve> SolveDrive(const Dataset& d, const SmootherOptions& o, const SmootherInitialGuess* guess,
                                       ProgressCallback progress) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError("smoother options: " + why);
  if (d.imu.size() < 3) throw InputError("smoother: the dataset has no IMU data");
  if (d.gnss.empty()) throw InputError("smoother: the dataset has no DGPS data");
  auto ds = std::make_unique<DriveSolve>(d, o, std::move(progress));
  if (guess != nullptr || o.initialization != SmootherInitialization::kKalmanFilter) {
    SolveDriveImpl(ds.get(), {guess, nullptr});
    return ds;
  }
  // Method A's closed-loop trajectory, biases and calibration (paper §2.2), run on a thread of
  // its own while this one preintegrates the IMU (InitialParameters): the preintegration
  // needs only a bias linearisation point, and zero is within the re-linearisation thresholds
  // of a navigation-grade IMU's biases (it is redone at the filter's biases where it is not).
  // The filter is sequential, so the two overlap on two cores (docs/smoother.md §7). With
  // num_threads = 1 (e.g. Monte Carlo runs side by side) it runs first, on this thread.
  const auto filter_guess = [&d] {
    const KalmanRun kf = RunKalmanCalibration(d);
    SmootherInitialGuess g;
    g.trajectory = kf.trajectory;
    g.gyro_bias_b_radps = kf.gyro_bias_b_radps;
    g.accel_bias_b_mps2 = kf.accel_bias_b_mps2;
    g.calibration = kf.result.calibration;
    return g;
  };
  if (o.num_threads <= 1) {
    const SmootherInitialGuess g = filter_guess();
    ds->run.summary.time_initialization_s += SecondsSince(ds->t_start);
    SolveDriveImpl(ds.get(), g.trajectory.empty() ? GuessSource{} : GuessSource{&g, nullptr});
    return ds;
  }
  ds->filter = std::async(std::launch::async, filter_guess);
  SolveDriveImpl(ds.get(), {nullptr, &ds->filter});
  return ds;
}

}  // namespace smoother

namespace {

bool AdoptFilterGuess(const Context& c, const SensorTimes& times, PassState* s, Parameters* x, SmootherRun* run);

/// The solve passes under one noise model: solve; reject DGPS outliers; re-linearise the
/// preintegration at a new bias (Forster 2017 §VI.C) or the gravitation at moved nodes; solve
/// again until nothing changes. The first pass always builds the problem afresh. Without
/// `resolve_outliers` the fixes beyond the threshold are rejected but not solved without
/// (s->pending_rejections): for a solve that another one will follow anyway.
void SolvePasses(const Context& c, const SensorTimes& times, PassState* s, Parameters* x, SmootherRun* run,
                 const std::function<void(double)>& report, bool resolve_outliers = true,
                 double function_tolerance = kFinalFunctionTolerance) {
  const SmootherOptions& o = c.options;
  const Dataset& d = c.d;
  const NodeLayout& layout = c.layout;
  const size_t n = layout.time_s.size();
  const size_t n_bias = std::max(x->bg.size(), x->ba.size());
  std::vector<IntervalData>& intervals = s->intervals;
  std::vector<bool>& rejected = s->rejected;
  BuiltProblem& built = s->built;
  Clock::time_point t0;
  // + at most kMaxRelinearizations bias and as many gravitation re-linearisations (per drive).
  constexpr int kMaxRelinearizations = 2;
  const int max_passes = o.max_outlier_passes + 2 * kMaxRelinearizations;
  bool rebuild = true;
  // BuildProblem evaluates the gravitation at these positions (GravitationLinearization, and
  // constant over each interval in the LDV and DGPS factors).
  std::vector<std::array<double, 3>> p_gravitation;
  for (int pass = 0; pass < max_passes; ++pass) {
    if (rebuild) {
      s->built = BuiltProblem{};  // the old problem refers to the manifolds: release it first
      s->manifolds.clear();
      p_gravitation = x->p;
      built = BuildProblem(c, intervals, rejected, x, &s->so3, s->loss.get(), &s->manifolds);
      if (s->pending_guess != nullptr && AdoptFilterGuess(c, times, s, x, run)) {
        s->built = BuiltProblem{};  // preintegrated anew at the filter's biases
        s->manifolds.clear();
        p_gravitation = x->p;
        built = BuildProblem(c, intervals, rejected, x, &s->so3, s->loss.get(), &s->manifolds);
      }
    } else {
      DropRejectedFixes(rejected, s->loss.get(), &built);  // only fixes went: the rest stands
    }
    t0 = Clock::now();
    // Armed only while a rejection would still be acted on (the outlier pass below).
    OutlierCheck outlier_check(built.gnss, o.gnss_outlier_threshold);
    const bool check = pass < o.max_outlier_passes && o.max_iterations > 0;
    const SolveOutcome so = Solve(built.problem.get(), o, check ? &outlier_check : nullptr, function_tolerance);
    run->summary.time_solve_s += SecondsSince(t0);
    if (run->summary.solves == 0) run->summary.initial_cost = so.initial_cost;
    run->summary.final_cost = so.final_cost;
    run->summary.iterations += so.iterations;
    run->summary.converged = so.converged;
    run->summary.solver_report = so.report;
    ++run->summary.solves;
    report(std::min(0.8, 0.2 + 0.1 * run->summary.solves));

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
      relinearize |= (Vec(x->bg[std::min(k, x->bg.size() - 1)]) - bg_lin).cwiseAbs().maxCoeff() > o.relinearize_gyro_bias_radps;
      relinearize |= (Vec(x->ba[std::min(k, x->ba.size() - 1)]) - ba_lin).cwiseAbs().maxCoeff() > o.relinearize_accel_bias_mps2;
    }
    if (relinearize && run->summary.relinearizations < kMaxRelinearizations) {
      t0 = Clock::now();
      // With per-node biases the preintegration is redone at the mean bias; the remaining
      // per-node differences are tiny and handled by the Jacobians.
      Eigen::Vector3d bg = Eigen::Vector3d::Zero(), ba = Eigen::Vector3d::Zero();
      for (const auto& b : x->bg) bg += Vec(b) / double(x->bg.size());
      for (const auto& b : x->ba) ba += Vec(b) / double(x->ba.size());
      intervals = PreintegrateAll(d, layout, times, bg, ba, o);
      run->summary.time_preintegration_s += SecondsSince(t0);
      ++run->summary.relinearizations;
    } else {
      relinearize = false;
    }
    // Gravitation re-linearisation: through a DGPS outage the initial positions are the chord
    // between the fixes around it (InitializeFromDgps), up to ~1 km off the road through a
    // turn; a converged solve there is the optimum of a problem with the wrong gravity in its
    // LDV factors (options.relinearize_position_m). Rebuilding at the solved positions and
    // solving again removes it; with DGPS the nodes move by the DGPS noise and this never runs.
    double moved_m = 0.0;
    for (size_t k = 0; k < n; ++k) moved_m = std::max(moved_m, (Vec(x->p[k]) - Vec(p_gravitation[k])).norm());
    const bool regravitate =
        moved_m > o.relinearize_position_m && run->summary.gravity_relinearizations < kMaxRelinearizations;
    if (regravitate) ++run->summary.gravity_relinearizations;
    run->summary.max_node_move_m = moved_m;
    rebuild = relinearize || regravitate;
    s->pending_rejections = new_rejections > 0 && !rebuild;
    if (new_rejections == 0 && !rebuild) break;
    if (!resolve_outliers && !rebuild) break;
  }
}

/// Writes the initial values into x's blocks, whose sizes are already set: the states (positions
/// relative to c.origin), every bias entry, the turn-on biases and the calibration.
void SetInitialValues(const InitialValues& init, const Context& c, Parameters* x) {
  const SmootherOptions& o = c.options;
  for (size_t k = 0; k < x->q.size(); ++k) {
    const EcefNavState& s = init.states[k];
    x->q[k] = {s.q_e_b.x(), s.q_e_b.y(), s.q_e_b.z(), s.q_e_b.w()};
    const Eigen::Vector3d p = s.r_e_m - c.origin;
    x->v[k] = {s.v_e_mps.x(), s.v_e_mps.y(), s.v_e_mps.z()};
    x->p[k] = {p.x(), p.y(), p.z()};
  }
  const std::array<double, 3> bg0 = {init.gyro_bias_radps.x(), init.gyro_bias_radps.y(), init.gyro_bias_radps.z()};
  const std::array<double, 3> ba0 = {init.accel_bias_mps2.x(), init.accel_bias_mps2.y(), init.accel_bias_mps2.z()};
  std::fill(x->bg.begin(), x->bg.end(), bg0);
  std::fill(x->ba.begin(), x->ba.end(), ba0);
  x->bg_turn_on = bg0;
  x->ba_turn_on = ba0;
  x->misalignment = {init.calibration.heading_misalignment_rad, init.calibration.pitch_misalignment_rad,
                     init.calibration.roll_misalignment_rad};
  const double half_diff = 0.5 * (init.calibration.tilt_error_beam1_rad - init.calibration.tilt_error_beam2_rad);
  x->tilt = {init.calibration.mean_tilt_error_rad(), o.estimate_beam_tilts ? half_diff : 0.0};
  // The caller's calibration may carry a time offset (0 from the DGPS or filter start); without
  // estimate_ldv_time_offset the block is constant and the LDV factors ignore it.
  x->time_offset = {init.calibration.time_offset_s};
}

/// The initial values of every parameter block: the caller's guess, or the DGPS start
/// (smoother_initialization.h); sets c->origin and preintegrates (s->intervals). With the
/// filter still running (source.pending) the DGPS start stands in for it: the problem is built
/// on it (its positions are good to the DGPS noise for the gravitation, which is all the build
/// reads of them) while the filter runs, and AdoptFilterGuess writes the filter's values over it
/// before the first solve.
Parameters InitialParameters(GuessSource source, const SensorTimes& times, Context* c, PassState* s,
                             SmootherRun* run) {
  const Dataset& d = c->d;
  const SmootherOptions& o = c->options;
  const NodeLayout& layout = c->layout;
  const size_t n = layout.time_s.size();
  const SmootherInitialGuess* guess = source.ready;
  Clock::time_point t0 = Clock::now();
  InitialValues init;
  if (guess != nullptr) {
    init.gyro_bias_radps = guess->gyro_bias_b_radps;
    init.accel_bias_mps2 = guess->accel_bias_b_mps2;
    init.calibration = guess->calibration;
  }
  s->intervals = PreintegrateAll(d, layout, times, init.gyro_bias_radps, init.accel_bias_mps2, o);
  run->summary.time_preintegration_s += SecondsSince(t0);
  t0 = Clock::now();
  if (guess != nullptr) {
    init.states = StatesFromTrajectory(guess->trajectory, layout.time_s);
  } else {
    std::vector<Eigen::Matrix3d> delta_R(n, Eigen::Matrix3d::Identity());
    for (size_t k = 0; k + 1 < n; ++k) delta_R[k] = s->intervals[k].imu.delta_R;
    init = InitializeFromDgps(d, layout.time_s, delta_R, c->fixes_e);
  }
  run->summary.time_initialization_s += SecondsSince(t0);
  if (source.pending != nullptr) {
    s->pending_guess = source.pending;
    s->dgps_start_warning = init.warning;  // only if the filter gives nothing
  } else if (!init.warning.empty()) {
    run->result.warnings.push_back(init.warning);
  }

  c->origin = init.states.front().r_e_m;
  Parameters x;
  x.q.resize(n);
  x.v.resize(n);
  x.p.resize(n);
  // Bias model per sensor: a wander where its instability is declared (kAuto, kGaussMarkov).
  const ImuConfig& imu = d.config.imu;
  const bool wander_model = o.bias_model == SmootherBiasModel::kAuto || o.bias_model == SmootherBiasModel::kGaussMarkov;
  const bool correlation = imu.bias_correlation_s.value_or(0.0) > 0.0;
  x.gyro_wander = wander_model && correlation && imu.gyro_bias_instability_radps.value_or(0.0) > 0.0;
  x.accel_wander = wander_model && correlation && imu.accel_bias_instability_mps2.value_or(0.0) > 0.0;
  const bool random_walk = o.bias_model == SmootherBiasModel::kRandomWalk;
  x.bg.resize(random_walk || x.gyro_wander ? n : 1);
  x.ba.resize(random_walk || x.accel_wander ? n : 1);
  x.scale_factors = ScaleFactorsModelled(o, imu);
  if (x.scale_factors) {
    x.sg_prior_sigma = imu.gyro_scale_factor.value_or(0.0);
    x.sa_prior_sigma = imu.accel_scale_factor.value_or(0.0);
  }
  const Eigen::Vector3d lever0 = d.config.ldv.lever_arm_b_m;
  x.lever = {lever0.x(), lever0.y(), lever0.z()};
  SetInitialValues(init, *c, &x);
  return x;
}

/// The filter's trajectory, biases and calibration written over the DGPS start (once, after the
/// first build, InitialParameters). The preintegration was done at zero bias; where the
/// filter's biases are beyond the re-linearisation thresholds it is redone at them and the
/// problem rebuilt (returns true), as SolvePasses would after the first solve. A filter that
/// gives no trajectory leaves the DGPS start (and its warning).
bool AdoptFilterGuess(const Context& c, const SensorTimes& times, PassState* s, Parameters* x, SmootherRun* run) {
  const Clock::time_point t0 = Clock::now();
  const SmootherInitialGuess guess = s->pending_guess->get();  // rethrows what the filter threw
  s->pending_guess = nullptr;
  run->summary.time_initialization_s += SecondsSince(t0);  // the part not overlapped
  if (guess.trajectory.empty()) {
    if (!s->dgps_start_warning.empty()) run->result.warnings.push_back(s->dgps_start_warning);
    return false;
  }
  InitialValues init;
  init.states = StatesFromTrajectory(guess.trajectory, c.layout.time_s);
  init.gyro_bias_radps = guess.gyro_bias_b_radps;
  init.accel_bias_mps2 = guess.accel_bias_b_mps2;
  init.calibration = guess.calibration;
  SetInitialValues(init, c, x);
  const SmootherOptions& o = c.options;
  if (init.gyro_bias_radps.cwiseAbs().maxCoeff() <= o.relinearize_gyro_bias_radps &&
      init.accel_bias_mps2.cwiseAbs().maxCoeff() <= o.relinearize_accel_bias_mps2) {
    return false;
  }
  const Clock::time_point t1 = Clock::now();
  s->intervals = PreintegrateAll(c.d, c.layout, times, init.gyro_bias_radps, init.accel_bias_mps2, o);
  run->summary.time_preintegration_s += SecondsSince(t1);
  return true;
}

/// Median over the fixes of each axis' total sigma (gnss.csv), m.
Eigen::Vector3d MedianTotalSigma(const Dataset& d) {
  Eigen::Vector3d out;
  std::vector<double> v(d.gnss.size());
  for (int a = 0; a < 3; ++a) {
    for (size_t i = 0; i < d.gnss.size(); ++i) v[i] = d.gnss[i].sigma_enu_m(a);
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    out(a) = v[v.size() / 2];
  }
  return out;
}

/// The DGPS fixes' differences from the solved trajectory, predicted antenna position - fix, per
/// ENU axis at the used fixes' epochs: under the Gauss-Markov model the trajectory follows the
/// IMU and LDV at the scale of tau, so these are the DGPS error (white and correlated) but for
/// the part of its slow error the trajectory and the calibration took (FitGnssModelByEm).
void DgpsMinusTrajectory(const BuiltProblem& built, const Dataset& d, const std::vector<bool>& rejected,
                         std::vector<double>* time_s, std::vector<double> series[3]) {
  std::vector<std::pair<double, Eigen::Vector3d>> rows;
  for (const auto& g : built.gnss) {
    for (size_t f = 0; f < g.fixes.size(); ++f) {
      if (rejected[g.fixes[f]]) continue;  // rejected after the last solve
      const GnssFixTerms& fix = g.factor->fix_terms(f);
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      const int error_blocks = g.factor->num_error_blocks();
      if (error_blocks >= 1) e += fix.error_weight_k * Eigen::Map<const Eigen::Vector3d>(g.blocks[5]);
      if (error_blocks >= 2) e += fix.error_weight_k1 * Eigen::Map<const Eigen::Vector3d>(g.blocks[6]);
      // RawResidual = (predicted - fix + e) / sigma_white per axis.
      const Eigen::Vector3d diff = g.sigma_enu[f].cwiseProduct(g.factor->RawResidual(f, g.blocks.data())) - e;
      rows.emplace_back(d.gnss[g.fixes[f]].time_s, diff);
    }
  }
  std::sort(rows.begin(), rows.end(), [](const auto& l, const auto& r) { return l.first < r.first; });
  time_s->clear();
  for (int a = 0; a < 3; ++a) series[a].clear();
  for (const auto& [t, diff] : rows) {
    time_s->push_back(t);
    for (int a = 0; a < 3; ++a) series[a].push_back(diff(a));
  }
}

/// The EM update of the DGPS error model about the solved problem (docs/smoother.md §5.3): the
/// expected complete-data log-likelihood, with the posterior covariance of the error states and
/// of each fix's prediction from the chain elimination's backward pass (chain_covariance.h),
/// maximised over sigma_m, tau (FitGaussMarkovChainMoments) and the white sigma per axis,
///   sigma_w^2 = mean over the used fixes of E[(fix - prediction - e(t))^2] - the bridge's part,
///   E[(.)^2] = residual^2 + the posterior variance of the prediction,
/// the white sigma as a fraction of each fix's total (as SetGnssWhitening applies it). The
/// series about the solution alone (DgpsMinusTrajectory) has lost what the trajectory and the
/// calibration took of the slow error; the posterior covariance is that part. Returns false
/// (fit untouched) where the chain elimination gives no posterior (not a chain, rank deficient).
bool FitGnssModelByEm(const Context& c, const PassState& s, Parameters* x, GaussMarkovFit* fit) {
  const BuiltProblem& built = s.built;
  const size_t n = x->gnss_error.size();
  if (n < 3) return false;
  ChainLayout chain;
  AppendChainNodes(*x, &chain);
  for (const auto& b : StaticBlocks(x, c.options)) chain.statics.push_back(b.first);
  ChainPosteriorRequest request;
  for (size_t k = 0; k + 1 < n; ++k) request.block_pairs.emplace_back(x->gnss_error[k].data(), x->gnss_error[k + 1].data());
  for (const auto& g : built.gnss) request.residual_leverages.push_back(g.id);
  ChainCovarianceOptions options;
  options.num_threads = c.options.num_threads;
  ChainPosteriorResult posterior;
  if (!ComputeChainMarginalCovariance(*built.problem, chain, options, &request, &posterior).ok) return false;

  GaussMarkovChainMoments moments;
  moments.time_s = c.layout.time_s;
  for (int a = 0; a < 3; ++a) {
    moments.second[a].resize(n);
    moments.lag_one[a].resize(n - 1);
  }
  for (size_t k = 0; k + 1 < n; ++k) {
    const Eigen::MatrixXd& P = posterior.block_pair_covariance[k];  // [e_k; e_k+1]
    const Eigen::Vector3d e0 = Vec(x->gnss_error[k]), e1 = Vec(x->gnss_error[k + 1]);
    for (int a = 0; a < 3; ++a) {
      moments.second[a][k] = e0(a) * e0(a) + P(a, a);
      moments.lag_one[a][k] = e0(a) * e1(a) + P(a, 3 + a);
      if (k + 2 == n) moments.second[a][k + 1] = e1(a) * e1(a) + P(3 + a, 3 + a);
    }
  }
  GaussMarkovFit out =
      FitGaussMarkovChainMoments(moments, c.options.gnss_markov_min_tau_s, c.options.gnss_markov_max_tau_s);

  // The white part, as a fraction of each fix's total sigma per axis.
  const GnssNoiseModel& m = c.gnss_model;
  const std::vector<double>& t = c.layout.time_s;
  Eigen::Vector3d sum_ratio2 = Eigen::Vector3d::Zero();
  int used = 0;
  for (size_t j = 0; j < built.gnss.size(); ++j) {
    const auto& g = built.gnss[j];
    // The block's leverage tr(P J^T J), spread evenly over its fixes and axes (its rows may be
    // compressed: gnss_factor.h). Per axis it is nearly even (realistic seed 1, per fix: 0.0203,
    // 0.0214, 0.0214 for E, N, U).
    const double leverage = posterior.residual_leverage[j] / (3.0 * static_cast<double>(g.fixes.size()));
    for (size_t f = 0; f < g.fixes.size(); ++f) {
      if (s.rejected[g.fixes[f]]) continue;
      const GnssSample& fix = c.d.gnss[g.fixes[f]];
      const Eigen::Vector3d r = g.factor->RawResidual(f, g.blocks.data());
      const size_t k = static_cast<size_t>(std::upper_bound(t.begin(), t.end(), fix.time_s) - t.begin()) - 1;
      const double interval = k + 1 < t.size() ? t[k + 1] - t[k] : 0.0;
      const GaussMarkovBridge bridge = GaussMarkovBridge::At(fix.time_s - t[std::min(k, t.size() - 1)], interval, m.markov_tau_s);
      for (int a = 0; a < 3; ++a) {
        const double sigma = g.sigma_enu[f](a);
        const double expected2 = sigma * sigma * (r(a) * r(a) + leverage);
        const double white2 = expected2 - bridge.variance_fraction * m.markov_sigma_enu_m(a) * m.markov_sigma_enu_m(a);
        sum_ratio2(a) += white2 / (fix.sigma_enu_m(a) * fix.sigma_enu_m(a));
      }
      ++used;
    }
  }
  if (used == 0) return false;
  for (int a = 0; a < 3; ++a) {
    const double ratio = std::sqrt(std::max(sum_ratio2(a) / used, 0.0));
    out.white_sigma(a) = ratio * m.median_total_sigma_enu_m(a);
    // A variance from `used` squares: its relative 1-sigma sqrt(2 / used), the sigma's
    // 1 / sqrt(2 used) (the complete-data information, as for the chain).
    out.white_sigma_sigma(a) = out.white_sigma(a) / std::sqrt(2.0 * used);
  }
  *fit = out;
  return true;
}

/// The values of a model, without its per-fix sigmas (SquaremStep's iterates).
GnssNoiseModel ModelValues(const GnssNoiseModel& used) {
  GnssNoiseModel m;
  m.markov = used.markov;
  m.markov_sigma_enu_m = used.markov_sigma_enu_m;
  m.markov_tau_s = used.markov_tau_s;
  m.white_sigma_at_median_enu_m = used.white_sigma_at_median_enu_m;
  m.median_total_sigma_enu_m = used.median_total_sigma_enu_m;
  return m;
}
/// The values of `used` with those `fit` gives.
GnssNoiseModel ModelOf(const GaussMarkovFit& fit, const GnssNoiseModel& used) {
  GnssNoiseModel m = ModelValues(used);
  m.markov_sigma_enu_m = fit.markov_sigma;
  m.markov_tau_s = fit.tau_s;
  m.white_sigma_at_median_enu_m = fit.white_sigma;
  return m;
}

/// EM converges linearly, and slowly where much of the information is missing: on the 300-s
/// stress drive each round took tau only ~half the way on to its limit (195, 247, 272, 286, 293,
/// 298 s over six rounds, seed 1). From three successive EM values the SQUAREM step (Varadhan &
/// Roland 2008, scheme S3) goes on along the sequence to where its geometric convergence leads:
///   r = theta_1 - theta_0,  v = theta_2 - 2 theta_1 + theta_0,  alpha = -|r| / |v|,
///   theta' = theta_0 - 2 alpha r + alpha^2 v,
/// in (log tau, log sigma_m, log sigma_w); alpha = -1 is theta_2 itself. alpha is kept in
/// [-kMaxSquaremStep, -1] and tau in the options' range, so a step never goes back nor far past
/// what the sequence shows.
GnssNoiseModel SquaremStep(const std::vector<GnssNoiseModel>& iterates, double min_tau_s, double max_tau_s) {
  constexpr double kMaxSquaremStep = 4.0;
  auto as_vector = [](const GnssNoiseModel& m) {
    Eigen::Matrix<double, 7, 1> z;
    z(0) = std::log(m.markov_tau_s);
    z.segment<3>(1) = m.markov_sigma_enu_m.array().log();
    z.segment<3>(4) = m.white_sigma_at_median_enu_m->array().log();
    return z;
  };
  const Eigen::Matrix<double, 7, 1> z0 = as_vector(iterates[0]), z1 = as_vector(iterates[1]), z2 = as_vector(iterates[2]);
  const Eigen::Matrix<double, 7, 1> r = z1 - z0, v = z2 - 2.0 * z1 + z0;
  const double alpha = v.norm() > 0.0 ? std::clamp(-r.norm() / v.norm(), -kMaxSquaremStep, -1.0) : -1.0;
  const Eigen::Matrix<double, 7, 1> z = z0 - 2.0 * alpha * r + alpha * alpha * v;
  GnssNoiseModel out = iterates[2];
  out.markov_tau_s = std::clamp(std::exp(z(0)), min_tau_s, max_tau_s);
  out.markov_sigma_enu_m = z.segment<3>(1).array().exp();
  out.white_sigma_at_median_enu_m = Eigen::Vector3d(z.segment<3>(4).array().exp());
  return out;
}

/// The DGPS error model stage (docs/smoother.md §5.3). Declared (dataset.yaml): the
/// correlated part with its values. Unknown: kAuto first solves under the white model and
/// keeps it if its DGPS residuals pass the whiteness test; otherwise the error states go in and
/// the drive is solved with a first guess of sigma and tau, the white and correlated sigmas and
/// tau are fitted by maximum likelihood to the DGPS-minus-trajectory series, and the drive is
/// solved again and the values updated by EM over the error states (FitGnssModelByEm, with
/// SquaremStep after two EM rounds) until they settle. The residuals about a white solution
/// understate the correlated part (the trajectory follows it); about the Gauss-Markov solution
/// the series still lacks what the trajectory took of the slow error, which EM's posterior
/// covariance restores.
void SolveWithGnssModel(const SensorTimes& times, Context* c, PassState* s, Parameters* x, SmootherRun* run,
                        const std::function<void(double)>& report) {
  const SmootherOptions& o = c->options;
  const GnssConfig& gc = c->d.config.gnss;
  const bool declared = gc.markov_sigma_enu_m.has_value() && gc.markov_tau_s.has_value();
  const bool declared_markov = declared && gc.markov_sigma_enu_m->maxCoeff() > 0.0;
  auto note = [run](const std::string& name, double value, double sigma, const std::string& source) {
    run->result.noise_model.push_back({name, value, sigma, source});
  };
  const double kNaN = std::numeric_limits<double>::quiet_NaN();
  const char* axes[3] = {"e", "n", "u"};
  // A declared zero correlated part is the white model, whatever the options ask.
  bool markov = (o.gnss_model == SmootherGnssModel::kGaussMarkov && (!declared || declared_markov)) ||
                (o.gnss_model == SmootherGnssModel::kAuto && declared_markov);
  if (!markov) {
    SetGnssWhitening(c);
    SolvePasses(*c, times, s, x, run, report);
    double worst = 1.0;
    if (o.gnss_model == SmootherGnssModel::kAuto && !declared && o.max_iterations > 0) {
      // Kept as the run's output if the white model stands (the solution does not change).
      run->result.whiteness = ResidualWhitenessTests(s->built, c->layout, c->d);
      for (const ResidualWhiteness& w : run->result.whiteness) {
        if (w.series.rfind("gnss", 0) == 0) worst = std::max(worst, w.sigma_optimism_factor);
      }
      markov = worst > o.gnss_whiteness_threshold;
      if (markov) run->result.whiteness.clear();
    }
    if (!markov) {
      const std::string source = declared ? "dataset.yaml"
                                 : o.gnss_model == SmootherGnssModel::kWhite
                                     ? "options (white model)"
                                     : "white model: the DGPS residuals pass the whiteness test";
      for (int a = 0; a < 3; ++a) note(std::string("gnss_markov_sigma_") + axes[a] + "_m", 0.0, kNaN, source);
      return;
    }
  }
  GnssNoiseModel& m = c->gnss_model;
  m.markov = true;
  m.median_total_sigma_enu_m = MedianTotalSigma(c->d);
  if (declared) {
    // An axis declared without a correlated part keeps a negligible one (the prior needs a
    // sigma > 0): 1e-3 of its total.
    constexpr double kMinMarkovFraction = 1e-3;
    m.markov_sigma_enu_m = gc.markov_sigma_enu_m->cwiseMax(kMinMarkovFraction * m.median_total_sigma_enu_m);
    m.markov_tau_s = *gc.markov_tau_s;
  } else {
    m.markov_sigma_enu_m = std::sqrt(o.gnss_markov_initial_variance_share) * m.median_total_sigma_enu_m;
    m.markov_tau_s = o.gnss_markov_initial_tau_s;
  }
  x->gnss_error.assign(x->q.size(), {0.0, 0.0, 0.0});
  // A round whose fit moves the values is solved again: its outlier re-solve would be wasted
  // (the next build leaves the rejected fixes out); it is done after the last round instead.
  const bool estimating = !declared && o.max_iterations > 0;
  GaussMarkovFit fit;
  bool settled = declared;
  std::vector<double> t_fix, series[3];
  std::vector<GnssNoiseModel> em_iterates;  // successive EM values, for SquaremStep
  for (int round = 0; round < o.gnss_model_max_rounds; ++round) {
    SetGnssWhitening(c);
    // The first round of an estimation is never the last (below): it need not converge fully.
    const bool fit_only = estimating && round == 0 && o.gnss_model_max_rounds > 1;
    SolvePasses(*c, times, s, x, run, report, !estimating,
                fit_only ? kFitRoundFunctionTolerance : kFinalFunctionTolerance);
    ++run->summary.gnss_model_rounds;
    if (!estimating) break;
    // The first round (from generic values) by the maximum likelihood of the DGPS-minus-trajectory
    // series, which lands near the values from any start but short of them (the trajectory and the
    // calibration took part of the slow error); the rounds after by EM over the error states from
    // there, which does not lose that part (FitGnssModelByEm).
    const bool em = round > 0 && FitGnssModelByEm(*c, *s, x, &fit);
    if (!em) {
      DgpsMinusTrajectory(s->built, c->d, s->rejected, &t_fix, series);
      fit = FitGaussMarkovPlusWhite(t_fix, series, o.gnss_markov_min_tau_s, o.gnss_markov_max_tau_s);
      em_iterates.clear();
    }
    const double d_tau = std::abs(fit.tau_s - m.markov_tau_s) / m.markov_tau_s;
    const double d_sigma =
        ((fit.markov_sigma - m.markov_sigma_enu_m).cwiseAbs().array() / m.markov_sigma_enu_m.array().max(1e-9))
            .maxCoeff();
    settled = d_tau < o.gnss_model_tolerance && d_sigma < o.gnss_model_tolerance;
    if (settled && !s->pending_rejections && !fit_only) break;  // m holds the values the solution used
    if (em) {
      // The values this round used and the EM step from them: EM iterates while each round uses
      // the previous round's fit. Three make an extrapolated step (SquaremStep).
      if (em_iterates.empty()) em_iterates.push_back(ModelValues(m));
      em_iterates.push_back(ModelOf(fit, m));
    }
    if (!settled && em_iterates.size() == 3) {
      const GnssNoiseModel next = SquaremStep(em_iterates, o.gnss_markov_min_tau_s, o.gnss_markov_max_tau_s);
      fit.markov_sigma = next.markov_sigma_enu_m;
      fit.tau_s = next.markov_tau_s;
      fit.white_sigma = *next.white_sigma_at_median_enu_m;
      em_iterates = {next};
    }
    m.markov_sigma_enu_m = fit.markov_sigma;
    m.markov_tau_s = fit.tau_s;
    m.white_sigma_at_median_enu_m = fit.white_sigma;
    if (settled && !fit_only) break;  // solved once more below, without the rejected fixes
  }
  if (s->pending_rejections) {
    SetGnssWhitening(c);
    SolvePasses(*c, times, s, x, run, report);
  }
  run->summary.gnss_markov = true;
  const std::string source = declared ? "dataset.yaml" : "estimated";
  for (int a = 0; a < 3; ++a) {
    note(std::string("gnss_markov_sigma_") + axes[a] + "_m", m.markov_sigma_enu_m(a),
         declared ? kNaN : fit.markov_sigma_sigma(a), source);
  }
  note("gnss_markov_tau_s", m.markov_tau_s, declared ? kNaN : fit.tau_sigma_s, source);
  if (!declared && m.white_sigma_at_median_enu_m) {
    for (int a = 0; a < 3; ++a) {
      note(std::string("gnss_white_sigma_") + axes[a] + "_m", (*m.white_sigma_at_median_enu_m)(a),
           fit.white_sigma_sigma(a), source);
    }
  }
  if (!settled && o.max_iterations > 0) {
    // Seen on stress-bias-instability (a strong IMU bias wander, undeclared): the fit chases what
    // the trajectory leaves of the IMU's error (tau 731 s after 4 rounds) and the pitch came out
    // 46 sigma off with white-looking residuals. Unsettled rounds are the symptom to report.
    char buf[400];
    std::snprintf(buf, sizeof(buf),
                  "smoother: the DGPS Gauss-Markov sigma and tau had not settled after %d rounds (last fit: tau %.1f s): "
                  "the DGPS error model may be fitting an error that is not the DGPS's (an undeclared IMU bias "
                  "instability?), and the sigmas of this run may be optimistic; declare the IMU's bias instability "
                  "(dataset.yaml or noise.* in --config) or the DGPS process (gnss.markov_*)",
                  run->summary.gnss_model_rounds, fit.tau_s);
    run->result.warnings.push_back(buf);
  }
}

/// The IMU and LDV noise-model values the build used, and where they came from, into the
/// run's noise_model: what dataset.yaml (after calibrate --config) declares is modelled; what it
/// leaves unknown is not, and says so.
void NoteImuAndLdvModel(const Parameters& x, const Dataset& d, SmootherRun* run) {
  const ImuConfig& imu = d.config.imu;
  const double kNaN = std::numeric_limits<double>::quiet_NaN();
  auto note = [run, kNaN](const std::string& name, double value, const std::string& source) {
    run->result.noise_model.push_back({name, value, kNaN, source});
  };
  const std::string unknown = "unknown: not modelled (constant bias)";
  note("gyro_bias_instability_dph", imu.gyro_bias_instability_radps.value_or(0.0) / kDphToRadps,
       x.gyro_wander ? "dataset.yaml" : imu.gyro_bias_instability_radps ? "dataset.yaml (constant bias)" : unknown);
  note("accel_bias_instability_ug", imu.accel_bias_instability_mps2.value_or(0.0) / kMicroGToMps2,
       x.accel_wander ? "dataset.yaml" : imu.accel_bias_instability_mps2 ? "dataset.yaml (constant bias)" : unknown);
  if (x.gyro_wander || x.accel_wander) note("bias_correlation_s", *imu.bias_correlation_s, "dataset.yaml");
  const char* scale_names[2] = {"gyro_scale_factor_ppm", "accel_scale_factor_ppm"};
  const std::optional<double> scale_sigma[2] = {imu.gyro_scale_factor, imu.accel_scale_factor};
  for (int i = 0; i < 2; ++i) {
    note(scale_names[i], scale_sigma[i].value_or(0.0) / kPpm,
         x.scale_factors && scale_sigma[i].value_or(0.0) > 0.0 ? "dataset.yaml (estimated with this prior)"
         : scale_sigma[i]                                       ? "dataset.yaml (zero: not estimated)"
                                                                : "unknown: not modelled (zero scale factor)");
  }
  const std::optional<double>& rel = d.config.ldv.velocity_noise_rel;
  note("ldv_velocity_noise_rel", rel.value_or(0.0), rel ? "dataset.yaml" : "unknown: not modelled (white LDV noise)");
}

/// Warnings for residual series that stay correlated: the sigmas they feed are optimistic.
void WarnOfCorrelatedResiduals(SmootherRun* run) {
  double worst = 1.0;
  for (const ResidualWhiteness& w : run->result.whiteness) {
    worst = std::max(worst, w.sigma_optimism_factor);
    if (w.white) continue;
    char buf[300];
    std::snprintf(buf, sizeof(buf),
                  "smoother: the %s residuals are correlated (autocorrelation %.2f at %.0f s, effective sample size "
                  "%.0f of %d): the sigmas they feed are likely optimistic by a factor of about %.2g",
                  w.series.c_str(), w.autocorrelation.empty() ? 0.0 : w.autocorrelation.front(),
                  w.lags_s.empty() ? 0.0 : w.lags_s.front(), w.effective_sample_size, w.count, w.sigma_optimism_factor);
    run->result.warnings.push_back(buf);
  }
  run->result.summary["max_sigma_optimism_factor"] = worst;
}

void SolveDriveImpl(DriveSolve* ds, GuessSource guess) {
  const Dataset& d = ds->d;
  const SmootherOptions& o = ds->options;
  Context& c = ds->c;
  PassState& s = ds->s;
  SmootherRun& run = ds->run;
  run.result.method = "smoother";
  c.detected_stops = DetectedStops(d, o);  // static factors there too (docs/smoother.md §6.1)
  c.fixes_e.reserve(d.gnss.size());
  for (const auto& g : d.gnss) c.fixes_e.push_back(geodesy::EcefFromGeodetic({g.lat_rad, g.lon_rad, g.height_m}));
  c.sigma_f_hz = FrequencyNoise_hz(d.config.ldv.velocity_noise_mps, d.config.ldv.wavelength_m,
                                   d.config.ldv.design_tilt_rad);

  ds->x = InitialParameters(guess, ds->times, &c, &s, &run);
  Parameters& x = ds->x;
  ds->report(0.15);
  if (o.gnss_loss == RobustLoss::kHuber) s.loss = std::make_unique<ceres::HuberLoss>(o.gnss_loss_scale);
  if (o.gnss_loss == RobustLoss::kCauchy) s.loss = std::make_unique<ceres::CauchyLoss>(o.gnss_loss_scale);
  s.rejected.assign(d.gnss.size(), false);
  SolveWithGnssModel(ds->times, &c, &s, &x, &run, ds->report);
  NoteImuAndLdvModel(x, d, &run);
  run.summary.rejected_gnss_epochs = static_cast<int>(std::count(s.rejected.begin(), s.rejected.end(), true));
  run.summary.gnss_epochs_used = s.built.gnss_fixes;
  run.summary.ldv_epochs_used = s.built.ldv_epochs;
  run.summary.detected_stops = c.detected_stops;
  run.summary.zero_velocity_factors = s.built.zero_velocity_factors;
  run.summary.zero_rotation_factors = s.built.zero_rotation_factors;
  run.summary.num_nodes = static_cast<int>(ds->layout.time_s.size());
  ds->report(0.85);
}

}  // namespace

namespace smoother {

int SolveAssembled(ceres::Problem* problem, const SmootherOptions& o, bool* converged, std::string* report) {
  const SolveOutcome so = Solve(problem, o, nullptr, kFinalFunctionTolerance);
  *converged = so.converged;
  *report = so.report;
  return so.iterations;
}

void FinishDrive(DriveSolve* ds, const StaticCovariance* given) {
  const Dataset& d = ds->d;
  const SmootherOptions& o = ds->options;
  const NodeLayout& layout = ds->layout;
  PassState& s = ds->s;
  Parameters& x = ds->x;
  SmootherRun& run = ds->run;
  const size_t n = layout.time_s.size();
  StaticCovariance computed;
  if (given == nullptr) {
    const Clock::time_point t0 = Clock::now();
    computed = ComputeStaticCovariance(&s.built, &x, o, &s.manifolds, &run.result.warnings);
    run.summary.time_covariance_s = SecondsSince(t0);
  }
  const StaticCovariance& sc = given != nullptr ? *given : computed;

  WriteParameters(x, o, sc, &run.result);
  WriteAssumptions(d, o, x, &run.result);
  ApplyBeamTiltCheck(d, o, &run.result);
  run.gyro_bias_b_radps = Vec(x.bg[0]);
  run.accel_bias_b_mps2 = Vec(x.ba[0]);
  run.trajectory.clear();
  run.trajectory.reserve(n);
  for (size_t k = 0; k < n; ++k) run.trajectory.push_back(NavFromEcef(NodeState(x, ds->c.origin, k, layout.time_s[k])));
  run.residuals = ResidualStatistics(s.built, d);
  if (run.result.whiteness.empty()) run.result.whiteness = ResidualWhitenessTests(s.built, layout, d);
  WarnOfCorrelatedResiduals(&run);

  run.summary.time_total_s = SecondsSince(ds->t_start);
  CalibrationResult& res = run.result;
  res.runtime_s = run.summary.time_total_s;
  const std::map<std::string, double> summary = {
      {"nodes", run.summary.num_nodes},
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
      {"detected_stops", static_cast<double>(run.summary.detected_stops.size())},
      {"gnss_markov", run.summary.gnss_markov ? 1.0 : 0.0},
      {"gnss_model_rounds", run.summary.gnss_model_rounds},
      {"time_preintegration_s", run.summary.time_preintegration_s},
      {"time_initialization_s", run.summary.time_initialization_s},
      {"time_solve_s", run.summary.time_solve_s},
      {"time_covariance_s", run.summary.time_covariance_s}};
  for (const auto& [key, value] : summary) res.summary[key] = value;
  if (!run.summary.converged) res.warnings.push_back("smoother: Ceres did not report convergence: " + run.summary.solver_report);
  ds->report(1.0);
}

}  // namespace smoother
}  // namespace ldvcal
