#pragma once
/// \file
/// Cramér-Rao lower bound (CRLB) of the LDV calibration parameters for a scenario, for the
/// batch smoother's own measurement model (ldvcal/estimation/smoother.h, docs/smoother.md):
/// white Gaussian IMU angle/velocity random walk (preintegrated), white LDV frequency noise from
/// the declared speed noise, the no-side-slip pseudo-measurement with
/// SmootherOptions::side_slip_sigma_mps, white DGPS noise with the declared sigmas, the
/// zero-velocity / zero-rotation factors of the static period, and the turn-on bias prior —
/// all with the weights dataset.yaml declares (Scenario::DeclaredSensors).
///
/// For that model the Fisher information of all unknowns (node states, biases, calibration)
/// is J^T W J at the true values, J the Jacobian of the whitened residuals (Kay 1993,
/// "Fundamentals of Statistical Signal Processing: Estimation Theory", §3.9, eq. 3.31 for a
/// Gaussian model with a mean that depends on the parameters). The bound of the calibration
/// parameters is the corresponding block of its inverse (the nuisance states marginalised), and
/// because the bias prior enters as a measurement it is the Bayesian bound of Van Trees for the
/// biases (Van Trees 1968, §2.4.3). It is computed by running the smoother with
/// max_iterations = 0 started at the truth on the scenario simulated with perfect sensors and
/// the true calibration: the residuals are then zero (up to the model's interpolation error,
/// docs/smoother.md), the point is the solution, and ceres::Covariance returns the inverse
/// information at it.
///
/// Where the scenario has a time-correlated DGPS error, bias instability or a proportional LDV
/// noise, the bound is that of the model that includes them at their true values (the
/// coloured-noise bound): the Gauss-Markov DGPS error states and their exact prior
/// (docs/smoother.md §5.3), the white part of the DGPS error as the total less the correlated
/// part, the Gauss-Markov bias wander about the turn-on bias and the heteroscedastic LDV beams,
/// whatever noise model the method under test assumed. The IMU scale factors are parameters
/// with a prior, and enter as the smoother models them on the method's dataset.yaml (SPEC §3):
/// with the declared 1-sigma as prior where it declares one, with
/// SmootherOptions::unknown_scale_factor_prior_ppm (the loose prior, the default) where it
/// leaves them unknown — also on a scenario without them, which the smoother cannot know —
/// and not at all where it declares 0 or estimate_scale_factors is off.
///
/// What it is not: a bound for errors the model lacks (the LDV's roll misalignment, which the
/// smoother does not estimate; side slip beyond its sigma; the LDV scale wander, which the
/// smoother does not model). An
/// estimator using a different model (the paper's filter) is compared with it only as a
/// reference: where that model misses an effect its errors can exceed the bound by a bias.

#include <Eigen/Core>
#include <string>
#include <vector>

#include "ldvcal/core/progress.h"
#include "ldvcal/estimation/calibration_result.h"
#include "ldvcal/estimation/smoother.h"
#include "ldvcal/evaluation/monte_carlo.h"
#include "ldvcal/sensors/sensor_config.h"
#include "ldvcal/sim/scenario.h"

namespace ldvcal::evaluation {

/// The scenario the bound is computed on: WithPerfectSensors(scenario) with the true
/// misalignment, beam tilt errors, LDV latency and low-speed dropout put back, so that the data
/// are noise-free but the LDV epochs and the calibration are those of the noisy scenario.
sim::Scenario NoiseFreeWithTrueCalibration(const sim::Scenario& scenario);

struct CrlbResult {
  /// The smoother's parameters (SPEC §5 names): value = the truth it was evaluated at,
  /// sigma = the bound (sqrt of the diagonal of the inverse information).
  std::vector<CalibrationParameter> parameters;
  std::vector<std::string> covariance_names;  ///< order of `covariance`
  Eigen::MatrixXd covariance;                 ///< inverse information, units of the names
  /// Residuals at the truth (normalised RMS well below 1: the model reproduces noise-free data).
  std::vector<SensorResidualStatistics> residuals;
  SmootherSummary summary;

  /// The bound of `name`, NaN if the smoother did not estimate it.
  double Sigma(const std::string& name) const;
};

/// The CRLB of `scenario` (see the file comment). `options` are the smoother's (its noise model
/// and parameter set define the bound); max_iterations is overridden to 0. `declared`: the
/// dataset.yaml the method reads where it is not the scenario's own (montecarlo --config's
/// sensor overrides); only its IMU scale-factor keys are used. Throws InputError for an
/// invalid scenario or options.
CrlbResult ComputeCrlb(const sim::Scenario& scenario, const SmootherOptions& options = {},
                       ProgressCallback progress = {}, const SensorConfig* declared = nullptr);

/// Sets crlb_sigma and efficiency = crlb_sigma / rms_error of every parameter statistic whose
/// name the bound has.
void AttachCrlb(const CrlbResult& crlb, MonteCarloResult* result);

}  // namespace ldvcal::evaluation
