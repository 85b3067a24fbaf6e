#include "ldvcal/estimation/smoother.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <future>
#include <limits>
#include <memory>
#include <optional>
#include <utility>

#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/estimation/gauss_markov.h"
#include "ldvcal/estimation/kalman_calibrator.h"
#include "ldvcal/estimation/residual_whiteness.h"
#include "ldvcal/estimation/smoother_convergence.h"
#include "ldvcal/estimation/smoother_initialization.h"
#include "ldvcal/estimation/so3_manifold.h"
#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/sensors/janus_ldv.h"
#include "smoother_bias_wander.h"
#include "smoother_covariance.h"
#include "smoother_drive.h"
#include "smoother_outputs.h"
#include "smoother_problem.h"
#include "smoother_scale_factors.h"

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
  if (!(unknown_scale_factor_prior_ppm >= 0.0 && std::isfinite(unknown_scale_factor_prior_ppm))) {
    return fail("unknown_scale_factor_prior_ppm must be finite and >= 0");
  }
  if (!(zero_velocity_sigma_mps > 0.0 && zero_rotation_sigma_rad > 0.0)) return fail("static-period sigmas must be > 0");
  if (use_detected_stops && !stop_detection.IsValid(why)) return false;
  if (!(relinearize_gyro_bias_radps > 0.0 && relinearize_accel_bias_mps2 > 0.0 && relinearize_position_m > 0.0)) {
    return fail("re-linearisation thresholds must be > 0");
  }
  if (!(bias_wander_test_level > 0.0 && bias_wander_test_level < 1.0)) {
    return fail("bias_wander_test_level must be in (0, 1)");
  }
  if (!(bias_wander_default_tau_s > 0.0)) return fail("bias_wander_default_tau_s must be > 0");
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

/// The solve of a Gauss-Markov round whose solution only feeds the maximum-likelihood fit of
/// the DGPS-minus-trajectory series (the first round, never the last): one Gauss-Newton step
/// from the white solution (the error states enter linearly). On realistic seed 1 the fit after
/// it is the fit at the round's optimum to the printed digits (tau 51.78 s, sigma_m 0.269 /
/// 0.289 / 0.487 m); the next round solves fully and fits again (docs/smoother.md §5.3).
const SolveStop kFitRoundStop{1.0, 1, {}, 0.0};

/// Ceres' function_tolerance, the backstop of ConvergenceCheck (and the test of
/// SolveAssembled): it ends a solve when an iteration lowers the cost by less than 1e-10 of it
/// (~1e-5 on the 80-min drives, where moving any parameter by 1 sigma costs 0.5).
constexpr double kFinalFunctionTolerance = 1e-10;

SolveOutcome Solve(ceres::Problem* problem, const SmootherOptions& o, ceres::IterationCallback* outlier_check,
                   double function_tolerance) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  // CXSparse first where this Ceres has it (2.1; gone in 2.2): it factors the triangle of J^T J
  // that Ceres assembles as it is, where CHOLMOD's simplicial factorisation (the one it picks for
  // a chain) first takes a transposed copy of it (cholmod_factorize.c; 122 MB at the 10-h drive's
  // peak, docs/smoother.md §9). Ceres orders the program for either with an AMD of its block
  // structure; the factors are as large, the solution differs by rounding (every parameter within
  // 3.2e-7 of its sigma, the sigmas within 5e-7 relative, on the 80-min and 10-h drives;
  // docs/results.md "Memory on long drives (session 10)"). Eigen's simplicial LDL^T took 130 MiB
  // more than CHOLMOD at that peak.
  so.sparse_linear_algebra_library_type = ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::SUITE_SPARSE)
                                              ? ceres::SUITE_SPARSE
                                              : ceres::EIGEN_SPARSE;
#if CERES_VERSION_MAJOR == 2 && CERES_VERSION_MINOR < 2
  if (ceres::IsSparseLinearAlgebraLibraryTypeAvailable(ceres::CX_SPARSE)) {
    so.sparse_linear_algebra_library_type = ceres::CX_SPARSE;
  }
#endif
  so.num_threads = o.num_threads;
  so.max_num_iterations = o.max_iterations;
  so.minimizer_progress_to_stdout = false;
  so.logging_type = ceres::SILENT;
  // The problem is nearly linear once the attitude is right: start close to Gauss-Newton.
  // Levenberg-Marquardt damps each direction by 1 / radius of its diagonal of J^T J: at
  // 1e8 that held back the slow modes of the bias wander and of the correlated DGPS error
  // (curvature ~1e-8 of their diagonal), and a Gauss-Markov round took 5 iterations where 2
  // reach the optimum, stopping 21 cost units short of it (realistic seed 1, session 7).
  so.initial_trust_region_radius = 1e12;
  so.function_tolerance = function_tolerance;
  so.gradient_tolerance = 1e-14;
  // No Jacobi scaling of the columns: Cholesky's rounding errors are invariant under a diagonal
  // scaling (Higham 2002, sec. 10.1), and Levenberg-Marquardt's damping is diag(J^T J) / radius
  // either way, so the steps are the same but for rounding (realistic seed 1: the calibration and
  // its sigma within 2e-7 sigma, the same 6 iterations), while the scaling cost a pass over the
  // Jacobian after every evaluation on the solve's thread (BlockSparseMatrix::ScaleColumns, 1.2 %
  // of the run's CPU in perf).
  so.jacobi_scaling = false;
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

SmootherRun RunSmoother(const Dataset& d, const SmootherOptions& o, std::future<SmootherInitialGuess> filter_start,
                        ProgressCallback progress) {
  if (!filter_start.valid()) throw InputError("smoother: no filter start given");
  if (o.initialization != SmootherInitialization::kKalmanFilter) {
    throw InputError("smoother: a filter start given, but options.initialization is not the filter");
  }
  const std::unique_ptr<DriveSolve> ds = SolveDrive(d, o, nullptr, std::move(progress), &filter_start);
  FinishDrive(ds.get());
  return std::move(ds->run);
}

SmootherInitialGuess KalmanFilterStart(const Dataset& d, ProgressCallback progress) {
  const KalmanRun kf = RunKalmanCalibration(d, KalmanOptions{}, std::move(progress));
  SmootherInitialGuess g;
  g.trajectory = kf.trajectory;
  g.gyro_bias_b_radps = kf.gyro_bias_b_radps;
  g.accel_bias_b_mps2 = kf.accel_bias_b_mps2;
  g.calibration = kf.result.calibration;
  return g;
}

