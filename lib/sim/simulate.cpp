#include "ldvcal/sim/simulate.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <thread>
#include <vector>

#include "ldvcal/core/error.h"
#include "ldvcal/math/rotation.h"
#include "ldvcal/sim/gnss_simulation.h"
#include "ldvcal/sim/ideal_imu.h"
#include "ldvcal/sim/imu_errors.h"
#include "ldvcal/sim/ldv_simulation.h"
#include "ldvcal/sim/road_trajectory.h"

namespace ldvcal::sim {
namespace {

// One part per million.
constexpr double kPpm = 1e-6;

// Shares of the run's time, for progress: building the trajectory (position grid), the ideal
// IMU (the bulk: 6 trajectory evaluations per sample), then truth, LDV and DGPS.
constexpr double kTrajectoryShare = 0.10;
constexpr double kEvaluationShare = 0.85;
// More threads than this gain nothing on the machines we run on and cost memory bandwidth.
constexpr unsigned kMaxThreads = 4;
// As IdealImuIncrements (ideal_imu.h): a sample whose interval ends within this fraction of a
// period after the trajectory's end is still produced.
constexpr double kEndTolerancePeriods = 1e-9;

ProgressCallback Scaled(const ProgressCallback& progress, double from, double to) {
  if (!progress) return {};
  return [progress, from, to](double fraction) { progress(from + (to - from) * fraction); };
}

// The error processes actually put in (all zero with perfect sensors), under truth.yaml's flat
// names; only those that are non-zero, and a correlation time only with its process.
void AddErrorProcessTruth(const ImuErrors& imu, const LdvScenario& ldv, const Eigen::Vector3d& gnss_markov_enu_m,
                          double gnss_markov_tau_s, std::map<std::string, double>* v) {
  const auto put = [v](const std::string& name, double value) {
    if (value != 0.0) (*v)[name] = value;
  };
  const char* axes[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    put(std::string("gyro_scale_factor_") + axes[i] + "_ppm", imu.gyro_scale_factor[i] / kPpm);
    put(std::string("accel_scale_factor_") + axes[i] + "_ppm", imu.accel_scale_factor[i] / kPpm);
  }
  put("gyro_bias_instability_dph", imu.gyro_bias_instability_radps / kDphToRadps);
  put("accel_bias_instability_ug", imu.accel_bias_instability_mps2 / kMicroGToMps2);
  if (imu.gyro_bias_instability_radps > 0.0 || imu.accel_bias_instability_mps2 > 0.0) {
    put("bias_correlation_s", imu.bias_correlation_s);
  }
  const char* enu[3] = {"e", "n", "u"};
  for (int i = 0; i < 3; ++i) put(std::string("gnss_markov_sigma_") + enu[i] + "_m", gnss_markov_enu_m[i]);
  if (gnss_markov_enu_m.maxCoeff() > 0.0) put("gnss_markov_tau_s", gnss_markov_tau_s);
  put("ldv_velocity_noise_rel", ldv.velocity_noise_rel);
  put("ldv_scale_wander_ppm", ldv.scale_wander_sigma / kPpm);
  if (ldv.scale_wander_sigma > 0.0) put("ldv_scale_wander_tau_s", ldv.scale_wander_tau_s);
}

std::map<std::string, double> TruthValues(const Scenario& s, const ImuErrors& imu) {
  std::map<std::string, double> v;
  v["heading_misalignment_deg"] = s.misalignment.heading_rad * kRadToDeg;
  v["pitch_misalignment_deg"] = s.misalignment.pitch_rad * kRadToDeg;
  v["roll_misalignment_deg"] = s.misalignment.roll_rad * kRadToDeg;
  v["tilt_error_beam1_deg"] = s.ldv.tilt_error_beam1_rad * kRadToDeg;
  v["tilt_error_beam2_deg"] = s.ldv.tilt_error_beam2_rad * kRadToDeg;
  v["tilt_error_deg"] = 0.5 * (s.ldv.tilt_error_beam1_rad + s.ldv.tilt_error_beam2_rad) * kRadToDeg;
  v["ldv_time_offset_s"] = s.ldv.time_offset_s;
  const char* axes[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    const std::string a = axes[i];
    v["gyro_bias_" + a + "_dph"] = imu.gyro_bias_radps[i] / kDphToRadps;
    v["accel_bias_" + a + "_ug"] = imu.accel_bias_mps2[i] / kMicroGToMps2;
    v["ldv_lever_arm_" + a + "_m"] = s.ldv.lever_arm_b_m[i];
    v["gnss_lever_arm_" + a + "_m"] = s.gnss.lever_arm_b_m[i];
  }
  return v;
}

// The number of IMU samples IdealImuIncrements produces (its documented rule).
std::size_t ImuSampleCount(const Trajectory& trajectory, double rate_hz) {
  const double span_periods = (trajectory.end_time_s() - trajectory.start_time_s()) * rate_hz;
  return span_periods > 0.0 ? static_cast<std::size_t>(std::floor(span_periods + kEndTolerancePeriods)) : 0;
}

std::size_t ThreadCount(const SimulationOptions& options, std::size_t samples) {
  unsigned n = options.threads > 0 ? static_cast<unsigned>(options.threads)
                                   : std::min(kMaxThreads, std::thread::hardware_concurrency());
  n = std::max(1u, n);
  return std::max<std::size_t>(1, std::min<std::size_t>(n, samples));
}

TruthSample Truth(const KinematicState& state) {
  TruthSample row;
  row.time_s = state.time_s;
  row.lat_rad = state.position.lat_rad;
  row.lon_rad = state.position.lon_rad;
  row.height_m = state.position.height_m;
  row.v_n_mps = state.v_n_mps;
  const EulerAngles euler = EulerFromDcm(state.C_n_b);
  row.roll_rad = euler.roll_rad;
  row.pitch_rad = euler.pitch_rad;
  row.yaw_rad = euler.yaw_rad;
  return row;
}

}  // namespace

Dataset Simulate(const Scenario& scenario, std::uint64_t seed, const ProgressCallback& progress,
                 SimulationReport* report, const SimulationOptions& options) {
  std::string why;
  if (!scenario.IsValid(&why)) throw InputError("scenario " + scenario.name + ": " + why);

  const RoadTrajectory trajectory(scenario.drive, scenario.misalignment.C_b_m(), {},
                                  Scaled(progress, 0.0, kTrajectoryShare));
  Dataset data;
  data.config = scenario.DeclaredSensors();
  LdvScenario ldv = scenario.ldv;
  if (scenario.perfect_sensors) {
    ldv.velocity_noise_mps = 0.0;
    ldv.velocity_noise_rel = 0.0;
    ldv.scale_wander_sigma = 0.0;
  }

  // The trajectory evaluations, in parallel chunks of IMU epochs: ideal increments, truth and
  // noise-free LDV frequencies. Everything random is added afterwards, in time order.
  const double rate_hz = scenario.imu.rate_hz;
  const std::size_t count = ImuSampleCount(trajectory, rate_hz);
  // The increments are computed in double and rounded to storage precision once, after the
  // errors are added (measurements.h).
  std::vector<ImuSampleDouble> imu(count);
  data.truth.resize(count);
  std::vector<Eigen::Vector2d> ideal_hz(count);
  const auto work = [&](std::size_t begin, std::size_t end, const ProgressCallback& chunk_progress) {
    const double start = trajectory.start_time_s();
    const std::size_t report_every = std::max<std::size_t>(1, (end - begin) / 100);
    for (std::size_t i = begin; i < end; ++i) {
      // Sample k = i + 1 covers (start + (k-1)/rate, start + k/rate] (ideal_imu.h).
      const double t0 = start + static_cast<double>(i) / rate_hz;
      const double t1 = start + static_cast<double>(i + 1) / rate_hz;
      imu[i] = IdealImuIncrement(trajectory, t0, t1);
      const KinematicState state = trajectory.At(t1);
      data.truth[i] = Truth(state);
      ideal_hz[i] = IdealLdvFrequencies_hz(
          ldv.time_offset_s == 0.0 ? state : trajectory.At(t1 - ldv.time_offset_s), ldv);
      if (chunk_progress && (i - begin) % report_every == 0) {
        chunk_progress(static_cast<double>(i - begin) / static_cast<double>(end - begin));
      }
    }
  };
  const std::size_t threads = ThreadCount(options, count);
  std::vector<std::thread> workers;
  std::vector<std::exception_ptr> failures(threads);
  const auto chunk = [&](std::size_t c) { return count * c / threads; };
  for (std::size_t c = 1; c < threads; ++c) {
    workers.emplace_back([&, c] {
      try {
        work(chunk(c), chunk(c + 1), {});
      } catch (...) {
        failures[c] = std::current_exception();
      }
    });
  }
  try {  // the calling thread takes the first chunk and reports progress (callbacks stay on it)
    work(chunk(0), chunk(1), Scaled(progress, kTrajectoryShare, kTrajectoryShare + kEvaluationShare));
  } catch (...) {
    failures[0] = std::current_exception();
  }
  for (std::thread& worker : workers) worker.join();
  for (const std::exception_ptr& failure : failures) {
    if (failure) std::rethrow_exception(failure);
  }

  ImuErrors imu_errors;  // all zero with perfect sensors
  if (!scenario.perfect_sensors) imu_errors = DrawImuErrors(scenario.imu, seed);
  AddImuErrors(imu_errors, 1.0 / rate_hz, seed, &imu);
  data.imu = ToStorage(imu);
  imu = {};

  LdvSimulator ldv_simulator(ldv, seed);
  data.ldv.mode = LdvMode::kFrequencies;
  data.ldv.samples.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    data.ldv.samples.push_back(ldv_simulator.FromIdeal(data.imu[i].time_s, ideal_hz[i]));
  }

