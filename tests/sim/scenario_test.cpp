#include "ldvcal/sim/scenario.h"

#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"

namespace ldvcal::sim {
namespace {

std::string ShippedFile(const std::string& name) {
  return std::string(LDVCAL_SCENARIO_DIR) + "/" + name + ".yaml";
}

// The InputError message of parsing `text`, or "" if it parsed.
std::string ParseError(const std::string& text) {
  try {
    ParseScenarioYaml(text, "bad.yaml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

const char* kMinimal = "profile:\n  - {type: stop, duration_s: 10}\n";

TEST(Scenario, BuiltInsAreValid) {
  for (const std::string& name : BuiltInScenarioNames()) {
    const Scenario s = LoadScenario(name);
    std::string why;
    EXPECT_TRUE(s.IsValid(&why)) << name << ": " << why;
    EXPECT_EQ(s.name, name);
  }
}

TEST(Scenario, ShippedFilesEqualTheBuiltIns) {
  // scenarios/*.yaml are written by hand with their reasons as comments; they must say exactly
  // what the compiled-in scenarios say. The canonical YAML writes every field.
  for (const std::string& name : BuiltInScenarioNames()) {
    const Scenario from_file = LoadScenario(ShippedFile(name));
    EXPECT_EQ(ScenarioToYaml(from_file), ScenarioToYaml(LoadScenario(name))) << name;
  }
}

TEST(Scenario, YamlRoundTrips) {
  Scenario s = PaperDriveScenario();
  s.imu.gyro_bias_radps = Eigen::Vector3d(1e-8, -2e-8, 3e-8);
  s.drive.start_grade_rad = std::atan(0.02);
  s.ldv.time_offset_s = 0.004;
  s.perfect_sensors = true;
  s.description = "quotes \" and back\\slashes\nand a second line";
  // Every error process, with true scale factors on one sensor and drawn on the other.
  s.declare_error_processes = true;
  s.imu.gyro_bias_instability_radps = 0.002 * kDphToRadps;
  s.imu.accel_bias_instability_mps2 = 10.0 * kMicroGToMps2;
  s.imu.bias_correlation_s = 3600.0;
  s.imu.gyro_scale_factor_sigma = 7e-6;
  s.imu.gyro_scale_factor = Eigen::Vector3d(5e-6, -6e-6, 7.5e-6);
  s.imu.accel_scale_factor_sigma = 45e-6;
  s.ldv.velocity_noise_rel = 0.0005;
  s.ldv.scale_wander_sigma = 5e-6;
  s.ldv.scale_wander_tau_s = 1200.0;
  s.gnss.markov_sigma_enu_m = Eigen::Vector3d(0.3, 0.3, 0.5);
  s.gnss.markov_tau_s = 60.0;
  const std::string yaml = ScenarioToYaml(s);
  const Scenario back = ParseScenarioYaml(yaml, "round-trip");
  EXPECT_EQ(ScenarioToYaml(back), yaml);
  EXPECT_TRUE(back.declare_error_processes);
  EXPECT_NEAR(back.imu.gyro_bias_instability_radps, s.imu.gyro_bias_instability_radps, 1e-22);
  EXPECT_NEAR(back.imu.accel_bias_instability_mps2, s.imu.accel_bias_instability_mps2, 1e-18);
  EXPECT_EQ(back.imu.bias_correlation_s, 3600.0);
  EXPECT_NEAR(back.imu.gyro_scale_factor_sigma, 7e-6, 1e-20);
  ASSERT_TRUE(back.imu.gyro_scale_factor.has_value());
  EXPECT_LT((*back.imu.gyro_scale_factor - *s.imu.gyro_scale_factor).norm(), 1e-20);
  EXPECT_FALSE(back.imu.accel_scale_factor.has_value());
  EXPECT_NEAR(back.imu.accel_scale_factor_sigma, 45e-6, 1e-20);
  EXPECT_EQ(back.ldv.velocity_noise_rel, 0.0005);
  EXPECT_NEAR(back.ldv.scale_wander_sigma, 5e-6, 1e-20);
  EXPECT_EQ(back.ldv.scale_wander_tau_s, 1200.0);
  EXPECT_EQ(back.gnss.markov_sigma_enu_m, s.gnss.markov_sigma_enu_m);
  EXPECT_EQ(back.gnss.markov_tau_s, 60.0);
  // The file keys, in the units they name.
  const Scenario keys = ParseScenarioYaml(std::string(kMinimal) +
      "declare_error_processes: true\n"
      "imu: {gyro_bias_instability_dph: 0.002, accel_bias_instability_ug: 10, bias_correlation_s: 3600,\n"
      "      gyro_scale_factor_ppm: 7, accel_scale_factor_ppm: 45, gyro_scale_factor_true_ppm: [1, 2, 3],\n"
      "      accel_scale_factor_true_ppm: [-10, 0, 10]}\n"
      "ldv: {velocity_noise_rel: 0.0005, scale_wander_ppm: 5, scale_wander_tau_s: 1200}\n"
      "gnss: {markov_sigma_enu_m: [0.3, 0.3, 0.5], markov_tau_s: 60}\n", "keys");
  EXPECT_TRUE(keys.declare_error_processes);
  EXPECT_DOUBLE_EQ(keys.imu.gyro_bias_instability_radps, 0.002 * kDphToRadps);
  EXPECT_DOUBLE_EQ(keys.imu.accel_bias_instability_mps2, 10.0 * kMicroGToMps2);
  EXPECT_DOUBLE_EQ(keys.imu.gyro_scale_factor_sigma, 7e-6);
  EXPECT_DOUBLE_EQ((*keys.imu.accel_scale_factor)[0], -10e-6);
  EXPECT_DOUBLE_EQ((*keys.imu.gyro_scale_factor)[2], 3e-6);
  EXPECT_DOUBLE_EQ(keys.ldv.scale_wander_sigma, 5e-6);
  EXPECT_EQ(keys.gnss.markov_sigma_enu_m, Eigen::Vector3d(0.3, 0.3, 0.5));
  EXPECT_FALSE(ParseScenarioYaml(kMinimal, "minimal").declare_error_processes);
  EXPECT_EQ(back.description, s.description);
  EXPECT_NEAR(back.misalignment.heading_rad, s.misalignment.heading_rad, 1e-17);
  EXPECT_NEAR(back.drive.segments.back().duration_s, 60.0, 0.0);
  // A drive that starts moving.
  const Scenario rolling =
      ParseScenarioYaml("start: {speed_mps: 12.5}\nprofile:\n  - {type: cruise, distance_m: 100}\n", "rolling");
  EXPECT_EQ(rolling.drive.start_speed_mps, 12.5);
  EXPECT_EQ(ScenarioToYaml(ParseScenarioYaml(ScenarioToYaml(rolling), "again")), ScenarioToYaml(rolling));
  EXPECT_DOUBLE_EQ(rolling.drive.Duration_s(), 8.0);
}

TEST(Scenario, PaperSimHasThePapersValues) {
  const Scenario s = PaperSimScenario();
  // §3.1 sensor values.
  EXPECT_DOUBLE_EQ(s.imu.gyro_bias_sigma_radps, 0.01 * kDphToRadps);
  EXPECT_EQ(*s.imu.gyro_bias_radps, Eigen::Vector3d::Constant(0.01 * kDphToRadps));
  EXPECT_DOUBLE_EQ(s.imu.gyro_arw_radpsqrts, 0.0005 * kDpshToRadpss);
  EXPECT_EQ(*s.imu.accel_bias_mps2, Eigen::Vector3d::Constant(50 * kMicroGToMps2));
  EXPECT_DOUBLE_EQ(s.imu.accel_vrw_mpspsqrts, 20 * kUgpsHzToMpsps);
  EXPECT_DOUBLE_EQ(s.ldv.tilt_error_beam1_rad, 1.0 * kDegToRad);
  EXPECT_DOUBLE_EQ(s.ldv.tilt_error_beam2_rad, 1.0 * kDegToRad);
  EXPECT_DOUBLE_EQ(s.ldv.velocity_noise_mps, 0.02);
  EXPECT_EQ(s.gnss.sigma_enu_m, Eigen::Vector3d::Constant(0.5));
  EXPECT_DOUBLE_EQ(s.imu.rate_hz, 100.0);
  // (0.5, 0.3, 1) deg read as pitch, roll, heading.
  EXPECT_DOUBLE_EQ(s.misalignment.heading_rad, 1.0 * kDegToRad);
  EXPECT_DOUBLE_EQ(s.misalignment.pitch_rad, 0.5 * kDegToRad);
  EXPECT_DOUBLE_EQ(s.misalignment.roll_rad, 0.3 * kDegToRad);
  // Static 780 s; dataset.yaml's alignment period.
  EXPECT_DOUBLE_EQ(s.DeclaredSensors().alignment.static_end_s, 780.0);
  // §3.2's calibrated values in the drive.
  const Scenario d = PaperDriveScenario();
  EXPECT_DOUBLE_EQ(d.misalignment.heading_rad, -0.31209 * kDegToRad);
  EXPECT_NEAR(0.5 * (d.ldv.tilt_error_beam1_rad + d.ldv.tilt_error_beam2_rad), 0.60414 * kDegToRad, 1e-15);
  EXPECT_LT(d.ldv.tilt_error_beam1_rad, d.ldv.tilt_error_beam2_rad);  // Fig. 7: the fore beam reads higher
  EXPECT_DOUBLE_EQ(d.imu.gyro_bias_sigma_radps, 0.003 * kDphToRadps);
  EXPECT_FALSE(d.imu.gyro_bias_radps.has_value());  // drawn per seed
  EXPECT_EQ(d.gnss.sigma_enu_m.head<2>(), Eigen::Vector2d::Constant(0.1));
}

TEST(Scenario, DefaultsAreThePapersSensorsAtNudt) {
  const Scenario s = ParseScenarioYaml(kMinimal, "minimal");
  EXPECT_NEAR(s.drive.start.lat_rad * kRadToDeg, 28.2, 1e-12);
  EXPECT_NEAR(s.drive.start.lon_rad * kRadToDeg, 113.0, 1e-12);
  const SensorConfig declared = s.DeclaredSensors();
  const SensorConfig spec_defaults;  // SPEC §3 dataset.yaml defaults
  EXPECT_DOUBLE_EQ(declared.imu.gyro_bias_radps, spec_defaults.imu.gyro_bias_radps);
  EXPECT_DOUBLE_EQ(declared.imu.accel_vrw_mpspsqrts, spec_defaults.imu.accel_vrw_mpspsqrts);
  EXPECT_DOUBLE_EQ(declared.ldv.velocity_noise_mps, spec_defaults.ldv.velocity_noise_mps);
  EXPECT_EQ(declared.gnss.sigma_enu_m, spec_defaults.gnss.sigma_enu_m);
  EXPECT_EQ(s.misalignment.heading_rad, 0.0);
  EXPECT_EQ(s.drive.jolts.heave_rms_m, 0.0);
}

TEST(Scenario, WithPerfectSensorsRemovesEveryErrorButKeepsTheRatings) {
  const Scenario s = WithPerfectSensors(PaperSimScenario());
  EXPECT_TRUE(s.perfect_sensors);
  EXPECT_EQ(s.misalignment.C_b_m(), Eigen::Matrix3d::Identity());
  EXPECT_EQ(s.ldv.tilt_error_beam1_rad, 0.0);
  EXPECT_EQ(s.ldv.tilt_error_beam2_rad, 0.0);
  EXPECT_EQ(s.ldv.min_trackable_speed_mps, 0.0);
  // dataset.yaml still declares the ratings: they weight the estimators.
  EXPECT_DOUBLE_EQ(s.DeclaredSensors().ldv.velocity_noise_mps, 0.02);
  EXPECT_EQ(s.DeclaredSensors().gnss.sigma_enu_m, Eigen::Vector3d::Constant(0.5));
  // The drive is untouched.
  EXPECT_DOUBLE_EQ(s.drive.Duration_s(), PaperSimScenario().drive.Duration_s());
  EXPECT_DOUBLE_EQ(s.drive.jolts.pitch_rms_rad, PaperSimScenario().drive.jolts.pitch_rms_rad);
}

TEST(Scenario, BadYamlNamesFileAndLine) {
  EXPECT_EQ(ParseError("name: x\nprofile: a: b\n"), "bad.yaml:2: bad YAML: illegal map value");
  const std::string unbalanced = ParseError("name: x\nprofile: [\n  - {type: stop, duration_s: 1}\n");
  EXPECT_TRUE(std::regex_search(unbalanced, std::regex("^bad\\.yaml:[0-9]+: bad YAML"))) << unbalanced;
  EXPECT_EQ(ParseError(""), "bad.yaml: empty scenario");
}

TEST(Scenario, UnknownKeysAndBadValuesAreErrorsAtTheirLine) {
  EXPECT_EQ(ParseError(std::string(kMinimal) + "imu:\n  rate_hz: 100\n  gyro_bias_dhp: 0.01\n"),
            "bad.yaml:5: imu.gyro_bias_dhp: unknown key");
  EXPECT_EQ(ParseError(std::string(kMinimal) + "imu:\n  rate_hz: fast\n"),
            "bad.yaml:4: imu.rate_hz: expected a number, got 'fast'");
  EXPECT_EQ(ParseError(std::string(kMinimal) + "gnss:\n  sigma_enu_m: [1, 2]\n"),
            "bad.yaml:4: gnss.sigma_enu_m: expected a list of 3 numbers [x, y, z]");
  EXPECT_EQ(ParseError(std::string(kMinimal) + "colour: blue\n"), "bad.yaml:3: colour: unknown key");
  EXPECT_EQ(ParseError("profile:\n  - {type: stop, duration_s: 10}\n  - {type: fly}\n"),
            "bad.yaml:3: profile[1].type: expected stop, cruise, speed or turn, got 'fly'");
  EXPECT_EQ(ParseError("profile:\n  - {type: turn, angle_deg: 90, to_mps: 3}\n"),
            "bad.yaml:2: profile[0].to_mps: unknown key");
  EXPECT_EQ(ParseError("profile:\n  - {type: stop, duration_s: -1}\n"),
            "bad.yaml:2: profile[0].duration_s: must be positive");
  EXPECT_EQ(ParseError("name: x\n"), "bad.yaml:1: profile: required (the list of drive segments)");
}

TEST(Scenario, BadErrorProcessValuesAreErrorsAtTheirLine) {
  const std::string m = kMinimal;
  EXPECT_EQ(ParseError(m + "imu:\n  rate_hz: 100\n  gyro_bias_instability_dph: -1\n"),
            "bad.yaml:5: imu.gyro_bias_instability_dph: must be >= 0");
  EXPECT_EQ(ParseError(m + "imu:\n  accel_bias_instability_ug: 10\n"),
            "bad.yaml:4: imu.bias_correlation_s: must be positive where a bias instability is given");
  EXPECT_EQ(ParseError(m + "imu:\n  accel_bias_instability_ug: 10\n  bias_correlation_s: 0\n"),
            "bad.yaml:5: imu.bias_correlation_s: must be positive where a bias instability is given");
  EXPECT_EQ(ParseError(m + "imu:\n  gyro_scale_factor_ppm: lots\n"),
            "bad.yaml:4: imu.gyro_scale_factor_ppm: expected a number, got 'lots'");
  EXPECT_EQ(ParseError(m + "imu:\n  accel_scale_factor_true_ppm: [1, 2]\n"),
            "bad.yaml:4: imu.accel_scale_factor_true_ppm: expected a list of 3 numbers [x, y, z]");
  EXPECT_EQ(ParseError(m + "imu:\n  gyro_scale_factor_ppn: 7\n"), "bad.yaml:4: imu.gyro_scale_factor_ppn: unknown key");
  EXPECT_EQ(ParseError(m + "ldv:\n  velocity_noise_rel: -0.1\n"), "bad.yaml:4: ldv.velocity_noise_rel: must be >= 0");
  EXPECT_EQ(ParseError(m + "ldv:\n  velocity_noise_rel: 1.5\n"), "bad.yaml:4: ldv.velocity_noise_rel: must be below 1");
  EXPECT_EQ(ParseError(m + "ldv:\n  scale_wander_ppm: 5\n"),
            "bad.yaml:4: ldv.scale_wander_tau_s: must be positive where scale_wander_ppm is given");
  EXPECT_EQ(ParseError(m + "ldv:\n  scale_wander_ppm: 5\n  scale_wander_tau_s: -3\n"),
            "bad.yaml:5: ldv.scale_wander_tau_s: must be >= 0");
  EXPECT_EQ(ParseError(m + "gnss:\n  rate_hz: 10\n  markov_sigma_enu_m: [0.3, -0.3, 0.5]\n  markov_tau_s: 60\n"),
            "bad.yaml:5: gnss.markov_sigma_enu_m: must be >= 0");
  EXPECT_EQ(ParseError(m + "gnss:\n  markov_sigma_enu_m: [0.3, 0.3, 0.5]\n"),
            "bad.yaml:4: gnss.markov_tau_s: must be positive where markov_sigma_enu_m is given");
  EXPECT_EQ(ParseError(m + "gnss:\n  markov_tau_s: .inf\n"), "bad.yaml:4: gnss.markov_tau_s: must be finite");
  EXPECT_EQ(ParseError(m + "declare_error_processes: maybe\n"),
            "bad.yaml:3: declare_error_processes: expected true or false");
  // A scale factor of 20 % passes the parser and fails the scenario's own check.
  EXPECT_EQ(ParseError(m + "imu:\n  gyro_scale_factor_true_ppm: [0, 200000, 0]\n"),
            "bad.yaml: imu scale factors must be finite and within 100000 ppm");
}

TEST(Scenario, InvalidDrivesAreErrorsAtTheSegmentsLine) {
  const std::string stop_at_speed =
      "profile:\n"
      "  - {type: speed, to_mps: 10}\n"
      "  - {type: cruise, duration_s: 5}\n"
      "  - {type: stop, duration_s: 10}\n";
  const std::string message = ParseError(stop_at_speed);
  EXPECT_EQ(message.rfind("bad.yaml:4: profile[2]: stop at 10", 0), 0u) << message;
  EXPECT_EQ(ParseError("profile:\n  - {type: turn, angle_deg: 90}\n"),
            "bad.yaml:2: profile[0]: turn at speed 0: a car cannot turn on the spot");
  const std::string grades =
      "profile:\n  - {type: speed, to_mps: 10}\nroad:\n  grade:\n"
      "    - {at_m: 100, grade_percent: 2, length_m: 50}\n"
      "    - {at_m: 120, grade_percent: 0}\n";
  EXPECT_EQ(ParseError(grades),
            "bad.yaml:6: road.grade[1]: grade changes must be in order of distance and not overlap");
  EXPECT_EQ(ParseError(std::string(kMinimal) + "misalignment: {heading_deg: 45}\n"),
            "bad.yaml: misalignment angles must be within +-10 deg");
}

TEST(Scenario, UnknownNameOrMissingFileIsAnInputError) {
  EXPECT_THROW(LoadScenario("paper-simm"), InputError);
  EXPECT_THROW(LoadScenario("/nonexistent/dir/x.yaml"), InputError);
}

}  // namespace
}  // namespace ldvcal::sim
