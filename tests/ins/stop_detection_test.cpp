// Stops found in the data (ldvcal/ins/stop_detection.h): synthetic drives with analytic motion,
// where the standing time is known exactly, and a short simulated drive with traffic-light
// stops checked against truth.csv. "Found" is the share of each true stop that a detected stop
// covers; a detected stop may never overlap motion.

#include "ldvcal/ins/stop_detection.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/geodesy/earth.h"
#include "ldvcal/sensors/janus_ldv.h"
#include "ldvcal/sim/scenario.h"
#include "ldvcal/sim/simulate.h"

namespace ldvcal {
namespace {

constexpr double kRate_hz = 100.0;
constexpr double kGnssRate_hz = 10.0;
constexpr double kLat_rad = 28.2 * kDegToRad;
constexpr double kHeight_m = 50.0;

// A level vehicle heading North (C_n_b = I, body RFU = ENU) that moves only along North with
// the acceleration a(t) = A sin(2 pi u), u = (t - t0) / T, in each move [t0, t0 + T]: its speed
// A T / (2 pi) (1 - cos 2 pi u) is > 0 inside the move and 0 at both ends, so the vehicle stands
// exactly still outside the moves.
struct Move {
  double start_s;
  double duration_s;
  double peak_accel_mps2;
};

struct SyntheticDrive {
  std::vector<Move> moves;
  double duration_s = 0.0;
  double cruise_speed_mps = 0.0;  // a constant speed on top, for the cruise tests
  bool ldv_zero = false;          // the LDV has no signal throughout (a dropout)
  bool with_gnss = true;
  double gnss_sigma_m = 0.5;
  std::vector<double> gnss_outlier_times_s;  // fixes displaced by 20 m East
  unsigned seed = 1;

