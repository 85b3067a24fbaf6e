#include "ldvcal/sim/gnss_simulation.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "ldvcal/core/units.h"

#include "ldvcal/sim/random.h"

namespace ldvcal::sim {
namespace {
// An epoch ending within this fraction of a period after the end is still produced (it absorbs
// the rounding of (end - start) * rate), as for the IMU (ideal_imu.h).
constexpr double kEndTolerancePeriods = 1e-9;
}  // namespace

geodesy::Geodetic AntennaPosition(const KinematicState& state, const Eigen::Vector3d& lever_arm_b_m,
                                  const Eigen::Vector3d& offset_enu_m) {
  const geodesy::LocalEnu local(state.position);
  return local.Reverse(state.C_n_b * lever_arm_b_m + offset_enu_m);
}

std::vector<double> GnssEpochs(const Trajectory& trajectory, double rate_hz) {
  const double start = trajectory.start_time_s();
  const double span = (trajectory.end_time_s() - start) * rate_hz;
  const long count = span > 0.0 ? static_cast<long>(std::floor(span + kEndTolerancePeriods)) : 0;
  std::vector<double> epochs;
  epochs.reserve(static_cast<std::size_t>(count));
  for (long j = 1; j <= count; ++j) epochs.push_back(start + static_cast<double>(j) / rate_hz);
  return epochs;
}

Eigen::Vector3d OutlierOffset_enu_m(const GnssOutliers& outliers, const double u[4]) {
  if (!(u[0] < outliers.fraction)) return Eigen::Vector3d::Zero();
  const double magnitude = outliers.min_m + u[1] * (outliers.max_m - outliers.min_m);
  const double z = 2.0 * u[2] - 1.0;
  const double azimuth = 2.0 * kPi * u[3];
  const double horizontal = std::sqrt(std::max(0.0, 1.0 - z * z));
  return magnitude * Eigen::Vector3d(horizontal * std::cos(azimuth), horizontal * std::sin(azimuth), z);
}

bool InGnssOutage(const std::vector<GnssOutage>& outages, double time_s) {
  for (const GnssOutage& o : outages) {
    if (time_s >= o.start_s && time_s < o.start_s + o.duration_s) return true;
  }
  return false;
}

std::vector<GnssSample> SimulateGnss(const Trajectory& trajectory, const GnssScenario& gnss,
                                     const Eigen::Vector3d& noise_sigma_enu_m, std::uint64_t seed,
                                     bool apply_faults, std::vector<std::size_t>* outlier_indices,
                                     bool add_markov) {
  RandomSource noise(seed, RandomStream::kGnssNoise);
  RandomSource faults(seed, RandomStream::kGnssOutliers);
  RandomSource markov_noise(seed, RandomStream::kGnssMarkov);
  std::array<GaussMarkov, 3> markov{{{gnss.markov_sigma_enu_m[0], gnss.markov_tau_s},
                                     {gnss.markov_sigma_enu_m[1], gnss.markov_tau_s},
                                     {gnss.markov_sigma_enu_m[2], gnss.markov_tau_s}}};
  const bool markov_on = add_markov && gnss.markov_sigma_enu_m.maxCoeff() > 0.0;
  const Eigen::Vector3d declared_sigma_enu_m = gnss.TotalSigma_enu_m();
  if (outlier_indices) outlier_indices->clear();
  std::vector<GnssSample> samples;
  double previous_t = 0.0;
  bool first = true;
  for (const double t : GnssEpochs(trajectory, gnss.rate_hz)) {
    Eigen::Vector3d offset;
    for (int i = 0; i < 3; ++i) offset[i] = noise_sigma_enu_m[i] * noise.Normal();
    if (markov_on) {  // exact steps at the fix epochs (random.h), E, N, U
      for (int i = 0; i < 3; ++i) {
        offset[i] += first ? markov[i].Start(markov_noise) : markov[i].Step(t - previous_t, markov_noise);
      }
    }
    first = false;
    previous_t = t;
    double u[4];
    for (double& ui : u) ui = faults.Uniform();
    if (apply_faults && InGnssOutage(gnss.outages, t)) continue;
    const bool is_outlier = apply_faults && u[0] < gnss.outliers.fraction;
    const Eigen::Vector3d outlier = is_outlier ? OutlierOffset_enu_m(gnss.outliers, u) : Eigen::Vector3d::Zero();
    if (outlier_indices && is_outlier) outlier_indices->push_back(samples.size());
    const geodesy::Geodetic p = AntennaPosition(trajectory.At(t), gnss.lever_arm_b_m, offset + outlier);
    GnssSample sample;
    sample.time_s = t;
    sample.lat_rad = p.lat_rad;
    sample.lon_rad = p.lon_rad;
    sample.height_m = p.height_m;
    sample.sigma_enu_m = declared_sigma_enu_m;
    samples.push_back(sample);
  }
  return samples;
}

}  // namespace ldvcal::sim
