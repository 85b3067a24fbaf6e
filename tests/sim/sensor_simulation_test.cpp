// The sensor models against the physics the estimators assume (SPEC §2, paper eqs. 6, 11, 12)
// and their noise against the scenario's figures, with honest statistical bounds: each check
// allows 4 standard errors of the estimate, so a correct model fails with probability < 1e-4.

#include <gtest/gtest.h>

#include <cmath>

#include "ldvcal/core/units.h"
#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/geodesy/earth.h"
#include "ldvcal/math/rotation.h"
#include "ldvcal/sensors/janus_ldv.h"
#include "ldvcal/sim/gnss_simulation.h"
#include "ldvcal/sim/imu_errors.h"
#include "ldvcal/sim/ldv_simulation.h"
#include "ldvcal/sim/random.h"
#include "ldvcal/sim/road_trajectory.h"
#include "ldvcal/sim/simulate.h"
#include "sim_test_support.h"

namespace ldvcal::sim {
namespace {

using testing::MomentsOf;

constexpr double kSigmas = 4.0;  // tolerance of every statistical check, in standard errors

Eigen::Matrix3d TruthAttitude(const TruthSample& row) {
  return DcmFromEuler({row.roll_rad, row.pitch_rad, row.yaw_rad});
}

// The simulator stores the frequencies in single precision, rounded once (measurements.h): each
// check below allows that rounding, 2^-24 of the value, on top of its own tolerance.
constexpr double kStorage = kSampleRelativeRounding;

double Janus(const LdvSample& s, const LdvScenario& ldv) {
  return JanusSpeed_mps(static_cast<double>(s.f1_hz), static_cast<double>(s.f2_hz), ldv.wavelength_m,
                        ldv.design_tilt_rad);
}

// A level road without jolts or body motion (only turns and speed changes).
Scenario LevelCalmScenario() {
  Scenario s = testing::ShortScenario();
  s.drive.grade_changes.clear();
  s.drive.body = {};
  return WithPerfectSensors(s);
}

TEST(LdvSimulation, FrequenciesAreTheBeamModelOfTheTruth) {
  // Zero lever arm: the LDV sees the IMU's own velocity, so f1, f2 follow from truth.csv alone:
  // v_m = C_m_b C_b_n v_n with C_b_m from truth.yaml, then SPEC §2's beam model.
  Scenario s = WithPerfectSensors(testing::WithJolts(testing::ShortScenario()));
  s.ldv.lever_arm_b_m.setZero();
  s.misalignment = {1.0 * kDegToRad, 0.5 * kDegToRad, 0.3 * kDegToRad};
  s.ldv.tilt_error_beam1_rad = 1.2 * kDegToRad;
  s.ldv.tilt_error_beam2_rad = 0.7 * kDegToRad;
  const Dataset data = Simulate(s, 3);
  const Eigen::Matrix3d C_b_m = DcmFromEuler({data.truth_values.at("roll_misalignment_deg") * kDegToRad,
                                              data.truth_values.at("pitch_misalignment_deg") * kDegToRad,
                                              data.truth_values.at("heading_misalignment_deg") * kDegToRad});
  const JanusBeams beams{s.ldv.wavelength_m,
                         (70.0 + data.truth_values.at("tilt_error_beam1_deg")) * kDegToRad,
                         (70.0 + data.truth_values.at("tilt_error_beam2_deg")) * kDegToRad};
  ASSERT_EQ(data.ldv.samples.size(), data.truth.size());
  int moving = 0;
  for (std::size_t k = 0; k < data.truth.size(); ++k) {
    const TruthSample& truth = data.truth[k];
    const LdvSample& ldv = data.ldv.samples[k];
    ASSERT_EQ(ldv.time_s, truth.time_s);
    const Eigen::Vector3d v_m = (TruthAttitude(truth) * C_b_m).transpose() * truth.v_n_mps;
    const Eigen::Vector2d f = DopplerFrequencies_hz(v_m, beams);
    EXPECT_NEAR(ldv.f1_hz, f[0], (1e-9 + kStorage) * std::abs(f[0]) + 1e-6) << "t " << truth.time_s;
    EXPECT_NEAR(ldv.f2_hz, f[1], (1e-9 + kStorage) * std::abs(f[1]) + 1e-6) << "t " << truth.time_s;
    if (f[0] > 0.0) ++moving;
  }
  EXPECT_GT(moving, 5000);
}

TEST(LdvSimulation, LeverArmAddsTheRotationOfTheBody) {
  // With the LDV 0.8 m ahead of and 0.3 m below the IMU, v_ldv = v + C_n_b (omega_eb x l). The
  // body rate is taken here from the truth attitude by central differences (O(dt^2), about
  // 1e-4 m/s under these jolts), independent of the simulator's analytic rates.
  Scenario s = WithPerfectSensors(testing::WithJolts(testing::ShortScenario()));
  s.ldv.lever_arm_b_m = Eigen::Vector3d(0.0, 0.8, -0.3);
  const Dataset data = Simulate(s, 3);
  const JanusBeams beams{s.ldv.wavelength_m, s.ldv.design_tilt_rad, s.ldv.design_tilt_rad};
  const double hz_per_mps = 2.0 / s.ldv.wavelength_m;
  double worst_without_lever_mps = 0.0;
  for (std::size_t k = 1; k + 1 < data.truth.size(); ++k) {
    const TruthSample& t = data.truth[k];
    const double dt = data.truth[k + 1].time_s - data.truth[k - 1].time_s;
    const Eigen::Matrix3d C_n_b = TruthAttitude(t);
    const Eigen::Vector3d omega_nb_b =
        LogSO3(TruthAttitude(data.truth[k - 1]).transpose() * TruthAttitude(data.truth[k + 1])) / dt;
    const Eigen::Vector3d omega_en_n = geodesy::TransportRate_n(t.lat_rad, t.height_m, t.v_n_mps);
    const Eigen::Vector3d omega_eb_b = omega_nb_b + C_n_b.transpose() * omega_en_n;
    const Eigen::Vector3d v_ldv_n = t.v_n_mps + C_n_b * omega_eb_b.cross(s.ldv.lever_arm_b_m);
    const Eigen::Vector3d v_m = C_n_b.transpose() * v_ldv_n;  // C_b_m = I here
    const Eigen::Vector2d f = DopplerFrequencies_hz(v_m, beams);
    EXPECT_NEAR(data.ldv.samples[k].f1_hz, f[0], 3e-4 * hz_per_mps) << "t " << t.time_s;
    EXPECT_NEAR(data.ldv.samples[k].f2_hz, f[1], 3e-4 * hz_per_mps) << "t " << t.time_s;
    const Eigen::Vector2d f_imu = DopplerFrequencies_hz(C_n_b.transpose() * t.v_n_mps, beams);
    worst_without_lever_mps = std::max(worst_without_lever_mps, std::abs(f_imu[0] - f[0]) / hz_per_mps);
  }
  // ... and the lever arm matters: ignoring it would be off by far more than the tolerance.
  EXPECT_GT(worst_without_lever_mps, 0.01);
}

TEST(LdvSimulation, JanusSpeedIsTheAlongRoadSpeedOnALevelCalmRoad) {
  // Level road, no jolts, perfect sensors: eq. 11 gives the speed along the road, also in the
  // turns (the lever arm's turning velocity is lateral, outside the beams' plane). What is
  // left is the Earth's curvature under the 0.3 m lever arm, v * 0.3 / R ~ 1e-6 m/s.
  Scenario s = LevelCalmScenario();
  s.ldv.lever_arm_b_m = Eigen::Vector3d(0.0, 0.8, -0.3);
  const Dataset data = Simulate(s, 1);
  const RoadTrajectory road(s.drive, Eigen::Matrix3d::Identity());
  for (const LdvSample& sample : data.ldv.samples) {
    const double v = road.Road(sample.time_s).speed_mps;
    EXPECT_NEAR(Janus(sample, s.ldv), v, 1e-6 + kStorage * v) << sample.time_s;
  }
}

TEST(LdvSimulation, TiltErrorReadsLowByTanThetaTimesTheError) {
  Scenario s = LevelCalmScenario();
  s.ldv.tilt_error_beam1_rad = s.ldv.tilt_error_beam2_rad = 1.0 * kDegToRad;
  const Dataset data = Simulate(s, 1);
  const RoadTrajectory road(s.drive, Eigen::Matrix3d::Identity());
  const double theta = s.ldv.design_tilt_rad, d = 1.0 * kDegToRad;
  int checked = 0;
  for (const LdvSample& sample : data.ldv.samples) {
    const double v = road.Road(sample.time_s).speed_mps;
    if (v < 1.0) continue;
    const double relative = Janus(sample, s.ldv) / v - 1.0;
    // Exact: cos(theta + d) / cos(theta) - 1; to first order -tan(theta) d (SPEC §2).
    EXPECT_NEAR(relative, std::cos(theta + d) / std::cos(theta) - 1.0,
                1e-9 + kStorage * std::cos(theta + d) / std::cos(theta));
    EXPECT_NEAR(relative, -std::tan(theta) * d, 0.01 * std::tan(theta) * d);
    ++checked;
  }
  EXPECT_GT(checked, 5000);
}

TEST(LdvSimulation, UnderJoltsSingleBeamFollowsEq6AndJanusEq12) {
  // The body pitches by dtheta about the level road and heaves at v_z (no roll, zero lever
  // arm): a single beam reads v' with eq. 6's relative error, the Janus pair eq. 12's.
  Scenario s = WithPerfectSensors(testing::WithJolts(testing::ShortScenario(), 0.5, 0.0, 0.02));
  s.drive.grade_changes.clear();
  s.drive.body.roll_per_lateral_accel_rad_per_mps2 = 0.0;  // no roll in the turns either
  s.ldv.lever_arm_b_m.setZero();
  const Dataset data = Simulate(s, 1);
  const RoadTrajectory road(s.drive, Eigen::Matrix3d::Identity());
  const double theta = s.ldv.design_tilt_rad;
  double single_rms = 0.0, janus_rms = 0.0;
  int n = 0;
  for (const LdvSample& sample : data.ldv.samples) {
    const RoadState r = road.Road(sample.time_s);
    if (r.speed_mps < 2.0) continue;
    const double dth = r.body_pitch_rad, ratio = r.heave_rate_mps / r.speed_mps;
    // Eq. 6 with its signs: cos dth + tan th sin dth - (v_z/v_y)(tan th cos dth - sin dth) - 1.
    const double eq6 = std::cos(dth) + std::tan(theta) * std::sin(dth) -
                       ratio * (std::tan(theta) * std::cos(dth) - std::sin(dth)) - 1.0;
    const double single =
        SingleBeamSpeed_mps(static_cast<double>(sample.f1_hz), s.ldv.wavelength_m, theta) / r.speed_mps - 1.0;
    EXPECT_NEAR(single, eq6, 1e-9 + kStorage * (1.0 + std::abs(eq6))) << sample.time_s;  // relative to f
    const double janus = Janus(sample, s.ldv) / r.speed_mps - 1.0;
    EXPECT_NEAR(janus, std::sqrt(1.0 + ratio * ratio) - 1.0, 1e-9 + kStorage * std::sqrt(1.0 + ratio * ratio))
        << sample.time_s;  // eq. 12
    single_rms += single * single;
    janus_rms += janus * janus;
    ++n;
  }
  ASSERT_GT(n, 5000);
  // Paper Fig. 7: the Janus pair is far smoother than one beam.
  EXPECT_GT(std::sqrt(single_rms / n), 100.0 * std::sqrt(janus_rms / n));
}

TEST(LdvSimulation, NoSignalAtRestOrBelowTheTrackableSpeedAndNeverNegative) {
  const Scenario s = testing::ShortScenario();  // noisy, with the 5 cm/s threshold
  const RoadTrajectory road(s.drive, Eigen::Matrix3d::Identity());
  std::vector<double> times;
  for (double t = 0.01; t < road.end_time_s(); t += 0.01) times.push_back(t);
  const LdvSeries series = SimulateLdv(road, times, s.ldv, 5);
  int below = 0, above = 0;
  for (const LdvSample& sample : series.samples) {
    EXPECT_GE(sample.f1_hz, 0.0);
    EXPECT_GE(sample.f2_hz, 0.0);
    const double v = road.Road(sample.time_s).speed_mps;
    if (v < s.ldv.min_trackable_speed_mps) {
      EXPECT_EQ(sample.f1_hz, 0.0) << sample.time_s;
      EXPECT_EQ(sample.f2_hz, 0.0) << sample.time_s;
      ++below;
    } else {
      EXPECT_GT(sample.f1_hz + sample.f2_hz, 0.0);
      ++above;
    }
  }
  EXPECT_GT(below, 2000);  // the static start and the final stop
  EXPECT_GT(above, 5000);
}

TEST(LdvSimulation, NoiseIsWhiteIndependentPerBeamAndGivesTheScenariosSpeedNoise) {
  const Scenario s = testing::ShortScenario(1.0);
  const RoadTrajectory road(s.drive, Eigen::Matrix3d::Identity());
  std::vector<double> times;
  for (double t = 0.01; t < road.end_time_s(); t += 0.01) times.push_back(t);
  LdvScenario clean_ldv = s.ldv;
  clean_ldv.velocity_noise_mps = 0.0;
  const LdvSeries noisy = SimulateLdv(road, times, s.ldv, 11), clean = SimulateLdv(road, times, clean_ldv, 11);
  std::vector<double> speed_error, e1, e2;
  for (std::size_t k = 0; k < times.size(); ++k) {
    if (road.Road(times[k]).speed_mps < 1.0) continue;  // far from the |f| fold at 0
    speed_error.push_back(Janus(noisy.samples[k], s.ldv) - Janus(clean.samples[k], s.ldv));
    e1.push_back(noisy.samples[k].f1_hz - clean.samples[k].f1_hz);
    e2.push_back(noisy.samples[k].f2_hz - clean.samples[k].f2_hz);
  }
  const std::size_t n = speed_error.size();
  ASSERT_GT(n, 8000u);
  const testing::Moments v = MomentsOf(speed_error), m1 = MomentsOf(e1), m2 = MomentsOf(e2);
  const double se_sd = 1.0 / std::sqrt(2.0 * n);  // relative standard error of a sample sd
  EXPECT_NEAR(v.sd / s.ldv.velocity_noise_mps, 1.0, kSigmas * se_sd);
  EXPECT_NEAR(v.mean, 0.0, kSigmas * s.ldv.velocity_noise_mps / std::sqrt(n));
  const double sigma_f = FrequencyNoise_hz(s.ldv.velocity_noise_mps, s.ldv.wavelength_m, s.ldv.design_tilt_rad);
  EXPECT_NEAR(m1.sd / sigma_f, 1.0, kSigmas * se_sd);
  EXPECT_NEAR(m2.sd / sigma_f, 1.0, kSigmas * se_sd);
  double cross = 0.0, lag1 = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    cross += (e1[k] - m1.mean) * (e2[k] - m2.mean);
    if (k + 1 < n) lag1 += (e1[k] - m1.mean) * (e1[k + 1] - m1.mean);
  }
  // Correlations of independent white sequences: standard error 1/sqrt(n).
  EXPECT_NEAR(cross / ((n - 1) * m1.sd * m2.sd), 0.0, kSigmas / std::sqrt(n));
  EXPECT_NEAR(lag1 / ((n - 1) * m1.sd * m1.sd), 0.0, kSigmas / std::sqrt(n));
}

TEST(GnssSimulation, AntennaIsTheLeverArmAwayAndItsNoiseHasTheScenariosSigma) {
  Scenario s = testing::ShortScenario();
  s.gnss.lever_arm_b_m = Eigen::Vector3d(0.3, 0.5, 1.2);
  s.gnss.sigma_enu_m = Eigen::Vector3d(0.5, 0.4, 1.0);
  s.drive.segments.push_back(testing::StopFor(1500.0));  // long enough for tight statistics
  const Eigen::Matrix3d C_b_m = s.misalignment.C_b_m();
  const RoadTrajectory road(s.drive, C_b_m);
  const std::vector<GnssSample> clean = SimulateGnss(road, s.gnss, Eigen::Vector3d::Zero(), 9);
  const std::vector<GnssSample> noisy = SimulateGnss(road, s.gnss, s.gnss.sigma_enu_m, 9);
  ASSERT_EQ(clean.size(), noisy.size());
  ASSERT_NEAR(clean.back().time_s, road.end_time_s(), 1e-9);
  std::vector<double> error[3];
  for (std::size_t k = 0; k < clean.size(); ++k) {
    // The clean antenna is exactly |l| from the IMU, in the direction C_n_b l (checked in ECEF).
    const KinematicState state = road.At(clean[k].time_s);
    const Eigen::Vector3d r_imu = geodesy::EcefFromGeodetic(state.position);
    const Eigen::Vector3d r_antenna =
        geodesy::EcefFromGeodetic({clean[k].lat_rad, clean[k].lon_rad, clean[k].height_m});
    const geodesy::LocalEnu local(state.position);
    const Eigen::Vector3d lever_n = local.Forward({clean[k].lat_rad, clean[k].lon_rad, clean[k].height_m});
    EXPECT_NEAR((r_antenna - r_imu).norm(), s.gnss.lever_arm_b_m.norm(), 1e-8);
    EXPECT_LT((lever_n - state.C_n_b * s.gnss.lever_arm_b_m).norm(), 1e-8);
    EXPECT_EQ(noisy[k].sigma_enu_m, s.gnss.sigma_enu_m);
    const geodesy::LocalEnu at_clean({clean[k].lat_rad, clean[k].lon_rad, clean[k].height_m});
    const Eigen::Vector3d d = at_clean.Forward({noisy[k].lat_rad, noisy[k].lon_rad, noisy[k].height_m});
    for (int i = 0; i < 3; ++i) error[i].push_back(d[i]);
  }
  const std::size_t n = clean.size();
  for (int i = 0; i < 3; ++i) {
    const testing::Moments m = MomentsOf(error[i]);
    EXPECT_NEAR(m.sd / s.gnss.sigma_enu_m[i], 1.0, kSigmas / std::sqrt(2.0 * n)) << "axis " << i;
    EXPECT_NEAR(m.mean, 0.0, kSigmas * s.gnss.sigma_enu_m[i] / std::sqrt(n)) << "axis " << i;
  }
}

TEST(ImuErrors, IncrementNoiseHasTheArwAndVrwAndTheBiasesAreAdded) {
  // Two runs of the same drive and seed: with errors, and with perfect sensors (same mount).
  // Their difference is bias * dt + noise; the noise must have ARW sqrt(dt), VRW sqrt(dt).
  Scenario noisy = testing::ShortScenario(180.0);
  noisy.misalignment = {1.0 * kDegToRad, 0.5 * kDegToRad, 0.3 * kDegToRad};
  Scenario perfect = noisy;
  perfect.perfect_sensors = true;
  const Dataset a = Simulate(noisy, 21), b = Simulate(perfect, 21);
  ASSERT_EQ(a.imu.size(), b.imu.size());
  const double dt = 1.0 / noisy.imu.rate_hz;
  const ImuErrors errors = DrawImuErrors(noisy.imu, 21);
  const char* axes[3] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(a.truth_values.at(std::string("gyro_bias_") + axes[i] + "_dph"),
                errors.gyro_bias_radps[i] / kDphToRadps, 1e-12);
    EXPECT_NEAR(a.truth_values.at(std::string("accel_bias_") + axes[i] + "_ug"),
                errors.accel_bias_mps2[i] / kMicroGToMps2, 1e-9);
    std::vector<double> gyro, accel;
    for (std::size_t k = 0; k < a.imu.size(); ++k) {
      gyro.push_back(a.imu[k].dtheta_b_rad[i] - b.imu[k].dtheta_b_rad[i] - errors.gyro_bias_radps[i] * dt);
      accel.push_back(a.imu[k].dvel_b_mps[i] - b.imu[k].dvel_b_mps[i] - errors.accel_bias_mps2[i] * dt);
    }
    const std::size_t n = gyro.size();
    const testing::Moments g = MomentsOf(gyro), f = MomentsOf(accel);
    const double arw = noisy.imu.gyro_arw_radpsqrts, vrw = noisy.imu.accel_vrw_mpspsqrts;
    EXPECT_NEAR(g.sd / (arw * std::sqrt(dt)), 1.0, kSigmas / std::sqrt(2.0 * n)) << "gyro " << axes[i];
    EXPECT_NEAR(f.sd / (vrw * std::sqrt(dt)), 1.0, kSigmas / std::sqrt(2.0 * n)) << "accel " << axes[i];
    EXPECT_NEAR(g.mean, 0.0, kSigmas * arw * std::sqrt(dt / n)) << "gyro " << axes[i];
    EXPECT_NEAR(f.mean, 0.0, kSigmas * vrw * std::sqrt(dt / n)) << "accel " << axes[i];
  }
  // The truth is the same drive: the seed does not change it.
  EXPECT_EQ(a.truth.back().lat_rad, b.truth.back().lat_rad);
}

