#pragma once
/// \file
/// Unit conversions used at the input/output boundary. Internally everything is SI and radians;
/// these constants are the only place where degrees, hours, micro-g and friends appear.

#include <cmath>

namespace ldvcal {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegToRad = kPi / 180.0;
inline constexpr double kRadToDeg = 180.0 / kPi;
inline constexpr double kSecondsPerHour = 3600.0;
inline constexpr double kArcsecToRad = kDegToRad / 3600.0;

/// Standard gravity, used only to convert micro-g (BIPM, 9.80665 m/s^2 exactly).
inline constexpr double kStandardGravity_mps2 = 9.80665;
inline constexpr double kMicroGToMps2 = 1e-6 * kStandardGravity_mps2;

/// deg/h -> rad/s (gyro bias).
inline constexpr double kDphToRadps = kDegToRad / kSecondsPerHour;
/// deg/sqrt(h) -> rad/sqrt(s) (angle random walk): 1 deg/sqrt(h) = (pi/180)/60 rad/sqrt(s).
inline constexpr double kDpshToRadpss = kDegToRad / 60.0;
/// parts per million -> dimensionless (scale factors).
inline constexpr double kPpm = 1e-6;
/// micro-g/sqrt(Hz) -> (m/s^2)/sqrt(Hz) = m/s/sqrt(s) (velocity random walk).
inline constexpr double kUgpsHzToMpsps = kMicroGToMps2;

}  // namespace ldvcal
