#include "ldvcal/sim/ideal_imu.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/geodesy/earth.h"
#include "ldvcal/math/rotation.h"
#include "sim/analytic_trajectories.h"

namespace ldvcal::sim {
namespace {

using analytic::PitchHeaveTrajectory;
using analytic::StationaryTrajectory;
using analytic::TurnTrajectory;

// Wuhan-like site: the paper's test area.
const geodesy::Geodetic kSite{30.5 * kDegToRad, 114.3 * kDegToRad, 50.0};
// A few ulp of the sums of six to ten products: the relative rounding floor of the quadrature.
constexpr double kRoundingRelative = 1e-15;

double RelativeError(const Eigen::Vector3d& actual, const Eigen::Vector3d& expected) {
  return (actual - expected).norm() / expected.norm();
}

TEST(IdealImu, StationaryIncrementsAreEarthRateAndGravityForEveryRule) {
  const Eigen::Matrix3d C_n_b = DcmFromEuler({2.0 * kDegToRad, -3.0 * kDegToRad, 40.0 * kDegToRad});
  const StationaryTrajectory still(kSite, C_n_b, 1000.0);
  const double t0 = 123.0, t1 = 123.01, dt = t1 - t0;
  // Groves 2013 eq. 5.53 at rest: omega_ib^b = C_b^n omega_ie^n, f^b = -C_b^n g^n.
  const Eigen::Vector3d dtheta = C_n_b.transpose() * geodesy::EarthRate_n(kSite.lat_rad) * dt;
  const Eigen::Vector3d dvel =
      -(C_n_b.transpose() * geodesy::Gravity_n(kSite.lat_rad, kSite.height_m)) * dt;
  // Each rule's weights must sum to 2: a wrong weight shows here at once.
  for (int points = 1; points <= 5; ++points) {
    for (int subintervals : {1, 2, 7}) {
      IdealImuOptions options;
      options.gauss_points = points;
      options.subintervals = subintervals;
      const ImuSampleDouble s = IdealImuIncrement(still, t0, t1, options);
      EXPECT_EQ(s.time_s, t1);
      EXPECT_LT(RelativeError(s.dtheta_b_rad, dtheta), kRoundingRelative)
          << points << " points x " << subintervals;
      EXPECT_LT(RelativeError(s.dvel_b_mps, dvel), kRoundingRelative)
          << points << " points x " << subintervals;
    }
  }
  // Sign convention: a level IMU at rest senses the reaction to gravity, upwards.
  const ImuSampleDouble level =
      IdealImuIncrement(StationaryTrajectory(kSite, Eigen::Matrix3d::Identity(), 1.0), 0.0, dt);
  EXPECT_NEAR(level.dvel_b_mps.z() / dt, 9.7932, 1e-3);
  EXPECT_NEAR(level.dtheta_b_rad.z() / dt, geodesy::kEarthRate_radps * std::sin(kSite.lat_rad),
              1e-18);
}

TEST(IdealImu, QuadratureConvergesAtTheGaussLegendreOrder) {
  // A car body at 2 Hz on its suspension, sampled coarsely (20 Hz) so that the quadrature
  // error is far above rounding. The composite n-point rule's error falls as S^-(2n) with the
  // number S of sub-intervals, so successive differences I(S) - I(2S) shrink by 2^(2n).
  PitchHeaveTrajectory::Params p;
  p.position = kSite;
  p.pitch_amplitude_rad = 0.05;
  p.heave_amplitude_m = 0.02;
  p.frequency_hz = 2.0;
  p.heave_phase_rad = 0.7;
  const PitchHeaveTrajectory body(p);
  const double t0 = 3.013, t1 = t0 + 0.05;
  for (int points = 1; points <= 3; ++points) {
    std::vector<ImuSampleDouble> by_subintervals;
    for (int subintervals : {2, 4, 8}) {
      IdealImuOptions options;
      options.gauss_points = points;
      options.subintervals = subintervals;
      by_subintervals.push_back(IdealImuIncrement(body, t0, t1, options));
    }
    const double expected_ratio = std::pow(2.0, 2 * points);
    const double theta_ratio =
        (by_subintervals[0].dtheta_b_rad - by_subintervals[1].dtheta_b_rad).norm() /
        (by_subintervals[1].dtheta_b_rad - by_subintervals[2].dtheta_b_rad).norm();
    const double vel_ratio =
        (by_subintervals[0].dvel_b_mps - by_subintervals[1].dvel_b_mps).norm() /
        (by_subintervals[1].dvel_b_mps - by_subintervals[2].dvel_b_mps).norm();
    EXPECT_NEAR(theta_ratio / expected_ratio, 1.0, 0.1) << points << " points";
    EXPECT_NEAR(vel_ratio / expected_ratio, 1.0, 0.1) << points << " points";
  }
}

TEST(IdealImu, DefaultQuadratureIsConvergedAt100Hz) {
  // The same motion at 100 Hz. The 3-point rule's error on a sub-interval of length h is
  // h^7 f^(6) / 2016000 (Abramowitz & Stegun 1964, §25.4). For the pitch rate f^(6) <= A w^7; for
  // the specific force the largest sixth derivatives are those of the heave B w^8, of the
  // pitch-heave product (2w)^6 A B w^2 / 2 = 32 A B w^8 and of g sin(pitch), g A w^6. Halving
  // the sub-intervals changes the increments by the error less its 1/64: at most these bounds,
  // 2e-16 rad and 3e-15 m/s per sample (2e-5 arcsec, 1e-9 m/s per hour even if they added up).
  PitchHeaveTrajectory::Params p;
  p.position = kSite;
  p.pitch_amplitude_rad = 0.05;
  p.heave_amplitude_m = 0.02;
  p.frequency_hz = 2.0;
  const PitchHeaveTrajectory body(p);
  const double w = 2.0 * kPi * p.frequency_hz, A = p.pitch_amplitude_rad, B = p.heave_amplitude_m;
  const int subintervals = IdealImuOptions{}.subintervals;
  const double h = 0.01 / subintervals;
  const double rule_error = subintervals * std::pow(h, 7) / 2016000.0;  // times f^(6)
  const double theta_bound = rule_error * A * std::pow(w, 7);
  const double g = 9.8;
  const double vel_bound =
      rule_error * (B * std::pow(w, 8) * (1.0 + 32.0 * A) + g * A * std::pow(w, 6));
  IdealImuOptions fine;
  fine.subintervals = 2 * subintervals;
  for (double t0 : {0.0, 0.1234, 7.77}) {
    const ImuSampleDouble coarse = IdealImuIncrement(body, t0, t0 + 0.01);
    const ImuSampleDouble refined = IdealImuIncrement(body, t0, t0 + 0.01, fine);
    EXPECT_LT((coarse.dtheta_b_rad - refined.dtheta_b_rad).norm(), theta_bound);
    EXPECT_LT((coarse.dvel_b_mps - refined.dvel_b_mps).norm(), vel_bound);
  }
}

TEST(IdealImu, TurningOnTheSpotAddsTheYawRateToEarthRate) {
  TurnTrajectory::Params p;
  p.start = kSite;
  p.speed_mps = 0.0;
  p.yaw_rate_radps = 0.3;
  p.initial_yaw_rad = 0.2;
  const TurnTrajectory turn(p);
  const double t0 = 12.34, t1 = 12.35, r = p.yaw_rate_radps;
  const double psi0 = p.initial_yaw_rad + r * t0, psi1 = p.initial_yaw_rad + r * t1;
  const double omega_n = geodesy::kEarthRate_radps * std::cos(kSite.lat_rad);
  const double omega_u = geodesy::kEarthRate_radps * std::sin(kSite.lat_rad);
  // C_b^n omega_ie^n = Rz(-psi) [0, Omega cos L, Omega sin L] integrated in closed form.
  const Eigen::Vector3d dtheta(omega_n * (std::cos(psi0) - std::cos(psi1)) / r,
                               omega_n * (std::sin(psi1) - std::sin(psi0)) / r,
                               (r + omega_u) * (t1 - t0));
  const Eigen::Vector3d g = geodesy::Gravity_n(kSite.lat_rad, kSite.height_m);
  const Eigen::Vector3d dvel(-g.y() * (std::cos(psi0) - std::cos(psi1)) / r,
                             -g.y() * (std::sin(psi1) - std::sin(psi0)) / r, -g.z() * (t1 - t0));
  const ImuSampleDouble s = IdealImuIncrement(turn, t0, t1);
  EXPECT_LT(RelativeError(s.dtheta_b_rad, dtheta), 1e-14);
  EXPECT_LT(RelativeError(s.dvel_b_mps, dvel), kRoundingRelative);
  EXPECT_GT(s.dtheta_b_rad.z(), r * (t1 - t0));  // Earth rate adds at northern latitudes
}

TEST(IdealImu, DrivingInACircleAddsTransportRateAndCentripetalForce) {
  TurnTrajectory::Params p;
  p.start = kSite;
  p.speed_mps = 15.0;
  p.yaw_rate_radps = 0.2;
  p.initial_yaw_rad = -0.4;
  p.duration_s = 100.0;
  const TurnTrajectory turn(p);
  const double t0 = 41.0, t1 = 41.01, dt = t1 - t0, r = p.yaw_rate_radps, V = p.speed_mps;
  const double psi0 = p.initial_yaw_rad + r * t0, psi1 = p.initial_yaw_rad + r * t1;
  const KinematicState mid = turn.At(0.5 * (t0 + t1));
  const double lat = mid.position.lat_rad, h = mid.position.height_m;
  // Level attitude: body Z is Up, so dtheta_z = r dt + int (Omega sin L + v_E tan L / (R_E+h)),
  // with int v_E dt = V (cos psi1 - cos psi0) / r (Groves 2013 eq. 5.44). Latitude moves by
  // 2e-8 rad over the interval: its effect on the transport term is below 1e-18 rad.
  const double transport = V * (std::cos(psi1) - std::cos(psi0)) / r * std::tan(lat) /
                           (geodesy::TransverseRadius_m(lat) + h);
  const double dtheta_z = r * dt + geodesy::kEarthRate_radps * std::sin(lat) * dt + transport;
  const ImuSampleDouble s = IdealImuIncrement(turn, t0, t1);
  EXPECT_NEAR(s.dtheta_b_rad.z(), dtheta_z, 1e-17);
  EXPECT_GT(std::abs(transport), 1e-10);  // the transport term is resolved, not lost in rounding
  // Body X (right) senses the centripetal acceleration -V r (a left turn pulls to the left),
  // plus the Coriolis and transport terms and the East/North gravity resolved on it; those
  // vary by less than 1e-9 m/s^2 over the interval, so the midpoint value is exact to 1e-11 m/s.
  const Eigen::Vector3d x_n = mid.C_n_b.col(0);
  const Eigen::Vector3d omega_ie = geodesy::EarthRate_n(lat);
  const Eigen::Vector3d omega_en = geodesy::TransportRate_n(lat, h, mid.v_n_mps);
  const double other =
      x_n.dot((2.0 * omega_ie + omega_en).cross(mid.v_n_mps) - geodesy::Gravity_n(lat, h));
  EXPECT_NEAR(s.dvel_b_mps.x(), (-V * r + other) * dt, 1e-11);
  // Body Y (forward) is along v: the acceleration, Coriolis and transport terms are all
  // perpendicular to it, and gravity has only a sub-micro-g North component at 50 m.
  EXPECT_NEAR(s.dvel_b_mps.y(), 0.0, 1e-8);
}

TEST(IdealImu, IncrementsCoverTheTrajectoryOnePeriodEach) {
  const StationaryTrajectory still(kSite, Eigen::Matrix3d::Identity(), 2.005, 1000.0);
  std::vector<double> fractions;
  const std::vector<ImuSampleDouble> samples =
      IdealImuIncrements(still, 100.0, [&](double f) { fractions.push_back(f); });
  ASSERT_EQ(samples.size(), 200u);                    // the 201st would end after the trajectory
  EXPECT_DOUBLE_EQ(samples.front().time_s, 1000.01);  // one period after the start (SPEC imu.csv)
  EXPECT_DOUBLE_EQ(samples.back().time_s, 1002.0);
  for (size_t k = 0; k < samples.size(); ++k) {
    EXPECT_NEAR(samples[k].time_s, 1000.0 + 0.01 * static_cast<double>(k + 1), 1e-10);
  }
  // Each sample is the increment of its own one-period interval.
  const ImuSampleDouble fifth = IdealImuIncrement(still, samples[3].time_s, samples[4].time_s);
  EXPECT_LT(RelativeError(samples[4].dvel_b_mps, fifth.dvel_b_mps), kRoundingRelative);
  EXPECT_NEAR(samples.front().dvel_b_mps.z(), fifth.dvel_b_mps.z(), 1e-15);
  ASSERT_FALSE(fractions.empty());
  EXPECT_EQ(fractions.back(), 1.0);
  for (size_t k = 1; k < fractions.size(); ++k) EXPECT_GE(fractions[k], fractions[k - 1]);

  // A span of a whole number of periods that rounds below it still gets its last sample.
  const StationaryTrajectory short_still(kSite, Eigen::Matrix3d::Identity(), 0.4 - 0.1, 0.1);
  EXPECT_EQ(IdealImuIncrements(short_still, 10.0).size(), 3u);
}

TEST(IdealImu, InvalidOptionsAreRejected) {
  const StationaryTrajectory still(kSite, Eigen::Matrix3d::Identity(), 1.0);
  IdealImuOptions options;
  std::string why;
  EXPECT_TRUE(options.IsValid(&why));
  options.gauss_points = 6;
  EXPECT_FALSE(options.IsValid(&why));
  EXPECT_NE(why.find("gauss_points"), std::string::npos);
  EXPECT_THROW(IdealImuIncrement(still, 0.0, 0.01, options), InputError);
  options = {};
  options.subintervals = 0;
  EXPECT_FALSE(options.IsValid(nullptr));
  EXPECT_THROW(IdealImuIncrements(still, 100.0, {}, options), InputError);
  EXPECT_THROW(IdealImuIncrements(still, 0.0), InputError);
}

}  // namespace
}  // namespace ldvcal::sim