TEST(ImuErrors, TurnOnBiasesAreDrawnWithTheirSigmaOrFixed) {
  ImuScenario imu;  // 0.01 deg/h, 50 ug
  imu.gyro_bias_radps.reset();
  imu.accel_bias_mps2.reset();
  constexpr int kSeeds = 4000;
  std::vector<double> gyro[3], accel[3];
  for (int seed = 0; seed < kSeeds; ++seed) {
    const ImuErrors e = DrawImuErrors(imu, static_cast<std::uint64_t>(seed));
    for (int i = 0; i < 3; ++i) {
      gyro[i].push_back(e.gyro_bias_radps[i]);
      accel[i].push_back(e.accel_bias_mps2[i]);
    }
  }
  for (int i = 0; i < 3; ++i) {
    const testing::Moments g = MomentsOf(gyro[i]), a = MomentsOf(accel[i]);
    EXPECT_NEAR(g.sd / imu.gyro_bias_sigma_radps, 1.0, kSigmas / std::sqrt(2.0 * kSeeds));
    EXPECT_NEAR(a.sd / imu.accel_bias_sigma_mps2, 1.0, kSigmas / std::sqrt(2.0 * kSeeds));
    EXPECT_NEAR(g.mean, 0.0, kSigmas * imu.gyro_bias_sigma_radps / std::sqrt(kSeeds));
    EXPECT_NEAR(a.mean, 0.0, kSigmas * imu.accel_bias_sigma_mps2 / std::sqrt(kSeeds));
  }
  // Fixing the gyro bias leaves the accelerometer's draw as it was.
  ImuScenario fixed = imu;
  fixed.gyro_bias_radps = Eigen::Vector3d(1e-7, 2e-7, 3e-7);
  const ImuErrors e = DrawImuErrors(fixed, 42), e_free = DrawImuErrors(imu, 42);
  EXPECT_EQ(e.gyro_bias_radps, *fixed.gyro_bias_radps);
  EXPECT_EQ(e.accel_bias_mps2, e_free.accel_bias_mps2);
}