namespace smoother {

DriveSolve::DriveSolve(const Dataset& dataset, const SmootherOptions& o, ProgressCallback progress)
    : d(dataset),
      options(o),
      layout(MakeLayout(dataset.imu, o.node_interval_s)),
      times(MakeSensorTimes(dataset)),
      c{dataset, options, layout, Eigen::Vector3d::Zero(), {}, 1.0},
      t_start(Clock::now()),
      report([progress = std::move(progress)](double f) {
        if (progress) progress(f);
      }) {}

std::unique_ptr<DriveSolve> SolveDrive(const Dataset& d, const SmootherOptions& o, const SmootherInitialGuess* guess,
                                       ProgressCallback progress, std::future<SmootherInitialGuess>* filter_start) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError("smoother options: " + why);
  if (d.imu.size() < 3) throw InputError("smoother: the dataset has no IMU data");
  if (d.gnss.empty()) throw InputError("smoother: the dataset has no DGPS data");
  auto ds = std::make_unique<DriveSolve>(d, o, std::move(progress));
  if (filter_start != nullptr) {  // the filter below, started by the caller
    ds->filter = std::move(*filter_start);
    SolveDriveImpl(ds.get(), {nullptr, &ds->filter});
    return ds;
  }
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
  const auto filter_guess = [&d] { return KalmanFilterStart(d); };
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
/// (s->pending_rejections): for a solve that another one will follow anyway. `stop` says where
/// each solve ends (SolveStop); a solve its probe abandons ends the passes (*abandoned = true).
void SolvePasses(const Context& c, const SensorTimes& times, PassState* s, Parameters* x, SmootherRun* run,
                 const std::function<void(double)>& report, bool resolve_outliers = true,
                 const SolveStop& stop = SolveStop{}, bool* abandoned = nullptr) {
  bool abandoned_here = false;
  if (abandoned == nullptr) abandoned = &abandoned_here;
  *abandoned = false;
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
    s->covariance_at_solution.reset();  // of the solution before this solve
    ConvergenceCheck convergence(stop);
    const SolveOutcome so = Solve(built.problem.get(), o, &convergence, kFinalFunctionTolerance);
    run->summary.time_solve_s += SecondsSince(t0);
    if (run->summary.solves == 0) run->summary.initial_cost = so.initial_cost;
    run->summary.final_cost = so.final_cost;
    run->summary.iterations += so.iterations;
    run->summary.converged = so.converged || convergence.converged();
    if (convergence.abandoned()) {  // the next model's solve starts from here (and finds the outliers)
      ++run->summary.solves;
      *abandoned = true;
      return;
    }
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
    const Eigen::Vector3d bg_lin = intervals.front().imu->gyro_bias_lin_radps;
    const Eigen::Vector3d ba_lin = intervals.front().imu->accel_bias_lin_mps2;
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
  // Beside the filter (source.pending) on this thread alone: the filter is the longer of the
  // two, and a second preintegration thread would take its core (the numbers are the same on
  // any number of threads: each interval is integrated on its own).
  SmootherOptions preintegration = o;
  if (source.pending != nullptr) preintegration.num_threads = 1;
  s->intervals = PreintegrateAll(d, layout, times, init.gyro_bias_radps, init.accel_bias_mps2, preintegration);
  run->summary.time_preintegration_s += SecondsSince(t0);
  t0 = Clock::now();
  if (guess != nullptr) {
    init.states = StatesFromTrajectory(guess->trajectory, layout.time_s);
  } else {
    std::vector<Eigen::Matrix3d> delta_R(n, Eigen::Matrix3d::Identity());
    for (size_t k = 0; k + 1 < n; ++k) delta_R[k] = s->intervals[k].imu->delta_R;
    init = InitializeFromDgps(d, layout.time_s, delta_R, FixPositionsEcef(d));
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
  // Bias model per sensor (docs/smoother.md §3.3): a wander where its instability is declared
  // (> 0; kAuto, kGaussMarkov) with its sigma; an unknown one kGaussMarkov estimates from the
  // start, and kAuto after the first solve where the DGPS model is estimated or the
  // constant-bias solution shows it (StartUnknownBiasWander). tau: dataset.yaml's, or the default.
  const ImuConfig& imu = d.config.imu;
  const bool wander_model = o.bias_model == SmootherBiasModel::kAuto || o.bias_model == SmootherBiasModel::kGaussMarkov;
  x.wander_tau_s = imu.bias_correlation_s.value_or(0.0) > 0.0 ? *imu.bias_correlation_s : o.bias_wander_default_tau_s;
  x.gyro_wander = wander_model && imu.gyro_bias_instability_radps.value_or(0.0) > 0.0;
  x.accel_wander = wander_model && imu.accel_bias_instability_mps2.value_or(0.0) > 0.0;
  x.gyro_wander_sigma = imu.gyro_bias_instability_radps.value_or(0.0);
  x.accel_wander_sigma = imu.accel_bias_instability_mps2.value_or(0.0);
  const bool random_walk = o.bias_model == SmootherBiasModel::kRandomWalk;
  x.bg.resize(random_walk || x.gyro_wander ? n : 1);
  x.ba.resize(random_walk || x.accel_wander ? n : 1);
  x.scale_factors = ScaleFactorsModelled(o, imu);
  if (x.scale_factors) {
    const double loose = o.unknown_scale_factor_prior_ppm * kPpm;
    x.sg_unknown = !imu.gyro_scale_factor.has_value() && loose > 0.0;
    x.sa_unknown = !imu.accel_scale_factor.has_value() && loose > 0.0;
    // Held at 0 in the white solve for the Gauss-Newton step after it, but solved for where the
    // beam tilts are estimated: that problem is rank deficient by construction (p and h enter
    // as p - h), its covariance holds p and h, and a step conditioned on them would leave p - h
    // at its s = 0 value (session 9: 1e-4 deg from the tilts-fixed run's p; smoother_scale_factors.h).
    x.sg_held = x.sg_unknown && !o.estimate_beam_tilts;
    x.sa_held = x.sa_unknown && !o.estimate_beam_tilts;
    x.sg_prior_sigma = x.sg_unknown ? loose : imu.gyro_scale_factor.value_or(0.0);
    x.sa_prior_sigma = x.sa_unknown ? loose : imu.accel_scale_factor.value_or(0.0);
  }
  const Eigen::Vector3d lever0 = d.config.ldv.lever_arm_b_m;
  x.lever = {lever0.x(), lever0.y(), lever0.z()};
  SetInitialValues(init, *c, &x);
  if (o.bias_model == SmootherBiasModel::kGaussMarkov) {  // unknown instability: estimated from the start
    StartEstimatedBiasWander(&x, n, !imu.gyro_bias_instability_radps, !imu.accel_bias_instability_mps2,
                             imu.gyro_bias_radps, imu.accel_bias_mps2);
  }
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
/// the part of its slow error the trajectory and the calibration took (GnssEmStep).
void DgpsMinusTrajectory(const BuiltProblem& built, const Dataset& d, const std::vector<bool>& rejected,
                         std::vector<double>* time_s, std::vector<double> series[3]) {
  std::vector<std::pair<double, Eigen::Vector3d>> rows;
  for (const auto& g : built.gnss) {
    for (size_t f = 0; f < g.fixes.size(); ++f) {
      if (rejected[g.fixes[f]]) continue;  // rejected after the last solve
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      const int error_blocks = g.factor->num_error_blocks();
      if (error_blocks >= 1) e += g.factor->error_weights(f).w_k * Eigen::Map<const Eigen::Vector3d>(g.blocks[5]);
      if (error_blocks >= 2) e += g.factor->error_weights(f).w_k1 * Eigen::Map<const Eigen::Vector3d>(g.blocks[6]);
      // RawResidual = (predicted - fix + e) / sigma_white per axis.
      const Eigen::Vector3d diff = g.WhiteSigma(f, d).cwiseProduct(g.factor->RawResidual(f, g.blocks.data())) - e;
      rows.emplace_back(d.gnss[g.fixes[f]].time_s, diff);
    }
  }
  std::sort(rows.begin(), rows.end(), [](const auto& l, const auto& r) { return l.first < r.first; });
  time_s->clear();
  time_s->reserve(rows.size());  // exactly (push_back alone rounds the capacity up to a power of two)
  for (int a = 0; a < 3; ++a) {
    series[a].clear();
    series[a].reserve(rows.size());
  }
  for (const auto& [t, diff] : rows) {
    time_s->push_back(t);
    for (int a = 0; a < 3; ++a) series[a].push_back(diff(a));
  }
}

/// The static parameters' covariance as ComputeStaticCovariance gives it where the chain
/// elimination succeeds at once: `covariance` of `blocks` (StaticBlocks) stacked.
StaticCovariance StaticCovarianceOf(const std::vector<std::pair<double*, int>>& blocks, Eigen::MatrixXd covariance) {
  StaticCovariance out;
  out.blocks = blocks;
  for (const auto& b : blocks) {
    out.offset.push_back(out.dim);
    out.dim += b.second;
  }
  out.covariance = std::move(covariance);
  out.ok = true;
  return out;
}

/// The EM update of the DGPS error model about the solved problem (docs/smoother.md §5.3): the
/// expected complete-data log-likelihood, with the posterior covariance of the error states and
/// of each fix's prediction from the chain elimination's backward pass (chain_covariance.h),
/// maximised over sigma_m, tau (FitGaussMarkovChainMoments) and the white sigma per axis,
///   sigma_w^2 = mean over the used fixes of E[(fix - prediction - e(t))^2] - the bridge's part,
///   E[(.)^2] = residual^2 + the posterior variance of the prediction,
/// the white sigma as a fraction of each fix's total (as SetGnssWhitening applies it). The
/// series about the solution alone (DgpsMinusTrajectory) has lost what the trajectory and the
/// calibration took of the slow error; the posterior covariance is that part. `posterior` holds
/// the pairs (e_k, e_k+1) first and every DGPS block's leverage (PosteriorUpdate). Returns false
/// (fit untouched) where no fix is used.
bool GnssEmStep(const Context& c, const PassState& s, const Parameters& x, const ChainPosteriorResult& posterior,
                GaussMarkovFit* fit) {
  const BuiltProblem& built = s.built;
  const size_t n = x.gnss_error.size();
  GaussMarkovChainMoments moments;
  moments.time_s = c.layout.time_s;
  for (int a = 0; a < 3; ++a) {
    moments.second[a].resize(n);
    moments.lag_one[a].resize(n - 1);
  }
  for (size_t k = 0; k + 1 < n; ++k) {
    const Eigen::MatrixXd& P = posterior.block_pair_covariance[k];  // [e_k; e_k+1]
    const Eigen::Vector3d e0 = Vec(x.gnss_error[k]), e1 = Vec(x.gnss_error[k + 1]);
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
        const double sigma = g.WhiteSigma(f, c.d)(a);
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

/// What one estimation round's posterior gives (PosteriorUpdate).
struct RoundUpdate {
  bool ok = false;   ///< the chain elimination gave a posterior
  bool gnss = false; ///< gnss_fit is the DGPS model's EM update
  GaussMarkovFit gnss_fit;
  std::array<GaussMarkovSigmaUpdate, 2> wander{};  ///< gyro, accelerometer: where estimated
};

/// The updates of the estimated noise values from the posterior of the solved problem: one
/// chain elimination with its backward pass (chain_covariance.h: the Rauch-Tung-Striebel
/// recursion in the information form) gives the posterior of the DGPS error states (with `gnss`:
/// GnssEmStep, the EM update of sigma_m, tau, sigma_w) and of the estimated bias wanders (the
/// evidence update of their sigma, smoother_bias_wander.h), and the static parameters'
/// covariance at this solution, kept for FinishDrive. ok = false where the chain elimination
/// gives no posterior (not a chain, rank deficient).
RoundUpdate PosteriorUpdate(const Context& c, PassState* s, Parameters* x, bool gnss) {
  RoundUpdate out;
  const BuiltProblem& built = s->built;
  if (x->q.size() < 3) return out;
  gnss = gnss && !x->gnss_error.empty();
  ChainLayout chain;
  AppendChainNodes(*x, &chain);
  const std::vector<std::pair<double*, int>> statics = StaticBlocks(x, c.options);
  for (const auto& b : statics) chain.statics.push_back(b.first);
  ChainPosteriorRequest request;
  if (gnss) {
    for (size_t k = 0; k + 1 < x->gnss_error.size(); ++k) {
      request.block_pairs.emplace_back(x->gnss_error[k].data(), x->gnss_error[k + 1].data());
    }
    for (const auto& g : built.gnss) request.residual_leverages.push_back(g.id);
  }
  const size_t wander_pairs = RequestWanderPosterior(x, &request);
  ChainCovarianceOptions options;
  options.num_threads = c.options.num_threads;
  ChainPosteriorResult posterior;
  ChainCovarianceResult covariance = ComputeChainMarginalCovariance(*built.problem, chain, options, &request, &posterior);
  if (!covariance.ok) return out;
  s->covariance_at_solution = StaticCovarianceOf(statics, std::move(covariance.covariance));
  out.ok = true;
  out.gnss = gnss && GnssEmStep(c, *s, *x, posterior, &out.gnss_fit);
  out.wander = UpdateWanderSigmas(x, c.layout, posterior, wander_pairs);
  return out;
}

/// Which noise values the estimation rounds estimate.
struct Estimated {
  bool gnss = false;  ///< the DGPS model's tau, sigma_m, sigma_w
  bool gyro = false, accel = false;  ///< the bias wanders' sigmas
  bool any() const { return gnss || gyro || accel; }
};

/// The DGPS model's values as logarithms (SquaremStep's iterates): tau, sigma_m (3), sigma_w (3).
Eigen::VectorXd GnssLogValues(const GnssNoiseModel& m) {
  Eigen::VectorXd z(7);
  z(0) = std::log(m.markov_tau_s);
  z.segment<3>(1) = m.markov_sigma_enu_m.array().log();
  z.segment<3>(4) = m.white_sigma_at_median_enu_m.value_or(m.markov_sigma_enu_m).array().log();
  return z;
}

/// EM converges linearly, and slowly where much of the information is missing: on the 300-s
/// stress drive each round took tau only ~half the way on to its limit (195, 247, 272, 286, 293,
/// 298 s over six rounds, seed 1), and the evidence update of a bias wander's sigma halves its
/// distance per round (tests/estimation/gauss_markov_test.cpp). From three successive values the
/// SQUAREM step (Varadhan & Roland 2008, scheme S3) goes on along the sequence to where its
/// geometric convergence leads:
///   r = theta_1 - theta_0,  v = theta_2 - 2 theta_1 + theta_0,  alpha = -|r| / |v|,
///   theta' = theta_0 - 2 alpha r + alpha^2 v,
/// each group of values apart (the DGPS model's in the logarithms, each wander sigma in sigma,
/// WanderSquaremStep: one step length for values that converge at different rates would carry
/// one past its limit with the other's); alpha = -1 is theta_2 itself. alpha is kept in
/// [-kMaxSquaremStep, -1], so a step never goes back nor far past what the sequence shows (the
/// caller keeps tau in the options' range).
Eigen::VectorXd SquaremStep(const std::vector<Eigen::VectorXd>& z) {
  constexpr double kMaxSquaremStep = 4.0;
  const Eigen::VectorXd r = z[1] - z[0], v = z[2] - 2.0 * z[1] + z[0];
  const double alpha = v.norm() > 0.0 ? std::clamp(-r.norm() / v.norm(), -kMaxSquaremStep, -1.0) : -1.0;
  return z[0] - 2.0 * alpha * r + alpha * alpha * v;
}

/// SquaremStep for a bias wander's sigma, from three successive values `sigma` (not their
/// logarithms): the evidence update's map is nearly affine in sigma, where SQUAREM lands on the
/// limit, and far from a power law, where the step in the logarithms would. Measured on realistic
/// seeds 1-3 (accelerometer, nothing declared; from the turn-on 50 micro-g, rounds 0-1: 50, 31.8,
/// 22.8 on seed 1): the step in sigma lands at 14.0 / 10.8 / 10.5 micro-g for limits of 12.8 /
/// 9.1 / 10.2, the step in the logarithms at 8.9 / 5.3 / 5.2, which the rounds after then climb
/// back from (one round more; docs/smoother.md §3.3); on stress-bias-instability (upward, 50,
/// 67.7, 72.5) the two agree (74.3, 73.9). A step below the floor (the map far from affine
/// there) is taken in the logarithms instead, which stays positive.
double WanderSquaremStep(const std::vector<Eigen::VectorXd>& sigma, double floor) {
  const double linear = SquaremStep(sigma)(0);
  if (linear >= floor) return linear;
  std::vector<Eigen::VectorXd> log_sigma;
  for (const Eigen::VectorXd& s : sigma) log_sigma.push_back(s.array().log());
  return std::max(std::exp(SquaremStep(log_sigma)(0)), floor);
}

/// The largest sigma-optimism factor of the DGPS residual series (residual_whiteness.h).
double WorstGnssOptimism(const std::vector<ResidualWhiteness>& whiteness) {
  double worst = 1.0;
  for (const ResidualWhiteness& w : whiteness) {
    if (w.series.rfind("gnss", 0) == 0) worst = std::max(worst, w.sigma_optimism_factor);
  }
  return worst;
}

/// The white solve's whiteness probe (SolveWhiteModel): the whiteness test needs the residuals,
/// not the optimum. A Gauss-Newton step that lowered the cost by delta changed the whitened
/// residuals by sqrt(2 delta) in all, so by an RMS of sqrt(2 delta / N) per DGPS component at
/// most, and the steps after it change them far less (SolveStop). Probed once that is below
/// 0.1 (delta < 0.005 N: 730 on the 80-min drives, where the second step from the filter's
/// start lowers the cost by ~280), the residuals differ from those at the optimum by a slowly
/// varying part of at most 1 % of their variance, which cannot move the test's factor across
/// its threshold (1.2) unless it was within ~1 % of it.
constexpr double kWhitenessProbeRms = 0.1;

/// The solve under the white DGPS model. With `test` (kAuto, the correlated part unknown) the
/// DGPS residuals are tested for whiteness (residual_whiteness.h, threshold
/// gnss_whiteness_threshold), first while the solve converges: a failed test there abandons the
/// solve (the Gauss-Markov rounds start from that point: realistic seed 1 saves its last linear
/// solve), a passed one lets it converge and is tested again at the optimum. Returns whether the
/// white model stands (always without `test`); where it does, the test at the optimum is kept
/// as the run's whiteness output (the solution does not change).
bool SolveWhiteModel(const SensorTimes& times, bool test, Context* c, PassState* s, Parameters* x, SmootherRun* run,
                     const std::function<void(double)>& report) {
  const SmootherOptions& o = c->options;
  SetGnssWhitening(c);
  SolveStop stop;
  if (test) {
    const double components = 3.0 * static_cast<double>(c->d.gnss.size());
    stop.probe_decrease = 0.5 * kWhitenessProbeRms * kWhitenessProbeRms * components;
    stop.abandon = [&] {
      return WorstGnssOptimism(ResidualWhitenessTests(s->built, c->layout, c->d)) > o.gnss_whiteness_threshold;
    };
  }
  bool abandoned = false;
  SolvePasses(*c, times, s, x, run, report, true, stop, &abandoned);
  if (!test) return true;
  if (abandoned) return false;
  run->result.whiteness = ResidualWhitenessTests(s->built, c->layout, c->d);
  if (WorstGnssOptimism(run->result.whiteness) <= o.gnss_whiteness_threshold) return true;
  run->result.whiteness.clear();
  return false;
}

/// A bias wander's sigma is kept at least this fraction of the sensor's turn-on sigma: below it
/// the wander is negligible for any calibration (1e-3 of a 0.01 deg/h turn-on bias is 1e-5 deg/h,
/// 1e-5 of paper-sim's gyro sigma over the drive), and the factors of a vanishing sigma only make
/// the problem stiff.
constexpr double kMinWanderFraction = 1e-3;

/// The unknown bias wanders (kAuto, a sensor's instability unknown; its bias then constant in
/// the solve just done). With `test`, where the accelerometers' scores show a wander
/// (smoother_bias_wander.h); without, unconditionally: where the DGPS model is estimated in the
/// rounds anyway (its correlated part unknown and the white model failed), the white solution's
/// bias scores also carry the unmodelled DGPS error and scale factors, and no test of them tells
/// the wander apart (stress-bias-instability seed 11: KPSS 0.58 / 0.57 for 0.647 on a 50-micro-g
/// wander; realistic without any wander: scores' variance 3.8-4.6 times the noise's), so its
/// sigma goes into the rounds and the drive puts it where it is (near its floor where there is
/// none). The unknown sensors' wander goes in started at the turn-on sigma. An accelerometer
/// whose wander dataset.yaml declares leaves nothing to test: an unknown gyro wander is then
/// estimated. Returns whether a wander was started.
bool StartUnknownBiasWander(const Context& c, bool test, PassState* s, Parameters* x) {
  const SmootherOptions& o = c.options;
  const ImuConfig& imu = c.d.config.imu;
  const bool gyro_unknown = !imu.gyro_bias_instability_radps, accel_unknown = !imu.accel_bias_instability_mps2;
  if (o.bias_model != SmootherBiasModel::kAuto || !(gyro_unknown || accel_unknown) || o.max_iterations == 0) {
    return false;
  }
  bool start = x->accel_wander || !test;  // declared: no constant accelerometer bias to test
  if (!start) {
    s->wander_test = TestBiasWander(s->built, *x, o.bias_wander_test_level);
    start = s->wander_test.wanders;
  }
  if (!start) return false;
  StartEstimatedBiasWander(x, x->q.size(), gyro_unknown, accel_unknown, imu.gyro_bias_radps, imu.accel_bias_mps2);
  return x->gyro_wander_estimated || x->accel_wander_estimated;
}

/// The least DGPS sigma of the Gauss-Markov model, as a fraction of the median total sigma per
/// axis (for its correlated and its white part alike). Below it a part carries < 1e-6 of the
/// variance: negligible for any calibration, while a sigma at 0 divides the prior and the fix
/// factors by zero. An axis declared without a correlated part keeps this much of one; EM, which
/// on a drive without that part converges to the boundary (on perfect sensors both parts go
/// to 0: session 7 saw NaN sigmas and a failed CHOLMOD solve), stops there.
constexpr double kMinGnssSigmaFraction = 1e-3;

/// The estimated DGPS model's values at least kMinGnssSigmaFraction of the total; a value that
/// is not finite (nothing should make one) at that floor too, so the next solve stays defined.
void FloorGnssModel(GnssNoiseModel* m) {
  const Eigen::Vector3d floor = kMinGnssSigmaFraction * m->median_total_sigma_enu_m;
  for (int a = 0; a < 3; ++a) {
    if (!(m->markov_sigma_enu_m(a) >= floor(a))) m->markov_sigma_enu_m(a) = floor(a);
    if (m->white_sigma_at_median_enu_m && !((*m->white_sigma_at_median_enu_m)(a) >= floor(a))) {
      (*m->white_sigma_at_median_enu_m)(a) = floor(a);
    }
  }
}

/// The DGPS model's values where it goes Gauss-Markov: dataset.yaml's, or where unknown the
/// first guess (half the total variance, gnss_markov_initial_tau_s); the error states at 0.
void StartGnssMarkov(bool declared, Context* c, Parameters* x) {
  const SmootherOptions& o = c->options;
  const GnssConfig& gc = c->d.config.gnss;
  GnssNoiseModel& m = c->gnss_model;
  m.markov = true;
  // Unknown scale factors held at 0 under the white model go into the Gauss-Markov solves: an
  // error they leave in the trajectory would otherwise feed the DGPS error model's fit.
  x->sg_held = x->sa_held = false;
  m.median_total_sigma_enu_m = MedianTotalSigma(c->d);
  if (declared) {
    m.markov_sigma_enu_m = *gc.markov_sigma_enu_m;
    FloorGnssModel(&m);
    m.markov_tau_s = *gc.markov_tau_s;
  } else {
    m.markov_sigma_enu_m = std::sqrt(o.gnss_markov_initial_variance_share) * m.median_total_sigma_enu_m;
    m.markov_tau_s = o.gnss_markov_initial_tau_s;
  }
  x->gnss_error.assign(x->q.size(), {0.0, 0.0, 0.0});
}

/// A bias wander's sigma has settled when a round moves it by less than this fraction of its
/// own 1-sigma (GaussMarkovSigmaUpdate::sigma_sigma, sigma / sqrt(2 gamma)), or by less than the
/// rounds' tolerance: the drive determines it no better. Where the drive sees little of a wander
/// (gamma 0.2-5 for realistic's 0.002 deg/h gyro: sigma known to 30-160 %) its evidence update
/// creeps by ~10 % a round without mattering; a well-seen one (gamma ~400 on
/// stress-bias-instability's accelerometers) is held to the tolerance (3 %).
constexpr double kWanderSettledFraction = 0.5;

/// Whether a round's update moves no estimated value by more than the tolerance (relative; a
/// wander sigma by less than kWanderSettledFraction of its 1-sigma counts, and at its floor).
bool Settled(const Estimated& e, const GnssNoiseModel& used, const GnssNoiseModel& next, const double used_sigma[2],
             const double next_sigma[2], const std::array<GaussMarkovSigmaUpdate, 2>& wander_fit, const double floor[2],
             double tolerance) {
  if (e.gnss) {
    const double d_tau = std::abs(next.markov_tau_s - used.markov_tau_s) / used.markov_tau_s;
    const double d_sigma = ((next.markov_sigma_enu_m - used.markov_sigma_enu_m).cwiseAbs().array() /
                            used.markov_sigma_enu_m.array().max(1e-9))
                               .maxCoeff();
    if (!(d_tau < tolerance && d_sigma < tolerance)) return false;
  }
  const bool wander[2] = {e.gyro, e.accel};
  for (int i = 0; i < 2; ++i) {
    if (!wander[i]) continue;
    const bool at_floor = used_sigma[i] <= floor[i] * (1.0 + tolerance) && next_sigma[i] <= floor[i] * (1.0 + tolerance);
    const double allowed = std::max(tolerance * used_sigma[i], kWanderSettledFraction * wander_fit[i].sigma_sigma);
    if (!(at_floor || std::abs(next_sigma[i] - used_sigma[i]) < allowed)) return false;
  }
  return true;
}

/// The estimation rounds (docs/smoother.md §3.3, §5.3): solve with the current values, update
/// the estimated ones from the solution, until no value moves by more than gnss_model_tolerance
/// or after gnss_model_max_rounds solves. The DGPS model's first update is the maximum
/// likelihood of the DGPS-minus-trajectory series (from generic values; after the white solve
/// its round is one Gauss-Newton step, kFitRoundStop), which lands near the values from any
/// start but short of them (the trajectory and the calibration took part of the slow error);
/// the updates after are EM over the error states, which does not lose that part. A bias
/// wander's sigma is updated by the evidence update over the wander states in the same chain
/// elimination (PosteriorUpdate). Three successive updates make an extrapolated step
/// (SquaremStep). With `test_wander` the first round's solution is tested for a wander
/// (StartUnknownBiasWander). Returns whether the values settled; the last DGPS fit in *fit.
bool EstimationRounds(const SensorTimes& times, bool from_white, bool test_wander, Estimated e, Context* c,
                      PassState* s, Parameters* x, SmootherRun* run, const std::function<void(double)>& report,
                      GaussMarkovFit* fit) {
  const SmootherOptions& o = c->options;
  GnssNoiseModel& m = c->gnss_model;
  const ImuConfig& imu = c->d.config.imu;
  const double floor[2] = {kMinWanderFraction * imu.gyro_bias_radps, kMinWanderFraction * imu.accel_bias_mps2};
  bool settled = !e.any();
  // Successive EM / evidence values of each group (the DGPS model, the gyro and accelerometer
  // wanders), for SquaremStep.
  std::vector<Eigen::VectorXd> gnss_iterates, wander_iterates[2];
  for (int round = 0; round < o.gnss_model_max_rounds; ++round) {
    if (m.markov) SetGnssWhitening(c);
    // The first round of a DGPS estimation is never the last (below): it need not converge.
    const bool fit_only = e.gnss && round == 0 && o.gnss_model_max_rounds > 1;
    const bool wander_solved = e.gyro || e.accel;  // this round's solve has the estimated wanders
    // A round whose update moves the values is solved again: its outlier re-solve would be
    // wasted (the next build leaves the rejected fixes out); it is done after the last round.
    SolvePasses(*c, times, s, x, run, report, !e.any(), fit_only && from_white ? kFitRoundStop : SolveStop{});
    ++run->summary.gnss_model_rounds;
    if (round == 0 && test_wander && StartUnknownBiasWander(*c, /*test=*/true, s, x)) {
      e.gyro = x->gyro_wander_estimated;
      e.accel = x->accel_wander_estimated;
      settled = false;
      if (!e.gnss) continue;  // nothing to update before a solve with the wander
    }
    if (!e.any()) break;
    const RoundUpdate update =
        (e.gnss && round > 0) || wander_solved ? PosteriorUpdate(*c, s, x, e.gnss && round > 0) : RoundUpdate{};
    GnssNoiseModel next = m;
    const double used_sigma[2] = {x->gyro_wander_sigma, x->accel_wander_sigma};
    double next_sigma[2] = {used_sigma[0], used_sigma[1]};
    if (e.gnss) {
      if (update.gnss) {
        *fit = update.gnss_fit;
      } else {
        // The series live only for the fit: held across the rounds they were four vectors of a
        // double per fix (16.8 MB at 10 h) beside the next round's solve, where the drive's peak
        // is (docs/results.md "Memory on long drives (session 12)").
        std::vector<double> t_fix, series[3];
        DgpsMinusTrajectory(s->built, c->d, s->rejected, &t_fix, series);
        *fit = FitGaussMarkovPlusWhite(t_fix, series, o.gnss_markov_min_tau_s, o.gnss_markov_max_tau_s);
      }
      next.markov_sigma_enu_m = fit->markov_sigma;
      next.markov_tau_s = fit->tau_s;
      next.white_sigma_at_median_enu_m = fit->white_sigma;
      FloorGnssModel(&next);
    }
    const bool wander[2] = {e.gyro, e.accel};
    const bool wander_updated = wander_solved && update.ok;
    for (int i = 0; i < 2; ++i) {
      if (!wander[i] || !wander_updated) continue;
      next_sigma[i] = std::max(update.wander[i].sigma, floor[i]);
      s->wander_fit[i] = update.wander[i];
    }
    settled = wander_solved == (e.gyro || e.accel) && Settled(e, m, next, used_sigma, next_sigma, update.wander, floor,
                                                             o.gnss_model_tolerance);
    if (settled && !s->pending_rejections && !fit_only) break;  // m and x hold the values the solution used
    // Each group's sequence: the values this round used and the update from them (a DGPS fit of
    // the series, not EM, starts it again).
    if (e.gnss && !update.gnss) gnss_iterates.clear();
    if (e.gnss && update.gnss) {
      if (gnss_iterates.empty()) gnss_iterates.push_back(GnssLogValues(m));
      gnss_iterates.push_back(GnssLogValues(next));
      if (!settled && gnss_iterates.size() == 3) {
        const Eigen::VectorXd z = SquaremStep(gnss_iterates);
        next.markov_tau_s = std::clamp(std::exp(z(0)), o.gnss_markov_min_tau_s, o.gnss_markov_max_tau_s);
        next.markov_sigma_enu_m = z.segment<3>(1).array().exp();
        next.white_sigma_at_median_enu_m = Eigen::Vector3d(z.segment<3>(4).array().exp());
        FloorGnssModel(&next);
        gnss_iterates = {GnssLogValues(next)};
      }
    }
    for (int i = 0; i < 2; ++i) {
      if (!wander[i] || !wander_updated) continue;
      std::vector<Eigen::VectorXd>& w = wander_iterates[i];
      if (w.empty()) w.push_back(Eigen::VectorXd::Constant(1, used_sigma[i]));
      w.push_back(Eigen::VectorXd::Constant(1, next_sigma[i]));
      if (!settled && w.size() == 3) {
        next_sigma[i] = WanderSquaremStep(w, floor[i]);
        w = {Eigen::VectorXd::Constant(1, next_sigma[i])};
      }
    }
    m.markov_sigma_enu_m = next.markov_sigma_enu_m;
    m.markov_tau_s = next.markov_tau_s;
    m.white_sigma_at_median_enu_m = next.white_sigma_at_median_enu_m;
    x->gyro_wander_sigma = next_sigma[0];
    x->accel_wander_sigma = next_sigma[1];
    if (settled && !fit_only) break;  // solved once more below, without the rejected fixes
  }
  return settled;
}

/// noise_model's DGPS entries: the white model (with why), or the Gauss-Markov values the last
/// solve used (dataset.yaml's, or estimated with their sigma from `fit`).
void NoteGnssModel(const Context& c, bool declared, const GaussMarkovFit& fit, SmootherRun* run) {
  const SmootherOptions& o = c.options;
  const GnssNoiseModel& m = c.gnss_model;
  const double kNaN = std::numeric_limits<double>::quiet_NaN();
  const char* axes[3] = {"e", "n", "u"};
  auto note = [run](const std::string& name, double value, double sigma, const std::string& source) {
    run->result.noise_model.push_back({name, value, sigma, source});
  };
  if (!m.markov) {
    const std::string source = declared                                   ? "dataset.yaml"
                               : o.gnss_model == SmootherGnssModel::kWhite ? "options (white model)"
                                                                            : "white model: the DGPS residuals pass the whiteness test";
    for (int a = 0; a < 3; ++a) note(std::string("gnss_markov_sigma_") + axes[a] + "_m", 0.0, kNaN, source);
    return;
  }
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
}

/// The warning of rounds that did not settle: a symptom. Seen on stress-bias-instability with
/// the bias instability unknown and not modelled (session 6): the DGPS fit chased what the
/// trajectory leaves of the IMU's error (tau 731 s after 4 rounds) and the pitch came out 46
/// sigma off with white-looking residuals.
void WarnOfUnsettledRounds(const Context& c, const Parameters& x, const GaussMarkovFit& fit, SmootherRun* run) {
  char buf[500];
  const bool wander = x.gyro_wander || x.accel_wander;
  std::snprintf(buf, sizeof(buf),
                "smoother: the noise values estimated from the drive had not settled after %d rounds (last DGPS fit: "
                "tau %.1f s%s): %s, and the sigmas of this run may be optimistic; declare %s",
                run->summary.gnss_model_rounds, fit.tau_s, wander ? ", the bias wander estimated too" : "",
                wander ? "the DGPS or the bias-wander model may not fit the drive's errors"
                       : "the DGPS error model may be fitting an error that is not the DGPS's (an undeclared IMU bias "
                         "instability?)",
                wander ? "what is known of them (dataset.yaml, or noise.* in --config)"
                       : "the IMU's bias instability (dataset.yaml or noise.* in --config) or the DGPS process "
                         "(gnss.markov_*)");
  (void)c;
  run->result.warnings.push_back(buf);
}

/// The sigma of each estimated bias wander at which the static covariance is taken
/// (SmootherOptions::wander_sigma_uncertainty; WanderSigmaForCovariance, gauss_markov.h): into
/// s->wander_sigma_for_covariance, the estimate where the option is off.
void ChooseWanderSigmasForCovariance(const Context& c, PassState* s, const Parameters& x) {
  const ImuConfig& imu = c.d.config.imu;
  const double cap[2] = {imu.gyro_bias_radps, imu.accel_bias_mps2};
  const double estimate[2] = {x.gyro_wander_sigma, x.accel_wander_sigma};
  const bool estimated[2] = {x.gyro_wander && x.gyro_wander_estimated, x.accel_wander && x.accel_wander_estimated};
  for (int i = 0; i < 2; ++i) {
    double& chosen = s->wander_sigma_for_covariance[i];
    if (!estimated[i]) {
      chosen = 0.0;
    } else {
      chosen = c.options.wander_sigma_uncertainty ? WanderSigmaForCovariance(s->wander_fit[i], estimate[i], cap[i])
                                                  : estimate[i];
    }
  }
}

/// Rebuilds the problem at the solution with each estimated wander's factors at the sigma chosen
/// for the covariance, where one is above the estimate; returns whether it did. Only the
/// wander's prior weights change, so the estimates stay the solve's (and the unknown scale
/// factors' step, done before on the estimate's covariance); the change of the estimate with
/// the wander's sigma is left out (realistic, 50 seeds: solved again at these sigmas the pitch
/// moves by 0.17 of its sigma RMS).
bool RebuildAtWanderSigmasForCovariance(const Context& c, PassState* s, Parameters* x) {
  const std::optional<std::array<double, 2>> estimate = RaiseWanderSigmasForCovariance(*s, x);
  if (!estimate) return false;
  s->built = BuiltProblem{};  // the old problem refers to the manifolds: release it first
  s->manifolds.clear();
  s->built = BuildProblem(c, s->intervals, s->rejected, x, &s->so3, s->loss.get(), &s->manifolds);
  RestoreWanderSigmas(*estimate, x);
  return true;
}

/// The noise-model stage (docs/smoother.md §3.3, §5.3). The DGPS error: declared (dataset.yaml),
/// its Gauss-Markov part with those values; unknown, kAuto first solves under the white model and
/// keeps it if its DGPS residuals pass the whiteness test (SolveWhiteModel), otherwise the error
/// states go in and their sigmas and tau are estimated in the rounds (EstimationRounds). The
/// residuals about a white solution understate the correlated part (the trajectory follows it);
/// about the Gauss-Markov solution the series still lacks what the trajectory took of the slow
/// error, which EM's posterior covariance restores. The bias instability: declared, modelled
/// (InitialParameters); unknown, kAuto tests the first solution (constant biases) for a wander
/// and estimates its sigma in the same rounds where it finds one.
void SolveWithGnssModel(const SensorTimes& times, Context* c, PassState* s, Parameters* x, SmootherRun* run,
                        const std::function<void(double)>& report) {
  const SmootherOptions& o = c->options;
  const GnssConfig& gc = c->d.config.gnss;
  const bool declared = gc.markov_sigma_enu_m.has_value() && gc.markov_tau_s.has_value();
  const bool declared_markov = declared && gc.markov_sigma_enu_m->maxCoeff() > 0.0;
  // A declared zero correlated part is the white model, whatever the options ask.
  const bool markov = (o.gnss_model == SmootherGnssModel::kGaussMarkov && (!declared || declared_markov)) ||
                      (o.gnss_model == SmootherGnssModel::kAuto && declared_markov);
  bool white_stands = false;
  if (!markov) {
    const bool test = o.gnss_model == SmootherGnssModel::kAuto && !declared && o.max_iterations > 0;
    white_stands = SolveWhiteModel(times, test, c, s, x, run, report);
    const bool wander = StartUnknownBiasWander(*c, /*test=*/white_stands, s, x);
    if (white_stands && !wander) {
      NoteGnssModel(*c, declared, GaussMarkovFit{}, run);
      return;
    }
    run->result.whiteness.clear();  // of the white solution: the rounds change it
  }
  Estimated e;
  bool test_wander = false;  // after the first round: no white solve tested it
  if (!white_stands) {
    StartGnssMarkov(declared, c, x);
    e.gnss = !declared && o.max_iterations > 0;
    if (markov && e.gnss) StartUnknownBiasWander(*c, /*test=*/false, s, x);  // the rounds run anyway
    test_wander = markov && !e.gnss;
  }
  e.gyro = x->gyro_wander_estimated;
  e.accel = x->accel_wander_estimated;
  GaussMarkovFit fit;
  const bool settled = EstimationRounds(times, !markov, test_wander, e, c, s, x, run, report, &fit);
  if (s->pending_rejections) {
    if (c->gnss_model.markov) SetGnssWhitening(c);
    SolvePasses(*c, times, s, x, run, report);
  }
  ChooseWanderSigmasForCovariance(*c, s, *x);
  run->summary.gnss_markov = c->gnss_model.markov;
  NoteGnssModel(*c, declared, fit, run);
  if (!settled && o.max_iterations > 0) WarnOfUnsettledRounds(*c, *x, fit, run);
}

/// noise_model's bias-instability entries: the wander sigma and tau the last build used and
/// where they came from (dataset.yaml; estimated, with its sigma; the default tau), or why the
/// bias is constant (declared 0, unknown and not found by the wander test, or not modelled).
void NoteBiasWander(const Parameters& x, const ImuConfig& imu, const PassState& s, SmootherRun* run) {
  const double kNaN = std::numeric_limits<double>::quiet_NaN();
  const BiasWanderTest& test = s.wander_test;
  char tested[200] = "";
  if (test.tested) {
    std::snprintf(tested, sizeof(tested), "; wander test of the constant-bias solution: KPSS %.3g / %.3g / %.3g, %s %.3g",
                  test.statistic[0], test.statistic[1], test.statistic[2], test.wanders ? "above" : "all below",
                  test.critical_value);
  }
  struct Sensor {
    const char* name;
    const char* name_for_covariance;
    double unit;
    bool wander, estimated;
    double sigma;
    const std::optional<double>& declared;
    const GaussMarkovSigmaUpdate& fit;
    double for_covariance;
  };
  const Sensor sensors[2] = {
      {"gyro_bias_instability_dph", "gyro_bias_instability_for_covariance_dph", kDphToRadps, x.gyro_wander,
       x.gyro_wander_estimated, x.gyro_wander_sigma, imu.gyro_bias_instability_radps, s.wander_fit[0],
       s.wander_sigma_for_covariance[0]},
      {"accel_bias_instability_ug", "accel_bias_instability_for_covariance_ug", kMicroGToMps2, x.accel_wander,
       x.accel_wander_estimated, x.accel_wander_sigma, imu.accel_bias_instability_mps2, s.wander_fit[1],
       s.wander_sigma_for_covariance[1]}};
  for (const Sensor& w : sensors) {
    std::string source;
    double sigma = kNaN;
    if (w.estimated) {
      source = std::string("estimated (evidence update over the wander states") + tested + ")";
      sigma = w.fit.sigma_sigma / w.unit;
    } else if (w.wander) {
      source = "dataset.yaml";
    } else if (w.declared) {
      source = "dataset.yaml (constant bias)";
    } else {
      source = std::string("unknown: not modelled (constant bias") + tested + ")";
    }
    run->result.noise_model.push_back({w.name, w.wander ? w.sigma / w.unit : w.declared.value_or(0.0) / w.unit, sigma, source});
    if (w.estimated) {
      char why[200];
      std::snprintf(why, sizeof(why),
                    w.for_covariance > w.sigma ? "the static covariance's: the estimate's error bar averaged in, sigma "
                                                 "exp(1 / (2 gamma)) with gamma %.3g, at most the turn-on sigma"
                                               : "the static covariance's: the estimate (gamma %.3g)",
                    w.fit.well_determined);
      run->result.noise_model.push_back({w.name_for_covariance, w.for_covariance / w.unit, kNaN, why});
    }
  }
  if (x.gyro_wander || x.accel_wander) {
    run->result.noise_model.push_back(
        {"bias_correlation_s", x.wander_tau_s, kNaN,
         imu.bias_correlation_s.value_or(0.0) > 0.0 ? "dataset.yaml"
                                                    : "default (smoother.bias_wander_default_tau_s: a drive of about "
                                                      "an hour cannot tell a longer tau from a random walk)"});
  }
  if (test.tested) {
    run->result.summary["bias_wander_kpss_max"] = *std::max_element(test.statistic.begin(), test.statistic.end());
    run->result.summary["bias_wander_kpss_critical"] = test.critical_value;
  }
}

/// The IMU and LDV noise-model values the build used, and where they came from, into the
/// run's noise_model: what dataset.yaml (after calibrate --config) declares is modelled; what it
/// leaves unknown is not, and says so.
void NoteImuAndLdvModel(const Parameters& x, const Dataset& d, const PassState& s, SmootherRun* run) {
  const ImuConfig& imu = d.config.imu;
  const double kNaN = std::numeric_limits<double>::quiet_NaN();
  auto note = [run, kNaN](const std::string& name, double value, const std::string& source) {
    run->result.noise_model.push_back({name, value, kNaN, source});
  };
  NoteBiasWander(x, imu, s, run);
  const char* scale_names[2] = {"gyro_scale_factor_ppm", "accel_scale_factor_ppm"};
  const std::optional<double> scale_sigma[2] = {imu.gyro_scale_factor, imu.accel_scale_factor};
  const bool scale_unknown[2] = {x.sg_unknown, x.sa_unknown};
  for (int i = 0; i < 2; ++i) {
    if (scale_unknown[i]) continue;  // FinishUnknownScaleFactors notes it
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
  c.sigma_f_hz = FrequencyNoise_hz(d.config.ldv.velocity_noise_mps, d.config.ldv.wavelength_m,
                                   d.config.ldv.design_tilt_rad);

  ds->x = InitialParameters(guess, ds->times, &c, &s, &run);
  Parameters& x = ds->x;
  ds->report(0.15);
  if (o.gnss_loss == RobustLoss::kHuber) s.loss = std::make_unique<ceres::HuberLoss>(o.gnss_loss_scale);
  if (o.gnss_loss == RobustLoss::kCauchy) s.loss = std::make_unique<ceres::CauchyLoss>(o.gnss_loss_scale);
  s.rejected.assign(d.gnss.size(), false);
  SolveWithGnssModel(ds->times, &c, &s, &x, &run, ds->report);
  NoteImuAndLdvModel(x, d, s, &run);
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
  const bool own_covariance = given == nullptr;  // not the joint smoother's
  // Scale factors dataset.yaml leaves unknown may have been held at 0 in the solve; the
  // covariance includes them, and their Gauss-Newton step follows it (smoother_scale_factors.h).
  const UnknownScaleFactors unknown_scale = given == nullptr ? ReleaseUnknownScaleFactors(&s.built, &x) : UnknownScaleFactors{};
  if (given == nullptr && s.covariance_at_solution && !unknown_scale.any()) {
    given = &*s.covariance_at_solution;  // the last estimation round's, at this solution
  } else if (given == nullptr && s.covariance_at_solution && !unknown_scale.held) {
    // The unknown scale factors were solved for (the Gauss-Markov rounds): the last round's
    // covariance has them in, with the loose prior, at this solution (StaticBlocks), and their
    // gradient is 0, so the same elimination again would give the same matrix. The step below
    // then only writes the values back and fits the drive's sigma.
    computed = std::move(*s.covariance_at_solution);
    s.covariance_at_solution.reset();
  } else if (given == nullptr) {
    const Clock::time_point t0 = Clock::now();
    computed = ComputeStaticCovariance(&s.built, &x, o, &s.manifolds, &run.result.warnings);
    run.summary.time_covariance_s = SecondsSince(t0);
  }

  // The trajectory and the residuals are the solve's: before the scale factors' Gauss-Newton
  // step moves the static parameters (not the nodes).
  run.trajectory.clear();
  run.trajectory.reserve(n);
  for (size_t k = 0; k < n; ++k) run.trajectory.push_back(NavFromEcef(NodeState(x, ds->c.origin, k, layout.time_s[k])));
  run.residuals = ResidualStatistics(s.built, d);
  if (run.result.whiteness.empty()) run.result.whiteness = ResidualWhitenessTests(s.built, layout, d);
  WarnOfCorrelatedResiduals(&run);
  FinishUnknownScaleFactors(unknown_scale, &x, &computed, &run.result.noise_model);
  // The estimates are final; the covariance they carry averages over an estimated wander's sigma.
  if (own_covariance && o.max_iterations > 0 && RebuildAtWanderSigmasForCovariance(ds->c, &s, &x)) {
    const Clock::time_point t0 = Clock::now();
    std::vector<std::string> warnings;  // the same problem's structure: those not given before
    computed = ComputeStaticCovariance(&s.built, &x, o, &s.manifolds, &warnings);
    for (std::string& w : warnings) {
      if (std::find(run.result.warnings.begin(), run.result.warnings.end(), w) == run.result.warnings.end()) {
        run.result.warnings.push_back(std::move(w));
      }
    }
    run.summary.time_covariance_s += SecondsSince(t0);
    given = nullptr;
  }
  const StaticCovariance& sc = given != nullptr ? *given : computed;

  WriteParameters(x, o, sc, &run.result);
  WriteAssumptions(d, o, x, &run.result);
  ApplyBeamTiltCheck(d, o, &run.result);
  run.gyro_bias_b_radps = Vec(x.bg[0]);
  run.accel_bias_b_mps2 = Vec(x.ba[0]);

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

std::optional<std::array<double, 2>> RaiseWanderSigmasForCovariance(const PassState& s, Parameters* x) {
  double* sigma[2] = {&x->gyro_wander_sigma, &x->accel_wander_sigma};
  const std::array<double, 2> estimate = {*sigma[0], *sigma[1]};
  bool moved = false;
  for (int i = 0; i < 2; ++i) {
    if (s.wander_sigma_for_covariance[i] > estimate[i]) {
      *sigma[i] = s.wander_sigma_for_covariance[i];
      moved = true;
    }
  }
  if (!moved) return std::nullopt;
  return estimate;
}

void RestoreWanderSigmas(const std::array<double, 2>& estimate, Parameters* x) {
  x->gyro_wander_sigma = estimate[0];
  x->accel_wander_sigma = estimate[1];
}

}  // namespace smoother
}  // namespace ldvcal
