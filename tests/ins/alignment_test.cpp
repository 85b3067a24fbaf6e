// Initial alignment (ldvcal/ins/alignment.h) on static IMU data generated here exactly: a body
// fixed to the Earth senses omega_ib_b = C_b_n omega_ie_n and f_ib_b = -C_b_n g_n, constant, so
// the increments over dt are those times dt. Biases and white noise are added on top.

#include "ldvcal/ins/alignment.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/geodesy/earth.h"
#include "ldvcal/math/rotation.h"

namespace ldvcal {
namespace {

constexpr double kRate_hz = 100.0;
constexpr double kStatic_s = 780.0;  // paper §3.1
const geodesy::Geodetic kPosition{28.2 * kDegToRad, 112.9 * kDegToRad, 60.0};

struct StaticImuErrors {
  Eigen::Vector3d gyro_bias_b = Eigen::Vector3d::Zero();   // rad/s
  Eigen::Vector3d accel_bias_b = Eigen::Vector3d::Zero();  // m/s^2
  double gyro_arw = 0.0;   // rad/sqrt(s)
  double accel_vrw = 0.0;  // m/s/sqrt(s)
  unsigned seed = 1;
};

std::vector<ImuSample> StaticImu(const Eigen::Matrix3d& C_n_b, double duration_s, const StaticImuErrors& e) {
  const double dt = 1.0 / kRate_hz;
  const Eigen::Vector3d omega_b = C_n_b.transpose() * geodesy::EarthRate_n(kPosition.lat_rad);
  const Eigen::Vector3d f_b = -C_n_b.transpose() * geodesy::Gravity_n(kPosition.lat_rad, kPosition.height_m);
  std::mt19937_64 rng(e.seed);
  std::normal_distribution<double> normal;
  std::vector<ImuSample> imu;
  const int n = static_cast<int>(std::lround(duration_s * kRate_hz));
  for (int k = 1; k <= n; ++k) {
    ImuSampleDouble s;
    s.time_s = k * dt;
    s.dtheta_b_rad = (omega_b + e.gyro_bias_b) * dt;
    s.dvel_b_mps = (f_b + e.accel_bias_b) * dt;
    for (int a = 0; a < 3; ++a) {
      // Random walks: increments of sigma sqrt(dt) per sample.
      s.dtheta_b_rad[a] += e.gyro_arw * std::sqrt(dt) * normal(rng);
      s.dvel_b_mps[a] += e.accel_vrw * std::sqrt(dt) * normal(rng);
    }
    imu.push_back(ToStorage(s));
  }
  return imu;
}

// Attitude error of the estimate as (yaw, pitch, roll) differences, rad.
EulerAngles EulerError(const Eigen::Quaterniond& q_estimate, const Eigen::Matrix3d& C_true) {
  const EulerAngles a = EulerFromQuaternion(q_estimate);
  const EulerAngles b = EulerFromDcm(C_true);
  return {WrapToPi(a.roll_rad - b.roll_rad), WrapToPi(a.pitch_rad - b.pitch_rad),
          WrapToPi(a.yaw_rad - b.yaw_rad)};
}

const Eigen::Matrix3d kAttitude = DcmFromEuler({2.0 * kDegToRad, -1.0 * kDegToRad, 37.0 * kDegToRad});

TEST(CoarseAlign, RecoversAnyAttitudeFromExactMeans) {
  for (const EulerAngles& e : {EulerAngles{0.0, 0.0, 0.0}, EulerAngles{0.1, -0.2, 2.5},
                               EulerAngles{-0.3, 0.25, -1.9}}) {
    const Eigen::Matrix3d C = DcmFromEuler(e);
    const Eigen::Vector3d omega = C.transpose() * geodesy::EarthRate_n(kPosition.lat_rad);
    const Eigen::Vector3d f = -C.transpose() * geodesy::Gravity_n(kPosition.lat_rad, 0.0);
    const CoarseAlignment coarse = CoarseAlign(f, omega);
    // Gravity has no East component and a North one below 1e-9 g at h = 0.
    EXPECT_NEAR(coarse.euler.roll_rad, e.roll_rad, 1e-9);
    EXPECT_NEAR(coarse.euler.pitch_rad, e.pitch_rad, 1e-9);
    EXPECT_NEAR(WrapToPi(coarse.euler.yaw_rad - e.yaw_rad), 0.0, 1e-8);
  }
}

TEST(Alignment, PerfectSensorsGiveArcsecondAttitude) {
  const std::vector<ImuSample> imu = StaticImu(kAttitude, kStatic_s, {});
  const AlignmentResult r = Align(imu, kPosition, ImuConfig{}, 0.0, kStatic_s);
  const EulerAngles err = EulerError(r.state.q_n_b, kAttitude);
  EXPECT_LT(std::abs(err.roll_rad), 0.1 * kArcsecToRad);
  EXPECT_LT(std::abs(err.pitch_rad), 0.1 * kArcsecToRad);
  EXPECT_LT(std::abs(err.yaw_rad), 1.0 * kArcsecToRad);
  EXPECT_LT(r.state.v_n_mps.norm(), 1e-6);
  EXPECT_NEAR(r.state.time_s, kStatic_s, 1e-9);
  EXPECT_EQ(r.next_imu_index, imu.size());
  // One update per 0.1 s over 780 s.
  EXPECT_NEAR(r.zero_velocity_updates, 7800, 1);
  EXPECT_EQ(r.trajectory.size(), r.history.size());
}

TEST(Alignment, GyroBiasLeavesTheHeadingErrorEpsEastOverEarthRateCosLatitude) {
  StaticImuErrors e;
  e.gyro_bias_b = Eigen::Vector3d(0.01, -0.006, 0.008) * kDphToRadps;
  const std::vector<ImuSample> imu = StaticImu(kAttitude, kStatic_s, e);
  const AlignmentResult r = Align(imu, kPosition, ImuConfig{}, 0.0, kStatic_s);
  const double eps_east = (kAttitude * e.gyro_bias_b).x();
  const double expected = eps_east / (geodesy::kEarthRate_radps * std::cos(kPosition.lat_rad));
  const EulerAngles err = EulerError(r.state.q_n_b, kAttitude);
  // Sign and size (yaw computed - yaw true = +eps_E / (Omega cos L)); 2 % covers the part of
  // the bias the filter attributes to eps_E through its prior (docs/alignment.md §3).
  ASSERT_GT(std::abs(expected), 10.0 * kArcsecToRad);
  EXPECT_NEAR(err.yaw_rad, expected, 0.02 * std::abs(expected));
  // The North gyro bias is observable at rest (it tilts the platform about North): estimated.
  const double eps_north = (kAttitude * e.gyro_bias_b).y();
  const double eps_north_estimate = (kAttitude * r.gyro_bias_b_radps).y();
  EXPECT_NEAR(eps_north_estimate, eps_north, 0.1 * std::abs(eps_north));
  // The coarse alignment has the same limit.
  EXPECT_NEAR(WrapToPi(r.coarse.euler.yaw_rad - EulerFromDcm(kAttitude).yaw_rad), expected,
              0.02 * std::abs(expected));
}

TEST(Alignment, KnownGyroBiasRemovesTheGyrocompassLimit) {
  // The same bias as above, now known (as the smoother estimates it over a drive) to within
  // sigma_k: the heading error is what is left of the bias, (eps - eps_known)_E / (Omega cos L),
  // and the limit and sigma scale down with sigma_k.
  StaticImuErrors e;
  e.gyro_bias_b = Eigen::Vector3d(0.01, -0.006, 0.008) * kDphToRadps;
  const std::vector<ImuSample> imu = StaticImu(kAttitude, kStatic_s, e);
  const Eigen::Vector3d residual_b = Eigen::Vector3d(0.0004, -0.0003, 0.0002) * kDphToRadps;
  AlignmentOptions options;
  options.known_gyro_bias_b_radps = e.gyro_bias_b - residual_b;
  options.known_gyro_bias_sigma_radps = Eigen::Vector3d::Constant(0.0005 * kDphToRadps);
  const AlignmentResult r = Align(imu, kPosition, ImuConfig{}, 0.0, kStatic_s, options);
  const double omega_h = geodesy::kEarthRate_radps * std::cos(kPosition.lat_rad);
  const double expected = (kAttitude * residual_b).x() / omega_h;
  const EulerAngles err = EulerError(r.state.q_n_b, kAttitude);
  ASSERT_GT(std::abs(expected), 1.0 * kArcsecToRad);
  EXPECT_NEAR(err.yaw_rad, expected, 0.05 * std::abs(expected));
  EXPECT_NEAR(WrapToPi(r.coarse.euler.yaw_rad - EulerFromDcm(kAttitude).yaw_rad), expected,
              0.05 * std::abs(expected));
  EXPECT_NEAR(r.heading_limit_rad, 0.0005 * kDphToRadps / omega_h, 1e-15);
  // The reported sigma is now the root sum of the smaller bias limit, the angle random walk and
  // the tilt term of ImuConfig{}'s ratings (docs/alignment.md §3): above the new limit, within
  // 25 % of that sum (measured: 1.18 x; the fine filter spends part of the 780 s converging
  // from its wide prior), and far below the turn-on limit of 0.01 deg/h.
  EXPECT_GE(r.heading_sigma_rad, r.heading_limit_rad);
  EXPECT_LE(r.heading_sigma_rad, 1.25 * r.coarse.heading_sigma_rad);
  EXPECT_LT(r.heading_sigma_rad, 0.2 * ImuConfig{}.gyro_bias_radps / omega_h);
  // The bias reported is the whole bias: the known part plus the North residual it observed
  // (to 5e-5 deg/h: 1 % of the known sigma).
  EXPECT_NEAR((kAttitude * r.gyro_bias_b_radps).y(), (kAttitude * e.gyro_bias_b).y(), 5e-5 * kDphToRadps);
  AlignmentOptions bad = options;
  bad.known_gyro_bias_sigma_radps.setZero();
  EXPECT_FALSE(bad.IsValid(nullptr));
}

TEST(Alignment, AccelerometerBiasLeavesTiltErrorsNablaOverG) {
  StaticImuErrors e;
  e.accel_bias_b = Eigen::Vector3d(40.0, -60.0, 0.0) * kMicroGToMps2;
  const Eigen::Matrix3d level_north = Eigen::Matrix3d::Identity();  // b = n: x East, y North
  const std::vector<ImuSample> imu = StaticImu(level_north, kStatic_s, e);
  const AlignmentResult r = Align(imu, kPosition, ImuConfig{}, 0.0, kStatic_s);
  const double g = -geodesy::Gravity_n(kPosition.lat_rad, kPosition.height_m).z();
  const EulerAngles err = EulerError(r.state.q_n_b, level_north);
  // f_b = [-g sin r, g sin p, g]: a bias nabla_x reads as roll -nabla_x/g, nabla_y as pitch
  // +nabla_y/g.
  EXPECT_NEAR(err.roll_rad, -e.accel_bias_b.x() / g, 0.01 * e.accel_bias_b.norm() / g);
  EXPECT_NEAR(err.pitch_rad, e.accel_bias_b.y() / g, 0.01 * e.accel_bias_b.norm() / g);
}

TEST(Alignment, HeadingSigmaReachesThePhysicalLimit) {
  const std::vector<ImuSample> imu = StaticImu(kAttitude, kStatic_s, {});
  ImuConfig config;  // 0.01 deg/h bias sigma
  const AlignmentResult r = Align(imu, kPosition, config, 0.0, kStatic_s);
  const double limit = config.gyro_bias_radps / (geodesy::kEarthRate_radps * std::cos(kPosition.lat_rad));
  EXPECT_NEAR(r.heading_limit_rad, limit, 1e-15);
  // Cannot beat the limit; after 13 min the noise part has decayed to a few per cent of it.
  EXPECT_GE(r.heading_sigma_rad, 0.999 * limit);
  EXPECT_LT(r.heading_sigma_rad, 1.05 * limit);
}

TEST(Alignment, ReportedSigmaMatchesTheSpreadOverSeeds) {
  // Biases drawn from the configured turn-on sigmas, white noise from the configured densities:
  // the normalised heading and tilt errors must have unit mean square (chi-square with 20
  // degrees of freedom: 95 % of draws within [0.48, 1.71] times 20).
  ImuConfig config;
  config.gyro_bias_radps = 0.01 * kDphToRadps;
  config.gyro_arw_radpsqrts = 0.0005 * kDpshToRadpss;
  config.accel_bias_mps2 = 50 * kMicroGToMps2;
  config.accel_vrw_mpspsqrts = 20 * kUgpsHzToMpsps;
  constexpr int kSeeds = 20;
  std::mt19937_64 rng(2024);
  std::normal_distribution<double> normal;
  double nees_heading = 0.0, nees_tilt = 0.0;
  for (int seed = 0; seed < kSeeds; ++seed) {
    StaticImuErrors e;
    for (int a = 0; a < 3; ++a) {
      e.gyro_bias_b[a] = config.gyro_bias_radps * normal(rng);
      e.accel_bias_b[a] = config.accel_bias_mps2 * normal(rng);
    }
    e.gyro_arw = config.gyro_arw_radpsqrts;
    e.accel_vrw = config.accel_vrw_mpspsqrts;
    e.seed = 100 + seed;
    // 300 s keeps the test fast; the heading is then still partly noise-limited.
    const std::vector<ImuSample> imu = StaticImu(kAttitude, 300.0, e);
    const AlignmentResult r = Align(imu, kPosition, config, 0.0, 300.0);
    // phi from the attitude error: (I - [phi x]) C_true = C_computed.
    const Eigen::Vector3d phi = -LogSO3(r.state.q_n_b.toRotationMatrix() * kAttitude.transpose());
    nees_heading += std::pow(phi.z(), 2) / r.covariance(2, 2);
    nees_tilt += 0.5 * (std::pow(phi.x(), 2) / r.covariance(0, 0) + std::pow(phi.y(), 2) / r.covariance(1, 1));
  }
  EXPECT_GT(nees_heading / kSeeds, 0.48);
  EXPECT_LT(nees_heading / kSeeds, 1.71);
  EXPECT_GT(nees_tilt / kSeeds, 0.48);
  EXPECT_LT(nees_tilt / kSeeds, 1.71);
}

TEST(Alignment, RejectsTooShortStaticPeriodAndBadOptions) {
  const std::vector<ImuSample> imu = StaticImu(kAttitude, 10.0, {});
  EXPECT_THROW(Align(imu, kPosition, ImuConfig{}, 20.0, 30.0), InputError);  // no data there
  AlignmentOptions bad;
  bad.zero_velocity_sigma_mps = 0.0;
  std::string why;
  EXPECT_FALSE(bad.IsValid(&why));
  EXPECT_FALSE(why.empty());
  EXPECT_THROW(Align(imu, kPosition, ImuConfig{}, 0.0, 10.0, bad), InputError);
}

TEST(MeanGnssPosition, AveragesTheSamplesInTheWindowWithTheirStandardError) {
  std::vector<GnssSample> gnss;
  for (int k = 0; k < 4; ++k) {
    GnssSample g;
    g.time_s = k;
    g.lat_rad = 0.5 + 1e-7 * k;
    g.lon_rad = 2.0;
    g.height_m = 10.0 + k;
    g.sigma_enu_m = Eigen::Vector3d(0.4, 0.4, 0.8);
    gnss.push_back(g);
  }
  const MeanPosition m = MeanGnssPosition(gnss, 1.0, 3.0);
  EXPECT_EQ(m.samples, 3);
  EXPECT_NEAR(m.position.lat_rad, 0.5 + 2e-7, 1e-15);
  EXPECT_NEAR(m.position.height_m, 12.0, 1e-12);
  EXPECT_NEAR(m.sigma_enu_m.x(), 0.4 / std::sqrt(3.0), 1e-12);
  EXPECT_EQ(MeanGnssPosition(gnss, 10.0, 20.0).samples, 0);
}

}  // namespace
}  // namespace ldvcal
