#pragma once
/// \file
/// An IMU bias instability that dataset.yaml leaves unknown (internal to lib/estimation; SPEC
/// §3: an absent key means unknown, not zero). With bias_model kAuto the constant-bias solution
/// is tested for a wander; where one is found, the per-node bias wanders about the turn-on bias
/// as a first-order Gauss-Markov process (bias_factor.h) whose sigma the estimation rounds fit to
/// the drive by the evidence update over the wander states (gauss_markov.h,
/// UpdateGaussMarkovSigma), in the same chain elimination as the DGPS error model's EM.
/// docs/smoother.md §3.3.
///
/// The test. At the constant-bias solution the cost's gradient with respect to the bias
/// vanishes in total; split by the node whose factors it comes from, s_k = sum of J_b^T r over
/// the IMU, LDV and DGPS factors of node k, it is a series whose partial sums wander like a
/// Brownian bridge when the bias is constant and grow like a random walk's when the bias drifts
/// over the drive. That is the KPSS statistic's alternative (level_stationarity.h), the score test
/// of a zero random-walk variance, with the short-range correlation the trajectory's adjustment
/// leaves in s_k absorbed by its long-run variance. Only the accelerometer axes are tested: the
/// gyro scores carry the heading's long memory even without a wander (paper-sim, 6 seeds: KPSS
/// 0.3-3.8 on the gyro axes at the test's bandwidth, 0.02-0.29 on the accelerometer axes, whose
/// 1 % critical value is 0.74), so no critical value applies to them; where the accelerometers
/// wander, both sensors' wander is modelled and each sigma estimated (a gyro without one comes
/// out near 0).

#include <array>
#include <vector>

#include "ldvcal/estimation/chain_covariance.h"
#include "ldvcal/estimation/gauss_markov.h"
#include "smoother_problem.h"

namespace ldvcal::smoother {

/// An axis whose scores' long-run variance is below this fraction of the bias information per
/// node is not tested (BiasWanderTest::variance_ratio). With the declared noise in the
/// residuals the ratio is the share of the bias's information the other parameters leave it,
/// ~0.5-0.9 on the 80-min white drives (paper-sim seeds 1, 2) and 1.6-216 where the bias
/// wanders (realistic, stress-bias-instability, seed 1); on noise-free data (the tests' perfect
/// sensors) it is < 1e-3, what is left there being the models' own smooth approximation, which
/// the scale-free KPSS statistic would take for a wander; and an axis the drive barely sees (the
/// vertical accelerometer of a 2-min drive, held by its prior: 9e-5) has nothing to test.
inline constexpr double kMinScoreVariance = 1e-2;

/// The wander test of a constant-bias solution.
struct BiasWanderTest {
  bool tested = false;
  bool wanders = false;
  std::array<double, 3> statistic{};  ///< KPSS eta of the accelerometer x, y, z scores
  /// Their long-run variance over the mean bias information per node (kMinScoreVariance).
  std::array<double, 3> variance_ratio{};
  double critical_value = 0.0;        ///< at the per-axis level (level / 3, Bonferroni)
  int bandwidth = 0;
};

/// The per-node bias scores s_k = d cost / d b at node k (gyro x, y, z, accelerometer x, y, z;
/// the factors' whitened, loss-corrected residuals), at the current values of a build with
/// constant biases (x->bg, x->ba of size 1), and the diagonal of the bias information
/// J_b^T J_b of those factors (the variance s_k would have if no other parameter took part of it).
struct BiasScoreSeries {
  std::vector<std::array<double, 6>> score, information;
};
BiasScoreSeries BiasScores(const BuiltProblem& built, const Parameters& x);

/// The test above at family-wise `level` over the three accelerometer axes.
BiasWanderTest TestBiasWander(const BuiltProblem& built, const Parameters& x, double level);

/// Switches the wander on for the sensors asked (`gyro`, `accel`, each unless it wanders
/// already) with sigma to be estimated from the drive, starting from `gyro_sigma` (rad/s) and
/// `accel_sigma` (m/s^2): per-node biases at the constant bias, the turn-on bias at it (the
/// next build adds the wander's factors; the tau is x->wander_tau_s).
void StartEstimatedBiasWander(Parameters* x, size_t nodes, bool gyro, bool accel, double gyro_sigma,
                              double accel_sigma);

/// The pairs of blocks the evidence update needs of the chain's posterior, appended to
/// *request: per estimated sensor, (b_k, b_k+1) and (b_k, turn-on) at every node. Returns the
/// index of the first appended pair.
size_t RequestWanderPosterior(Parameters* x, ChainPosteriorRequest* request);

/// The evidence update of each estimated sensor's wander sigma from the posterior of the
/// requested pairs (starting at `first_pair`), g_k = b_k - turn-on: its mean, variance and
/// lag-one covariance (with the turn-on bias's own uncertainty). Index 0 gyro, 1 accelerometer;
/// a sensor not estimated gets sigma 0.
std::array<GaussMarkovSigmaUpdate, 2> UpdateWanderSigmas(Parameters* x, const NodeLayout& layout,
                                                         const ChainPosteriorResult& posterior, size_t first_pair);

}  // namespace ldvcal::smoother
