#include "ldvcal/ins/mechanization.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>

#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/geodesy/earth.h"
#include "ldvcal/math/rotation.h"
#include "ldvcal/sim/ideal_imu.h"
#include "sim/analytic_trajectories.h"

namespace ldvcal {
namespace {

using sim::analytic::ParallelTrajectory;
using sim::analytic::PitchHeaveTrajectory;
using sim::analytic::StationaryTrajectory;
using sim::analytic::TurnTrajectory;

const geodesy::Geodetic kSite{30.5 * kDegToRad, 114.3 * kDegToRad, 50.0};
constexpr double kRate_hz = 100.0;
constexpr double kHour_s = kSecondsPerHour;
const Eigen::Matrix3d kTilt = DcmFromEuler({1.5 * kDegToRad, -2.0 * kDegToRad, 0.0});

NavState TruthState(const sim::KinematicState& k) {
  NavState s;
  s.time_s = k.time_s;
  s.q_n_b = Eigen::Quaterniond(k.C_n_b);
  s.v_n_mps = k.v_n_mps;
  s.position = k.position;
  return s;
}

/// Attitude error as a small rotation resolved in n: C_est = Exp(psi) C_true.
Eigen::Vector3d AttitudeError_n(const NavState& est, const Eigen::Matrix3d& C_n_b_true) {
  return LogSO3(est.q_n_b.toRotationMatrix() * C_n_b_true.transpose());
}

/// Position error in local metres (East, North, Up).
Eigen::Vector3d PositionError_enu(const geodesy::Geodetic& est, const geodesy::Geodetic& truth) {
  return geodesy::EnuFromGeodeticDelta(
      truth.lat_rad, truth.height_m,
      {est.lat_rad - truth.lat_rad, WrapToPi(est.lon_rad - truth.lon_rad),
       est.height_m - truth.height_m});
}

struct Errors {
  double horizontal_m = 0.0;  ///< largest over the run
  double vertical_m = 0.0;
  double velocity_mps = 0.0;
  double attitude_arcsec = 0.0;
};

enum class Height { kFree, kHeldToTruth };

/// Runs the mechanization from the true initial state over `duration_s` at kRate_hz with
/// increments from `increment(t0, t1)` and returns the largest errors against the truth.
Errors Navigate(const sim::Trajectory& truth, double duration_s, Height height,
                const std::function<ImuSampleDouble(double, double)>& increment,
                MechanizationOptions options = {}) {
  StrapdownMechanization mech(TruthState(truth.At(truth.start_time_s())), options);
  Errors e;
  const long steps = std::lround(duration_s * kRate_hz);
  for (long k = 1; k <= steps; ++k) {
    const double t0 = truth.start_time_s() + static_cast<double>(k - 1) / kRate_hz;
    const double t1 = truth.start_time_s() + static_cast<double>(k) / kRate_hz;
    const ImuSampleDouble sample = increment(t0, t1);
    const sim::KinematicState ref = truth.At(t1);
    if (height == Height::kHeldToTruth) {
      mech.Update(sample, ref.position.height_m, ref.v_n_mps.z());
    } else {
      mech.Update(sample);
    }
    const NavState& s = mech.state();
    const Eigen::Vector3d dp = PositionError_enu(s.position, ref.position);
    e.horizontal_m = std::max(e.horizontal_m, dp.head<2>().norm());
    e.vertical_m = std::max(e.vertical_m, std::abs(dp.z()));
    e.velocity_mps = std::max(e.velocity_mps, (s.v_n_mps - ref.v_n_mps).norm());
    e.attitude_arcsec =
        std::max(e.attitude_arcsec, AttitudeError_n(s, ref.C_n_b).norm() / kArcsecToRad);
  }
  return e;
}

void Report(const char* what, const Errors& e) {
  std::printf("%s: max errors %.3g m horizontal, %.3g m vertical, %.3g m/s, %.3g arcsec\n", what,
              e.horizontal_m, e.vertical_m, e.velocity_mps, e.attitude_arcsec);
}

std::function<ImuSampleDouble(double, double)> IdealIncrements(const sim::Trajectory& truth) {
  return [&truth](double t0, double t1) { return sim::IdealImuIncrement(truth, t0, t1); };
}

/// The ideal increments of the whole trajectory at kRate_hz, computed once for several runs.
std::function<ImuSampleDouble(double, double)> Precomputed(const std::vector<ImuSampleDouble>& samples,
                                                     const sim::Trajectory& truth) {
  return [&samples, &truth](double, double t1) {
    return samples.at(static_cast<size_t>(std::lround((t1 - truth.start_time_s()) * kRate_hz)) - 1);
  };
}

// ---------------------------------------------------------------------------------------
// At rest.

/// Exact increments at rest for this latitude (Groves 2013 eq. 5.53 with v = a = 0).
std::function<ImuSampleDouble(double, double)> StationaryIncrements(const Eigen::Matrix3d& C_n_b) {
  const Eigen::Vector3d omega_ib_b = C_n_b.transpose() * geodesy::EarthRate_n(kSite.lat_rad);
  const Eigen::Vector3d f_b =
      -(C_n_b.transpose() * geodesy::Gravity_n(kSite.lat_rad, kSite.height_m));
  return [=](double t0, double t1) {
    ImuSampleDouble s;
    s.time_s = t1;
    s.dtheta_b_rad = omega_ib_b * (t1 - t0);
    s.dvel_b_mps = f_b * (t1 - t0);
    return s;
  };
}

TEST(StrapdownMechanization, PerfectImuAtRestStaysPutForAnHour) {
  // Rotation compensation, the n-frame rotation, its second-order terms and gravity must
  // cancel: a missing first-order term leaves ~4e-6 m/s^2 (metres within the hour), a missing
  // second-order one 2e-12 m/s^2, which the free vertical channel grows by cosh(t / 9.5 min)
  // ~ 280 to 0.1 mm. What is left is rounding: the attitude quaternion picks up ~1e-16 rad a
  // step, 4e-11 rad (1e-5 arcsec) an hour, and the Schuler loop turns that tilt into ~2e-5 m.
  // The bar is ten times that floor and a tenth of the 1 mm / 0.01 arcsec asked for.
  const Eigen::Matrix3d C_n_b = DcmFromEuler({1.5 * kDegToRad, -2.0 * kDegToRad, 35.0 * kDegToRad});
  const StationaryTrajectory still(kSite, C_n_b, kHour_s);
  for (Height height : {Height::kFree, Height::kHeldToTruth}) {
    const Errors e = Navigate(still, kHour_s, height, StationaryIncrements(C_n_b));
    Report(height == Height::kFree ? "at rest, free vertical" : "at rest, height held", e);
    EXPECT_LT(e.horizontal_m, 1e-4);
    EXPECT_LT(e.vertical_m, 1e-4);
    EXPECT_LT(e.velocity_mps, 1e-7);
    EXPECT_LT(e.attitude_arcsec, 1e-3);
  }
}

/// What a tilt error does to a perfect IMU at rest with height held: the zero crossings of
/// the velocity error along `channel` (0 East, 1 North), its largest magnitude, and the
/// extreme of the tilt error about `tilt_axis`.
struct SchulerRun {
  std::vector<double> crossings_s;
  double max_abs_velocity_mps = 0.0;
  double min_tilt_rad = 0.0;
};

SchulerRun RunWithTilt(const geodesy::Geodetic& site, int tilt_axis, double tilt_rad, int channel,
                       double duration_s) {
  NavState initial;
  initial.position = site;
  Eigen::Vector3d tilt = Eigen::Vector3d::Zero();
  tilt[tilt_axis] = tilt_rad;
  initial.q_n_b = ExpQuaternion(tilt);  // the truth is level: C_n_b = I
  MechanizationOptions options;
  options.vertical = VerticalChannel::kExternalHeight;  // the free channel would diverge
  StrapdownMechanization mech(initial, options);
  // Exact increments at rest (Groves 2013 eq. 5.53 with v = a = 0), constant in time.
  ImuSampleDouble sample;
  sample.dtheta_b_rad = geodesy::EarthRate_n(site.lat_rad) / kRate_hz;
  sample.dvel_b_mps = -geodesy::Gravity_n(site.lat_rad, site.height_m) / kRate_hz;
  SchulerRun run;
  double previous = 0.0;
  const long steps = std::lround(duration_s * kRate_hz);
  for (long k = 1; k <= steps; ++k) {
    sample.time_s = static_cast<double>(k) / kRate_hz;
    mech.Update(sample);
    const double v = mech.state().v_n_mps[channel];  // the truth is at rest: this is the error
    if (k > 1 && (v > 0.0) != (previous > 0.0)) {
      run.crossings_s.push_back(sample.time_s - (v / (v - previous)) / kRate_hz);
    }
    previous = v;
    run.max_abs_velocity_mps = std::max(run.max_abs_velocity_mps, std::abs(v));
    run.min_tilt_rad = std::min(
        run.min_tilt_rad, AttitudeError_n(mech.state(), Eigen::Matrix3d::Identity())[tilt_axis]);
  }
  return run;
}

// The Schuler period 2 pi sqrt(R / g), 84.4 min for the mean Earth radius (Groves 2013 §5.7).
constexpr double kSchulerPeriod_s = 84.4 * 60.0;
constexpr double kTilt_rad = 10.0 * kArcsecToRad;

TEST(StrapdownMechanization, TiltAboutNorthAtTheEquatorGivesThePureSchulerOscillation) {
  // At the equator Earth rate lies along North, parallel to the tilt, and has no Up component:
  // nothing couples the East channel to the others (no Foucault term). The computed specific
  // force leans East by g * tilt; the East velocity error turns n about North at
  // v_E / (R_E + h), the tilt reverses: v_E = (g tilt / w_s) sin(w_s t), w_s^2 = g / (R_E + h).
  const geodesy::Geodetic equator{0.0, 114.3 * kDegToRad, 50.0};
  const SchulerRun run = RunWithTilt(equator, 1, kTilt_rad, 0, 3.1 * kSchulerPeriod_s);
  ASSERT_EQ(run.crossings_s.size(), 6u);  // every half period over three periods
  const double measured_s = 2.0 * (run.crossings_s.back() - run.crossings_s.front()) / 5.0;
  const double g = -geodesy::Gravity_n(equator.lat_rad, equator.height_m).z();
  const double radius = geodesy::TransverseRadius_m(equator.lat_rad) + equator.height_m;
  const double period_s = 2.0 * kPi * std::sqrt(radius / g);
  std::printf("Schuler period at the equator: %.3f min measured, %.3f min expected\n",
              measured_s / 60.0, period_s / 60.0);
  EXPECT_NEAR(measured_s / kSchulerPeriod_s, 1.0, 0.01);
  // The uncoupled channel matches the Earth model used to 1e-5.
  EXPECT_NEAR(measured_s / period_s, 1.0, 1e-5);
  // Amplitudes: velocity g tilt / w_s = tilt sqrt(g R); the tilt swings to -10 arcsec.
  EXPECT_NEAR(run.max_abs_velocity_mps / (kTilt_rad * std::sqrt(g * radius)), 1.0, 1e-3);
  EXPECT_NEAR(run.min_tilt_rad / -kTilt_rad, 1.0, 1e-3);
}

TEST(StrapdownMechanization, TiltAboutEastExcitesTheSchulerOscillation) {
  // At 30.5 deg N, a 10 arcsec tilt about East: the North velocity error oscillates at the
  // Schuler frequency, through R_N. Earth rate couples in the rest: the Foucault term
  // (Omega sin L) shortens the period by (Omega sin L / w_s)^2 / 2 = 4e-4, and the tilt about
  // East rotated by Earth rate feeds a slowly growing azimuth error that offsets v_N, moving
  // the upward and downward zero crossings in opposite directions. Averaging whole periods
  // between crossings of both kinds cancels that offset to first order.
  const SchulerRun run = RunWithTilt(kSite, 0, kTilt_rad, 1, 3.1 * kSchulerPeriod_s);
  ASSERT_EQ(run.crossings_s.size(), 6u);
  const std::vector<double>& c = run.crossings_s;
  const double measured_s = 0.25 * ((c[4] - c[0]) + (c[5] - c[1]));
  const double g = -geodesy::Gravity_n(kSite.lat_rad, kSite.height_m).z();
  const double radius = geodesy::MeridianRadius_m(kSite.lat_rad) + kSite.height_m;
  std::printf("Schuler period at 30.5 deg N: %.3f min measured, %.3f min for R_N\n",
              measured_s / 60.0, 2.0 * kPi * std::sqrt(radius / g) / 60.0);
  EXPECT_NEAR(measured_s / kSchulerPeriod_s, 1.0, 0.01);
  EXPECT_NEAR(run.max_abs_velocity_mps / (kTilt_rad * std::sqrt(g * radius)), 1.0, 0.02);
  EXPECT_NEAR(run.min_tilt_rad / -kTilt_rad, 1.0, 0.02);
}

// ---------------------------------------------------------------------------------------
// Moving, with increments from the ideal IMU.

TEST(StrapdownMechanization, ReproducesConstantVelocityAlongAParallel) {
  // 20 m/s East for an hour (72 km): Coriolis and transport rate at full size (2 Omega v ~
  // 3e-3 m/s^2: a wrong sign or a missing term moves kilometres). Body rate and specific force
  // are constant, so the two-sample terms are exact and only rounding is left, as at rest.
  const ParallelTrajectory drive(kSite, 20.0, RotZ(-kPi / 2) * kTilt, kHour_s);
  const std::vector<ImuSampleDouble> samples = sim::IdealImuIncrements(drive, kRate_hz);
  for (Height height : {Height::kFree, Height::kHeldToTruth}) {
    const Errors e = Navigate(drive, kHour_s, height, Precomputed(samples, drive));
    Report(
        height == Height::kFree ? "east at 20 m/s, free vertical" : "east at 20 m/s, height held",
        e);
    EXPECT_LT(e.horizontal_m, 1e-4);
    EXPECT_LT(e.vertical_m, 1e-4);
    EXPECT_LT(e.velocity_mps, 1e-7);
    EXPECT_LT(e.attitude_arcsec, 1e-3);
  }
}

TurnTrajectory::Params CircleParams(double duration_s) {
  // 10 m/s on a 50 m circle: 0.2 rad/s, 2 m/s^2 centripetal, with a tilted mounting.
  TurnTrajectory::Params p;
  p.start = kSite;
  p.speed_mps = 10.0;
  p.yaw_rate_radps = 0.2;
  p.initial_yaw_rad = 0.3;
  p.C_tilt = kTilt;
  p.duration_s = duration_s;
  return p;
}

TEST(StrapdownMechanization, ReproducesAConstantRateTurnForAnHour) {
  // Seen from the turning body, Earth rate's horizontal part rotates at the yaw rate r: a
  // coning motion. Its rectified term, -(1/12) r^2 dt^3 Omega_N a step, is a 2e-11 rad/s drift
  // about North if left out: with the Schuler loop, 0.5 m in an hour. The two-sample term
  // removes it up to the quadratic variation of the rate, which leaves Omega_N r^3 dt^4 / 24 a
  // step about East (checked against the exact rotation to 4 digits): a drift e = 2.1e-14
  // rad/s, and a North error R e (t - sin(w_s t) / w_s) = 0.58 mm after an hour. That is the
  // algorithm's own floor for a sustained turn at 100 Hz (it falls as dt^3); the test checks
  // the error is that and no more. Real drives turn both ways, and it cancels.
  const TurnTrajectory turn(CircleParams(kHour_s));
  const double omega_n = geodesy::EarthRate_n(kSite.lat_rad).y(), r = 0.2, dt = 1.0 / kRate_hz;
  const double drift_radps = omega_n * std::pow(r, 3) * std::pow(dt, 3) / 24.0;
  const double w_s = std::sqrt(-geodesy::Gravity_n(kSite.lat_rad, kSite.height_m).z() /
                               geodesy::MeridianRadius_m(kSite.lat_rad));
  const double predicted_m = geodesy::MeridianRadius_m(kSite.lat_rad) * drift_radps *
                             (kHour_s - std::sin(w_s * kHour_s) / w_s);
  const std::vector<ImuSampleDouble> samples = sim::IdealImuIncrements(turn, kRate_hz);
  for (Height height : {Height::kFree, Height::kHeldToTruth}) {
    const Errors e = Navigate(turn, kHour_s, height, Precomputed(samples, turn));
    Report(height == Height::kFree ? "circle, free vertical" : "circle, height held", e);
    EXPECT_NEAR(e.horizontal_m / predicted_m, 1.0, 0.1);
    EXPECT_LT(e.attitude_arcsec, 1e-3);
    // The free vertical channel grows what couples into it from the horizontal errors above
    // (of order 1e-12 m/s^2) by cosh(t / 9.5 min) - 1 ~ 280 in the hour: 0.7 mm here, falling
    // as dt^2 with the IMU interval.
    EXPECT_LT(e.vertical_m, 1e-3);
    EXPECT_LT(e.velocity_mps, 2e-6);
  }
}

TEST(StrapdownMechanization, OneStepFromTheTruthIsExactToRoundingOnATurn) {
  // The local error of one update, started from the exact state (and the exact previous
  // increments), averaged around a circle so that what rotates with the heading cancels and
  // what is systematic stays. The terms of the velocity update that are 1e-15..1e-13 m/s a
  // step show here long before they show in an hour's drive: the second-order rotation of the
  // n frame (1/6) zeta x (zeta x dv), ~1e-14; the change of the transport rate over the
  // interval, (1/12) d_zeta x dv, 5e-14 Up; the Coriolis term from the chord midpoint instead
  // of the trapezoid, 1e-13 Up. With all of them the mean is rounding, < 2e-16 m/s; the
  // attitude keeps the two-sample floor Omega_N r^3 dt^4 / 24 about East (2.1e-16 rad).
  const TurnTrajectory turn(CircleParams(100.0));
  const double dt = 1.0 / kRate_hz, r = 0.2, period_s = 2.0 * kPi / r;
  constexpr int kStarts = 200;
  Eigen::Vector3d mean_dv = Eigen::Vector3d::Zero(), mean_dpsi = Eigen::Vector3d::Zero();
  for (int i = 0; i < kStarts; ++i) {
    const double t0 = 1.0 + period_s * i / kStarts;
    StrapdownMechanization mech(TruthState(turn.At(t0 - dt)));
    mech.Update(sim::IdealImuIncrement(turn, t0 - dt, t0));  // the previous increments
    mech.set_state(TruthState(turn.At(t0)));
    mech.Update(sim::IdealImuIncrement(turn, t0, t0 + dt));
    const sim::KinematicState ref = turn.At(t0 + dt);
    mean_dv += (mech.state().v_n_mps - ref.v_n_mps) / kStarts;
    mean_dpsi += AttitudeError_n(mech.state(), ref.C_n_b) / kStarts;
  }
  const double omega_n = geodesy::EarthRate_n(kSite.lat_rad).y();
  std::printf("mean one-step errors: velocity %.3g %.3g %.3g m/s, attitude %.3g %.3g %.3g rad\n",
              mean_dv.x(), mean_dv.y(), mean_dv.z(), mean_dpsi.x(), mean_dpsi.y(), mean_dpsi.z());
  EXPECT_LT(mean_dv.cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_NEAR(mean_dpsi.x() / -(omega_n * std::pow(r, 3) * std::pow(dt, 4) / 24.0), 1.0, 0.01);
  EXPECT_LT(mean_dpsi.tail<2>().norm(), 1e-16);
}

TEST(StrapdownMechanization, ConingAndScullingTermsMatterInATurn) {
  const TurnTrajectory turn(CircleParams(1200.0));
  MechanizationOptions plain;
  plain.coning_sculling = false;
  const Errors e = Navigate(turn, 1200.0, Height::kHeldToTruth, IdealIncrements(turn), plain);
  Report("circle, no coning/sculling terms", e);
  EXPECT_GT(e.horizontal_m, 0.05);  // 100 times what the compensated run leaves
}

TEST(StrapdownMechanization, ReproducesAClimbingTurnWithTheVerticalChannelFree) {
  // A helix: 15 m/s, 0.05 rad/s (300 m radius), climbing 0.5 m/s for 20 min (600 m). Free
  // vertical channel: gravity must follow the computed height. The quadratic expansion of
  // normal gravity (MechanizationOptions::gravity_refresh_distance_m) must then be as good as
  // calling GeographicLib every step: its neglected terms are below 2e-13 m/s^2.
  TurnTrajectory::Params p;
  p.start = kSite;
  p.speed_mps = 15.0;
  p.yaw_rate_radps = 0.05;
  p.climb_rate_mps = 0.5;
  p.C_tilt = kTilt;
  p.duration_s = 1200.0;
  const TurnTrajectory helix(p);
  const Errors e = Navigate(helix, p.duration_s, Height::kFree, IdealIncrements(helix));
  Report("climbing helix, free vertical", e);
  EXPECT_LT(e.horizontal_m, 1e-4);
  EXPECT_LT(e.vertical_m, 1e-4);
  EXPECT_LT(e.attitude_arcsec, 1e-3);

  MechanizationOptions exact_gravity;
  exact_gravity.gravity_refresh_distance_m = 0.0;
  StrapdownMechanization cached(TruthState(helix.At(0.0)));
  StrapdownMechanization exact(TruthState(helix.At(0.0)), exact_gravity);
  double max_difference_m = 0.0;
  for (long k = 1; k <= std::lround(p.duration_s * kRate_hz); ++k) {
    const ImuSampleDouble s = sim::IdealImuIncrement(helix, (k - 1) / kRate_hz, k / kRate_hz);
    cached.Update(s);
    exact.Update(s);
    max_difference_m =
        std::max(max_difference_m,
                 PositionError_enu(cached.state().position, exact.state().position).norm());
  }
  std::printf("gravity expansion vs GeographicLib every step: %.3g m\n", max_difference_m);
  EXPECT_LT(max_difference_m, 2e-8);  // without the second derivatives it is 3e-6 m
}

TEST(StrapdownMechanization, ScullingCompensationHandlesSuspensionMotion) {
  // Pitch and heave at 1.5 Hz in phase (0.6 deg, 1 cm): the pitch rate and the heave
  // acceleration rectify, and the velocity algorithm must follow it within each interval.
  // Without the sculling term it misses a constant specific force along body Y: 3.9 m of
  // Schuler motion in 20 min. The two-sample term leaves the fraction (w dt)^2 / 5 of it,
  // the same as the two-sample coning term does of the coning drift (the coning-sculling
  // duality, Savage 1998 part 2): 7 mm here.
  PitchHeaveTrajectory::Params p;
  p.position = kSite;
  p.yaw_rad = 0.4;
  p.pitch_amplitude_rad = 0.01;
  p.heave_amplitude_m = 0.01;
  p.frequency_hz = 1.5;
  p.duration_s = 1200.0;
  const PitchHeaveTrajectory body(p);
  const Errors e = Navigate(body, p.duration_s, Height::kHeldToTruth, IdealIncrements(body));
  Report("pitch and heave, two-sample sculling", e);
  MechanizationOptions plain;
  plain.coning_sculling = false;
  const Errors uncompensated =
      Navigate(body, p.duration_s, Height::kHeldToTruth, IdealIncrements(body), plain);
  Report("pitch and heave, no sculling term", uncompensated);
  const double x = 2.0 * kPi * p.frequency_hz / kRate_hz;
  EXPECT_GT(uncompensated.horizontal_m, 1.0);
  EXPECT_NEAR(e.horizontal_m / uncompensated.horizontal_m / (x * x / 5.0), 1.0, 0.1);
  EXPECT_LT(e.attitude_arcsec, 1e-3);
}

TEST(StrapdownMechanization, UnevenSampleIntervalsKeepTheTwoSampleTermsExact) {
  // Intervals alternating 7 ms and 13 ms: the two-sample terms assume equal intervals and are
  // rescaled by 2 T2^2 / (T1 (T1 + T2)), exact for rates linear in time. Unscaled, they would
  // be 2.4 times too large after a short interval and 2.7 times too small after a long one.
  const TurnTrajectory turn(CircleParams(1200.0));
  StrapdownMechanization mech(TruthState(turn.At(0.0)));
  double t0 = 0.0, max_horizontal_m = 0.0;
  for (long k = 0; t0 < 1199.9; ++k) {
    const double t1 = t0 + (k % 2 == 0 ? 0.007 : 0.013);
    mech.Update(sim::IdealImuIncrement(turn, t0, t1), turn.At(t1).position.height_m, 0.0);
    max_horizontal_m =
        std::max(max_horizontal_m,
                 PositionError_enu(mech.state().position, turn.At(t1).position).head<2>().norm());
    t0 = t1;
  }
  std::printf("alternating 7/13 ms intervals: %.3g m\n", max_horizontal_m);
  EXPECT_LT(max_horizontal_m, 2e-4);
}

// ---------------------------------------------------------------------------------------
// The attitude update alone.

TEST(UpdateAttitude, ClassicalConingMotionIsFollowed) {
  // C(t) = Rz(W t) Rx(beta) Rz(-W t): the body axis Z sweeps a cone of half-angle beta at W,
  // with omega_nb^b = W (C^T z - z) = W [-sin b sin Wt, sin b cos Wt, cos b - 1] and so the
  // increments in closed form.
  const double W = 2.0 * kPi * 2.0, beta = 1.0 * kDegToRad, dt = 0.01, duration = 100.0;
  const auto C = [&](double t) { return Eigen::Matrix3d(RotZ(W * t) * RotX(beta) * RotZ(-W * t)); };
  const auto dtheta = [&](double t0, double t1) {
    return Eigen::Vector3d(std::sin(beta) * (std::cos(W * t1) - std::cos(W * t0)),
                           std::sin(beta) * (std::sin(W * t1) - std::sin(W * t0)),
                           W * (std::cos(beta) - 1.0) * (t1 - t0));
  };
  double error_rad[2] = {0.0, 0.0};
  for (bool coning : {false, true}) {
    Eigen::Quaterniond q(C(0.0));
    Eigen::Vector3d previous = Eigen::Vector3d::Zero();
    const long steps = std::lround(duration / dt);
    for (long k = 1; k <= steps; ++k) {
      const Eigen::Vector3d d = dtheta((k - 1) * dt, k * dt);
      q = UpdateAttitude(q, d, previous, Eigen::Vector3d::Zero(), dt, coning);
      previous = d;
    }
    error_rad[coning] = LogSO3(q.toRotationMatrix() * C(steps * dt).transpose()).norm();
  }
  // Per interval the true coning term is (1/2) sin^2(b) (x - sin x), x = W dt; the two-sample
  // term gives (1/3) sin^2(b) sin^2(x/2) sin x. Their series differ first at x^3/12 (none
  // taken) and at x^5/60 (two-sample): drift rates W^3 b^2 dt^2 / 12 and W^5 b^2 dt^4 / 60.
  const double s2 = std::sin(beta) * std::sin(beta);
  const double uncompensated_rad = s2 * std::pow(W, 3) * dt * dt / 12.0 * duration;
  const double two_sample_rad = s2 * std::pow(W, 5) * std::pow(dt, 4) / 60.0 * duration;
  std::printf("coning drift over %.0f s: %.3g rad uncompensated, %.3g rad two-sample\n", duration,
              error_rad[false], error_rad[true]);
  EXPECT_NEAR(error_rad[false] / uncompensated_rad, 1.0, 0.02);
  EXPECT_NEAR(error_rad[true] / two_sample_rad, 1.0, 0.05);
}

TEST(UpdateAttitude, NavigationFrameRotationIsRemoved) {
  // A body that turns with n (at omega_in) keeps its attitude in n exactly.
  const Eigen::Quaterniond q_n_b = QuaternionFromEuler({0.1, -0.2, 2.5});
  const Eigen::Vector3d omega_in(1e-5, 6e-5, 4e-5);
  const double dt = 0.01;
  const Eigen::Vector3d dtheta = q_n_b.conjugate() * (omega_in * dt);
  const Eigen::Quaterniond q1 = UpdateAttitude(q_n_b, dtheta, dtheta, omega_in, dt, true);
  EXPECT_LT(q1.angularDistance(q_n_b), 1e-15);
}

// ---------------------------------------------------------------------------------------
// Interface behaviour.

TEST(StrapdownMechanization, HeldHeightIgnoresVerticalSpecificForce) {
  MechanizationOptions options;
  options.vertical = VerticalChannel::kExternalHeight;
  NavState initial;
  initial.position = kSite;
  StrapdownMechanization mech(initial, options);
  ImuSampleDouble s;
  s.time_s = 0.01;
  s.dvel_b_mps = Eigen::Vector3d(0.0, 0.0, 0.5);  // far from the 0.098 m/s that gravity needs
  mech.Update(s);
  EXPECT_EQ(mech.state().position.height_m, kSite.height_m);
  EXPECT_EQ(mech.state().v_n_mps.z(), 0.0);
  s.time_s = 0.02;
  mech.Update(s, 51.0, 0.25);
  EXPECT_EQ(mech.state().position.height_m, 51.0);
  EXPECT_EQ(mech.state().v_n_mps.z(), 0.25);
  EXPECT_EQ(mech.state().time_s, 0.02);
}

TEST(StrapdownMechanization, InvalidOptionsAreRejected) {
  MechanizationOptions options;
  std::string why;
  EXPECT_TRUE(options.IsValid(&why));
  options.gravity_refresh_distance_m = -1.0;
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_NE(why.find("gravity_refresh_distance_m"), std::string::npos);
  EXPECT_THROW(StrapdownMechanization(NavState{}, options), InputError);
}

}  // namespace
}  // namespace ldvcal
