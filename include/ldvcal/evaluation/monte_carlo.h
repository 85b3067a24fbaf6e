#pragma once
/// \file
/// Monte Carlo evaluation of the calibration methods on a simulated scenario: for seeds
/// first_seed .. first_seed + runs - 1, simulate the drive (the drive is the scenario's, the
/// sensor errors the seed's; ldvcal/sim/simulate.h), run every requested method on it and
/// compare each LDV calibration parameter it reports with
///  - the truth (the simulator's value, truth.yaml), and
///  - the reference: the value the method's model can represent. For the smoother that is the
///    truth. The paper's 14-state filter (methods A, C) and the fixed-point method B have no
///    pitch or roll misalignment: the direction of travel they see lies at
///    psi + atan(tan r sin p) from the IMU's forward axis and the horizontal LDV velocity reads
///    cos p of the speed, which their tilt absorbs: cos(theta_d + dtheta_ref) =
///    cos(theta_d + dtheta) cos p (docs/kalman-filter.md §3.1). Their heading and tilt are
///    compared with these values, so that the NEES says whether their sigma describes their
///    spread; the bias against the truth is reported beside it.
/// Statistics per method and parameter: consistency.h; definitions: docs/evaluation.md.

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "ldvcal/core/progress.h"
#include "ldvcal/estimation/fixed_point_calibrator.h"
#include "ldvcal/estimation/kalman_calibrator.h"
#include "ldvcal/estimation/smoother.h"
#include "ldvcal/evaluation/consistency.h"
#include "ldvcal/io/dataset.h"
#include "ldvcal/sim/scenario.h"

namespace ldvcal::evaluation {

/// The calibration methods (the CLI's --method names).
enum class Method {
  kSmoother,    ///< "smoother": RunSmoother
  kKalman,      ///< "kf": the paper's method A, RunKalmanCalibration(kPaperA)
  kKalmanVelocityDifference,  ///< "kf-veldiff": method C, RunKalmanCalibration(kVelocityDifferenceC)
  kFixedPoint,  ///< "fixed-point": method B, CalibrateFixedPoint
};

/// "smoother", "kf", "kf-veldiff", "fixed-point".
const char* MethodName(Method method);
/// The method called `name`; false (and *method untouched) for an unknown name.
bool ParseMethod(const std::string& name, Method* method);
/// Comma-separated method names ("smoother,kf"); throws InputError naming a bad or repeated one.
std::vector<Method> ParseMethodList(const std::string& comma_separated);

/// LDV calibration parameters that are evaluated when a method reports them (SPEC §5 names):
/// heading/pitch/roll misalignment, mean and per-beam tilt error, LDV time offset, LDV lever
/// arm. IMU biases are nuisance parameters here and are not tabulated.
const std::vector<std::string>& EvaluatedParameterNames();

/// The reference values (see the file comment) of `method` for the truth `truth_values`
/// (truth.yaml names) of a drive whose LDV beams have the design tilt `design_tilt_rad`:
/// the truth, with heading_misalignment_deg and tilt_error_deg replaced by the 14-state model's
/// values for kf, kf-veldiff and fixed-point. Missing truth keys are taken as 0.
std::map<std::string, double> ReferenceValues(Method method, const std::map<std::string, double>& truth_values,
                                              double design_tilt_rad);

/// Changes a simulated dataset before the methods see it (e.g. DGPS outliers); called from
/// worker threads, concurrently, with each run's seed.
using DatasetModifier = std::function<void(std::uint64_t seed, Dataset* dataset)>;

struct MonteCarloOptions {
  int runs = 20;                 ///< number of seeds (>= 1)
  std::uint64_t first_seed = 1;  ///< seeds first_seed .. first_seed + runs - 1
  /// Methods run on every seed's data, in this order (no repeats, at least one).
  std::vector<Method> methods = {Method::kSmoother, Method::kKalman};
  /// Runs done in parallel (std::thread, >= 1). Each run's simulation and smoother use one
  /// thread each, whatever this is, so that the results do not depend on `threads` (Ceres'
  /// multi-threaded evaluation sums in a thread-dependent order): estimates are bit-for-bit the
  /// same; the smoother's sigmas agree to ~1e-14 relative, because ceres::Covariance orders the
  /// parameter blocks by memory address (so two runs in one process differ that much anyway).
  int threads = 1;
  /// Options of the methods. smoother.num_threads is overridden to 1 (see `threads`).
  SmootherOptions smoother;
  KalmanOptions kalman;  ///< variant is set per method (kf, kf-veldiff)
  FixedPointOptions fixed_point;
  /// Applied to each simulated dataset before the methods (empty: none).
  DatasetModifier modify_dataset;

