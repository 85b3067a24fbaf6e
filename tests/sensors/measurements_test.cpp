#include "ldvcal/sensors/measurements.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "ldvcal/core/units.h"
#include "ldvcal/geodesy/earth.h"

namespace ldvcal {
namespace {

// The sensors' own output quanta that float storage must stay far below (measurements.h): a
// ring-laser gyro's pulse is ~1 urad, a navigation-grade accelerometer's ~1e-5 m/s.
constexpr double kRingLaserGyroQuantum_rad = 1e-6;
constexpr double kAccelerometerQuantum_mps = 1e-5;
constexpr double kImuRate_hz = 100.0;
// The paper's gyro angle random walk (paper-sim scenario, 0.0005 deg/sqrt(h)).
constexpr double kPaperGyroArw_dpsh = 0.0005;

double StorageError(double value) { return std::abs(static_cast<double>(static_cast<float>(value)) - value); }

TEST(Measurements, SinglePrecisionKeepsTheSensorsQuantum) {
  // A 0.3 rad/s turn's 10-ms angle increment and 1 g's velocity increment.
  const double turn_increment_rad = 0.3 / kImuRate_hz;
  const double one_g_increment_mps = kStandardGravity_mps2 / kImuRate_hz;
  EXPECT_LE(StorageError(turn_increment_rad), kSampleRelativeRounding * turn_increment_rad);
  EXPECT_LE(StorageError(turn_increment_rad), 2e-10);  // the header's "~2e-10 rad"
  EXPECT_LT(StorageError(turn_increment_rad), 1e-3 * kRingLaserGyroQuantum_rad);
  EXPECT_LE(StorageError(one_g_increment_mps), kSampleRelativeRounding * one_g_increment_mps);
  EXPECT_LT(StorageError(one_g_increment_mps), 1e-3 * kAccelerometerQuantum_mps);
  // The Earth rate at rest (the smallest increments the alignment sums): ~1e-13 rad a sample.
  const double earth_increment_rad = geodesy::kEarthRate_radps / kImuRate_hz;
  EXPECT_LE(StorageError(earth_increment_rad), kSampleRelativeRounding * earth_increment_rad);
  // A 25-MHz Doppler frequency keeps ~1.5 Hz: 6e-8 of the speed.
  const double doppler_hz = 25e6;
  EXPECT_LE(StorageError(doppler_hz), kSampleRelativeRounding * doppler_hz);
  EXPECT_LE(StorageError(doppler_hz), 2.0);

  // As a random error, half an ulp uniform (sigma = ulp / sqrt(12)) per sample of the turn:
  // an angle random walk ulp / sqrt(12) * sqrt(rate). It stays below 1% of the paper's gyro
  // (it is ~2.3e-6 deg/sqrt(h) in this turn, far less on a straight).
  const float stored = static_cast<float>(turn_increment_rad);
  const double ulp_rad = static_cast<double>(std::nextafter(stored, 1.0F) - stored);
  const double arw_dpsh = ulp_rad / std::sqrt(12.0) * std::sqrt(kImuRate_hz) / kDpshToRadpss;
  EXPECT_LT(arw_dpsh, 1e-2 * kPaperGyroArw_dpsh);

  // The stated bound holds for any value of the samples' range (round to nearest).
  std::mt19937_64 engine(11);
  std::uniform_real_distribution<double> log10_value(-12.0, 8.0);
  for (int i = 0; i < 100000; ++i) {
    const double value = std::pow(10.0, log10_value(engine));
    ASSERT_LE(StorageError(value), kSampleRelativeRounding * value) << value;
  }
}

TEST(Measurements, StorageHalvesTheSamples) {
  // The memory the change is for (docs/smoother.md §9): 56 -> 32 and 32 -> 24 bytes, and 16 with
  // LdvSample's union of f1_hz and speed_mps.
  EXPECT_EQ(sizeof(ImuSample), 32u);
  EXPECT_EQ(sizeof(LdvSample), 16u);
}

TEST(Measurements, WideningIsExactAndRoundingHappensOnce) {
  ImuSampleDouble exact;
  exact.time_s = 345600.01;
  exact.dtheta_b_rad = Eigen::Vector3d(3e-3, -7.292115e-7, 1.0 / 3.0);
  exact.dvel_b_mps = Eigen::Vector3d(0.0980665, -0.0, 1e-30);
  const ImuSample stored = ToStorage(exact);
  EXPECT_EQ(stored.time_s, exact.time_s);  // times stay double
  EXPECT_EQ(stored.dtheta_b_rad, exact.dtheta_b_rad.cast<float>());
  EXPECT_TRUE(std::signbit(stored.dvel_b_mps.y()));
  // Widening and storing again gives the same bits.
  const ImuSample again = ToStorage(ToDouble(stored));
  EXPECT_EQ(again.dtheta_b_rad, stored.dtheta_b_rad);
  EXPECT_EQ(again.dvel_b_mps, stored.dvel_b_mps);
  for (int k = 0; k < 3; ++k) {
    EXPECT_LE(std::abs(ToDouble(stored).dtheta_b_rad[k] - exact.dtheta_b_rad[k]),
              kSampleRelativeRounding * std::abs(exact.dtheta_b_rad[k]));
  }
}

}  // namespace
}  // namespace ldvcal
