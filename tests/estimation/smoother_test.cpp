// The batch smoother end to end on shortened paper-sim drives (testing::ShortPaperSim): the
// truth is a zero-residual point with perfect sensors, a known calibration is recovered, noisy
// estimates lie within 3 sigma, DGPS outliers are rejected, unobservable parameters are flagged.
#include "ldvcal/estimation/smoother.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdio>
#include <future>
#include <string>
#include <vector>

#include "smoother_test_util.h"
#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/sensors/janus_ldv.h"
#include "ldvcal/sim/gnss_simulation.h"
#include "ldvcal/sim/simulate.h"

namespace ldvcal {
namespace {

using smoother::testing::PerfectWithCalibration;
using smoother::testing::ShortPaperSim;
using smoother::testing::TruthGuess;
using smoother::testing::TruthTrajectory;

const SensorResidualStatistics& Stats(const SmootherRun& run, const std::string& sensor) {
  for (const auto& s : run.residuals) {
    if (s.sensor == sensor) return s;
  }
  throw std::runtime_error("no residual statistics for " + sensor);
}

double Value(const SmootherRun& run, const std::string& name) {
  const CalibrationParameter* p = run.result.Find(name);
  EXPECT_NE(p, nullptr) << name;
  return p != nullptr ? p->value : std::nan("");
}

double Sigma(const SmootherRun& run, const std::string& name) {
  const CalibrationParameter* p = run.result.Find(name);
  EXPECT_NE(p, nullptr) << name;
  return p != nullptr ? p->sigma : std::nan("");
}

const CalibrationParameter& Param(const SmootherRun& run, const std::string& name) {
  const CalibrationParameter* p = run.result.Find(name);
  if (p == nullptr) throw std::runtime_error("no parameter " + name);
  return *p;
}

// A 12-minute drive: 2 min static, the paper's manoeuvres with 150 s straights.
Dataset PerfectDrive(double heading_deg, double pitch_deg, double tilt_deg) {
  return sim::Simulate(PerfectWithCalibration(ShortPaperSim(120.0, 150.0), heading_deg * kDegToRad,
                                              pitch_deg * kDegToRad, tilt_deg * kDegToRad),
                       1);
}

TEST(SmootherOptions, DefaultsAreValidAndBadValuesAreRejected) {
  SmootherOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.node_interval_s = 0.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("node_interval_s"), std::string::npos);
  o = SmootherOptions();
  o.gnss_outlier_threshold = -1.0;
  EXPECT_FALSE(o.IsValid(nullptr));
  o = SmootherOptions();
  o.num_threads = 0;
  EXPECT_FALSE(o.IsValid(nullptr));
  o = SmootherOptions();
  o.relinearize_position_m = 0.0;
  EXPECT_FALSE(o.IsValid(nullptr));
  Dataset empty;
  EXPECT_THROW(RunSmoother(empty), InputError);
}

// With perfect sensors the true states, biases and calibration satisfy every factor: whatever
// the factors approximate (interval means of the LDV, gravity along an interval, the
// preintegration) stays far below the noise the factors are weighted with.
TEST(Smoother, TruthIsAZeroResidualPointWithPerfectSensors) {
  const Dataset d = PerfectDrive(1.0, 0.5, 1.0);
  const SmootherInitialGuess truth = TruthGuess(d, 1.0 * kDegToRad, 0.5 * kDegToRad, 1.0 * kDegToRad);
  SmootherOptions o;
  o.max_iterations = 0;
  const SmootherRun run = RunSmoother(d, o, truth);
  for (const char* sensor : {"imu_rotation", "imu_velocity", "imu_position"}) {
    std::printf("truth residual %s: rms %.3g %s, normalised %.3g\n", sensor, Stats(run, sensor).rms_raw,
                Stats(run, sensor).unit.c_str(), Stats(run, sensor).rms_normalised);
    // Measured at 2-s nodes: rotation 9e-4, velocity 9e-4, position 0.02 of sigma (3.6e-6 m per
    // interval; 0.07 at 1-s nodes: the per-sample position quadrature against the simulator's
    // own position integration).
    EXPECT_LT(Stats(run, sensor).rms_normalised, 0.1) << sensor;
  }
  std::printf("truth residual ldv: rms %.3g Hz normalised %.3g; lateral %.3g m/s normalised %.3g; gnss %.3g m\n",
              Stats(run, "ldv").rms_raw, Stats(run, "ldv").rms_normalised, Stats(run, "ldv_lateral").rms_raw,
              Stats(run, "ldv_lateral").rms_normalised, Stats(run, "gnss").rms_raw);
  // LDV: mean frequencies to < 2 % of their noise; 0.05 of the side-slip sigma (the simulated
  // vehicle's own slip from body roll x pitch, ~1e-4 m/s).
  EXPECT_LT(Stats(run, "ldv").rms_normalised, 0.02);
  EXPECT_LT(Stats(run, "ldv").rms_raw, 40.0);  // Hz, of ~2.5e7 Hz
  EXPECT_LT(Stats(run, "ldv_lateral").rms_normalised, 0.1);
  EXPECT_LT(Stats(run, "gnss").rms_raw, 0.005);  // m: the lever arm and between-node propagation
  EXPECT_GT(Stats(run, "ldv").count, 200);  // one factor per 2-s interval while moving
}

TEST(Smoother, RecoversAKnownMisalignmentAndTiltWithPerfectSensors) {
  const Dataset d = PerfectDrive(1.0, 0.0, 1.0);
  const SmootherRun run = RunSmoother(d);
  EXPECT_NEAR(Value(run, "heading_misalignment_deg"), 1.0, 1e-4);
  EXPECT_NEAR(Value(run, "tilt_error_deg"), 1.0, 1e-5);
  EXPECT_NEAR(Value(run, "pitch_misalignment_deg"), 0.0, 1e-4);
  EXPECT_TRUE(run.summary.converged) << run.summary.solver_report;
  EXPECT_EQ(run.summary.rejected_gnss_epochs, 0);
  EXPECT_EQ(run.result.method, "smoother");
  ASSERT_EQ(run.trajectory.size(), static_cast<size_t>(run.summary.num_nodes));
}

// A DGPS outage through a turn: the initial positions there are the chord between the fixes
// around it (InitializeFromDgps), ~1.2 km off the road at the turn, and the LDV factors hold
// the gravity of the positions the problem was built at (the free-air gradient, 3.1e-6 s^-2,
// makes that 4e-3 m/s^2 there). Ceres converges on that problem (parameter tolerance, gradient
// 1e-11 of its start), so the smoother must rebuild it at the solved positions: then noise-free
// data give the truth as with all the DGPS (measured: tilt +8e-8 deg, heading -1.7e-5 deg;
// -6e-7 and -1.4e-5 with all of it). Without the rebuild: tilt +1.8e-5, heading +3.4e-4 deg.
TEST(Smoother, RebuildsTheGravityAfterAnOutageThroughATurnAndGivesTheTruth) {
  const Dataset all = PerfectDrive(1.0, 0.0, 1.0);
  // 230-430 s: 70 s of the 150-s straight at 20 m/s, the 90-degree turn at ~300-335 s, ~100 s
  // of the next straight.
  const std::vector<sim::GnssOutage> outage = {{230.0, 200.0}};
  Dataset cut = all;
  cut.gnss.clear();
  for (const GnssSample& g : all.gnss) {
    if (!sim::InGnssOutage(outage, g.time_s)) cut.gnss.push_back(g);
  }
  ASSERT_EQ(all.gnss.size() - cut.gnss.size(), 2000u);  // 200 s at 10 Hz

  // The scale factors held at 0, as the simulation has them: with them free (the default, none
  // declared) the model's interpolation error on these noise-free data reaches the tilt through
  // them (below), which would hide a gravity error of that size.
  SmootherOptions no_scale_factors;
  no_scale_factors.unknown_scale_factor_prior_ppm = 0.0;
  const SmootherRun run = RunSmoother(cut, no_scale_factors);
  EXPECT_NEAR(Value(run, "tilt_error_deg"), 1.0, 1e-6);
  EXPECT_NEAR(Value(run, "heading_misalignment_deg"), 1.0, 1e-4);
  EXPECT_TRUE(run.summary.converged) << run.summary.solver_report;
  // One rebuild, after which the nodes settle (the second solve moves them by ~6 cm).
  EXPECT_EQ(run.summary.gravity_relinearizations, 1);
  EXPECT_LT(run.summary.max_node_move_m, SmootherOptions().relinearize_position_m);
  // Free (the default): still the truth, to a small fraction of sigma, as on a drive without
  // the outage (SmootherScaleFactors.UnknownScaleFactorsOnAPerfectDrive...; measured: tilt
  // +3.4e-6 deg = 0.019 sigma, heading -1.0e-5 deg = 0.006 sigma).
  const SmootherRun free = RunSmoother(cut);
  EXPECT_EQ(free.summary.gravity_relinearizations, 1);
  for (const char* name : {"tilt_error_deg", "heading_misalignment_deg"}) {
    std::printf("scale factors free: %s error %.3g deg, sigma %.3g deg\n", name, Value(free, name) - 1.0,
                Sigma(free, name));
    EXPECT_NEAR(Value(free, name), 1.0, 0.05 * Sigma(free, name)) << name;
  }

  // The same data without the rebuild: the first solve moved nodes by > 1 km and its tilt is
  // 20x the tolerance above; this is what the rebuild is for.
  SmootherOptions frozen = no_scale_factors;
  frozen.relinearize_position_m = 1e9;
  const SmootherRun stale = RunSmoother(cut, frozen);
  EXPECT_EQ(stale.summary.gravity_relinearizations, 0);
  EXPECT_GT(stale.summary.max_node_move_m, 1000.0);
  EXPECT_GT(std::abs(Value(stale, "tilt_error_deg") - 1.0), 1e-5);
  EXPECT_GT(std::abs(Value(stale, "heading_misalignment_deg") - 1.0), 2e-4);
}

// With all the DGPS the first solve moves the nodes only by the DGPS noise: no rebuild.
TEST(Smoother, DoesNotRebuildTheGravityWithDgpsThroughout) {
  const SmootherRun run = RunSmoother(sim::Simulate(ShortPaperSim(120.0, 150.0), 3));
  EXPECT_EQ(run.summary.gravity_relinearizations, 0);
  EXPECT_LT(run.summary.max_node_move_m, 2.0);
  EXPECT_EQ(run.result.summary.at("gravity_relinearizations"), 0.0);
}

// Noisy sensors (the paper's IMU, LDV and DGPS): every estimated calibration parameter within
// 3 sigma of the truth on each seed, and the sigma itself of the size the drive supports.
class SmootherNoisy : public ::testing::TestWithParam<std::uint64_t> {};

TEST_P(SmootherNoisy, EstimatesAreWithinThreeSigma) {
  {
    const std::uint64_t seed = GetParam();
    const Dataset d = sim::Simulate(ShortPaperSim(300.0, 200.0), seed);
    const SmootherRun run = RunSmoother(d);
    for (const char* name : {"heading_misalignment_deg", "tilt_error_deg", "pitch_misalignment_deg"}) {
      const CalibrationParameter& p = Param(run, name);
      const double truth = d.truth_values.at(name);
      EXPECT_TRUE(p.observable) << name;
      EXPECT_GT(p.sigma, 0.0) << name;
      EXPECT_LT(std::abs(p.value - truth), 3.0 * p.sigma) << name << " seed " << seed << ": " << p.value << " +- "
                                                         << p.sigma << " truth " << truth;
    }
    EXPECT_LT(Param(run, "heading_misalignment_deg").sigma, 0.02);
    EXPECT_LT(Param(run, "tilt_error_deg").sigma, 0.002);
    // The residuals fit their noise models (normalised RMS ~ 1 where the sensor is noisy).
    EXPECT_NEAR(Stats(run, "ldv").rms_normalised, 1.0, 0.15);
    EXPECT_NEAR(Stats(run, "gnss").rms_normalised, 1.0, 0.1);
  }
}
INSTANTIATE_TEST_SUITE_P(Seeds, SmootherNoisy, ::testing::Values(1u, 2u, 3u));

// With the filter's start (what `ldvcal calibrate` uses) the filter runs beside the
// preintegration and the build on two threads, its values written over the DGPS start before
// the first solve (docs/smoother.md §7); with one thread it runs first and its values are used
// from the start. The two give the same calibration to a small fraction of its sigma, also
// where a bias is beyond the re-linearisation threshold (the concurrent path preintegrates at
// zero bias, then again at the filter's).
TEST(Smoother, FilterStartGivesTheSameResultBesideTheBuildAsBeforeIt) {
  for (const double accel_bias_mps2 : {0.0, 3e-3}) {
    sim::Scenario scenario = ShortPaperSim(300.0, 200.0);
    if (accel_bias_mps2 > 0.0) scenario.imu.accel_bias_mps2 = Eigen::Vector3d::Constant(accel_bias_mps2);
    const Dataset d = sim::Simulate(scenario, 5);
    SmootherOptions o;
    o.initialization = SmootherInitialization::kKalmanFilter;
    o.num_threads = 1;
    const SmootherRun before = RunSmoother(d, o);
    o.num_threads = 2;
    const SmootherRun beside = RunSmoother(d, o);
    EXPECT_TRUE(beside.summary.converged);
    for (const char* name : {"heading_misalignment_deg", "tilt_error_deg", "pitch_misalignment_deg"}) {
      // Not equal: the build's gravitation is at the DGPS start's positions, ~0.5 m from the
      // filter's (within relinearize_position_m's design, docs/smoother.md §9): 0.02 sigma in
      // pitch on this 14-min drive.
      EXPECT_NEAR(Value(beside, name), Value(before, name), 0.05 * Sigma(before, name)) << name;
      EXPECT_NEAR(Sigma(beside, name), Sigma(before, name), 1e-3 * Sigma(before, name)) << name;
      EXPECT_LT(std::abs(Value(beside, name) - d.truth_values.at(name)), 3.0 * Sigma(beside, name)) << name;
    }
    // The same passes: beyond the threshold the concurrent path preintegrated again at the
    // filter's bias before the first solve, as the sequential one did from the start.
    EXPECT_EQ(beside.summary.relinearizations, before.summary.relinearizations) << accel_bias_mps2;
    EXPECT_EQ(beside.summary.solves, before.summary.solves) << accel_bias_mps2;
    // And the solve started from the filter's values, not the DGPS start's: as few iterations as
    // the sequential path, fewer than from the DGPS start.
    o.initialization = SmootherInitialization::kDgpsMechanization;
    const SmootherRun dgps = RunSmoother(d, o);
    std::printf("iterations: filter first %d, beside %d, DGPS start %d\n", before.summary.iterations,
                beside.summary.iterations, dgps.summary.iterations);
    EXPECT_EQ(beside.summary.iterations, before.summary.iterations);
    EXPECT_LT(beside.summary.iterations, dgps.summary.iterations);
  }
}

// The filter's start computed by the caller (`ldvcal calibrate` starts it beside the dataset's
// checks) is the concurrent path above with its filter started sooner: the same run, bit for bit.
TEST(Smoother, FilterStartFromTheCallerGivesTheSameRun) {
  const Dataset d = sim::Simulate(ShortPaperSim(300.0, 200.0), 5);
  SmootherOptions o;
  o.initialization = SmootherInitialization::kKalmanFilter;
  o.num_threads = 2;
  const SmootherRun own = RunSmoother(d, o);
  const SmootherRun given = RunSmoother(d, o, std::async(std::launch::async, [&d] { return KalmanFilterStart(d); }));
  ASSERT_EQ(given.result.parameters.size(), own.result.parameters.size());
  for (size_t i = 0; i < own.result.parameters.size(); ++i) {
    EXPECT_EQ(given.result.parameters[i].value, own.result.parameters[i].value) << own.result.parameters[i].name;
    EXPECT_EQ(given.result.parameters[i].sigma, own.result.parameters[i].sigma) << own.result.parameters[i].name;
  }
  EXPECT_EQ(given.summary.iterations, own.summary.iterations);
  EXPECT_EQ(given.summary.solves, own.summary.solves);
  // What the filter threw comes out of RunSmoother.
  std::promise<SmootherInitialGuess> failing;
  failing.set_exception(std::make_exception_ptr(InputError("kalman filter: no IMU data after the static period")));
  EXPECT_THROW(RunSmoother(d, o, failing.get_future()), InputError);
}

TEST(Smoother, RejectsDgpsOutliersAndKeepsTheEstimate) {
  Dataset d = sim::Simulate(ShortPaperSim(300.0, 200.0), 4);
  const SmootherRun clean = RunSmoother(d);
  // 30 fixes 20 m off in the horizontal (40 sigma), spread over the drive.
  int injected = 0;
  for (size_t j = 500; j < d.gnss.size() && injected < 30; j += d.gnss.size() / 31) {
    d.gnss[j].lat_rad += 20.0 / 6.4e6;
    ++injected;
  }
  const SmootherRun run = RunSmoother(d);
  EXPECT_GE(run.summary.rejected_gnss_epochs, injected);
  EXPECT_LE(run.summary.rejected_gnss_epochs, injected + 3);
  for (const char* name : {"heading_misalignment_deg", "tilt_error_deg"}) {
    EXPECT_NEAR(Value(run, name), Value(clean, name), 0.2 * Param(clean, name).sigma) << name;
  }
}

// A pitch misalignment p and half the beam tilt difference h enter both beams' directions only
// as p - h (the bisector's pitch; docs/smoother.md §8.2), with or without jolts (the LDV is rigid
// with the IMU): estimating both, the smoother says neither is observable. (Jolts and body
// pitch are switched off here only to keep the drive the simplest one.)
TEST(Smoother, FlagsPitchAndBeamTiltsUnobservableWhenBothAreEstimated) {
  sim::Scenario s = PerfectWithCalibration(ShortPaperSim(120.0, 150.0), 1.0 * kDegToRad, 0.5 * kDegToRad, 1.0 * kDegToRad);
  s.drive.jolts = sim::JoltOptions{};
  s.drive.body = sim::BodyResponse{};
  const Dataset d = sim::Simulate(s, 1);
  SmootherOptions o;
  o.estimate_beam_tilts = true;
  const SmootherRun run = RunSmoother(d, o);
  EXPECT_TRUE(Param(run, "heading_misalignment_deg").observable);
  EXPECT_TRUE(Param(run, "tilt_error_deg").observable);
  EXPECT_NEAR(Value(run, "tilt_error_deg"), 1.0, 1e-4);
  EXPECT_FALSE(Param(run, "pitch_misalignment_deg").observable);
  EXPECT_FALSE(Param(run, "tilt_error_beam1_deg").observable);
  EXPECT_FALSE(run.result.warnings.empty());
}

// ldv.csv with a combined speed column (SPEC §3): the same drive, the frequencies turned into
// the eq. 11 speed. Mean tilt and heading are observable; pitch is not estimated. The eq. 11
// speed is |[v_y, v_z]| sample by sample while the factor predicts the interval-mean v_y: the
// jolts' v_z (0.2 deg of body pitch RMS) bias the tilt by mean(v_z^2)/(2 v^2 tan th_d), ~2e-4 deg
// here (docs/smoother.md §4.3), which bounds the tolerance below; the frequencies have no such term.
TEST(Smoother, CalibratesFromTheCombinedSpeed) {
  Dataset d = PerfectDrive(1.0, 0.0, 1.0);
  d.ldv.mode = LdvMode::kCombinedSpeed;
  for (auto& s : d.ldv.samples) {
    s.speed_mps = JanusSpeed_mps(s.f1_hz, s.f2_hz, d.config.ldv.wavelength_m, d.config.ldv.design_tilt_rad);
  }
  SmootherOptions o;
  o.estimate_pitch_misalignment = false;
  const SmootherRun run = RunSmoother(d, o);
  EXPECT_NEAR(Value(run, "heading_misalignment_deg"), 1.0, 2e-4);
  EXPECT_NEAR(Value(run, "tilt_error_deg"), 1.0, 5e-4);
  EXPECT_LT(Value(run, "tilt_error_deg"), 1.0);  // the sign of the |v_yz| bias: reads low
  EXPECT_EQ(run.result.Find("pitch_misalignment_deg"), nullptr);
}

}  // namespace
}  // namespace ldvcal

