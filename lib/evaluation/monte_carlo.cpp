#include "ldvcal/evaluation/monte_carlo.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <mutex>
#include <thread>

#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/sim/simulate.h"

namespace ldvcal::evaluation {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double Get(const std::map<std::string, double>& values, const std::string& key) {
  const auto it = values.find(key);
  return it == values.end() ? 0.0 : it->second;
}

// Runs one method on one dataset; the CalibrationResult it returns.
CalibrationResult RunMethod(Method method, const Dataset& data, const MonteCarloOptions& o) {
  switch (method) {
    case Method::kSmoother: {
      SmootherOptions s = o.smoother;
      s.num_threads = 1;  // bit-identical results whatever MonteCarloOptions::threads
      return RunSmoother(data, s).result;
    }
    case Method::kKalman:
    case Method::kKalmanVelocityDifference: {
      KalmanOptions k = o.kalman;
      k.variant = method == Method::kKalman ? KalmanVariant::kPaperA : KalmanVariant::kVelocityDifferenceC;
      return RunKalmanCalibration(data, k).result;
    }
    case Method::kFixedPoint:
      return CalibrateFixedPoint(data, o.fixed_point);
  }
  return {};
}

// The record of one method's result against the truth of its dataset.
MethodRunRecord MakeRecord(Method method, std::uint64_t seed, const Dataset& data, const CalibrationResult& r) {
  MethodRunRecord rec;
  rec.seed = seed;
  rec.method = method;
  rec.summary = r.summary;
  for (const NoiseModelValue& v : r.noise_model) {
    rec.summary[kNoiseModelPrefix + v.name] = v.value;
    if (std::isfinite(v.sigma)) rec.summary[kNoiseModelPrefix + v.name + kNoiseModelSigmaSuffix] = v.sigma;
  }
  const std::map<std::string, double> reference =
      ReferenceValues(method, data.truth_values, data.config.ldv.design_tilt_rad);
  for (const std::string& name : EvaluatedParameterNames()) {
    const CalibrationParameter* p = r.Find(name);
    if (p == nullptr) continue;
    ParameterRecord pr;
    pr.name = name;
    pr.estimate = p->value;
    pr.sigma = p->sigma;
    pr.truth = Get(data.truth_values, name);
    pr.reference = reference.at(name);
    pr.observable = p->observable;
    rec.parameters.push_back(pr);
  }
  // Joint NEES over the observable parameters with a covariance entry.
  std::vector<int> index;
  std::vector<double> error;
  for (const ParameterRecord& pr : rec.parameters) {
    if (!pr.observable) continue;
    const auto it = std::find(r.covariance_names.begin(), r.covariance_names.end(), pr.name);
    if (it == r.covariance_names.end()) continue;
    index.push_back(static_cast<int>(it - r.covariance_names.begin()));
    error.push_back(pr.error());
  }
  rec.joint_nees = kNaN;
  rec.joint_dimension = 0;
  const int d = static_cast<int>(index.size());
  if (d > 0 && r.covariance.rows() == static_cast<int>(r.covariance_names.size())) {
    Eigen::MatrixXd P(d, d);
    Eigen::VectorXd e(d);
    for (int i = 0; i < d; ++i) {
      e(i) = error[i];
      for (int j = 0; j < d; ++j) P(i, j) = r.covariance(index[i], index[j]);
    }
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(P);
    if (P.allFinite() && ldlt.info() == Eigen::Success && ldlt.isPositive() &&
        (ldlt.vectorD().array() > 0.0).all()) {
      rec.joint_nees = e.dot(ldlt.solve(e));
      rec.joint_dimension = d;
    }
  }
  return rec;
}

}  // namespace

const char* MethodName(Method method) {
  switch (method) {
    case Method::kSmoother: return "smoother";
    case Method::kKalman: return "kf";
    case Method::kKalmanVelocityDifference: return "kf-veldiff";
    case Method::kFixedPoint: return "fixed-point";
  }
  return "?";
}

bool ParseMethod(const std::string& name, Method* method) {
  for (Method m : {Method::kSmoother, Method::kKalman, Method::kKalmanVelocityDifference, Method::kFixedPoint}) {
    if (name == MethodName(m)) {
      *method = m;
      return true;
    }
  }
  return false;
}