TEST(Random, StreamsAreReproducibleDistinctAndNormal) {
  RandomSource a(7, RandomStream::kGyroNoise), b(7, RandomStream::kGyroNoise);
  RandomSource c(7, RandomStream::kAccelNoise), d(8, RandomStream::kGyroNoise);
  constexpr int kN = 200000;
  double sum = 0, sum2 = 0, sum4 = 0, ac = 0, ad = 0;
  for (int i = 0; i < kN; ++i) {
    const double x = a.Normal();
    EXPECT_EQ(x, b.Normal());
    const double y = c.Normal(), z = d.Normal();
    sum += x;
    sum2 += x * x;
    sum4 += x * x * x * x;
    ac += x * y;
    ad += x * z;
  }
  EXPECT_NEAR(sum / kN, 0.0, kSigmas / std::sqrt(kN));
  EXPECT_NEAR(sum2 / kN, 1.0, kSigmas * std::sqrt(2.0 / kN));
  EXPECT_NEAR(sum4 / kN, 3.0, kSigmas * std::sqrt(96.0 / kN));  // var(x^4) = 105 - 9
  EXPECT_NEAR(ac / kN, 0.0, kSigmas / std::sqrt(kN));  // other stream, same seed
  EXPECT_NEAR(ad / kN, 0.0, kSigmas / std::sqrt(kN));  // same stream, next seed
  for (int i = 0; i < 1000; ++i) {
    const double u = a.Uniform();
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
  }
}

}  // namespace
}  // namespace ldvcal::sim