namespace ldvcal {
namespace {

// The covariance from the compressed DGPS information equals the one from every DGPS factor.
// Their J^T J are equal to rounding; the two sparse QRs (different rows, a 1e14 dynamic range of
// information between attitude and calibration) agree to 3e-4 of a sigma, measured: the
// tolerance is 1e-3 of it.
TEST(SmootherCovariance, CompressedDgpsGivesTheSameSigmas) {
  const Dataset d = sim::Simulate(ShortPaperSim(120.0, 100.0), 5);
  SmootherOptions o;
  o.covariance_algorithm = SmootherCovarianceAlgorithm::kCeresSparseQr;  // the option is its
  const SmootherRun compressed = RunSmoother(d, o);
  o.compress_gnss_for_covariance = false;
  const SmootherRun full = RunSmoother(d, o);
  ASSERT_EQ(compressed.result.parameters.size(), full.result.parameters.size());
  for (size_t i = 0; i < full.result.parameters.size(); ++i) {
    const CalibrationParameter& a = compressed.result.parameters[i];
    const CalibrationParameter& b = full.result.parameters[i];
    EXPECT_EQ(a.name, b.name);
    EXPECT_NEAR(a.sigma, b.sigma, 1e-3 * b.sigma) << b.name;
    // The solve is the same; the values then take the unknown scale factors' Gauss-Newton step
    // m0 - P g (smoother_scale_factors.h), through each covariance P: to its 1e-3 of a sigma.
    std::printf("%s: values %.3g sigma apart\n", b.name.c_str(), std::abs(a.value - b.value) / b.sigma);
    EXPECT_NEAR(a.value, b.value, 1e-3 * b.sigma) << b.name;
  }
  EXPECT_LT((compressed.result.covariance - full.result.covariance).norm(), 2e-3 * full.result.covariance.norm());
}

}  // namespace
}  // namespace ldvcal