std::vector<Method> ParseMethodList(const std::string& comma_separated) {
  std::vector<Method> methods;
  std::size_t start = 0;
  while (start <= comma_separated.size()) {
    const std::size_t end = std::min(comma_separated.find(',', start), comma_separated.size());
    const std::string name = comma_separated.substr(start, end - start);
    Method m;
    if (!ParseMethod(name, &m)) {
      throw InputError("unknown method '" + name + "' (smoother, kf, kf-veldiff, fixed-point)");
    }
    if (std::find(methods.begin(), methods.end(), m) != methods.end()) {
      throw InputError("method '" + name + "' given twice");
    }
    methods.push_back(m);
    start = end + 1;
  }
  return methods;
}

const std::vector<std::string>& EvaluatedParameterNames() {
  static const std::vector<std::string> names = {
      "heading_misalignment_deg", "pitch_misalignment_deg", "roll_misalignment_deg", "tilt_error_deg",
      "tilt_error_beam1_deg",     "tilt_error_beam2_deg",   "ldv_time_offset_s",     "ldv_lever_arm_x_m",
      "ldv_lever_arm_y_m",        "ldv_lever_arm_z_m"};
  return names;
}

std::map<std::string, double> ReferenceValues(Method method, const std::map<std::string, double>& truth_values,
                                              double design_tilt_rad) {
  std::map<std::string, double> ref;
  for (const std::string& name : EvaluatedParameterNames()) ref[name] = Get(truth_values, name);
  if (method == Method::kSmoother) return ref;
  // The 14-state model (docs/kalman-filter.md §3.1): heading psi + atan(tan r sin p), tilt from
  // cos(theta_d + dtheta_ref) = cos(theta_d + dtheta) cos p.
  const double psi = ref["heading_misalignment_deg"] * kDegToRad;
  const double p = ref["pitch_misalignment_deg"] * kDegToRad;
  const double r = ref["roll_misalignment_deg"] * kDegToRad;
  const double dtheta = ref["tilt_error_deg"] * kDegToRad;
  ref["heading_misalignment_deg"] = (psi + std::atan(std::tan(r) * std::sin(p))) * kRadToDeg;
  ref["tilt_error_deg"] =
      (std::acos(std::cos(design_tilt_rad + dtheta) * std::cos(p)) - design_tilt_rad) * kRadToDeg;
  return ref;
}

bool MonteCarloOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& w) {
    if (why != nullptr) *why = w;
    return false;
  };
  if (runs < 1) return fail("runs must be >= 1");
  if (threads < 1) return fail("threads must be >= 1");
  if (methods.empty()) return fail("methods must name at least one method");
  for (std::size_t i = 0; i < methods.size(); ++i) {
    if (std::find(methods.begin() + i + 1, methods.end(), methods[i]) != methods.end()) {
      return fail(std::string("method ") + MethodName(methods[i]) + " given twice");
    }
  }
  std::string w;
  if (!smoother.IsValid(&w)) return fail("smoother: " + w);
  if (!kalman.IsValid(&w)) return fail("kalman: " + w);
  if (!fixed_point.IsValid(&w)) return fail("fixed_point: " + w);
  return true;
}

