#include "ldvcal/evaluation/crlb.h"

#include <cmath>
#include <limits>

#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/math/rotation.h"
#include "ldvcal/sim/simulate.h"

namespace ldvcal::evaluation {

sim::Scenario NoiseFreeWithTrueCalibration(const sim::Scenario& scenario) {
  sim::Scenario s = sim::WithPerfectSensors(scenario);
  s.misalignment = scenario.misalignment;
  s.ldv.tilt_error_beam1_rad = scenario.ldv.tilt_error_beam1_rad;
  s.ldv.tilt_error_beam2_rad = scenario.ldv.tilt_error_beam2_rad;
  s.ldv.time_offset_s = scenario.ldv.time_offset_s;
  s.ldv.min_trackable_speed_mps = scenario.ldv.min_trackable_speed_mps;
  return s;
}

double CrlbResult::Sigma(const std::string& name) const {
  for (const CalibrationParameter& p : parameters) {
    if (p.name == name) return p.sigma;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

CrlbResult ComputeCrlb(const sim::Scenario& scenario, const SmootherOptions& options, ProgressCallback progress,
                       const SensorConfig* declared) {
  const sim::Scenario noise_free = NoiseFreeWithTrueCalibration(scenario);
  // Half the work is the simulation, half the evaluation.
  auto sub = [&progress](double offset) -> ProgressCallback {
    if (!progress) return {};
    return [&progress, offset](double f) { progress(offset + 0.5 * f); };
  };
  Dataset data = sim::Simulate(noise_free, 1, sub(0.0));
  // The bound of the model that includes the scenario's error processes, at their true values
  // (as if dataset.yaml declared them): the correlated DGPS error and the proportional LDV
  // noise. (The perfect-sensor data keep the total DGPS sigma in gnss.csv.)
  if (scenario.gnss.markov_sigma_enu_m.maxCoeff() > 0.0) {
    data.config.gnss.markov_sigma_enu_m = scenario.gnss.markov_sigma_enu_m;
    data.config.gnss.markov_tau_s = scenario.gnss.markov_tau_s;
  }
  if (scenario.ldv.velocity_noise_rel > 0.0) data.config.ldv.velocity_noise_rel = scenario.ldv.velocity_noise_rel;
  // The scale factors are parameters, not noise: the bound is that of the model the smoother
  // uses on the method's dataset.yaml (SPEC §3), their prior the declared sigma where it
  // declares one and options.unknown_scale_factor_prior_ppm (the loose prior) where it leaves
  // them unknown, whatever the scenario's truth (docs/results.md "Unknown scale factors").
  // (The scenario's own declarations, not the noise-free one's: that declares its zeros.) The
  // loose prior goes in as declared: the same information, without the Gauss-Newton step an
  // unknown one takes after the solve, which would move the values off the truth by the
  // model's interpolation error (1.3e-5 deg of heading on the test's short drive).
  const SensorConfig scenario_declared = scenario.DeclaredSensors();
  const ImuConfig& declared_imu = declared ? declared->imu : scenario_declared.imu;
  const double loose = options.unknown_scale_factor_prior_ppm * kPpm;
  data.config.imu.gyro_scale_factor = declared_imu.gyro_scale_factor;
  data.config.imu.accel_scale_factor = declared_imu.accel_scale_factor;
  if (!declared_imu.gyro_scale_factor && loose > 0.0) data.config.imu.gyro_scale_factor = loose;
  if (!declared_imu.accel_scale_factor && loose > 0.0) data.config.imu.accel_scale_factor = loose;
  if (scenario.imu.bias_correlation_s > 0.0 &&
      (scenario.imu.gyro_bias_instability_radps > 0.0 || scenario.imu.accel_bias_instability_mps2 > 0.0)) {
    data.config.imu.gyro_bias_instability_radps = scenario.imu.gyro_bias_instability_radps;
    data.config.imu.accel_bias_instability_mps2 = scenario.imu.accel_bias_instability_mps2;
    data.config.imu.bias_correlation_s = scenario.imu.bias_correlation_s;
  }

  SmootherInitialGuess guess;
  guess.trajectory.reserve(data.truth.size());
  for (const TruthSample& t : data.truth) {
    NavState s;
    s.time_s = t.time_s;
    s.position = {t.lat_rad, t.lon_rad, t.height_m};
    s.v_n_mps = t.v_n_mps;
    s.q_n_b = QuaternionFromEuler({t.roll_rad, t.pitch_rad, t.yaw_rad});
    guess.trajectory.push_back(s);
  }
  // Perfect sensors: the true biases are zero, as the guess's.
  guess.calibration.heading_misalignment_rad = noise_free.misalignment.heading_rad;
  guess.calibration.pitch_misalignment_rad = noise_free.misalignment.pitch_rad;
  guess.calibration.roll_misalignment_rad = noise_free.misalignment.roll_rad;
  guess.calibration.tilt_error_beam1_rad = noise_free.ldv.tilt_error_beam1_rad;
  guess.calibration.tilt_error_beam2_rad = noise_free.ldv.tilt_error_beam2_rad;
  guess.calibration.lever_arm_b_m = noise_free.ldv.lever_arm_b_m;
  guess.calibration.time_offset_s = noise_free.ldv.time_offset_s;

  SmootherOptions o = options;
  o.max_iterations = 0;  // evaluate the information at the truth, do not move
  o.gnss_model = SmootherGnssModel::kAuto;  // the true model above, whatever the method assumed
  o.bias_model = SmootherBiasModel::kAuto;
  if (guess.trajectory.empty()) throw InputError("crlb: the simulation produced no truth trajectory");
  const SmootherRun run = RunSmoother(data, o, guess, sub(0.5));

  CrlbResult r;
  r.parameters = run.result.parameters;
  r.covariance_names = run.result.covariance_names;
  r.covariance = run.result.covariance;
  r.residuals = run.residuals;
  r.summary = run.summary;
  return r;
}

void AttachCrlb(const CrlbResult& crlb, MonteCarloResult* result) {
  for (ParameterStatistics& p : result->parameters) {
    p.crlb_sigma = crlb.Sigma(p.parameter);
    p.efficiency = p.crlb_sigma / p.errors.rms_error;
  }
}

}  // namespace ldvcal::evaluation