namespace ldvcal {
namespace {

// A bias per node tied by a random walk: the same calibration from perfect data, and the
// per-node biases stay at the (zero) truth.
TEST(Smoother, RandomWalkBiasModelRecoversTheCalibration) {
  const Dataset d = PerfectDrive(1.0, 0.0, 1.0);
  SmootherOptions o;
  o.bias_model = SmootherBiasModel::kRandomWalk;
  const SmootherRun run = RunSmoother(d, o);
  EXPECT_NEAR(Value(run, "heading_misalignment_deg"), 1.0, 1e-4);
  EXPECT_NEAR(Value(run, "tilt_error_deg"), 1.0, 1e-5);
  EXPECT_EQ(run.result.Find("gyro_bias_x_dph"), nullptr);  // no single bias to report
  EXPECT_LT(run.gyro_bias_b_radps.norm(), 1e-3 * kDphToRadps);
  EXPECT_LT(run.accel_bias_b_mps2.norm(), 1.0 * kMicroGToMps2);
}

// The LDV lever arm from perfect data, started 0.22 m off: the jolts' pitch rate moves the LDV
// origin along Z_m and Y_m in proportion to it, so paper-sim's jolts make it observable
// (measured sigmas 7, 14, 39 mm with the LDV's nominal noise weights).
TEST(Smoother, LeverArmIsRecovered) {
  Dataset d = PerfectDrive(1.0, 0.0, 1.0);
  const Eigen::Vector3d truth = d.config.ldv.lever_arm_b_m;
  d.config.ldv.lever_arm_b_m += Eigen::Vector3d(0.0, 0.2, 0.1);  // a wrong start
  SmootherOptions o;
  o.estimate_lever_arm = true;
  const SmootherRun run = RunSmoother(d, o);
  const char* names[3] = {"ldv_lever_arm_x_m", "ldv_lever_arm_y_m", "ldv_lever_arm_z_m"};
  for (int i = 0; i < 3; ++i) {
    const CalibrationParameter& p = Param(run, names[i]);
    std::printf("%s %.4f +- %.4f (truth %.4f)%s\n", names[i], p.value, p.sigma, truth(i), p.observable ? "" : " unobservable");
    EXPECT_TRUE(p.observable) << names[i];
    EXPECT_NEAR(p.value, truth(i), 3.0 * p.sigma) << names[i];
    EXPECT_LT(p.sigma, 0.05) << names[i];
  }
  EXPECT_NEAR(Value(run, "tilt_error_deg"), 1.0, 1e-4);
}

}  // namespace
}  // namespace ldvcal

