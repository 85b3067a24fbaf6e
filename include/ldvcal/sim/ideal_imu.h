#pragma once
/// \file
/// The inverse strapdown mechanization: what a perfect IMU carried along a Trajectory outputs.
/// A real IMU outputs integrals of angular rate and specific force over each interval, not
/// samples of them, so the increments here are those integrals, computed by Gauss-Legendre
/// quadrature of the exact rates (docs/mechanization.md, "Ideal IMU").

#include <Eigen/Core>
#include <string>
#include <vector>

#include "ldvcal/core/progress.h"
#include "ldvcal/sensors/measurements.h"
#include "ldvcal/sim/trajectory.h"

namespace ldvcal::sim {

/// Quadrature of the increments over one IMU interval.
struct IdealImuOptions {
  /// The interval is split into this many equal sub-intervals (>= 1).
  int subintervals = 2;
  /// Gauss-Legendre points per sub-interval, 1 to 5; n points integrate polynomials of degree
  /// 2n - 1 exactly, and the error of the composite rule falls as subintervals^-(2n). The
  /// default (2 x 3 points, 6 trajectory evaluations) is exact to rounding at 100 Hz for
  /// motion below about 5 Hz (tests/sim/ideal_imu_test.cpp).
  int gauss_points = 3;

  /// True when the options can be used; otherwise says why in *why (if not null).
  bool IsValid(std::string* why) const;
};

/// What a perfect IMU senses at one instant.
struct ImuRates {
  Eigen::Vector3d omega_ib_b_radps =
      Eigen::Vector3d::Zero();                            ///< angular rate w.r.t. inertial space
  Eigen::Vector3d f_ib_b_mps2 = Eigen::Vector3d::Zero();  ///< specific force
};

/// The exact rates of `state` (Groves 2013 eq. 5.53 rearranged, ENU):
/// \f$ \omega^b_{ib} = \omega^b_{nb} + C^b_n(\omega^n_{ie} + \omega^n_{en}) \f$ and
/// \f$ f^b = C^b_n\,[a^n + (2\omega^n_{ie} + \omega^n_{en})\times v^n - g^n] \f$, with
/// geodesy::EarthRate_n, TransportRate_n and Gravity_n at the state's position.
ImuRates IdealImuRates(const KinematicState& state);

/// The increments a perfect IMU outputs over (t0_s, t1_s]: time_s = t1_s,
/// dtheta_b_rad = integral of omega_ib_b (rad), dvel_b_mps = integral of f_ib_b (m/s).
/// In double: the simulator rounds to storage precision once, when it stores the sample.
/// Throws InputError if !options.IsValid().
ImuSampleDouble IdealImuIncrement(const Trajectory& trajectory, double t0_s, double t1_s,
                            const IdealImuOptions& options = {});

/// The increments of a perfect IMU at rate_hz (Hz) over the whole trajectory, as imu.csv has
/// them (SPEC §3): sample k (k = 1, 2, ...) covers (start + (k-1)/rate, start + k/rate], so the
/// first interval ends one period after the start and is one period long; the last sample is
/// the last one ending at or before end_time_s() (within 1e-9 of a period). Times are computed
/// from k, not accumulated. `progress` is called with the fraction done.
/// Throws InputError if rate_hz is not positive and finite or !options.IsValid().
std::vector<ImuSampleDouble> IdealImuIncrements(const Trajectory& trajectory, double rate_hz,
                                                const ProgressCallback& progress = {},
                                                const IdealImuOptions& options = {});

}  // namespace ldvcal::sim
