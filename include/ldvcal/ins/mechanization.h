#pragma once
/// \file
/// Strapdown inertial navigation in the local-level ENU frame from angle and velocity
/// increments (SPEC imu.csv), with Earth rate, transport rate, normal gravity, two-sample
/// coning and sculling compensation and the rotation of the navigation frame over the interval
/// (Savage 1998, "Strapdown inertial navigation integration algorithm design", parts 1-2;
/// Groves 2013 §5.5). Frames: see ldvcal/math/rotation.h and ldvcal/ins/nav_state.h.
/// The algorithm, its error terms and the accuracy measured in the tests: docs/mechanization.md.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

#include "ldvcal/ins/nav_state.h"
#include "ldvcal/sensors/measurements.h"

namespace ldvcal {

/// How the vertical channel (height, vertical velocity) is integrated.
enum class VerticalChannel {
  /// Pure inertial. Unstable: a height error e grows like cosh(t sqrt(2 g / R)), time constant
  /// about 9.5 min, because the computed gravity falls off with the computed height
  /// (Groves 2013 §5.7.1).
  kFree,
  /// Height and vertical velocity come from outside: Update(sample, height, vertical velocity)
  /// sets them after each step; Update(sample) holds the height at its current value with zero
  /// vertical velocity.
  kExternalHeight,
};

struct MechanizationOptions {
  /// Two-sample coning and sculling corrections (Savage 1998 part 1, two-sample coning
  /// algorithm; part 2, two-sample sculling algorithm), from the previous interval's increments.
  /// Off: the rotation vector of the body is the angle increment itself and the velocity
  /// increment gets only the rotation compensation.
  bool coning_sculling = true;
  VerticalChannel vertical = VerticalChannel::kFree;
  /// Normal gravity (geodesy::Gravity_n, GeographicLib, about 0.3 us a call) is evaluated
  /// with its first and second latitude/height derivatives at one point and expanded to second
  /// order about it; the expansion is refreshed once the position has moved this far (m) in
  /// north-south distance or in height from that point. The neglected third-order terms stay
  /// below 2e-13 m/s^2 at the default (docs/mechanization.md), six orders of magnitude under a
  /// 0.1 micro-g accelerometer. 0 calls Gravity_n at every step.
  double gravity_refresh_distance_m = 100.0;

  /// True when the options can be used; otherwise says why in *why (if not null).
  bool IsValid(std::string* why) const;
};

/// Factor for the previous interval's increments in the two-sample coning and sculling terms
/// when the intervals differ: 2 T2^2 / (T1 (T1 + T2)) with T1 = previous_dt_s, T2 = dt_s (s),
/// which keeps the equal-interval formulas exact for rates linear in time; 1 when T1 = T2.
double TwoSamplePreviousScale(double previous_dt_s, double dt_s);

/// Attitude update over one IMU interval (Savage 1998 part 1; Groves 2013 §5.5.1):
/// \f[ C^n_b(k) = \exp(-[\zeta\times])\, C^n_b(k-1)\, \exp([\phi\times]),\quad
///     \phi = \Delta\theta_k + \tfrac{1}{12}\,\Delta\theta_{k-1}\times\Delta\theta_k,\quad
///     \zeta = \omega^n_{in}\,\Delta t \f]
/// where phi is the rotation vector of the body frame over the interval relative to inertial
/// space (two-sample coning correction, exact for an angular rate linear in time over the two
/// intervals) and zeta the rotation of the navigation frame relative to inertial space.
/// Gyro-only dead reckoning uses this with omega_in_n = omega_ie_n + omega_en_n.
/// \param q_n_b                 attitude at the start of the interval (takes b-vectors to n)
/// \param dtheta_b_rad          angle increment of this interval, integral of omega_ib_b (rad)
/// \param previous_dtheta_b_rad angle increment of the previous interval (rad), times
///                              TwoSamplePreviousScale() if its length differs; zero at the
///                              first sample
/// \param omega_in_n_radps      rotation rate of n relative to inertial space, resolved in n,
///                              at the middle of the interval (rad/s)
/// \param dt_s                  interval length (s)
/// \param coning                apply the two-sample coning correction
/// \return the attitude at the end of the interval, normalised
Eigen::Quaterniond UpdateAttitude(const Eigen::Quaterniond& q_n_b,
                                  const Eigen::Vector3d& dtheta_b_rad,
                                  const Eigen::Vector3d& previous_dtheta_b_rad,
                                  const Eigen::Vector3d& omega_in_n_radps, double dt_s,
                                  bool coning);

/// Velocity change caused by the specific force over one interval, resolved in the body frame
/// at the start of the interval, b(k-1) (Savage 1998 part 2):
/// \f[ \Delta v^{b(k-1)} = \Delta v + \tfrac12\,\Delta\theta\times\Delta v
///     + \tfrac16\,\Delta\theta\times(\Delta\theta\times\Delta v)
///     + \tfrac1{12}(\Delta\theta_{k-1}\times\Delta v + \Delta v_{k-1}\times\Delta\theta) \f]
/// (rotation compensation, its second-order term, and the two-sample sculling correction,
/// the last one only when `sculling`). Units: rad and m/s; the previous increments are those
/// of the previous interval, scaled as for UpdateAttitude (zero at the first sample).
Eigen::Vector3d SpecificForceVelocityIncrement(const Eigen::Vector3d& dtheta_b_rad,
                                               const Eigen::Vector3d& dvel_b_mps,
                                               const Eigen::Vector3d& previous_dtheta_b_rad,
                                               const Eigen::Vector3d& previous_dvel_b_mps,
                                               bool sculling);

/// Integrates the strapdown equations one IMU interval at a time (Groves 2013 §5.4-5.5 in
/// ENU; Savage 1998 parts 1-2): attitude by UpdateAttitude; velocity with the specific-force
/// increment carried through the rotating navigation frame to second order, gravity at
/// mid-interval and the Coriolis term by the trapezoidal rule; position by the trapezoidal
/// rule on velocity, latitude and longitude summed with Kahan compensation. Mid-interval
/// position and velocity come from a predictor step with this interval's own increments.
/// Accuracy at 100 Hz (tests): 2e-5 m and 1e-5 arcsec per hour at rest or at constant velocity;
/// 0.6 mm per hour in a sustained 0.2 rad/s turn (the two-sample algorithm's own floor).
class StrapdownMechanization {
 public:
  /// \param initial state at initial.time_s; the first Update integrates from there
  explicit StrapdownMechanization(const NavState& initial,
                                  const MechanizationOptions& options = {});