namespace ldvcal {
namespace {

// ---- LDV time offset (docs/smoother.md §4.4). ----

// The perfect-sensor 12-minute drive with the LDV stamping 20 ms late (the simulator's
// ldv.time_offset_s: the sample stamped t measured the velocity at t - 20 ms).
Dataset PerfectDriveWithLatency(double offset_s) {
  sim::Scenario s = PerfectWithCalibration(ShortPaperSim(120.0, 150.0), 1.0 * kDegToRad, 0.0, 1.0 * kDegToRad);
  s.ldv.time_offset_s = offset_s;
  return sim::Simulate(s, 1);
}

TEST(Smoother, RecoversTheLdvTimeOffsetWithPerfectSensors) {
  const Dataset d = PerfectDriveWithLatency(0.020);
  SmootherOptions o;
  o.estimate_ldv_time_offset = true;
  const SmootherRun run = RunSmoother(d, o);
  const CalibrationParameter& tau = Param(run, "ldv_time_offset_s");
  std::printf("time offset %.6f +- %.2g s; heading %.6f tilt %.7f deg\n", tau.value, tau.sigma,
              Value(run, "heading_misalignment_deg"), Value(run, "tilt_error_deg"));
  EXPECT_NEAR(tau.value, 0.020, 2e-4);
  EXPECT_TRUE(tau.observable);
  EXPECT_GT(tau.sigma, 0.0);
  EXPECT_LT(tau.sigma, 0.005);
  EXPECT_NEAR(run.result.calibration.time_offset_s, tau.value, 1e-15);
  EXPECT_NEAR(Value(run, "heading_misalignment_deg"), 1.0, 1e-4);
  EXPECT_NEAR(Value(run, "tilt_error_deg"), 1.0, 1e-5);
}

// The same data without the parameter: the latency is absorbed by the other parameters. The
// 20-s accelerations to and from speed see a speed 20 ms old (2 cm/s at 1 m/s^2), which the
// mean tilt takes up in part.
TEST(Smoother, LeavingTheTimeOffsetOutBiasesTheCalibration) {
  const Dataset d = PerfectDriveWithLatency(0.020);
  const SmootherRun run = RunSmoother(d);
  const double heading_err = Value(run, "heading_misalignment_deg") - 1.0;
  const double tilt_err = Value(run, "tilt_error_deg") - 1.0;
  std::printf("offset not estimated: heading error %.3g deg, tilt error %.3g deg (sigmas %.2g, %.2g)\n", heading_err,
              tilt_err, Param(run, "heading_misalignment_deg").sigma, Param(run, "tilt_error_deg").sigma);
  // With the parameter the errors are < 1e-4 / 1e-5 deg (test above); without it the tilt
  // error is more than ten times that.
  EXPECT_GT(std::abs(tilt_err), 1e-4);
}

// A drive without acceleration (constant speed, straight, no jolts): nothing changes the
// velocity the LDV sees, so the time offset is unobservable and reported so, with a reason.
sim::Scenario StraightConstantSpeed(double duration_s) {
  sim::Scenario s = sim::WithPerfectSensors(sim::PaperSimScenario());
  s.misalignment.heading_rad = 1.0 * kDegToRad;
  s.ldv.tilt_error_beam1_rad = s.ldv.tilt_error_beam2_rad = 1.0 * kDegToRad;
  s.drive.start_speed_mps = 20.0;
  s.drive.segments.clear();
  sim::DriveSegment cruise;
  cruise.type = sim::SegmentType::kCruise;
  cruise.duration_s = duration_s;
  s.drive.segments.push_back(cruise);
  s.drive.grade_changes.clear();
  s.drive.jolts = sim::JoltOptions{};
  s.drive.body = sim::BodyResponse{};
  return s;
}

TEST(Smoother, FlagsTheTimeOffsetUnobservableWithoutAcceleration) {
  const Dataset d = sim::Simulate(StraightConstantSpeed(300.0), 1);
  SmootherOptions o;
  o.estimate_ldv_time_offset = true;
  o.estimate_pitch_misalignment = false;
  const SmootherRun run = RunSmoother(d, o);
  for (const auto& w : run.result.warnings) std::printf("warning: %s\n", w.c_str());
  const CalibrationParameter& tau = Param(run, "ldv_time_offset_s");
  std::printf("time offset %.4g +- %.3g s\n", tau.value, tau.sigma);
  EXPECT_FALSE(tau.observable);
  bool named = false;
  for (const auto& w : run.result.warnings) named |= w.find("ldv_time_offset_s is not observable") != std::string::npos;
  EXPECT_TRUE(named);
}

// Issue #8 item 5: a short straight drive at constant speed, no static period, no turn: the
// heading misalignment is flagged with its sigma, and the warning says why in words the CLI
// can print as they are.
TEST(Smoother, FlagsHeadingMisalignmentOnAStraightDriveWithItsSigma) {
  const Dataset d = sim::Simulate(StraightConstantSpeed(300.0), 1);
  SmootherOptions o;
  o.estimate_pitch_misalignment = false;
  const SmootherRun run = RunSmoother(d, o);
  const CalibrationParameter& h = Param(run, "heading_misalignment_deg");
  std::printf("straight drive: heading %.4f +- %.3g deg%s\n", h.value, h.sigma, h.observable ? "" : " (unobservable)");
  for (const auto& w : run.result.warnings) std::printf("warning: %s\n", w.c_str());
  EXPECT_FALSE(h.observable);
  EXPECT_TRUE(std::isfinite(h.sigma));
  EXPECT_GT(h.sigma, o.max_observable_sigma_deg);
  // Without turns the IMU's yaw comes from gyrocompassing on the move, limited by the gyro
  // bias's prior: sigma_bg / (omega_ie cos lat) (Groves 2013 §5.6.2) = 0.043 deg here.
  const double gyrocompass_deg =
      d.config.imu.gyro_bias_radps / (7.292115e-5 * std::cos(d.gnss.front().lat_rad)) * kRadToDeg;
  EXPECT_NEAR(h.sigma, gyrocompass_deg, 0.1 * gyrocompass_deg);
  bool explained = false;
  for (const auto& w : run.result.warnings) {
    explained |= w.find("heading_misalignment_deg is not observable") != std::string::npos &&
                 w.find("sigma") != std::string::npos;
  }
  EXPECT_TRUE(explained);
  // The mean tilt needs no turn: the DGPS speed fixes it.
  EXPECT_TRUE(Param(run, "tilt_error_deg").observable);
}

// ---- LDV dropouts (SPEC §3): lost samples (f1 = f2 = 0) and missing rows are skipped. ----
TEST(Smoother, SkipsLostAndMissingLdvSamples) {
  const Dataset clean = PerfectDrive(1.0, 0.0, 1.0);
  const SmootherRun clean_run = RunSmoother(clean);
  Dataset d = clean;
  const double t0 = d.config.alignment.static_end_s + 20.0;
  int lost = 0;
  // A 6-s blackout (at least two whole 2-s node intervals without any valid sample), ...
  for (auto& s : d.ldv.samples) {
    if (s.time_s >= t0 && s.time_s < t0 + 6.0) {
      s.f1_hz = s.f2_hz = 0.0;
      ++lost;
    }
  }
  // ... every 7th sample lost over a further minute, and every 11th row missing after it.
  for (auto& s : d.ldv.samples) {
    const long i = std::lround(s.time_s * 100.0);
    if (s.time_s >= t0 + 30.0 && s.time_s < t0 + 90.0 && i % 7 == 0) {
      s.f1_hz = s.f2_hz = 0.0;
      ++lost;
    }
  }
  const size_t before = d.ldv.samples.size();
  d.ldv.samples.erase(std::remove_if(d.ldv.samples.begin(), d.ldv.samples.end(),
                                     [&](const LdvSample& s) {
                                       return s.time_s >= t0 + 100.0 && s.time_s < t0 + 160.0 &&
                                              std::lround(s.time_s * 100.0) % 11 == 0;
                                     }),
                      d.ldv.samples.end());
  const int missing = static_cast<int>(before - d.ldv.samples.size());
  ASSERT_GT(missing, 400);
  const SmootherRun run = RunSmoother(d);
  // Every lost or missing epoch, and only those, is left out.
  EXPECT_EQ(run.summary.ldv_epochs_used, clean_run.summary.ldv_epochs_used - lost - missing);
  const int factors_clean = Stats(clean_run, "ldv").count, factors = Stats(run, "ldv").count;
  EXPECT_GE(factors_clean - factors, 2);  // the blackout's whole intervals have no LDV factor
  EXPECT_LE(factors_clean - factors, 3);
  // Zero frequencies used as a zero speed would pull the tilt and heading by degrees.
  EXPECT_NEAR(Value(run, "heading_misalignment_deg"), 1.0, 1e-4);
  EXPECT_NEAR(Value(run, "tilt_error_deg"), 1.0, 1e-5);
  EXPECT_LT(Stats(run, "ldv").rms_normalised, 0.02);
}

}  // namespace
}  // namespace ldvcal

