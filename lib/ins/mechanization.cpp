#include "ldvcal/ins/mechanization.h"

#include <cassert>
#include <cmath>

#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/geodesy/earth.h"
#include "ldvcal/math/rotation.h"

namespace ldvcal {
namespace {

// Finite-difference steps for the gravity expansion (docs/mechanization.md, "Gravity"): 30 m
// keeps both the rounding error of the second differences (about 4 ulp / step^2) and the
// truncation error of the central differences (step^2 g''' / 6) below 1e-13 m/s^2 over a
// 100 m expansion radius.
constexpr double kGravityHeightStep_m = 30.0;
constexpr double kGravityLatStep_rad = 30.0 / geodesy::kSemiMajorAxis_m;
// Beyond this radius the quadratic expansion's third-order terms (about 24 g / R^3 * d^3 / 6)
// exceed 1e-10 m/s^2; options asking for more are rejected.
constexpr double kMaxGravityRefreshDistance_m = 1000.0;

// sum + increment with compensated summation (Kahan 1965): *carry holds what the previous
// addition rounded away. At 100 Hz a latitude or longitude step is ~1e-8 of the angle, so
// each addition rounds away up to 1e-16 rad (0.7 nm), and at constant velocity the same way
// every step: 0.1-0.5 mm per hour, which this removes.
double CompensatedAdd(double sum, double increment, double* carry) {
  const double y = increment + *carry;
  const double t = sum + y;
  *carry = y - (t - sum);
  return t;
}

}  // namespace

double TwoSamplePreviousScale(double previous_dt_s, double dt_s) {
  // For rates linear in time over [-T1, T2] the coning and sculling integrals of the second
  // interval are T2^2 / (6 T1 (T1 + T2)) times the cross products of the two increments
  // (1/12 for T1 = T2, Savage 1998): the equal-interval formulas with the previous increments
  // scaled by this give exactly that (docs/mechanization.md §2).
  return 2.0 * dt_s * dt_s / (previous_dt_s * (previous_dt_s + dt_s));
}

bool MechanizationOptions::IsValid(std::string* why) const {
  if (!(gravity_refresh_distance_m >= 0.0 &&
        gravity_refresh_distance_m <= kMaxGravityRefreshDistance_m)) {
    if (why) {
      *why = "gravity_refresh_distance_m must be in [0, " +
             std::to_string(kMaxGravityRefreshDistance_m) + "] m";
    }
    return false;
  }
  return true;
}

Eigen::Quaterniond UpdateAttitude(const Eigen::Quaterniond& q_n_b,
                                  const Eigen::Vector3d& dtheta_b_rad,
                                  const Eigen::Vector3d& previous_dtheta_b_rad,
                                  const Eigen::Vector3d& omega_in_n_radps, double dt_s,
                                  bool coning) {
  // Body rotation vector over the interval relative to inertial space (Savage 1998 part 1):
  // phi = alpha + beta with the two-sample coning term beta = (1/12) alpha_{k-1} x alpha_k.
  Eigen::Vector3d phi_b = dtheta_b_rad;
  if (coning) phi_b += previous_dtheta_b_rad.cross(dtheta_b_rad) / 12.0;
  // Navigation-frame rotation over the interval (Savage 1998 part 1, zeta): the n frame of
  // the end of the interval sees vectors of the start rotated by -zeta.
  const Eigen::Vector3d zeta_n = omega_in_n_radps * dt_s;
  return (ExpQuaternion(-zeta_n) * q_n_b * ExpQuaternion(phi_b)).normalized();
}

Eigen::Vector3d SpecificForceVelocityIncrement(const Eigen::Vector3d& dtheta_b_rad,
                                               const Eigen::Vector3d& dvel_b_mps,
                                               const Eigen::Vector3d& previous_dtheta_b_rad,
                                               const Eigen::Vector3d& previous_dvel_b_mps,
                                               bool sculling) {
  // int_0^T C_{b(k-1)}^{b(t)} f dt to second order in the rotation: Savage's rotation
  // compensation (1/2) alpha x dv (part 2) and its second-order companion
  // (1/6) alpha x (alpha x dv), exact to that order for body rate and specific force constant
  // over the interval; the sculling term adds the effect of their linear variation. The
  // closed forms (1 - cos)/theta^2 and (theta - sin)/theta^3 of the two coefficients are not
  // used: their theta^2 terms are third order, where the two-sample terms are not exact
  // either, and on a turn they leave -g Omega_N r^2 dt^4 / 24 a step that the series does not.
  const Eigen::Vector3d rotation = dtheta_b_rad.cross(dvel_b_mps);
  Eigen::Vector3d dv_b = dvel_b_mps + 0.5 * rotation + dtheta_b_rad.cross(rotation) / 6.0;
  if (sculling) {
    dv_b +=
        (previous_dtheta_b_rad.cross(dvel_b_mps) + previous_dvel_b_mps.cross(dtheta_b_rad)) / 12.0;
  }
  return dv_b;
}

StrapdownMechanization::StrapdownMechanization(const NavState& initial,
                                               const MechanizationOptions& options)
    : options_(options), state_(initial), gravity_(options.gravity_refresh_distance_m) {
  std::string why;
  if (!options_.IsValid(&why)) throw InputError("MechanizationOptions: " + why);
}

void StrapdownMechanization::Update(const ImuSampleDouble& sample) {
  if (options_.vertical == VerticalChannel::kExternalHeight) {
    const ExternalVertical hold{state_.position.height_m, 0.0};
    Step(sample, &hold);
  } else {
    Step(sample, nullptr);
  }
}

void StrapdownMechanization::Update(const ImuSampleDouble& sample, double external_height_m,
                                    double external_vertical_velocity_mps) {
  const ExternalVertical external{external_height_m, external_vertical_velocity_mps};
  Step(sample, &external);
}

void StrapdownMechanization::Step(const ImuSampleDouble& sample, const ExternalVertical* external) {
  const double dt = sample.time_s - state_.time_s;
  assert(dt > 0.0 && "ImuSample times must increase");

  // Previous increments for the two-sample corrections, scaled to this interval's length.
  Eigen::Vector3d previous_dtheta = Eigen::Vector3d::Zero();
  Eigen::Vector3d previous_dvel = Eigen::Vector3d::Zero();
  if (options_.coning_sculling && has_previous_) {
    const double scale = TwoSamplePreviousScale(previous_dt_s_, dt);
    previous_dtheta = scale * previous_.dtheta_b_rad;
    previous_dvel = scale * previous_.dvel_b_mps;
  }

  const geodesy::Geodetic& p0 = state_.position;
  const Eigen::Vector3d v0 = state_.v_n_mps;
  const Eigen::Matrix3d C0_n_b = state_.q_n_b.toRotationMatrix();

  // Specific-force velocity increment, first in b(k-1) and then in n(k-1).
  const Eigen::Vector3d dv_sf_b =
      SpecificForceVelocityIncrement(sample.dtheta_b_rad, sample.dvel_b_mps, previous_dtheta,
                                     previous_dvel, options_.coning_sculling);
  const Eigen::Vector3d dv_sf_n0 = C0_n_b * dv_sf_b;

  // Predictor: the velocity at the end of the interval with the rates of its start, for the
  // mid-interval velocity and position that the Earth, transport, Coriolis and gravity terms
  // below need. It keeps the first-order n-frame rotation -zeta/2 x dv: without it the
  // mid-interval velocity is off by zeta/4 x dv and the Coriolis term by -zeta/2 x (zeta x dv)
  // per step, 2e-12 m/s^2 at rest, always the same way.
  const Eigen::Vector3d omega_ie0 = geodesy::EarthRate_n(p0.lat_rad);
  const Eigen::Vector3d omega_en0 = geodesy::TransportRate_n(p0.lat_rad, p0.height_m, v0);
  const Eigen::Vector3d zeta0 = (omega_ie0 + omega_en0) * dt;
  Eigen::Vector3d v_pred =
      v0 + dv_sf_n0 - 0.5 * zeta0.cross(dv_sf_n0) +
      (gravity_.Gravity_n(p0.lat_rad, p0.height_m) - (2.0 * omega_ie0 + omega_en0).cross(v0)) * dt;
  if (external) v_pred.z() = external->vertical_velocity_mps;
  const Eigen::Vector3d v_mid = 0.5 * (v0 + v_pred);
  const double h_mid =
      external ? 0.5 * (p0.height_m + external->height_m) : p0.height_m + 0.5 * dt * v_mid.z();
  const double lat_mid =
      p0.lat_rad + 0.5 * dt * v_mid.y() / (geodesy::MeridianRadius_m(p0.lat_rad) + p0.height_m);

  // Mid-interval Earth and transport rates (Groves 2013 eqs. 5.41, 5.44) and gravity. The
  // transport rate is linear in velocity, so its value for v_mid is the mean of its values
  // for the end velocities.
  const Eigen::Vector3d omega_ie = geodesy::EarthRate_n(lat_mid);
  const Eigen::Vector3d omega_en_v0 = geodesy::TransportRate_n(lat_mid, h_mid, v0);
  const Eigen::Vector3d omega_en_v1 = geodesy::TransportRate_n(lat_mid, h_mid, v_pred);
  const Eigen::Vector3d omega_en = 0.5 * (omega_en_v0 + omega_en_v1);
  const Eigen::Vector3d omega_in = omega_ie + omega_en;
  const Eigen::Vector3d g_n = gravity_.Gravity_n(lat_mid, h_mid);
  // Coriolis and transport term (2 omega_ie + omega_en) x v by the trapezoidal rule. It is
  // quadratic in v, and on a turn v_mid, the chord's midpoint, is shorter than v by
  // (r dt)^2 / 8: the midpoint value would miss V^2 (r dt)^2 / (4 R) of the Up component
  // V^2 / R, always the same way; the trapezoid is exact for it (constant speed).
  const Eigen::Vector3d coriolis_n = 0.5 * ((2.0 * omega_ie + omega_en_v0).cross(v0) +
                                            (2.0 * omega_ie + omega_en_v1).cross(v_pred));

  // Velocity (Groves 2013 eq. 5.53 integrated; Savage 1998 part 2): the specific-force
  // increment carried from n(k-1) through the rotating n frame, int C_{n(t)}^{n(k-1)} dt, which
  // Savage takes to first order, (I - zeta/2 x), plus gravity and the Coriolis term. Its
  // second-order terms are kept: (1/6) zeta x (zeta x dv), the cross term with the body
  // rotation -(1/12) zeta x C0 (dtheta x dvel), and (1/12) d_zeta x dv for the change of the
  // transport rate over the interval (it turns with v on a curve). They are 1e-15 to 1e-13 m/s
  // a step, but systematic (docs/mechanization.md §2).
  const Eigen::Vector3d zeta = omega_in * dt;
  const Eigen::Vector3d d_zeta = (omega_en_v1 - omega_en_v0) * dt;
  const Eigen::Vector3d dv_sf_n =
      dv_sf_n0 - 0.5 * zeta.cross(dv_sf_n0) + zeta.cross(zeta.cross(dv_sf_n0)) / 6.0 -
      zeta.cross(C0_n_b * sample.dtheta_b_rad.cross(sample.dvel_b_mps)) / 12.0 +
      d_zeta.cross(dv_sf_n0) / 12.0;
  Eigen::Vector3d v1 = v0 + dv_sf_n + (g_n - coriolis_n) * dt;
  if (external) v1.z() = external->vertical_velocity_mps;

  // Position: trapezoidal rule on velocity (Groves 2013 eq. 5.45 integrated). Its error is
  // -(dt^2/12) [a(T) - a(0)] in total: it does not accumulate (docs/mechanization.md).
  const Eigen::Vector3d v_mean = 0.5 * (v0 + v1);
  geodesy::Geodetic p1;
  p1.height_m = external ? external->height_m : p0.height_m + v_mean.z() * dt;
  const Eigen::Vector3d rate =
      geodesy::GeodeticRate(lat_mid, 0.5 * (p0.height_m + p1.height_m), v_mean);
  p1.lat_rad = CompensatedAdd(p0.lat_rad, rate.x() * dt, &lat_carry_rad_);
  p1.lon_rad = CompensatedAdd(p0.lon_rad, rate.y() * dt, &lon_carry_rad_);
  if (std::abs(p1.lon_rad) > kPi) {  // crossing the antimeridian: the carry stays valid
    p1.lon_rad = WrapToPi(p1.lon_rad);
  }

  // Attitude (Savage 1998 part 1).
  state_.q_n_b = UpdateAttitude(state_.q_n_b, sample.dtheta_b_rad, previous_dtheta, omega_in, dt,
                                options_.coning_sculling);
  state_.v_n_mps = v1;
  state_.position = p1;
  state_.time_s = sample.time_s;

  previous_ = sample;
  previous_dt_s_ = dt;
  has_previous_ = true;
}

Eigen::Vector3d StrapdownMechanization::GravityCache::Gravity_n(double lat_rad, double height_m) {
  if (refresh_distance_m_ <= 0.0) return geodesy::Gravity_n(lat_rad, height_m);
  if (!valid_ || std::abs(lat_rad - lat0_rad_) > refresh_lat_rad_ ||
      std::abs(height_m - height0_m_) > refresh_distance_m_) {
    Expand(lat_rad, height_m);
  }
  const double dl = lat_rad - lat0_rad_;
  const double dh = height_m - height0_m_;
  return g0_ + d_lat_ * dl + d_h_ * dh + 0.5 * d_lat_lat_ * (dl * dl) + 0.5 * d_h_h_ * (dh * dh) +
         d_lat_h_ * (dl * dh);
}

void StrapdownMechanization::GravityCache::Expand(double lat_rad, double height_m) {
  // Central differences for the first and second derivatives, a forward one for the mixed.
  const double sl = kGravityLatStep_rad, sh = kGravityHeightStep_m;
  const Eigen::Vector3d g = geodesy::Gravity_n(lat_rad, height_m);
  const Eigen::Vector3d g_lp = geodesy::Gravity_n(lat_rad + sl, height_m);
  const Eigen::Vector3d g_lm = geodesy::Gravity_n(lat_rad - sl, height_m);
  const Eigen::Vector3d g_hp = geodesy::Gravity_n(lat_rad, height_m + sh);
  const Eigen::Vector3d g_hm = geodesy::Gravity_n(lat_rad, height_m - sh);
  const Eigen::Vector3d g_lh = geodesy::Gravity_n(lat_rad + sl, height_m + sh);
  g0_ = g;
  d_lat_ = (g_lp - g_lm) / (2.0 * sl);
  d_h_ = (g_hp - g_hm) / (2.0 * sh);
  d_lat_lat_ = (g_lp - 2.0 * g + g_lm) / (sl * sl);
  d_h_h_ = (g_hp - 2.0 * g + g_hm) / (sh * sh);
  d_lat_h_ = (g_lh - g_lp - g_hp + g) / (sl * sh);
  lat0_rad_ = lat_rad;
  height0_m_ = height_m;
  refresh_lat_rad_ = refresh_distance_m_ / (geodesy::MeridianRadius_m(lat_rad) + height_m);
  valid_ = true;
}

}  // namespace ldvcal