  /// Advances the state from state().time_s to sample.time_s with the increments of that
  /// interval. The caller subtracts any bias estimate from the increments beforehand.
  /// Precondition: sample.time_s > state().time_s.
  void Update(const ImuSampleDouble& sample);
  /// As Update(ImuSampleDouble) with the stored sample widened to double.
  void Update(const ImuSample& sample) { Update(ToDouble(sample)); }
  /// As Update, with the vertical channel held to an external height whatever options.vertical
  /// says: the height at sample.time_s (m, ellipsoidal) and the vertical velocity there (m/s,
  /// Up) replace the inertial ones, and their mean over the interval is used mid-interval.
  void Update(const ImuSampleDouble& sample, double external_height_m,
              double external_vertical_velocity_mps);
  void Update(const ImuSample& sample, double external_height_m,
              double external_vertical_velocity_mps) {
    Update(ToDouble(sample), external_height_m, external_vertical_velocity_mps);
  }

  const NavState& state() const { return state_; }
  /// Replaces the state (closed-loop error feedback). The previous increments, used by the
  /// two-sample corrections, are kept: they describe the sensor's motion, not the estimate.
  void set_state(const NavState& state) {
    state_ = state;
    lat_carry_rad_ = lon_carry_rad_ = 0.0;
  }
  const MechanizationOptions& options() const { return options_; }

 private:
  struct ExternalVertical {
    double height_m;
    double vertical_velocity_mps;
  };
  /// Normal gravity from its second-order Taylor expansion about the last evaluation point
  /// (MechanizationOptions::gravity_refresh_distance_m).
  class GravityCache {
   public:
    explicit GravityCache(double refresh_distance_m) : refresh_distance_m_(refresh_distance_m) {}
    Eigen::Vector3d Gravity_n(double lat_rad, double height_m);

   private:
    void Expand(double lat_rad, double height_m);
    double refresh_distance_m_;
    bool valid_ = false;
    double lat0_rad_ = 0.0;
    double height0_m_ = 0.0;
    double refresh_lat_rad_ = 0.0;  ///< refresh_distance_m_ as latitude at the point
    Eigen::Vector3d g0_ = Eigen::Vector3d::Zero();         ///< m/s^2
    Eigen::Vector3d d_lat_ = Eigen::Vector3d::Zero();      ///< dg/dlat, m/s^2/rad
    Eigen::Vector3d d_h_ = Eigen::Vector3d::Zero();        ///< dg/dh, 1/s^2
    Eigen::Vector3d d_lat_lat_ = Eigen::Vector3d::Zero();  ///< m/s^2/rad^2
    Eigen::Vector3d d_h_h_ = Eigen::Vector3d::Zero();      ///< 1/(m s^2)
    Eigen::Vector3d d_lat_h_ = Eigen::Vector3d::Zero();    ///< 1/(rad s^2)
  };

  void Step(const ImuSampleDouble& sample, const ExternalVertical* external);

  MechanizationOptions options_;
  NavState state_;
  ImuSampleDouble previous_;  ///< the last interval's increments (two-sample corrections)
  double previous_dt_s_ = 0.0;
  bool has_previous_ = false;
  // Compensated (Kahan) summation of latitude and longitude: what the last addition rounded
  // away, added back at the next one (docs/mechanization.md, "Rounding").
  double lat_carry_rad_ = 0.0;
  double lon_carry_rad_ = 0.0;
  GravityCache gravity_;
};

}  // namespace ldvcal