namespace ldvcal {

// ---- The correlated DGPS error (docs/smoother.md §5.3) ----

namespace {

using smoother::testing::PerfectWithCalibration;
using smoother::testing::ShortPaperSim;
using smoother::testing::TruthGuess;
using smoother::testing::TruthTrajectory;

// A short paper-sim drive (~25 min) whose DGPS error is white 0.3/0.3/0.5 m plus a Gauss-Markov
// part 0.3/0.3/0.5 m with tau = 60 s (gnss.csv's sigma is the total), nothing else changed.
sim::Scenario CorrelatedDgpsDrive() {
  sim::Scenario s = ShortPaperSim(120.0, 500.0);
  s.gnss.sigma_enu_m = Eigen::Vector3d(0.3, 0.3, 0.5);
  s.gnss.markov_sigma_enu_m = Eigen::Vector3d(0.3, 0.3, 0.5);
  s.gnss.markov_tau_s = 60.0;
  return s;
}

double NoiseValue(const SmootherRun& run, const std::string& name, std::string* source = nullptr) {
  for (const auto& v : run.result.noise_model) {
    if (v.name != name) continue;
    if (source != nullptr) *source = v.source;
    return v.value;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

// kAuto: a white-noise drive keeps the white model (its residuals pass the whiteness test); a
// drive with a correlated DGPS error switches to the error states, estimates sigma and tau
// near the truth, and its DGPS residuals are then white.
TEST(SmootherGnssModel, AutoKeepsWhiteDrivesWhiteAndModelsCorrelatedOnes) {
  const SmootherRun white = RunSmoother(sim::Simulate(ShortPaperSim(120.0, 500.0), 5));
  EXPECT_EQ(white.summary.gnss_markov, false);
  std::string source;
  EXPECT_EQ(NoiseValue(white, "gnss_markov_sigma_e_m", &source), 0.0);
  EXPECT_NE(source.find("whiteness test"), std::string::npos) << source;

  const Dataset d = sim::Simulate(CorrelatedDgpsDrive(), 5);
  const SmootherRun run = RunSmoother(d);
  ASSERT_TRUE(run.summary.gnss_markov);
  EXPECT_GE(run.summary.gnss_model_rounds, 2);
  NoiseValue(run, "gnss_markov_tau_s", &source);
  EXPECT_EQ(source, "estimated");
  // One 25-min drive: tau within a factor 1.6, sigmas within 35 % (a single realisation; the
  // estimator's bias and spread over seeds are tested in gauss_markov_test.cpp).
  const double tau = NoiseValue(run, "gnss_markov_tau_s");
  EXPECT_GT(tau, 60.0 / 1.6);
  EXPECT_LT(tau, 60.0 * 1.6);
  EXPECT_NEAR(NoiseValue(run, "gnss_markov_sigma_e_m"), 0.3, 0.35 * 0.3);
  EXPECT_NEAR(NoiseValue(run, "gnss_markov_sigma_u_m"), 0.5, 0.35 * 0.5);
  EXPECT_NEAR(NoiseValue(run, "gnss_white_sigma_e_m"), 0.3, 0.1 * 0.3);
  for (const ResidualWhiteness& w : run.result.whiteness) {
    if (w.series.rfind("gnss", 0) == 0) {
      EXPECT_TRUE(w.white) << w.series << " " << w.sigma_optimism_factor;
    }
  }
  // The white model on the same data: its DGPS residuals fail the test and say so.
  SmootherOptions white_model;
  white_model.gnss_model = SmootherGnssModel::kWhite;
  const SmootherRun forced = RunSmoother(d, white_model);
  EXPECT_FALSE(forced.summary.gnss_markov);
  bool warned = false;
  for (const std::string& w : forced.result.warnings) warned |= w.find("residuals are correlated") != std::string::npos;
  EXPECT_TRUE(warned);
  EXPECT_GT(forced.result.summary.at("max_sigma_optimism_factor"), 2.0);
}

// Declared values are used as they are (no estimation round), and noise-free data with the error
// states in the model still give the truth: the states take no spurious error.
TEST(SmootherGnssModel, DeclaredValuesAreUsedAndPerfectDataGiveTheTruth) {
  Dataset d = sim::Simulate(PerfectWithCalibration(ShortPaperSim(120.0, 300.0), 1.0 * kDegToRad, 0.5 * kDegToRad,
                                                   1.0 * kDegToRad),
                            1);
  d.config.gnss.markov_sigma_enu_m = Eigen::Vector3d(0.2, 0.2, 0.3);
  d.config.gnss.markov_tau_s = 45.0;
  // And the IMU scale factors the simulation has: none (unknown, they would be free and take up
  // the model's interpolation error, 1.5e-6 deg of tilt here; SmootherScaleFactors.* test that).
  d.config.imu.gyro_scale_factor = 0.0;
  d.config.imu.accel_scale_factor = 0.0;
  const SmootherInitialGuess guess = TruthGuess(d, 1.0 * kDegToRad, 0.5 * kDegToRad, 1.0 * kDegToRad);
  const SmootherRun run = RunSmoother(d, SmootherOptions{}, guess);
  ASSERT_TRUE(run.summary.gnss_markov);
  EXPECT_EQ(run.summary.gnss_model_rounds, 1);
  std::string source;
  EXPECT_EQ(NoiseValue(run, "gnss_markov_tau_s", &source), 45.0);
  EXPECT_EQ(source, "dataset.yaml");
  EXPECT_NEAR(Value(run, "heading_misalignment_deg"), 1.0, 1e-4);
  EXPECT_NEAR(Value(run, "tilt_error_deg"), 1.0, 1e-6);
  EXPECT_NEAR(Value(run, "pitch_misalignment_deg"), 0.5, 1e-4);
  // Its sigmas are larger than the white model's with the same total sigma: the correlated part
  // no longer averages down with the number of fixes.
  SmootherOptions white_model;
  white_model.gnss_model = SmootherGnssModel::kWhite;
  const SmootherRun white = RunSmoother(d, white_model, guess);
  EXPECT_GT(Sigma(run, "heading_misalignment_deg"), Sigma(white, "heading_misalignment_deg"));
}

// Estimated on noise-free data, the DGPS model has no error to find: EM drives both its parts
// towards 0 (the boundary), where they stop at 1e-3 of the total sigma (smoother.cpp
// kMinGnssSigmaFraction) instead of dividing the factors by zero (session 7: NaN sigmas, a
// singular covariance and every parameter "poorly observable"). The calibration is the truth,
// with a finite sigma.
TEST(SmootherGnssModel, EstimatedOnPerfectDataStopsAtItsFloorAndGivesTheTruth) {
  const Dataset d = sim::Simulate(PerfectWithCalibration(ShortPaperSim(120.0, 300.0), 1.0 * kDegToRad,
                                                         0.5 * kDegToRad, 1.0 * kDegToRad),
                                  1);
  const SmootherInitialGuess guess = TruthGuess(d, 1.0 * kDegToRad, 0.5 * kDegToRad, 1.0 * kDegToRad);
  SmootherOptions markov;
  markov.gnss_model = SmootherGnssModel::kGaussMarkov;
  const SmootherRun run = RunSmoother(d, markov, guess);
  ASSERT_TRUE(run.summary.gnss_markov);
  const Eigen::Vector3d total = d.gnss.front().sigma_enu_m;  // every fix's: perfect data
  const char* axes[3] = {"e", "n", "u"};
  for (int a = 0; a < 3; ++a) {
    for (const std::string part : {"markov", "white"}) {
      const std::string name = "gnss_" + part + "_sigma_" + axes[a] + "_m";
      const double value = NoiseValue(run, name);
      EXPECT_TRUE(std::isfinite(value)) << name;
      EXPECT_GE(value, 1e-3 * total(a) * (1.0 - 1e-12)) << name;
      // Nothing to find: at (or next to) the floor, far below the total.
      EXPECT_LT(value, 0.01 * total(a)) << name;
    }
  }
  for (const char* name : {"heading_misalignment_deg", "tilt_error_deg", "pitch_misalignment_deg"}) {
    EXPECT_TRUE(std::isfinite(Sigma(run, name))) << name;
  }
  EXPECT_NEAR(Value(run, "heading_misalignment_deg"), 1.0, 1e-4);
  EXPECT_NEAR(Value(run, "tilt_error_deg"), 1.0, 1e-6);
  EXPECT_NEAR(Value(run, "pitch_misalignment_deg"), 0.5, 1e-4);
}

// Declared bias instability: the biases wander about the turn-on bias (bias_factor.h); the
// reported bias is the turn-on one, with a sigma, and the chain covariance still applies.
TEST(SmootherBiasModel, DeclaredInstabilityGivesAWanderAboutTheTurnOnBias) {
  Dataset d = sim::Simulate(ShortPaperSim(120.0, 300.0), 2);
  const SmootherRun constant = RunSmoother(d);
  d.config.imu.gyro_bias_instability_radps = 0.002 * kDphToRadps;
  d.config.imu.accel_bias_instability_mps2 = 10.0 * kMicroGToMps2;
  d.config.imu.bias_correlation_s = 3600.0;
  const SmootherRun wander = RunSmoother(d);
  EXPECT_TRUE(wander.summary.converged);
  for (const char* name : {"gyro_bias_z_dph", "accel_bias_x_ug", "heading_misalignment_deg", "tilt_error_deg"}) {
    EXPECT_TRUE(std::isfinite(Sigma(wander, name))) << name;
    // The wander is a freedom more: no sigma falls.
    EXPECT_GE(Sigma(wander, name), Sigma(constant, name) * (1.0 - 1e-6)) << name;
  }
  bool chain = true;
  for (const std::string& w : wander.result.warnings) chain &= w.find("ceres::Covariance") == std::string::npos;
  EXPECT_TRUE(chain) << "the wander must keep the problem a chain";
}

}  // namespace ldvcal

namespace ldvcal {
namespace {

using smoother::testing::PerfectWithCalibration;
using smoother::testing::ShortPaperSim;

// Declared IMU scale-factor sigmas make the scale factors parameters (smoother.h
// estimate_scale_factors): on noise-free data with true scale factors the calibration is then
// that of the truth, where leaving them out biases it; their estimates come back in ppm.
TEST(SmootherScaleFactors, DeclaredScaleFactorsAreEstimatedAndRemoveTheirBias) {
  sim::Scenario s = PerfectWithCalibration(ShortPaperSim(120.0, 300.0), 1.0 * kDegToRad, 0.5 * kDegToRad,
                                           1.0 * kDegToRad);
  Dataset d = sim::Simulate(s, 1);
  // The scale factors put into the noise-free increments exactly as the model has them
  // (measured = (I + diag(s)) true; perfect_sensors switches the simulator's own off).
  const Eigen::Vector3d s_g(0.0, 0.0, 200e-6), s_a(0.0, 500e-6, 0.0);
  for (ImuSample& m : d.imu) {
    m.dtheta_b_rad = m.dtheta_b_rad.cast<double>().cwiseProduct(Eigen::Vector3d::Ones() + s_g).cast<SampleScalar>();
    m.dvel_b_mps = m.dvel_b_mps.cast<double>().cwiseProduct(Eigen::Vector3d::Ones() + s_a).cast<SampleScalar>();
  }
  SmootherOptions not_modelled;
  not_modelled.unknown_scale_factor_prior_ppm = 0.0;  // unknown taken as 0 (before session 7)
  // ... and the biases constant: an unknown bias wander estimated from the drive would take up
  // part of the scale factors' error (heading error 2.9e-4 deg with it, 6.2e-4 deg without).
  not_modelled.bias_model = SmootherBiasModel::kConstant;
  const SmootherRun plain = RunSmoother(d, not_modelled);
  EXPECT_EQ(plain.result.Find("gyro_scale_factor_z_ppm"), nullptr);
  // Unknown, estimated with the loose prior, under the white DGPS model and a constant bias
  // (held at 0 in the solve, then the Gauss-Newton step): on these noise-free data the white
  // model's residuals would otherwise switch the Gauss-Markov rounds on.
  SmootherOptions loose;
  loose.unknown_scale_factor_prior_ppm = kLooseScaleFactorPriorPpm;
  loose.gnss_model = SmootherGnssModel::kWhite;
  loose.bias_model = SmootherBiasModel::kConstant;
  const SmootherRun unknown = RunSmoother(d, loose);
  d.config.imu.gyro_scale_factor = 300e-6;
  d.config.imu.accel_scale_factor = 600e-6;
  const SmootherRun modelled = RunSmoother(d);
  ASSERT_NE(modelled.result.Find("accel_scale_factor_y_ppm"), nullptr);
  const double tilt_plain = std::abs(Value(plain, "tilt_error_deg") - 1.0);
  const double tilt_modelled = std::abs(Value(modelled, "tilt_error_deg") - 1.0);
  const double heading_plain = std::abs(Value(plain, "heading_misalignment_deg") - 1.0);
  const double heading_modelled = std::abs(Value(modelled, "heading_misalignment_deg") - 1.0);
  std::printf("tilt error %.3g -> %.3g deg, heading error %.3g -> %.3g deg, s_a,y %.1f ppm, s_g,z %.1f ppm\n",
              tilt_plain, tilt_modelled, heading_plain, heading_modelled, Value(modelled, "accel_scale_factor_y_ppm"),
              Value(modelled, "gyro_scale_factor_z_ppm"));
  EXPECT_LT(tilt_modelled, 0.2 * tilt_plain);
  EXPECT_LT(heading_modelled, 0.1 * heading_plain);
  // Measured: tilt error 3.8e-5 -> 4.8e-7 deg, heading 4.1e-3 -> 3.1e-5 deg; s 494 / 199.8 ppm.
  EXPECT_NEAR(Value(modelled, "gyro_scale_factor_z_ppm"), 200.0, 20.0);
  EXPECT_NEAR(Value(modelled, "accel_scale_factor_y_ppm"), 500.0, 50.0);

  // Unknown: estimated with the loose prior (held at 0 in the white model's solve, then one
  // Gauss-Newton step) they come out as with the declared prior, and the drive's own estimate
  // of their sigma is reported.
  const NoiseModelValue* gyro_prior = nullptr;
  const NoiseModelValue* gyro_drive = nullptr;
  for (const NoiseModelValue& v : unknown.result.noise_model) {
    if (v.name == "gyro_scale_factor_ppm") gyro_prior = &v;
    if (v.name == "gyro_scale_factor_drive_ppm") gyro_drive = &v;
  }
  ASSERT_NE(gyro_prior, nullptr);
  ASSERT_NE(gyro_drive, nullptr);
  EXPECT_NEAR(gyro_prior->value, kLooseScaleFactorPriorPpm, 1e-9);
  EXPECT_EQ(gyro_prior->source.rfind("unknown", 0), 0u) << gyro_prior->source;
  // Three axes, 200 ppm on one: the maximum-likelihood sigma of the three ~115 ppm.
  EXPECT_GT(gyro_drive->value, 50.0);
  EXPECT_LT(gyro_drive->value, 300.0);
  ASSERT_NE(unknown.result.Find("gyro_scale_factor_z_ppm"), nullptr);
  std::printf("unknown: drive's sigma %.1f ppm, s_g,z %.1f ppm, s_a,y %.1f ppm, tilt error %.3g, heading error %.3g deg\n",
              gyro_drive->value, Value(unknown, "gyro_scale_factor_z_ppm"), Value(unknown, "accel_scale_factor_y_ppm"),
              std::abs(Value(unknown, "tilt_error_deg") - 1.0), std::abs(Value(unknown, "heading_misalignment_deg") - 1.0));
  EXPECT_NEAR(Value(unknown, "gyro_scale_factor_z_ppm"), 200.0, 20.0);
  EXPECT_NEAR(Value(unknown, "accel_scale_factor_y_ppm"), 500.0, 50.0);
  EXPECT_LT(std::abs(Value(unknown, "tilt_error_deg") - 1.0), 0.2 * tilt_plain);
  EXPECT_LT(std::abs(Value(unknown, "heading_misalignment_deg") - 1.0), 0.1 * heading_plain);
}

TEST(SmootherScaleFactors, UnknownScaleFactorsOnAPerfectDriveWithoutThemGiveTheTruthAndAWiderSigma) {
  // Perfect IMU and LDV without scale factors, none declared: the white model's one solve holds
  // them at 0 and the Gauss-Newton step after it moves the calibration by a small fraction of
  // its sigma; the sigmas are those of a model with three more unknowns per sensor (never
  // smaller), and the drive shows no scale factor.
  const sim::Scenario s = PerfectWithCalibration(ShortPaperSim(120.0, 300.0), 1.0 * kDegToRad, 0.5 * kDegToRad,
                                                 1.0 * kDegToRad);
  const Dataset d = sim::Simulate(s, 1);
  SmootherOptions not_modelled;
  not_modelled.unknown_scale_factor_prior_ppm = 0.0;
  const SmootherRun without = RunSmoother(d, not_modelled);
  SmootherOptions loose;
  loose.unknown_scale_factor_prior_ppm = kLooseScaleFactorPriorPpm;
  const SmootherRun unknown = RunSmoother(d, loose);
  int drive_estimates = 0;
  for (const NoiseModelValue& v : unknown.result.noise_model) {
    if (v.name != "gyro_scale_factor_drive_ppm" && v.name != "accel_scale_factor_drive_ppm") continue;
    ++drive_estimates;
    EXPECT_LT(v.value, 1.0) << v.name << ": " << v.source;
  }
  EXPECT_EQ(drive_estimates, 2);
  ASSERT_NE(unknown.result.Find("gyro_scale_factor_z_ppm"), nullptr);
  EXPECT_LT(std::abs(Value(unknown, "gyro_scale_factor_z_ppm")), 1.0);
  const double truth[3] = {1.0, 1.0, 0.5};
  const char* names[3] = {"heading_misalignment_deg", "tilt_error_deg", "pitch_misalignment_deg"};
  for (int i = 0; i < 3; ++i) {
    const CalibrationParameter* a = without.result.Find(names[i]);
    const CalibrationParameter* b = unknown.result.Find(names[i]);
    ASSERT_NE(a, nullptr);
    ASSERT_NE(b, nullptr);
    EXPECT_NEAR(b->value, truth[i], 3.0 * b->sigma) << names[i];
    EXPECT_NEAR(b->value, a->value, 0.05 * a->sigma) << names[i];
    EXPECT_GE(b->sigma, a->sigma * (1.0 - 1e-9)) << names[i];
    std::printf("%s: sigma %.4g (scale factors unknown) vs %.4g (not modelled)\n", names[i], b->sigma, a->sigma);
  }
}

// Under the Gauss-Markov rounds the unknown scale factors are solved for (not held), and their
// covariance is the last round's, at the solution (FinishDrive), as for declared ones: the run
// with them unknown is the run with them declared at the loose prior's sigma, every parameter
// and sigma to rounding (the same problem from the same start; only noise_model and the
// assumptions say where the prior came from), the scale factors' sigmas included. The DGPS
// model declared (no white solve, where unknown ones are held at 0 and declared ones not) and the
// bias wander estimated (kGaussMarkov), so that there are rounds with a posterior.
TEST(SmootherScaleFactors, UnknownOnesUnderTheGaussMarkovRoundsAreDeclaredOnesAtTheLoosePrior) {
  Dataset d = sim::Simulate(CorrelatedDgpsDrive(), 5);
  d.config.gnss.markov_sigma_enu_m = Eigen::Vector3d(0.3, 0.3, 0.5);
  d.config.gnss.markov_tau_s = 60.0;
  ASSERT_FALSE(d.config.imu.gyro_scale_factor.has_value());
  ASSERT_FALSE(d.config.imu.accel_scale_factor.has_value());
  SmootherOptions o;
  o.bias_model = SmootherBiasModel::kGaussMarkov;
  const SmootherRun unknown = RunSmoother(d, o);
  ASSERT_TRUE(unknown.summary.gnss_markov);
  ASSERT_GE(unknown.summary.gnss_model_rounds, 2);
  Dataset declared_d = d;
  declared_d.config.imu.gyro_scale_factor = kLooseScaleFactorPriorPpm * kPpm;
  declared_d.config.imu.accel_scale_factor = kLooseScaleFactorPriorPpm * kPpm;
  const SmootherRun declared = RunSmoother(declared_d, o);
  ASSERT_EQ(unknown.result.parameters.size(), declared.result.parameters.size());
  int scale_factors = 0;
  for (const CalibrationParameter& p : declared.result.parameters) {
    const CalibrationParameter* u = unknown.result.Find(p.name);
    ASSERT_NE(u, nullptr) << p.name;
    scale_factors += p.name.find("scale_factor") != std::string::npos;
    EXPECT_NEAR(u->value, p.value, 1e-9 * p.sigma) << p.name;
    EXPECT_NEAR(u->sigma, p.sigma, 1e-9 * p.sigma) << p.name;
  }
  EXPECT_EQ(scale_factors, 6);
  EXPECT_EQ(unknown.summary.gnss_model_rounds, declared.summary.gnss_model_rounds);
}

}  // namespace
}  // namespace ldvcal
