// The calibrate configuration: defaults that serve, every key parsed into SI with its unit,
// FILE:LINE errors for unknown keys and bad values, and an echo that lists every option.

#include "ldvcal/config/calibrate_config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>
#include <set>
#include <sstream>
#include <string>

#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"

namespace ldvcal {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

// The error message of parsing `text`, or "" if it parsed.
std::string ErrorOf(const std::string& text) {
  try {
    ParseCalibrateConfig(text, "cfg.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// The entries as a map key -> entry.
std::map<std::string, ConfigEntry> ByKey(const std::vector<ConfigEntry>& entries) {
  std::map<std::string, ConfigEntry> map;
  for (const ConfigEntry& e : entries) map[e.key] = e;
  return map;
}

// Every key set to a value that differs from its default, in the file's units.
const char* kEveryKey = R"(estimate:
  pitch_misalignment: false
  beam_tilts: true
  lever_arm: true
  ldv_time_offset: true
smoother:
  node_interval_s: 5
  initialization: dgps
  bias_model: random_walk
  bias_wander_test_level: 0.01
  bias_wander_tau_s: 1200
  wander_sigma_uncertainty: false
  gyro_bias_random_walk_radps_per_sqrts: 2.0e-10
  accel_bias_random_walk_mps2_per_sqrts: 3.0e-7
  bias_prior: false
  side_slip_sigma_mps: 0.05
  unknown_scale_factor_prior_ppm: 800
  robust_loss: cauchy
  robust_loss_scale: 2.5
  outlier_threshold: 6
  max_outlier_passes: 4
  zero_velocity_sigma_mps: 0.002
  zero_rotation_sigma_rad: 2.0e-6
  use_detected_stops: false
  max_iterations: 20
  threads: 1
  max_observable_sigma_deg: 0.05
  max_observable_sigma_m: 0.25
  max_abs_correlation: 0.99
  gnss_error_model: gauss_markov
kf:
  update_interval_s: 0.2
  dgps_window_samples: 5
  initial_heading_misalignment_sigma_deg: 2
  initial_tilt_error_sigma_deg: 4
  ldv_cross_track_sigma_mps: 0.01
  height_smoothing_window_s: 20
  veldiff_use_dgps_position: false
  history_interval_s: 0.5
  zupt_at_detected_stops: true
  zupt_sigma_mps: 0.01
joint:
  per_drive: [misalignment, lever_arm]
  agreement_alpha: 0.05
noise:
  gyro_bias_dph: 0.003
  gyro_arw_dpsh: 0.001
  accel_bias_ug: 100
  accel_vrw_ugpsHz: 10
  ldv_velocity_noise_mps: 0.05
  gnss_sigma_enu_m: [0.1, 0.2, 0.3]
  gnss_sigma_scale: 2.5
  gnss_sigma_floor_enu_m: [0.05, 0.05, 0.1]
  gnss_markov_sigma_enu_m: [0.05, 0.1, 0.2]
  gnss_markov_tau_s: 120
  gyro_bias_instability_dph: 0.004
  accel_bias_instability_ug: 20
  bias_correlation_s: 1800
  gyro_scale_factor_ppm: 30
  accel_scale_factor_ppm: 100
  ldv_velocity_noise_rel: 0.001
lever_arms:
  ldv_b_m: [0, 0.8, -0.3]
  gnss_b_m: [0.1, 0.5, 1.2]
)";

TEST(CalibrateConfig, DefaultsAreValidAndThoseOfTheLibrary) {
  const CalibrateConfig config;
  std::string why;
  EXPECT_TRUE(config.IsValid(&why)) << why;
  // The one deliberate difference from SmootherOptions: the filter starts the smoother.
  EXPECT_EQ(config.smoother.initialization, SmootherInitialization::kKalmanFilter);
  const SmootherOptions library;
  EXPECT_EQ(config.smoother.node_interval_s, library.node_interval_s);
  EXPECT_EQ(config.smoother.estimate_pitch_misalignment, library.estimate_pitch_misalignment);
  EXPECT_EQ(config.smoother.gnss_loss, library.gnss_loss);
  EXPECT_EQ(config.smoother.gnss_loss_scale, library.gnss_loss_scale);
  EXPECT_EQ(config.kalman.update_interval_s, KalmanOptions{}.update_interval_s);
  EXPECT_FALSE(config.overrides.gyro_bias_radps.has_value());
  EXPECT_FALSE(config.overrides.ldv_lever_arm_b_m.has_value());

  // An empty file and a file of empty sections are the defaults too.
  for (const char* text : {"", "# nothing\n", "smoother:\nkf:\n"}) {
    const CalibrateConfig parsed = ParseCalibrateConfig(text, "empty.yaml");
    EXPECT_TRUE(parsed.keys_from_file.empty()) << text;
    EXPECT_EQ(parsed.smoother.node_interval_s, library.node_interval_s);
    EXPECT_EQ(parsed.smoother.initialization, SmootherInitialization::kKalmanFilter);
  }
}

TEST(CalibrateConfig, EveryKeyIsParsedIntoSiUnits) {
  const CalibrateConfig c = ParseCalibrateConfig(kEveryKey, "every.yaml");
  // The test file sets every key the reader knows (so none escapes this test).
  const std::set<std::string> set(c.keys_from_file.begin(), c.keys_from_file.end());
  for (const ConfigKey& k : CalibrateConfigKeys()) EXPECT_EQ(set.count(k.key), 1u) << k.key;
  EXPECT_EQ(set.size(), CalibrateConfigKeys().size());

  EXPECT_FALSE(c.smoother.estimate_pitch_misalignment);
  EXPECT_EQ(c.smoother.gnss_model, SmootherGnssModel::kGaussMarkov);
  ASSERT_TRUE(c.overrides.gnss_sigma_scale.has_value());
  EXPECT_EQ(*c.overrides.gnss_sigma_scale, 2.5);
  std::vector<GnssSample> fixes(2);
  fixes[1].sigma_enu_m = Eigen::Vector3d(0.1, 0.2, 0.4);
  ApplyDataOverrides(c.overrides, &fixes);
  EXPECT_EQ(fixes[1].sigma_enu_m, Eigen::Vector3d(0.25, 0.5, 1.0));
  EXPECT_TRUE(c.smoother.estimate_beam_tilts);
  EXPECT_TRUE(c.smoother.estimate_lever_arm);
  EXPECT_TRUE(c.smoother.estimate_ldv_time_offset);
  EXPECT_EQ(c.smoother.node_interval_s, 5.0);
  EXPECT_EQ(c.smoother.initialization, SmootherInitialization::kDgpsMechanization);
  EXPECT_EQ(c.smoother.bias_model, SmootherBiasModel::kRandomWalk);
  EXPECT_EQ(c.smoother.bias_wander_test_level, 0.01);
  EXPECT_EQ(c.smoother.bias_wander_default_tau_s, 1200.0);
  EXPECT_FALSE(c.smoother.wander_sigma_uncertainty);
  EXPECT_EQ(c.smoother.gyro_bias_random_walk_radpsps, 2.0e-10);
  EXPECT_EQ(c.smoother.accel_bias_random_walk_mpspsps, 3.0e-7);
  EXPECT_FALSE(c.smoother.use_bias_prior);
  EXPECT_EQ(c.smoother.side_slip_sigma_mps, 0.05);
  EXPECT_EQ(c.smoother.unknown_scale_factor_prior_ppm, 800.0);
  EXPECT_EQ(c.smoother.gnss_loss, RobustLoss::kCauchy);
  EXPECT_EQ(c.smoother.gnss_loss_scale, 2.5);
  EXPECT_EQ(c.smoother.gnss_outlier_threshold, 6.0);
  EXPECT_EQ(c.smoother.max_outlier_passes, 4);
  EXPECT_EQ(c.smoother.zero_velocity_sigma_mps, 0.002);
  EXPECT_EQ(c.smoother.zero_rotation_sigma_rad, 2.0e-6);
  EXPECT_EQ(c.smoother.max_iterations, 20);
  EXPECT_EQ(c.smoother.num_threads, 1);
  EXPECT_EQ(c.smoother.max_observable_sigma_deg, 0.05);
  EXPECT_EQ(c.smoother.max_observable_sigma_m, 0.25);
  EXPECT_EQ(c.smoother.max_abs_correlation, 0.99);
  EXPECT_EQ(c.kalman.update_interval_s, 0.2);
  EXPECT_EQ(c.kalman.dgps_window_samples, 5);
  // Degrees in the file, radians in memory.
  EXPECT_DOUBLE_EQ(c.kalman.initial_heading_misalignment_sigma_rad, 2.0 * kDegToRad);
  EXPECT_DOUBLE_EQ(c.kalman.initial_tilt_error_sigma_rad, 4.0 * kDegToRad);
  EXPECT_EQ(c.kalman.ldv_cross_track_sigma_mps, 0.01);
  EXPECT_EQ(c.kalman.height_smoothing_window_s, 20.0);
  EXPECT_FALSE(c.kalman.veldiff_use_dgps_position);
  EXPECT_EQ(c.kalman.history_interval_s, 0.5);
  EXPECT_FALSE(c.smoother.use_detected_stops);
  EXPECT_TRUE(c.kalman.zupt_at_detected_stops);
  EXPECT_EQ(c.kalman.zupt_sigma_mps, 0.01);
  EXPECT_EQ(c.joint.per_drive, (std::vector<JointBlock>{JointBlock::kMisalignment, JointBlock::kLeverArm}));
  EXPECT_EQ(c.joint.agreement_alpha, 0.05);
  // The dataset.yaml units (SPEC §3) converted to SI: deg/h, deg/sqrt(h), micro-g, micro-g/sqrt(Hz).
  EXPECT_DOUBLE_EQ(*c.overrides.gyro_bias_radps, 0.003 * kDegToRad / 3600.0);
  EXPECT_DOUBLE_EQ(*c.overrides.gyro_arw_radpsqrts, 0.001 * kDegToRad / 60.0);
  EXPECT_DOUBLE_EQ(*c.overrides.accel_bias_mps2, 100e-6 * kStandardGravity_mps2);
  EXPECT_DOUBLE_EQ(*c.overrides.accel_vrw_mpspsqrts, 10e-6 * kStandardGravity_mps2);
  EXPECT_EQ(*c.overrides.ldv_velocity_noise_mps, 0.05);
  EXPECT_EQ(*c.overrides.gnss_sigma_enu_m, Eigen::Vector3d(0.1, 0.2, 0.3));
  EXPECT_EQ(*c.overrides.ldv_lever_arm_b_m, Eigen::Vector3d(0, 0.8, -0.3));
  EXPECT_EQ(*c.overrides.gnss_lever_arm_b_m, Eigen::Vector3d(0.1, 0.5, 1.2));
  // The optional error processes (SPEC §3), same units as dataset.yaml: ppm to a fraction.
  EXPECT_EQ(*c.overrides.gnss_markov_sigma_enu_m, Eigen::Vector3d(0.05, 0.1, 0.2));
  EXPECT_EQ(*c.overrides.gnss_markov_tau_s, 120.0);
  EXPECT_DOUBLE_EQ(*c.overrides.gyro_bias_instability_radps, 0.004 * kDegToRad / 3600.0);
  EXPECT_DOUBLE_EQ(*c.overrides.accel_bias_instability_mps2, 20e-6 * kStandardGravity_mps2);
  EXPECT_EQ(*c.overrides.bias_correlation_s, 1800.0);
  EXPECT_DOUBLE_EQ(*c.overrides.gyro_scale_factor, 30e-6);
  EXPECT_DOUBLE_EQ(*c.overrides.accel_scale_factor, 100e-6);
  EXPECT_EQ(*c.overrides.ldv_velocity_noise_rel, 0.001);
}

TEST(CalibrateConfig, ErrorProcessOverridesAreAppliedAndUnsetOnesKeepTheDataset) {
  SensorConfig dataset;
  dataset.gnss.markov_tau_s = 60.0;
  dataset.imu.bias_correlation_s = 3600.0;
  const CalibrateConfig every = ParseCalibrateConfig(kEveryKey, "every.yaml");
  const SensorConfig applied = ApplySensorOverrides(every.overrides, dataset);
  EXPECT_EQ(applied.gnss.markov_sigma_enu_m.value(), Eigen::Vector3d(0.05, 0.1, 0.2));
  EXPECT_EQ(applied.gnss.markov_tau_s.value(), 120.0);
  EXPECT_EQ(applied.imu.gyro_bias_instability_radps.value(), *every.overrides.gyro_bias_instability_radps);
  EXPECT_EQ(applied.imu.accel_bias_instability_mps2.value(), *every.overrides.accel_bias_instability_mps2);
  EXPECT_EQ(applied.imu.bias_correlation_s.value(), 1800.0);
  EXPECT_EQ(applied.imu.gyro_scale_factor.value(), *every.overrides.gyro_scale_factor);
  EXPECT_EQ(applied.imu.accel_scale_factor.value(), *every.overrides.accel_scale_factor);
  EXPECT_EQ(applied.ldv.velocity_noise_rel.value(), 0.001);

  // One override: the rest keep the dataset's, known or unknown (not zero).
  const CalibrateConfig one = ParseCalibrateConfig("noise:\n  gnss_markov_sigma_enu_m: [0.2, 0.2, 0.3]\n", "one.yaml");
  const SensorConfig partly = ApplySensorOverrides(one.overrides, dataset);
  EXPECT_EQ(partly.gnss.markov_sigma_enu_m.value(), Eigen::Vector3d(0.2, 0.2, 0.3));
  EXPECT_EQ(partly.gnss.markov_tau_s.value(), 60.0);
  EXPECT_EQ(partly.imu.bias_correlation_s.value(), 3600.0);
  EXPECT_FALSE(partly.imu.gyro_bias_instability_radps.has_value());
  EXPECT_FALSE(partly.ldv.velocity_noise_rel.has_value());
  // Zero is a value (no such process), allowed for the sigmas and scale factors.
  EXPECT_EQ(ErrorOf("noise:\n  gyro_scale_factor_ppm: 0\n  gnss_markov_sigma_enu_m: [0, 0, 0]\n"), "");
}

TEST(CalibrateConfig, BadErrorProcessValuesAreErrorsWithTheirLine) {
  EXPECT_EQ(ErrorOf("noise:\n  gnss_markov_tau_s: 0\n"), "cfg.yaml:2: noise.gnss_markov_tau_s must be in (0, inf), found 0");
  EXPECT_EQ(ErrorOf("noise:\n  bias_correlation_s: -3600\n"),
            "cfg.yaml:2: noise.bias_correlation_s must be in (0, inf), found -3600");
  EXPECT_EQ(ErrorOf("noise:\n  gyro_bias_instability_dph: -0.002\n"),
            "cfg.yaml:2: noise.gyro_bias_instability_dph must be in [0, inf), found -0.002");
  EXPECT_EQ(ErrorOf("noise:\n  accel_bias_instability_ug: nan\n"),
            "cfg.yaml:2: noise.accel_bias_instability_ug must be finite, found 'nan'");
  EXPECT_EQ(ErrorOf("noise:\n  gyro_scale_factor_ppm: -1\n"),
            "cfg.yaml:2: noise.gyro_scale_factor_ppm must be in [0, inf), found -1");
  EXPECT_EQ(ErrorOf("noise:\n  accel_scale_factor_ppm: lots\n"),
            "cfg.yaml:2: noise.accel_scale_factor_ppm must be a number, found 'lots'");
  EXPECT_EQ(ErrorOf("noise:\n  ldv_velocity_noise_rel: -0.001\n"),
            "cfg.yaml:2: noise.ldv_velocity_noise_rel must be in [0, inf), found -0.001");
  EXPECT_EQ(ErrorOf("noise:\n  gnss_markov_sigma_enu_m: [0.3, 0.3, -0.5]\n"),
            "cfg.yaml:2: noise.gnss_markov_sigma_enu_m[2] must be in [0, inf), found -0.5");
  EXPECT_THAT(ErrorOf("noise:\n  gnss_markov_sigma_enu_m: 0.3\n"),
              StartsWith("cfg.yaml:2: noise.gnss_markov_sigma_enu_m must be a list of 3 numbers"));
  // The Gauss-Markov part above the total, both in the file: at the offending element's line.
  EXPECT_EQ(ErrorOf("noise:\n  gnss_markov_sigma_enu_m:\n    - 0.3\n    - 0.6\n    - 0.3\n  gnss_sigma_enu_m: [0.5, 0.5, 0.5]\n"),
            "cfg.yaml:4: noise.gnss_markov_sigma_enu_m[1] 0.6 exceeds noise.gnss_sigma_enu_m[1] 0.5 (the total "
            "1-sigma, white and correlated together)");
  EXPECT_EQ(ErrorOf("noise:\n  gnss_sigma_enu_m: [0.5, 0.5, 0.5]\n  gnss_markov_sigma_enu_m: [0.5, 0.5, 0.5]\n"), "");
}

TEST(CalibrateConfig, EchoOfTheErrorProcessesSaysWhatIsKnownAndWhere) {
  SensorConfig dataset;
  dataset.gnss.markov_sigma_enu_m = Eigen::Vector3d(0.3, 0.3, 0.5);
  dataset.gnss.markov_tau_s = 60.0;
  dataset.imu.gyro_scale_factor = 10e-6;
  const CalibrateConfig c = ParseCalibrateConfig("noise:\n  gnss_markov_tau_s: 90\n  bias_correlation_s: 1800\n", "mine.yaml");
  const auto map = ByKey(DescribeCalibrateConfig(c, dataset));
  // From the file.
  EXPECT_EQ(map.at("noise.gnss_markov_tau_s").value, "90");
  EXPECT_EQ(map.at("noise.gnss_markov_tau_s").unit, "s");
  EXPECT_EQ(map.at("noise.gnss_markov_tau_s").origin, "config");
  EXPECT_EQ(map.at("noise.bias_correlation_s").value, "1800");
  EXPECT_EQ(map.at("noise.bias_correlation_s").origin, "config");
  // From the dataset, in the file's unit.
  EXPECT_EQ(map.at("noise.gnss_markov_sigma_enu_m").value, "[0.3, 0.3, 0.5]");
  EXPECT_EQ(map.at("noise.gnss_markov_sigma_enu_m").unit, "m");
  EXPECT_EQ(map.at("noise.gnss_markov_sigma_enu_m").origin, "dataset.yaml");
  EXPECT_EQ(map.at("noise.gyro_scale_factor_ppm").value, "10");
  EXPECT_EQ(map.at("noise.gyro_scale_factor_ppm").unit, "ppm");
  EXPECT_EQ(map.at("noise.gyro_scale_factor_ppm").origin, "dataset.yaml");
  // Neither: unknown (not zero).
  for (const char* key : {"noise.gyro_bias_instability_dph", "noise.accel_bias_instability_ug",
                          "noise.accel_scale_factor_ppm", "noise.ldv_velocity_noise_rel"}) {
    EXPECT_EQ(map.at(key).value, "unknown") << key;
    EXPECT_EQ(map.at(key).origin, "dataset.yaml") << key;
  }
  EXPECT_EQ(map.at("noise.gyro_bias_instability_dph").unit, "deg/h");
  EXPECT_EQ(map.at("noise.accel_bias_instability_ug").unit, "micro-g");
  EXPECT_EQ(map.at("noise.ldv_velocity_noise_rel").unit, "-");
  EXPECT_THAT(FormatConfigEcho(c, DescribeCalibrateConfig(c, dataset)),
              HasSubstr("  noise.gyro_bias_instability_dph = unknown"));
}

TEST(CalibrateConfig, OverridesReplaceOnlyWhatTheyName) {
  SensorConfig dataset;
  dataset.ldv.velocity_noise_mps = 0.03;
  dataset.gnss.lever_arm_b_m = Eigen::Vector3d(1, 2, 3);
  const CalibrateConfig c = ParseCalibrateConfig("noise:\n  ldv_velocity_noise_mps: 0.07\n", "n.yaml");
  const SensorConfig applied = ApplySensorOverrides(c.overrides, dataset);
  EXPECT_EQ(applied.ldv.velocity_noise_mps, 0.07);
  EXPECT_EQ(applied.gnss.lever_arm_b_m, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(applied.imu.gyro_bias_radps, dataset.imu.gyro_bias_radps);
  EXPECT_EQ(applied.gnss.sigma_enu_m, dataset.gnss.sigma_enu_m);
}

TEST(CalibrateConfig, UnknownKeysAndSectionsAreErrorsWithTheirLine) {
  EXPECT_EQ(ErrorOf("smoother:\n  node_interval_s: 2\n  node_intervl_s: 3\n"),
            "cfg.yaml:3: unknown key 'smoother.node_intervl_s'");
  EXPECT_THAT(ErrorOf("# comment\nsmother:\n  node_interval_s: 2\n"),
              StartsWith("cfg.yaml:2: unknown section 'smother' (expected estimate, smoother, kf, joint, noise, lever_arms)"));
  EXPECT_EQ(ErrorOf("kf:\n  update_interval_s: 0.1\n  update_interval_s: 0.2\n"),
            "cfg.yaml:3: duplicate key 'kf.update_interval_s'");
  EXPECT_THAT(ErrorOf("- a\n- b\n"), StartsWith("cfg.yaml:1: expected the sections"));
  EXPECT_EQ(ErrorOf("smoother: 3\n"), "cfg.yaml:1: 'smoother' must be a mapping of keys");
}

TEST(CalibrateConfig, BadValuesAreErrorsWithTheirLine) {
  EXPECT_EQ(ErrorOf("smoother:\n  node_interval_s: -1\n"),
            "cfg.yaml:2: smoother.node_interval_s must be in (0, 10], found -1");
  EXPECT_EQ(ErrorOf("smoother:\n  node_interval_s: 11\n"),
            "cfg.yaml:2: smoother.node_interval_s must be in (0, 10], found 11");
  EXPECT_EQ(ErrorOf("smoother:\n\n  node_interval_s: two\n"),
            "cfg.yaml:3: smoother.node_interval_s must be a number, found 'two'");
  EXPECT_EQ(ErrorOf("smoother:\n  node_interval_s: nan\n"),
            "cfg.yaml:2: smoother.node_interval_s must be finite, found 'nan'");
  EXPECT_EQ(ErrorOf("smoother:\n  robust_loss: tukey\n"),
            "cfg.yaml:2: smoother.robust_loss must be one of none, huber, cauchy, found 'tukey'");
  EXPECT_EQ(ErrorOf("estimate:\n  lever_arm: yes\n"),
            "cfg.yaml:2: estimate.lever_arm must be true or false, found 'yes'");
  EXPECT_EQ(ErrorOf("smoother:\n  max_iterations: 2.5\n"),
            "cfg.yaml:2: smoother.max_iterations must be a whole number >= 0, found '2.5'");
  EXPECT_EQ(ErrorOf("smoother:\n  threads: 0\n"),
            "cfg.yaml:2: smoother.threads must be a whole number >= 1, found '0'");
  EXPECT_THAT(ErrorOf("lever_arms:\n  ldv_b_m: [0, 1]\n"),
              StartsWith("cfg.yaml:2: lever_arms.ldv_b_m must be a list of 3 numbers"));
  EXPECT_EQ(ErrorOf("noise:\n  gnss_sigma_enu_m: [0.5, 0, 0.5]\n"),
            "cfg.yaml:2: noise.gnss_sigma_enu_m[1] must be in (0, inf), found 0");
  EXPECT_EQ(ErrorOf("noise:\n  gyro_bias_dph: -0.01\n"),
            "cfg.yaml:2: noise.gyro_bias_dph must be in (0, inf), found -0.01");
  EXPECT_EQ(ErrorOf("kf:\n  ldv_cross_track_sigma_mps: -1\n"),
            "cfg.yaml:2: kf.ldv_cross_track_sigma_mps must be in [0, inf), found -1");
  EXPECT_THAT(ErrorOf("smoother:\n  node_interval_s: [1\n"), StartsWith("cfg.yaml:"));
  EXPECT_THAT(ErrorOf("smoother:\n  node_interval_s: [1\n"), HasSubstr("invalid YAML"));
  // Zero is allowed where the library allows it.
  EXPECT_EQ(ErrorOf("kf:\n  ldv_cross_track_sigma_mps: 0\nsmoother:\n  max_iterations: 0\n"), "");
}

TEST(CalibrateConfig, JointBlocksAreNamedOnceEachFromTheList) {
  EXPECT_EQ(ErrorOf("joint:\n  per_drive: [tilt_error, time_offset]\n"), "");
  EXPECT_EQ(ErrorOf("joint:\n  per_drive: []\n"), "");
  EXPECT_EQ(ErrorOf("joint:\n  per_drive: [heading]\n"),
            "cfg.yaml:2: joint.per_drive[0] must be one of misalignment, tilt_error, lever_arm, time_offset");
  EXPECT_EQ(ErrorOf("joint:\n  per_drive: [tilt_error,\n    tilt_error]\n"),
            "cfg.yaml:3: joint.per_drive names tilt_error twice");
  EXPECT_THAT(ErrorOf("joint:\n  per_drive: misalignment\n"),
              StartsWith("cfg.yaml:2: joint.per_drive must be a list of blocks"));
  EXPECT_EQ(ErrorOf("joint:\n  agreement_alpha: 0.7\n"), "cfg.yaml:2: joint.agreement_alpha must be in (0, 0.5], found 0.7");
}

TEST(CalibrateConfig, MissingFileIsAnInputError) {
  try {
    ReadCalibrateConfig("/nonexistent/calibrate.yaml");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/calibrate.yaml: cannot open");
  }
}

TEST(CalibrateConfig, EchoListsEveryOptionWithItsUnitAndOrigin) {
  SensorConfig dataset;
  dataset.ldv.velocity_noise_mps = 0.03;
  const CalibrateConfig c = ParseCalibrateConfig("smoother:\n  node_interval_s: 5\nkf:\n  initial_tilt_error_sigma_deg: 4\n",
                                                 "mine.yaml");
  const std::vector<ConfigEntry> entries = DescribeCalibrateConfig(c, dataset);
  ASSERT_EQ(entries.size(), CalibrateConfigKeys().size());
  const std::string echo = FormatConfigEcho(c, entries);
  EXPECT_THAT(echo, StartsWith("configuration (mine.yaml"));
  // One line per key, holding the key, the value and the unit.
  for (const ConfigKey& k : CalibrateConfigKeys()) {
    const size_t at = echo.find("  " + std::string(k.key) + " = ");
    ASSERT_NE(at, std::string::npos) << k.key;
    const std::string line = echo.substr(at, echo.find('\n', at) - at);
    if (std::string(k.unit) != "-") {
      EXPECT_THAT(line, HasSubstr(std::string(" ") + k.unit + " ")) << line;
    }
  }
  const auto map = ByKey(entries);
  EXPECT_EQ(map.at("smoother.node_interval_s").value, "5");
  EXPECT_EQ(map.at("smoother.node_interval_s").unit, "s");
  EXPECT_EQ(map.at("smoother.node_interval_s").origin, "config");
  EXPECT_EQ(map.at("kf.initial_tilt_error_sigma_deg").value, "4");  // back in degrees
  EXPECT_EQ(map.at("kf.initial_tilt_error_sigma_deg").unit, "deg");
  EXPECT_EQ(map.at("smoother.robust_loss").value, "huber");
  EXPECT_EQ(map.at("smoother.robust_loss").origin, "default");
  // Not overridden: the dataset's value, and it says so.
  EXPECT_EQ(map.at("noise.ldv_velocity_noise_mps").value, "0.03");
  EXPECT_EQ(map.at("noise.ldv_velocity_noise_mps").origin, "dataset.yaml");
  EXPECT_EQ(map.at("noise.gyro_bias_dph").value, "0.01");
  EXPECT_EQ(map.at("noise.gyro_bias_dph").unit, "deg/h");
}

TEST(CalibrateConfig, EchoedValuesReadBackToTheSameConfiguration) {
  // The echo's values are in the file's units: written back as a file they give the same echo.
  const CalibrateConfig original = ParseCalibrateConfig(kEveryKey, "every.yaml");
  const SensorConfig dataset;
  const std::vector<ConfigEntry> entries = DescribeCalibrateConfig(original, dataset);
  std::ostringstream yaml;
  std::string section;
  for (const ConfigEntry& e : entries) {
    const std::string s = e.key.substr(0, e.key.find('.'));
    if (s != section) {
      yaml << s << ":\n";
      section = s;
    }
    yaml << "  " << e.key.substr(e.key.find('.') + 1) << ": " << e.value << "\n";
  }
  const CalibrateConfig again = ParseCalibrateConfig(yaml.str(), "again.yaml");
  const std::vector<ConfigEntry> entries_again = DescribeCalibrateConfig(again, dataset);
  ASSERT_EQ(entries.size(), entries_again.size());
  for (size_t i = 0; i < entries.size(); ++i) EXPECT_EQ(entries[i].value, entries_again[i].value) << entries[i].key;
  EXPECT_DOUBLE_EQ(*again.overrides.gyro_bias_radps, *original.overrides.gyro_bias_radps);
}

}  // namespace
}  // namespace ldvcal