  bool IsValid(std::string* why) const;
};

/// One evaluated parameter of one method on one run.
struct ParameterRecord {
  std::string name;        ///< SPEC §5 name, unit in the name
  double estimate = 0.0;
  double sigma = 0.0;      ///< reported 1-sigma (NaN if none)
  double truth = 0.0;      ///< simulator's value
  double reference = 0.0;  ///< the value the method's model can represent
  bool observable = true;  ///< as the method reported it
  double error() const { return estimate - reference; }
};

/// One method on one seed.
/// The keys under which a record's summary carries the noise-model values its run used
/// (CalibrationResult::noise_model): kNoiseModelPrefix + name, and + kNoiseModelSigmaSuffix for
/// the sigma of an estimated one. In the summary, they travel through campaign.json and merge.
inline const std::string kNoiseModelPrefix = "noise_model.";
inline const std::string kNoiseModelSigmaSuffix = ".sigma";

struct MethodRunRecord {
  std::uint64_t seed = 0;
  Method method = Method::kSmoother;
  bool ok = true;          ///< false: the method threw; `failure` says why, no parameters
  std::string failure;
  double wall_time_s = 0.0;  ///< of the method's call (not the simulation)
  std::vector<ParameterRecord> parameters;  ///< EvaluatedParameterNames() the method reported
  /// NEES e^T P^-1 e of the observable evaluated parameters with the method's covariance
  /// (errors against the reference), and its dimension; NaN / 0 without a usable covariance.
  double joint_nees = 0.0;
  int joint_dimension = 0;
  /// The method's CalibrationResult::summary, and its noise_model under kNoiseModelPrefix.
  std::map<std::string, double> summary;
};

/// Statistics of one parameter of one method over the runs.
struct ParameterStatistics {
  Method method = Method::kSmoother;
  std::string parameter;
  double truth = 0.0;      ///< the truth of the first run (the drive's; equal for all seeds)
  double reference = 0.0;  ///< the reference of the first run
  /// Against the reference; runs reported unobservable or without a sigma are left out.
  ErrorStatistics errors;
  int excluded_runs = 0;   ///< runs that reported the parameter unobservable or without sigma
  double truth_mean_error = 0.0;  ///< mean of estimate - truth over the same runs
  double truth_rms_error = 0.0;   ///< RMS of estimate - truth
  /// Cramér-Rao bound of the parameter (crlb.h; NaN unless AttachCrlb was called) and the
  /// efficiency crlb_sigma / errors.rms_error (1 for an efficient unbiased estimator).
  double crlb_sigma = 0.0;
  double efficiency = 0.0;
};

/// Joint NEES of one method over the runs (MethodRunRecord::joint_nees).
struct MethodStatistics {
  Method method = Method::kSmoother;
  int runs_ok = 0;
  int runs_failed = 0;
  double mean_wall_time_s = 0.0;
  /// Over the runs whose joint dimension is the most common one (`joint.dimension`).
  NeesStatistics joint;
  std::vector<std::string> joint_parameters;  ///< names entering the joint NEES (first such run)
};

struct MonteCarloResult {
  std::string scenario;  ///< Scenario::name
  MonteCarloOptions options;
  /// Seed-major: runs[i * methods + j] is method j on seed first_seed + i.
  std::vector<MethodRunRecord> runs;
  /// Method-major in options.methods order, parameters in EvaluatedParameterNames() order.
  std::vector<ParameterStatistics> parameters;
  std::vector<MethodStatistics> methods;
  double wall_time_s = 0.0;  ///< of the whole Monte Carlo
};

/// Runs the Monte Carlo. `progress` gets the fraction of (seed, method) pairs done; it is called
/// from the worker threads, one call at a time. Throws InputError for invalid options or an
/// invalid scenario; a method that throws on one seed is recorded as failed (ok = false).
MonteCarloResult RunMonteCarlo(const sim::Scenario& scenario, const MonteCarloOptions& options,
                               ProgressCallback progress = {});

/// Statistics of the records in `result.runs` (RunMonteCarlo calls it; public for tests and for
/// records from elsewhere): fills result->parameters and result->methods.
void Summarize(MonteCarloResult* result);

}  // namespace ldvcal::evaluation