  const bool faults = !scenario.perfect_sensors;
  std::size_t ldv_dropped = 0;
  if (faults) ldv_dropped = ApplyLdvDropouts(ldv.dropouts, rate_hz, seed, &data.ldv);

  const Eigen::Vector3d gnss_noise =
      scenario.perfect_sensors ? Eigen::Vector3d::Zero() : scenario.gnss.sigma_enu_m;
  std::vector<std::size_t> outliers;
  data.gnss = SimulateGnss(trajectory, scenario.gnss, gnss_noise, seed, faults, &outliers, !scenario.perfect_sensors);
  const std::size_t gnss_epochs = GnssEpochs(trajectory, scenario.gnss.rate_hz).size();
  const std::size_t outage_epochs = gnss_epochs - data.gnss.size();

  data.truth_values = TruthValues(scenario, imu_errors);
  AddErrorProcessTruth(imu_errors, ldv,
                       scenario.perfect_sensors ? Eigen::Vector3d::Zero() : scenario.gnss.markov_sigma_enu_m,
                       scenario.gnss.markov_tau_s, &data.truth_values);
  // What the faults put in, for whoever judges how an estimator coped with them.
  if (scenario.gnss.outliers.fraction > 0.0) data.truth_values["gnss_outlier_epochs"] = static_cast<double>(outliers.size());
  if (!scenario.gnss.outages.empty()) data.truth_values["gnss_outage_epochs"] = static_cast<double>(outage_epochs);
  if (ldv.dropouts.fraction > 0.0) data.truth_values["ldv_dropped_samples"] = static_cast<double>(ldv_dropped);
  if (report) {
    report->duration_s = trajectory.end_time_s();
    report->distance_m = trajectory.total_distance_m();
    report->static_end_s = scenario.drive.StaticDuration_s();
    report->imu_samples = data.imu.size();
    report->ldv_samples = data.ldv.samples.size();
    report->gnss_samples = data.gnss.size();
    report->gnss_outlier_indices = outliers;
    report->gnss_outage_epochs = outage_epochs;
    report->ldv_dropped_samples = ldv_dropped;
  }
  if (progress) progress(1.0);
  return data;
}

}  // namespace ldvcal::sim