  double Accel(double t) const {
    for (const Move& m : moves) {
      if (t > m.start_s && t < m.start_s + m.duration_s) {
        return m.peak_accel_mps2 * std::sin(2.0 * kPi * (t - m.start_s) / m.duration_s);
      }
    }
    return 0.0;
  }
  // Integral of Accel over (t0, t1] (exact: the cosine's antiderivative; moves do not overlap).
  double DeltaV(double t0, double t1) const {
    double dv = 0.0;
    for (const Move& m : moves) {
      const double a = std::max(t0, m.start_s), b = std::min(t1, m.start_s + m.duration_s);
      if (b <= a) continue;
      const double w = 2.0 * kPi / m.duration_s;
      dv += m.peak_accel_mps2 / w * (std::cos(w * (a - m.start_s)) - std::cos(w * (b - m.start_s)));
    }
    return dv;
  }
  double Speed(double t) const { return cruise_speed_mps + DeltaV(0.0, t); }
  // Distance North over [t0, t1]: the speed's integral by the trapezoid rule on a 1-ms grid
  // (millimetres matter nothing to a DGPS with half a metre of noise).
  double Distance(double t0, double t1) const {
    constexpr double h = 0.001;
    double s = 0.0;
    for (double u = t0; u < t1; u += h) s += 0.5 * h * (Speed(u) + Speed(std::min(t1, u + h)));
    return s;
  }
  bool Moving(double t) const { return Speed(t) > 0.0; }
};

Dataset MakeDataset(const SyntheticDrive& drive) {
  Dataset d;
  d.config.alignment.static_start_s = 0.0;
  d.config.alignment.static_end_s = 0.0;
  const ImuConfig& imu = d.config.imu;
  std::mt19937_64 rng(drive.seed);
  std::normal_distribution<double> normal;
  const double dt = 1.0 / kRate_hz;
  const Eigen::Vector3d gravity_n = geodesy::Gravity_n(kLat_rad, kHeight_m);
  const Eigen::Vector3d omega_ie_n = geodesy::EarthRate_n(kLat_rad);
  // Turn-on biases at one declared sigma.
  const Eigen::Vector3d gyro_bias = Eigen::Vector3d::Constant(imu.gyro_bias_radps);
  const Eigen::Vector3d accel_bias = Eigen::Vector3d::Constant(imu.accel_bias_mps2);
  const int n = static_cast<int>(std::lround(drive.duration_s * kRate_hz));
  for (int i = 1; i <= n; ++i) {
    const double t1 = i * dt, t0 = t1 - dt;
    ImuSampleDouble s;
    s.time_s = t1;
    // f = a - g in ENU = body (level, heading North); the acceleration is along North (Y).
    s.dvel_b_mps = (-gravity_n + accel_bias) * dt + Eigen::Vector3d(0.0, drive.DeltaV(t0, t1), 0.0);
    s.dtheta_b_rad = (omega_ie_n + gyro_bias) * dt;
    for (int k = 0; k < 3; ++k) {
      s.dvel_b_mps[k] += imu.accel_vrw_mpspsqrts * std::sqrt(dt) * normal(rng);
      s.dtheta_b_rad[k] += imu.gyro_arw_radpsqrts * std::sqrt(dt) * normal(rng);
    }
    d.imu.push_back(ToStorage(s));
    // LDV at the IMU epochs: both beams see the forward speed (SPEC §2), none below 5 cm/s.
    LdvSample l;
    l.time_s = t1;
    const double v = drive.Speed(t1);
    if (!drive.ldv_zero && v >= 0.05) {
      l.f1_hz = l.f2_hz = 2.0 * v * std::cos(d.config.ldv.design_tilt_rad) / d.config.ldv.wavelength_m;
    }
    d.ldv.samples.push_back(l);
  }
  if (drive.with_gnss) {
    const geodesy::Geodetic start{kLat_rad, 113.0 * kDegToRad, kHeight_m};
    const int m = static_cast<int>(std::lround(drive.duration_s * kGnssRate_hz));
    double distance = 0.0, t_prev = 0.0;
    for (int j = 1; j <= m; ++j) {
      const double t = j / kGnssRate_hz;
      distance += drive.Distance(t_prev, t);
      t_prev = t;
      Eigen::Vector3d enu(drive.gnss_sigma_m * normal(rng), distance + drive.gnss_sigma_m * normal(rng),
                          drive.gnss_sigma_m * normal(rng));
      for (double outlier : drive.gnss_outlier_times_s) {
        if (std::abs(outlier - t) < 1e-9) enu.x() += 20.0;
      }
      const Eigen::Vector3d dg = geodesy::GeodeticDeltaFromEnu(start.lat_rad, start.height_m, enu);
      GnssSample g;
      g.time_s = t;
      g.lat_rad = start.lat_rad + dg.x();
      g.lon_rad = start.lon_rad + dg.y();
      g.height_m = start.height_m + dg.z();
      g.sigma_enu_m = Eigen::Vector3d::Constant(drive.gnss_sigma_m);
      d.gnss.push_back(g);
    }
  }
  return d;
}

// Length of [a0, a1] inside the stops.
double Covered_s(double a0, double a1, const std::vector<StopInterval>& stops) {
  double total = 0.0;
  for (const StopInterval& s : stops) total += std::max(0.0, std::min(a1, s.end_s) - std::max(a0, s.start_s));
  return total;
}

void ExpectSorted(const std::vector<StopInterval>& stops, double min_duration_s) {
  for (std::size_t i = 0; i < stops.size(); ++i) {
    EXPECT_GE(stops[i].end_s - stops[i].start_s, min_duration_s);
    if (i > 0) {
      EXPECT_GT(stops[i].start_s, stops[i - 1].end_s);
    }
  }
}

TEST(StopDetection, FindsTheStandingTimeOfASyntheticDriveAndNothingWhileMoving) {
  SyntheticDrive drive;
  drive.moves.push_back({60.0, 20.0, 1.0});
  drive.moves.push_back({120.0, 15.0, 0.5});
  drive.duration_s = 200.0;
  const Dataset d = MakeDataset(drive);
  const StopDetectionOptions options;
  const std::vector<StopInterval> stops = DetectStops(d, options);
  ASSERT_EQ(stops.size(), 3u);
  ExpectSorted(stops, options.min_duration_s);
  // Each true stop found to within the guard and the window's onset lag: 2 x 0.2 s of the guard
  // and well under 0.5 s more (an accelerometer-only onset of 1 m/s^2 peak over 20 s).
  const double rest[3][2] = {{0.0, 60.0}, {80.0, 120.0}, {135.0, 200.0}};
  for (const auto& r : rest) {
    SCOPED_TRACE(r[0]);
    EXPECT_GT(Covered_s(r[0], r[1], stops), r[1] - r[0] - 1.0);
  }
  // No stop while moving, not even at the slow start and end of a move.
  for (const StopInterval& s : stops) {
    for (double t = s.start_s; t <= s.end_s; t += 0.001) ASSERT_FALSE(drive.Moving(t)) << t;
  }
}

TEST(StopDetection, WithoutGuardAndMinimumTheEdgesAreWithinAFewTenthsOfASecond) {
  // The windows alone place the edges of a stop: without the guard the found stop must reach
  // nearly the whole standing time; the guard is what keeps the edges off the motion.
  SyntheticDrive drive;
  drive.moves.push_back({30.0, 10.0, 1.0});
  drive.duration_s = 80.0;
  const Dataset d = MakeDataset(drive);
  StopDetectionOptions options;
  options.edge_guard_s = 0.0;
  const std::vector<StopInterval> stops = DetectStops(d, options);
  ASSERT_EQ(stops.size(), 2u);
  EXPECT_NEAR(stops[0].end_s, 30.0, 0.3);
  EXPECT_NEAR(stops[1].start_s, 40.0, 0.3);
}

TEST(StopDetection, LdvDopplerVetoesAQuietImu) {
  // A cruise at 10 m/s on a perfectly smooth road: the IMU alone cannot tell it from rest, the
  // LDV's Doppler can.
  SyntheticDrive drive;
  drive.cruise_speed_mps = 10.0;
  drive.duration_s = 60.0;
  drive.with_gnss = false;
  EXPECT_TRUE(DetectStops(MakeDataset(drive)).empty());
}

TEST(StopDetection, DgpsVetoesAQuietImuInAnLdvDropout) {
  // The same cruise with the LDV lost (no Doppler signal): the DGPS track shows the motion.
  SyntheticDrive drive;
  drive.cruise_speed_mps = 10.0;
  drive.duration_s = 60.0;
  drive.ldv_zero = true;
  EXPECT_TRUE(DetectStops(MakeDataset(drive)).empty());
  // Even at walking pace (1.5 m/s: 60 m over the minute, 40 m between the thirds' medians).
  drive.cruise_speed_mps = 1.5;
  EXPECT_TRUE(DetectStops(MakeDataset(drive)).empty());
}

TEST(StopDetection, ImuVetoesAnLdvWithoutSignal) {
  // LDV silent throughout (a dropout), the IMU sees the moves: the moves are no stops.
  SyntheticDrive drive;
  drive.moves.push_back({30.0, 20.0, 1.0});
  drive.duration_s = 80.0;
  drive.ldv_zero = true;
  drive.with_gnss = false;
  const std::vector<StopInterval> stops = DetectStops(MakeDataset(drive));
  ASSERT_EQ(stops.size(), 2u);
  EXPECT_LT(stops[0].end_s, 30.0);
  EXPECT_GT(stops[1].start_s, 50.0);
}

TEST(StopDetection, DgpsOutliersDoNotBreakAStop) {
  SyntheticDrive drive;
  drive.duration_s = 60.0;
  // Wrong fixes 20 m off, in the first and last thirds (where the medians are taken).
  drive.gnss_outlier_times_s = {2.0, 5.0, 10.0, 45.0, 50.0, 55.0};
  const std::vector<StopInterval> stops = DetectStops(MakeDataset(drive));
  ASSERT_EQ(stops.size(), 1u);
  EXPECT_GT(stops[0].end_s - stops[0].start_s, 59.0);
}

TEST(StopDetection, AnImuNoisierThanDeclaredIsNotAtRest) {
  // The variance test is against the declared noise: a declaration 10x too optimistic makes
  // the true noise 10x the threshold's sigma, so nothing is quiet (a mis-declared IMU loses
  // its stops rather than inventing them).
  SyntheticDrive drive;
  drive.duration_s = 30.0;
  Dataset d = MakeDataset(drive);
  d.config.imu.accel_vrw_mpspsqrts /= 10.0;
  d.config.imu.gyro_arw_radpsqrts /= 10.0;
  StopDetectionOptions options;
  options.min_accel_noise_mps2 = 0.0;
  options.min_gyro_noise_radps = 0.0;
  EXPECT_TRUE(DetectStops(d, options).empty());
  EXPECT_EQ(DetectStops(MakeDataset(drive), options).size(), 1u);
}

TEST(StopDetection, GapsInTheImuDataSplitAStop) {
  SyntheticDrive drive;
  drive.duration_s = 60.0;
  Dataset d = MakeDataset(drive);
  // Remove 20 s..25 s of IMU data.
  d.imu.erase(std::remove_if(d.imu.begin(), d.imu.end(),
                             [](const ImuSample& s) { return s.time_s > 20.0 && s.time_s < 25.0; }),
              d.imu.end());
  const std::vector<StopInterval> stops = DetectStops(d);
  ASSERT_EQ(stops.size(), 2u);
  EXPECT_LT(stops[0].end_s, 20.0);
  EXPECT_GT(stops[1].start_s, 25.0);
}

TEST(StopDetection, ShortStopsAreNotReportedAndEmptyDataGiveNone) {
  SyntheticDrive drive;
  drive.moves.push_back({2.0, 10.0, 1.0});
  drive.moves.push_back({14.0, 10.0, 1.0});  // 2 s at rest between them
  drive.duration_s = 40.0;
  const std::vector<StopInterval> stops = DetectStops(MakeDataset(drive));
  for (const StopInterval& s : stops) EXPECT_GT(s.start_s, 24.0);
  EXPECT_TRUE(DetectStops(Dataset{}).empty());
}

TEST(StopDetectionOptions, DefaultsAreValidAndBadValuesAreRejected) {
  StopDetectionOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  auto expect_invalid = [](StopDetectionOptions bad) {
    std::string reason;
    EXPECT_FALSE(bad.IsValid(&reason));
    EXPECT_FALSE(reason.empty());
    EXPECT_THROW(DetectStops(Dataset{}, bad), InputError);
  };
  o.window_s = 0.0;
  expect_invalid(o);
  o = {};
  o.noise_multiple = -1.0;
  expect_invalid(o);
  o = {};
  o.ldv_max_speed_mps = 0.0;
  expect_invalid(o);
  o = {};
  o.edge_guard_s = std::nan("");
  expect_invalid(o);
  o = {};
  o.gnss_motion_sigmas = 0.0;
  expect_invalid(o);
}

// A short simulated drive with three traffic-light stops (the simulator's jolts, body
// response, sensor errors and 5 cm/s LDV threshold), checked against truth.csv.
TEST(StopDetection, FindsTheStopsOfASimulatedDriveAgainstTheTruth) {
  sim::Scenario s = sim::PaperSimScenario();
  using sim::DriveSegment;
  using sim::SegmentType;
  auto segment = [](SegmentType type, double duration_s, double to_mps, double accel_mps2) {
    DriveSegment g;
    g.type = type;
    g.duration_s = duration_s;
    g.speed_mps = to_mps;
    g.accel_mps2 = accel_mps2;
    return g;
  };
  s.drive.segments = {segment(SegmentType::kStop, 60, 0, 1),   segment(SegmentType::kSpeed, 0, 15, 1),
                      segment(SegmentType::kCruise, 20, 0, 1), segment(SegmentType::kSpeed, 0, 0, 1.5),
                      segment(SegmentType::kStop, 20, 0, 1),   segment(SegmentType::kSpeed, 0, 10, 1),
                      segment(SegmentType::kCruise, 10, 0, 1), segment(SegmentType::kSpeed, 0, 0, 1.5),
                      segment(SegmentType::kStop, 30, 0, 1),   segment(SegmentType::kSpeed, 0, 15, 1),
                      segment(SegmentType::kCruise, 20, 0, 1)};
  sim::SimulationOptions sim_options;
  sim_options.threads = 2;
  const Dataset d = sim::Simulate(s, 7, {}, nullptr, sim_options);
  const std::vector<StopInterval> stops = DetectStops(d);
  ASSERT_EQ(stops.size(), 3u);
  // Truth: standing where the IMU's speed is 0 (the simulator's stops are exactly at rest).
  double standing = 0.0, found = 0.0;
  for (std::size_t i = 1; i < d.truth.size(); ++i) {
    const double a0 = d.truth[i - 1].time_s, a1 = d.truth[i].time_s;
    const double speed = std::max(d.truth[i - 1].v_n_mps.norm(), d.truth[i].v_n_mps.norm());
    const double covered = Covered_s(a0, a1, stops);
    if (speed < 1e-6) {
      standing += a1 - a0;
      found += covered;
    } else {
      ASSERT_EQ(covered, 0.0) << "false stop at " << a1 << " s, speed " << speed << " m/s";
    }
  }
  // 110 s standing; the guard costs 0.4 s per stop: >= 98.5 % found.
  EXPECT_NEAR(standing, 110.0, 1.0);
  EXPECT_GT(found / standing, 0.985);
}

}  // namespace
}  // namespace ldvcal