MonteCarloResult RunMonteCarlo(const sim::Scenario& scenario, const MonteCarloOptions& options,
                               ProgressCallback progress) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("montecarlo options: " + why);
  if (!scenario.IsValid(&why)) throw InputError("scenario " + scenario.name + ": " + why);
  const auto t_start = std::chrono::steady_clock::now();
  const std::size_t num_methods = options.methods.size();
  const std::size_t total = static_cast<std::size_t>(options.runs) * num_methods;

  MonteCarloResult result;
  result.scenario = scenario.name;
  result.options = options;
  result.runs.resize(total);

  std::mutex progress_mutex;
  std::size_t done = 0;
  auto report_one = [&]() {
    std::lock_guard<std::mutex> lock(progress_mutex);
    ++done;
    if (progress) progress(static_cast<double>(done) / static_cast<double>(total));
  };
  std::atomic<int> next_run{0};
  std::exception_ptr simulation_failure;
  std::mutex failure_mutex;
  auto worker = [&]() {
    for (int i = next_run++; i < options.runs; i = next_run++) {
      const std::uint64_t seed = options.first_seed + static_cast<std::uint64_t>(i);
      Dataset data;
      try {
        sim::SimulationOptions sim_options;
        sim_options.threads = 1;  // the data do not depend on it (simulate.h); runs are parallel
        data = sim::Simulate(scenario, seed, {}, nullptr, sim_options);
        if (options.modify_dataset) options.modify_dataset(seed, &data);
      } catch (...) {
        std::lock_guard<std::mutex> lock(failure_mutex);
        if (!simulation_failure) simulation_failure = std::current_exception();
        next_run = options.runs;  // stop the others
        return;
      }
      for (std::size_t j = 0; j < num_methods; ++j) {
        const Method method = options.methods[j];
        MethodRunRecord& rec = result.runs[static_cast<std::size_t>(i) * num_methods + j];
        const auto t0 = std::chrono::steady_clock::now();
        try {
          const CalibrationResult r = RunMethod(method, data, options);
          rec = MakeRecord(method, seed, data, r);
        } catch (const std::exception& e) {
          rec = MethodRunRecord();
          rec.seed = seed;
          rec.method = method;
          rec.ok = false;
          rec.failure = e.what();
          rec.joint_nees = kNaN;
        }
        rec.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        report_one();
      }
    }
  };
  const int num_workers = std::min(options.threads, options.runs);
  if (num_workers == 1) {
    worker();
  } else {
    std::vector<std::thread> pool;
    for (int t = 0; t < num_workers; ++t) pool.emplace_back(worker);
    for (std::thread& t : pool) t.join();
  }
  if (simulation_failure) std::rethrow_exception(simulation_failure);
  Summarize(&result);
  result.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  return result;
}

void Summarize(MonteCarloResult* result) {
  result->parameters.clear();
  result->methods.clear();
  for (Method method : result->options.methods) {
    MethodStatistics ms;
    ms.method = method;
    std::map<int, int> dimension_count;
    double time_sum = 0.0;
    for (const MethodRunRecord& rec : result->runs) {
      if (rec.method != method) continue;
      if (!rec.ok) {
        ++ms.runs_failed;
        continue;
      }
      ++ms.runs_ok;
      time_sum += rec.wall_time_s;
      if (rec.joint_dimension > 0) ++dimension_count[rec.joint_dimension];
    }
    ms.mean_wall_time_s = ms.runs_ok > 0 ? time_sum / ms.runs_ok : kNaN;
    int dimension = 0, best = 0;
    for (const auto& [d, count] : dimension_count) {
      if (count > best) {
        best = count;
        dimension = d;
      }
    }
    std::vector<double> joint;
    for (const MethodRunRecord& rec : result->runs) {
      if (rec.method != method || !rec.ok || rec.joint_dimension != dimension || dimension == 0) continue;
      if (ms.joint_parameters.empty()) {
        for (const ParameterRecord& p : rec.parameters) {
          if (p.observable) ms.joint_parameters.push_back(p.name);
        }
      }
      joint.push_back(rec.joint_nees);
    }
    ms.joint = ComputeNeesStatistics(joint, dimension);
    result->methods.push_back(ms);

    for (const std::string& name : EvaluatedParameterNames()) {
      std::vector<double> errors, sigmas, truth_errors;
      ParameterStatistics ps;
      ps.method = method;
      ps.parameter = name;
      bool seen = false;
      for (const MethodRunRecord& rec : result->runs) {
        if (rec.method != method || !rec.ok) continue;
        for (const ParameterRecord& p : rec.parameters) {
          if (p.name != name) continue;
          if (!seen) {
            ps.truth = p.truth;
            ps.reference = p.reference;
            seen = true;
          }
          if (!p.observable || !std::isfinite(p.sigma) || !(p.sigma > 0.0)) {
            ++ps.excluded_runs;
            continue;
          }
          errors.push_back(p.error());
          sigmas.push_back(p.sigma);
          truth_errors.push_back(p.estimate - p.truth);
        }
      }
      if (!seen) continue;
      ps.errors = ComputeErrorStatistics(errors, sigmas);
      double sum = 0.0, sum_sq = 0.0;
      for (double e : truth_errors) {
        sum += e;
        sum_sq += e * e;
      }
      const double n = static_cast<double>(truth_errors.size());
      ps.truth_mean_error = n > 0 ? sum / n : kNaN;
      ps.truth_rms_error = n > 0 ? std::sqrt(sum_sq / n) : kNaN;
      ps.crlb_sigma = kNaN;
      ps.efficiency = kNaN;
      result->parameters.push_back(ps);
    }
  }
}

}  // namespace ldvcal::evaluation
