#pragma once
/// \file
/// The simulated DGPS: antenna positions (IMU position plus the lever arm turned into n) with
/// white noise and a first-order Gauss-Markov error per ENU axis.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/sensors/measurements.h"
#include "ldvcal/sim/scenario.h"
#include "ldvcal/sim/trajectory.h"

namespace ldvcal::sim {

/// The antenna at lever arm l_b (m, in b), displaced by `offset_enu_m` (m): exactly, through
/// the local ENU frame of the IMU position (GeographicLib::LocalCartesian).
geodesy::Geodetic AntennaPosition(const KinematicState& state, const Eigen::Vector3d& lever_arm_b_m,
                                  const Eigen::Vector3d& offset_enu_m = Eigen::Vector3d::Zero());

/// Epochs start + j / rate_hz, j = 1, 2, ... up to the end (times from j, not accumulated, so
/// they coincide with the IMU epochs when the rates divide).
std::vector<double> GnssEpochs(const Trajectory& trajectory, double rate_hz);

/// The displacement of one DGPS epoch by gnss.outliers from four uniforms (u[0] selects the
/// epoch when < fraction; u[1] gives the magnitude, min + u (max - min); u[2], u[3] the
/// direction, uniform on the sphere by Archimedes' hat-box theorem: z = 2u - 1 and an azimuth
/// 2 pi u), m in ENU; zero when the epoch is not an outlier.
Eigen::Vector3d OutlierOffset_enu_m(const GnssOutliers& outliers, const double u[4]);

/// True when `time_s` lies in one of the outages (start_s <= t < start_s + duration_s).
bool InGnssOutage(const std::vector<GnssOutage>& outages, double time_s);

/// DGPS samples at GnssEpochs(gnss.rate_hz): antenna positions with N(0, noise_sigma_enu_m^2)
/// per ENU axis from the stream RandomStream::kGnssNoise (three draws per epoch, E, N, U);
/// with add_markov, plus the Gauss-Markov error of gnss.markov_sigma_enu_m and markov_tau_s
/// (a GaussMarkov per axis from the stream RandomStream::kGnssMarkov, three draws per epoch,
/// E, N, U: stationary start at the first epoch, one exact step per epoch after it, through
/// the outages too). Each sample's sigma_enu_m is gnss.TotalSigma_enu_m(), the declared total,
/// whatever is added.
/// With apply_faults, then gnss.outliers (OutlierOffset_enu_m from four uniforms per epoch of
/// the stream RandomStream::kGnssOutliers) and gnss.outages (the epochs removed). Every epoch
/// draws its noise and its outlier uniforms whether it is output or not, so the faults leave
/// the noise of the other epochs exactly as without them, and an outage does not move the
/// outliers. `outlier_indices` (if not null) receives the indices, in the returned samples, of
/// the outlier epochs that were output.
std::vector<GnssSample> SimulateGnss(const Trajectory& trajectory, const GnssScenario& gnss,
                                     const Eigen::Vector3d& noise_sigma_enu_m, std::uint64_t seed,
                                     bool apply_faults = true,
                                     std::vector<std::size_t>* outlier_indices = nullptr,
                                     bool add_markov = true);

}  // namespace ldvcal::sim
