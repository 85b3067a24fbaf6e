// dataset.yaml and truth.yaml: SPEC defaults, unit conversions (checked against the units
// written out from their definitions, not against our constants), warnings for unknown keys,
// one test per rejected value, exact round trips.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <random>

#include "io_test_util.h"
#include "ldvcal/core/units.h"
#include "ldvcal/io/dataset.h"

namespace ldvcal {
namespace {

using test::Bits;
using test::ExpectInputError;
using test::IoData;
using test::ScratchDir;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

// Unit definitions written out independently of core/units.h.
constexpr double kPiHere = 3.141592653589793;
constexpr double kDeg = kPiHere / 180.0;  // rad
constexpr double kHour = 3600.0;          // s
constexpr double kMicroG = 9.80665e-6;    // m/s^2 (standard gravity, BIPM)

// Relative tolerance for a value computed in two orders of multiplication.
constexpr double kRel = 4e-16;

void ExpectClose(double expected, double actual) { EXPECT_NEAR(actual, expected, kRel * std::abs(expected)); }

void ExpectSpecDefaults(const SensorConfig& config) {
  EXPECT_EQ(config.imu.axes, ImuAxes::kRFU);
  ExpectClose(0.01 * kDeg / kHour, config.imu.gyro_bias_radps);
  ExpectClose(0.0005 * kDeg / std::sqrt(kHour), config.imu.gyro_arw_radpsqrts);
  ExpectClose(50 * kMicroG, config.imu.accel_bias_mps2);
  ExpectClose(20 * kMicroG, config.imu.accel_vrw_mpspsqrts);
  EXPECT_EQ(config.ldv.wavelength_m, 532.0e-9);
  ExpectClose(70.0 * kDeg, config.ldv.design_tilt_rad);
  EXPECT_EQ(config.ldv.velocity_noise_mps, 0.02);
  EXPECT_EQ(config.ldv.lever_arm_b_m, Eigen::Vector3d::Zero());
  EXPECT_EQ(config.gnss.lever_arm_b_m, Eigen::Vector3d::Zero());
  EXPECT_EQ(config.gnss.sigma_enu_m, Eigen::Vector3d::Constant(0.5));
  EXPECT_EQ(config.alignment.static_start_s, 0.0);
  EXPECT_EQ(config.alignment.static_end_s, 780.0);
}

TEST(DatasetYaml, FileWithoutKeysGivesTheSpecDefaults) {
  std::vector<std::string> warnings;
  ExpectSpecDefaults(ReadDatasetYaml(IoData("dataset_comments_only.yaml"), &warnings));
  EXPECT_TRUE(warnings.empty());
}

TEST(DatasetYaml, DefaultSensorConfigIsTheSpecDefaults) { ExpectSpecDefaults(SensorConfig{}); }

TEST(DatasetYaml, ConvertsEveryKeyToSi) {
  std::vector<std::string> warnings;
  const SensorConfig config = ReadDatasetYaml(IoData("dataset_full.yaml"), &warnings);
  EXPECT_TRUE(warnings.empty());
  EXPECT_EQ(config.imu.axes, ImuAxes::kFRD);
  ExpectClose(0.02 * kDeg / kHour, config.imu.gyro_bias_radps);                // 9.70e-8 rad/s
  ExpectClose(0.001 * kDeg / std::sqrt(kHour), config.imu.gyro_arw_radpsqrts);  // 2.91e-7 rad/sqrt(s)
  ExpectClose(100 * kMicroG, config.imu.accel_bias_mps2);                      // 9.81e-4 m/s^2
  ExpectClose(30 * kMicroG, config.imu.accel_vrw_mpspsqrts);                   // 2.94e-4 m/s/sqrt(s)
  EXPECT_EQ(config.ldv.wavelength_m, 632.8e-9);
  ExpectClose(68.5 * kDeg, config.ldv.design_tilt_rad);
  EXPECT_EQ(config.ldv.velocity_noise_mps, 0.01);
  EXPECT_EQ(config.ldv.lever_arm_b_m, Eigen::Vector3d(0.12, -1.5, -0.8));
  EXPECT_EQ(config.gnss.lever_arm_b_m, Eigen::Vector3d(0.0, 0.4, 1.6));
  EXPECT_EQ(config.gnss.sigma_enu_m, Eigen::Vector3d(0.02, 0.03, 0.05)) << "sigma_enu_m overrides sigma_m";
  EXPECT_EQ(config.alignment.static_start_s, 10.0);
  EXPECT_EQ(config.alignment.static_end_s, 610.5);
}

TEST(DatasetYaml, SigmaMAloneSetsAllThreeAxes) {
  const SensorConfig config = ReadDatasetYaml(IoData("dataset_sigma_m_only.yaml"), nullptr);
  EXPECT_EQ(config.gnss.sigma_enu_m, Eigen::Vector3d::Constant(0.3));
}

TEST(DatasetYaml, UnknownKeysAreWarnedAboutAndIgnored) {
  std::vector<std::string> warnings;
  const SensorConfig config = ReadDatasetYaml(IoData("dataset_unknown_key.yaml"), &warnings);
  ExpectSpecDefaults(config);
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_THAT(warnings[0], HasSubstr("dataset_unknown_key.yaml: unknown key 'imu.rate_hz' ignored"));
  EXPECT_THAT(warnings[1], HasSubstr("dataset_unknown_key.yaml: unknown key 'vehicle' ignored"));
}

TEST(DatasetYaml, RejectsUnknownAxes) {
  ExpectInputError([] { ReadDatasetYaml(IoData("dataset_bad_axes.yaml"), nullptr); },
                   {"dataset_bad_axes.yaml:3: ", "imu.axes must be one of RFU, FRD, FLU, found 'XYZ'"});
}

TEST(DatasetYaml, RejectsZeroSigma) {
  ExpectInputError([] { ReadDatasetYaml(IoData("dataset_zero_sigma.yaml"), nullptr); },
                   {"dataset_zero_sigma.yaml:3: ", "gnss.sigma_m must be > 0, found 0"});
}

TEST(DatasetYaml, RejectsNegativeSigmaInAVector) {
  ExpectInputError([] { ReadDatasetYaml(IoData("dataset_negative_sigma_enu.yaml"), nullptr); },
                   {"dataset_negative_sigma_enu.yaml:2: ", "gnss.sigma_enu_m[1] must be > 0, found -0.5"});
}

TEST(DatasetYaml, RejectsNegativeNoise) {
  ExpectInputError([] { ReadDatasetYaml(IoData("dataset_negative_noise.yaml"), nullptr); },
                   {"dataset_negative_noise.yaml:2: ", "imu.gyro_arw_dpsh must be > 0, found -0.001"});
}

TEST(DatasetYaml, RejectsNonNumericValue) {
  ExpectInputError([] { ReadDatasetYaml(IoData("dataset_non_numeric.yaml"), nullptr); },
                   {"dataset_non_numeric.yaml:3: ", "imu.accel_bias_ug must be a number, found 'fifty'"});
}

TEST(DatasetYaml, RejectsNonFiniteValue) {
  ExpectInputError([] { ReadDatasetYaml(IoData("dataset_non_finite.yaml"), nullptr); },
                   {"dataset_non_finite.yaml:2: ", "ldv.velocity_noise_mps must be finite, found 'nan'"});
}

TEST(DatasetYaml, RejectsYamlSyntaxErrorWithItsLine) {
  ExpectInputError([] { ReadDatasetYaml(IoData("dataset_syntax_error.yaml"), nullptr); },
                   {"dataset_syntax_error.yaml:", "invalid YAML"});
}

TEST(DatasetYaml, RejectsDuplicateKey) {
  ExpectInputError([] { ReadDatasetYaml(IoData("dataset_duplicate_key.yaml"), nullptr); },
                   {"dataset_duplicate_key.yaml:4: ", "duplicate key 'ldv.design_tilt_deg'"});
}

TEST(DatasetYaml, RejectsLeverArmOfTwoNumbers) {
  ExpectInputError([] { ReadDatasetYaml(IoData("dataset_bad_lever_arm.yaml"), nullptr); },
                   {"dataset_bad_lever_arm.yaml:2: ", "ldv.lever_arm_b_m must be a list of 3 numbers"});
}

TEST(DatasetYaml, RejectsDesignTiltOutsideZeroToNinety) {
  ExpectInputError([] { ReadDatasetYaml(IoData("dataset_tilt_out_of_range.yaml"), nullptr); },
                   {"dataset_tilt_out_of_range.yaml:2: ", "ldv.design_tilt_deg must be in (0, 90), found 110"});
}

TEST(DatasetYaml, RejectsStaticEndBeforeStart) {
  ExpectInputError([] { ReadDatasetYaml(IoData("dataset_static_reversed.yaml"), nullptr); },
                   {"dataset_static_reversed.yaml:3: ", "alignment.static_end_s 780 is before alignment.static_start_s 800"});
}

TEST(DatasetYaml, RoundTripIsBitExact) {
  ScratchDir dir;
  std::mt19937_64 engine(11);
  std::uniform_real_distribution<double> unit(0.1, 10.0);
  for (int trial = 0; trial < 60; ++trial) {
    SensorConfig config;
    config.imu.axes = trial % 3 == 0 ? ImuAxes::kRFU : (trial % 3 == 1 ? ImuAxes::kFRD : ImuAxes::kFLU);
    // Values as a file would hold them, converted as the reader converts them.
    config.imu.gyro_bias_radps = unit(engine) * kDphToRadps;
    config.imu.gyro_arw_radpsqrts = unit(engine) * kDpshToRadpss;
    config.imu.accel_bias_mps2 = unit(engine) * kMicroGToMps2;
    config.imu.accel_vrw_mpspsqrts = unit(engine) * kUgpsHzToMpsps;
    config.ldv.wavelength_m = unit(engine) * 1e-7;
    config.ldv.design_tilt_rad = 8.0 * unit(engine) * kDegToRad;
    config.ldv.velocity_noise_mps = unit(engine) * 1e-3;
    config.ldv.lever_arm_b_m = Eigen::Vector3d(unit(engine), -unit(engine), unit(engine));
    config.gnss.lever_arm_b_m = Eigen::Vector3d(-unit(engine), unit(engine), -unit(engine));
    config.gnss.sigma_enu_m = Eigen::Vector3d(unit(engine), unit(engine), unit(engine));
    config.alignment.static_start_s = unit(engine);
    config.alignment.static_end_s = 100.0 * unit(engine);
    WriteDatasetYaml(dir.File("dataset.yaml"), config);
    std::vector<std::string> warnings;
    const SensorConfig read = ReadDatasetYaml(dir.File("dataset.yaml"), &warnings);
    ASSERT_TRUE(warnings.empty()) << warnings.front();
    ASSERT_EQ(read.imu.axes, config.imu.axes);
    ASSERT_EQ(Bits(read.imu.gyro_bias_radps), Bits(config.imu.gyro_bias_radps));
    ASSERT_EQ(Bits(read.imu.gyro_arw_radpsqrts), Bits(config.imu.gyro_arw_radpsqrts));
    ASSERT_EQ(Bits(read.imu.accel_bias_mps2), Bits(config.imu.accel_bias_mps2));
    ASSERT_EQ(Bits(read.imu.accel_vrw_mpspsqrts), Bits(config.imu.accel_vrw_mpspsqrts));
    ASSERT_EQ(Bits(read.ldv.wavelength_m), Bits(config.ldv.wavelength_m));
    ASSERT_EQ(Bits(read.ldv.design_tilt_rad), Bits(config.ldv.design_tilt_rad));
    ASSERT_EQ(Bits(read.ldv.velocity_noise_mps), Bits(config.ldv.velocity_noise_mps));
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(Bits(read.ldv.lever_arm_b_m[k]), Bits(config.ldv.lever_arm_b_m[k]));
      ASSERT_EQ(Bits(read.gnss.lever_arm_b_m[k]), Bits(config.gnss.lever_arm_b_m[k]));
      ASSERT_EQ(Bits(read.gnss.sigma_enu_m[k]), Bits(config.gnss.sigma_enu_m[k]));
    }
    ASSERT_EQ(Bits(read.alignment.static_start_s), Bits(config.alignment.static_start_s));
    ASSERT_EQ(Bits(read.alignment.static_end_s), Bits(config.alignment.static_end_s));
  }
}

TEST(DatasetYaml, WritesDefaultsAsTheSpecWritesThem) {
  // Shortest text among the exact candidates: 0.01, not 0.010000000000000002.
  ScratchDir dir;
  WriteDatasetYaml(dir.File("dataset.yaml"), SensorConfig{});
  const std::string text = test::Slurp(dir.File("dataset.yaml"));
  for (const char* entry : {"axes: RFU", "gyro_bias_dph: 0.01", "gyro_arw_dpsh: 5e-04", "accel_bias_ug: 50",
                            "accel_vrw_ugpsHz: 20", "design_tilt_deg: 70", "velocity_noise_mps: 0.02",
                            "sigma_enu_m: [0.5, 0.5, 0.5]", "static_end_s: 780"}) {
    EXPECT_THAT(text, HasSubstr(entry));
  }
}

TEST(DatasetYaml, WriterRefusesWhatTheReaderRejects) {
  ScratchDir dir;
  SensorConfig config;
  config.gnss.sigma_enu_m.z() = 0.0;
  ExpectInputError([&] { WriteDatasetYaml(dir.File("dataset.yaml"), config); },
                   {"dataset.yaml: refusing to write: gnss.sigma_enu_m[2] must be finite and > 0"});
  EXPECT_EQ(dir.Listing(), "");
}

// ------------------------------------------------------------------ optional error processes

TEST(DatasetYaml, OptionalErrorProcessesAreUnknownWhenAbsent) {
  for (const char* file : {"dataset_full.yaml", "dataset_comments_only.yaml"}) {
    SCOPED_TRACE(file);
    const SensorConfig config = ReadDatasetYaml(IoData(file), nullptr);
    EXPECT_FALSE(config.imu.gyro_bias_instability_radps.has_value());
    EXPECT_FALSE(config.imu.accel_bias_instability_mps2.has_value());
    EXPECT_FALSE(config.imu.bias_correlation_s.has_value());
    EXPECT_FALSE(config.imu.gyro_scale_factor.has_value());
    EXPECT_FALSE(config.imu.accel_scale_factor.has_value());
    EXPECT_FALSE(config.ldv.velocity_noise_rel.has_value());
    EXPECT_FALSE(config.gnss.markov_sigma_enu_m.has_value());
    EXPECT_FALSE(config.gnss.markov_tau_s.has_value());
  }
  // ... and the writer writes none of them then.
  ScratchDir dir;
  WriteDatasetYaml(dir.File("dataset.yaml"), SensorConfig{});
  const std::string text = test::Slurp(dir.File("dataset.yaml"));
  for (const char* key : {"instability", "bias_correlation_s", "scale_factor", "velocity_noise_rel", "markov"}) {
    EXPECT_THAT(text, ::testing::Not(HasSubstr(key)));
  }
}

TEST(DatasetYaml, ReadsTheOptionalErrorProcessesInSi) {
  std::vector<std::string> warnings;
  const SensorConfig config = ReadDatasetYaml(IoData("dataset_error_processes.yaml"), &warnings);
  EXPECT_TRUE(warnings.empty()) << "known keys, no unknown-key warning: " << warnings.front();
  ExpectClose(0.002 * kDeg / kHour, config.imu.gyro_bias_instability_radps.value());  // 9.70e-9 rad/s
  ExpectClose(10 * kMicroG, config.imu.accel_bias_instability_mps2.value());         // 9.81e-5 m/s^2
  EXPECT_EQ(config.imu.bias_correlation_s.value(), 3600.0);
  ExpectClose(10e-6, config.imu.gyro_scale_factor.value());
  ExpectClose(60e-6, config.imu.accel_scale_factor.value());
  EXPECT_EQ(config.ldv.velocity_noise_rel.value(), 0.0005);
  EXPECT_EQ(config.gnss.markov_sigma_enu_m.value(), Eigen::Vector3d(0.3, 0.3, 0.5));
  EXPECT_EQ(config.gnss.markov_tau_s.value(), 60.0);
  EXPECT_EQ(config.gnss.sigma_enu_m, Eigen::Vector3d(0.5, 0.5, 0.8)) << "the total is unchanged";
  // Zero is a known value (no such process), not an error.
  const SensorConfig zero = ParseDatasetYaml(
      "imu:\n  gyro_scale_factor_ppm: 0\ngnss:\n  markov_sigma_enu_m: [0, 0, 0]\n", "zero.yaml", nullptr);
  EXPECT_EQ(zero.imu.gyro_scale_factor.value(), 0.0);
  EXPECT_EQ(zero.gnss.markov_sigma_enu_m.value(), Eigen::Vector3d::Zero());
}

// The error message of parsing `text` as dataset.yaml, or "" if it parsed.
std::string DatasetYamlError(const std::string& text) {
  try {
    ParseDatasetYaml(text, "bad.yaml", nullptr);
  } catch (const InputError& error) {
    return error.what();
  }
  return "";
}

TEST(DatasetYaml, RejectsEveryBadErrorProcessValueWithItsLine) {
  EXPECT_EQ(DatasetYamlError("imu:\n  gyro_bias_instability_dph: -0.002\n"),
            "bad.yaml:2: imu.gyro_bias_instability_dph must be >= 0, found -0.002");
  EXPECT_EQ(DatasetYamlError("imu:\n  axes: RFU\n  accel_bias_instability_ug: nan\n"),
            "bad.yaml:3: imu.accel_bias_instability_ug must be finite, found 'nan'");
  EXPECT_EQ(DatasetYamlError("imu:\n  bias_correlation_s: 0\n"), "bad.yaml:2: imu.bias_correlation_s must be > 0, found 0");
  EXPECT_EQ(DatasetYamlError("imu:\n  gyro_scale_factor_ppm: -10\n"),
            "bad.yaml:2: imu.gyro_scale_factor_ppm must be >= 0, found -10");
  EXPECT_EQ(DatasetYamlError("imu:\n  accel_scale_factor_ppm: sixty\n"),
            "bad.yaml:2: imu.accel_scale_factor_ppm must be a number, found 'sixty'");
  EXPECT_EQ(DatasetYamlError("ldv:\n  velocity_noise_rel: -0.0005\n"),
            "bad.yaml:2: ldv.velocity_noise_rel must be >= 0, found -5e-04");
  EXPECT_EQ(DatasetYamlError("ldv:\n  velocity_noise_rel: inf\n"),
            "bad.yaml:2: ldv.velocity_noise_rel must be finite, found 'inf'");
  EXPECT_EQ(DatasetYamlError("gnss:\n  markov_sigma_enu_m: [0.3, -0.3, 0.5]\n"),
            "bad.yaml:2: gnss.markov_sigma_enu_m[1] must be >= 0, found -0.3");
  EXPECT_THAT(DatasetYamlError("gnss:\n  markov_sigma_enu_m: [0.3, 0.3]\n"),
              ::testing::StartsWith("bad.yaml:2: gnss.markov_sigma_enu_m must be a list of 3 numbers"));
  EXPECT_EQ(DatasetYamlError("gnss:\n  markov_tau_s: -60\n"), "bad.yaml:2: gnss.markov_tau_s must be > 0, found -60");
  EXPECT_EQ(DatasetYamlError("gnss:\n  markov_tau_s: 60\n  markov_tau_s: 61\n"),
            "bad.yaml:3: duplicate key 'gnss.markov_tau_s'");
}

TEST(DatasetYaml, RejectsAGaussMarkovPartAboveTheTotal) {
  // Against sigma_enu_m, axis by axis, at the line of the offending element.
  EXPECT_EQ(DatasetYamlError("gnss:\n  sigma_enu_m: [0.5, 0.5, 0.8]\n  markov_sigma_enu_m:\n    - 0.3\n    - 0.3\n"
                             "    - 0.9\n"),
            "bad.yaml:6: gnss.markov_sigma_enu_m[2] 0.9 exceeds gnss.sigma_enu_m[2] 0.8 (the total 1-sigma, white "
            "and correlated together)");
  // Against sigma_m, in whichever order the keys come.
  EXPECT_EQ(DatasetYamlError("gnss:\n  markov_sigma_enu_m: [0.4, 0.3, 0.3]\n  sigma_m: 0.35\n"),
            "bad.yaml:2: gnss.markov_sigma_enu_m[0] 0.4 exceeds gnss.sigma_m 0.35 (the total 1-sigma, white and "
            "correlated together)");
  // Equal is allowed (all of the error correlated); without a total in the file there is no check
  // (gnss.csv's sigma columns are the totals).
  EXPECT_EQ(DatasetYamlError("gnss:\n  sigma_enu_m: [0.5, 0.5, 0.8]\n  markov_sigma_enu_m: [0.5, 0.5, 0.8]\n"), "");
  EXPECT_EQ(DatasetYamlError("gnss:\n  markov_sigma_enu_m: [2, 2, 3]\n"), "");
}

TEST(DatasetYaml, OptionalErrorProcessesRoundTripBitExactly) {
  ScratchDir dir;
  std::mt19937_64 engine(13);
  std::uniform_real_distribution<double> unit(0.1, 10.0);
  for (int trial = 0; trial < 60; ++trial) {
    SensorConfig config;
    // Values as a file would hold them, converted as the reader converts them; every other
    // trial leaves some of them unknown.
    const bool all = trial % 2 == 0;
    config.imu.gyro_bias_instability_radps = unit(engine) * 1e-3 * kDphToRadps;
    config.imu.accel_bias_instability_mps2 = unit(engine) * kMicroGToMps2;
    if (all) config.imu.bias_correlation_s = 1000.0 * unit(engine);
    config.imu.gyro_scale_factor = unit(engine) * 1e-6;
    if (all) config.imu.accel_scale_factor = 10.0 * unit(engine) * 1e-6;
    config.ldv.velocity_noise_rel = unit(engine) * 1e-4;
    config.gnss.sigma_enu_m = Eigen::Vector3d(unit(engine), unit(engine), unit(engine));
    if (all) config.gnss.markov_sigma_enu_m = 0.1 * config.gnss.sigma_enu_m;
    config.gnss.markov_tau_s = 10.0 * unit(engine);
    WriteDatasetYaml(dir.File("dataset.yaml"), config);
    std::vector<std::string> warnings;
    const SensorConfig read = ReadDatasetYaml(dir.File("dataset.yaml"), &warnings);
    ASSERT_TRUE(warnings.empty()) << warnings.front();
    const auto same = [](const std::optional<double>& a, const std::optional<double>& b) {
      return a.has_value() == b.has_value() && (!a || Bits(*a) == Bits(*b));
    };
    ASSERT_TRUE(same(read.imu.gyro_bias_instability_radps, config.imu.gyro_bias_instability_radps));
    ASSERT_TRUE(same(read.imu.accel_bias_instability_mps2, config.imu.accel_bias_instability_mps2));
    ASSERT_TRUE(same(read.imu.bias_correlation_s, config.imu.bias_correlation_s));
    ASSERT_TRUE(same(read.imu.gyro_scale_factor, config.imu.gyro_scale_factor));
    ASSERT_TRUE(same(read.imu.accel_scale_factor, config.imu.accel_scale_factor));
    ASSERT_TRUE(same(read.ldv.velocity_noise_rel, config.ldv.velocity_noise_rel));
    ASSERT_EQ(read.gnss.markov_sigma_enu_m.has_value(), config.gnss.markov_sigma_enu_m.has_value());
    if (config.gnss.markov_sigma_enu_m) {
      for (int k = 0; k < 3; ++k) ASSERT_EQ(Bits((*read.gnss.markov_sigma_enu_m)[k]), Bits((*config.gnss.markov_sigma_enu_m)[k]));
    }
    ASSERT_TRUE(same(read.gnss.markov_tau_s, config.gnss.markov_tau_s));
  }
  // The SPEC's example values are written as the SPEC writes them.
  const SensorConfig spec = ReadDatasetYaml(IoData("dataset_error_processes.yaml"), nullptr);
  WriteDatasetYaml(dir.File("dataset.yaml"), spec);
  const std::string text = test::Slurp(dir.File("dataset.yaml"));
  for (const char* entry : {"gyro_bias_instability_dph: 0.002", "accel_bias_instability_ug: 10", "bias_correlation_s: 3600",
                            "gyro_scale_factor_ppm: 10", "accel_scale_factor_ppm: 60", "velocity_noise_rel: 5e-04",
                            "markov_sigma_enu_m: [0.3, 0.3, 0.5]", "markov_tau_s: 60"}) {
    EXPECT_THAT(text, HasSubstr(entry));
  }
}

TEST(DatasetYaml, WriterRefusesBadErrorProcesses) {
  ScratchDir dir;
  SensorConfig config;
  config.imu.bias_correlation_s = 0.0;
  ExpectInputError([&] { WriteDatasetYaml(dir.File("dataset.yaml"), config); },
                   {"dataset.yaml: refusing to write: imu.bias_correlation_s must be finite and > 0"});
  config = SensorConfig{};
  config.ldv.velocity_noise_rel = -1e-4;
  ExpectInputError([&] { WriteDatasetYaml(dir.File("dataset.yaml"), config); },
                   {"refusing to write: ldv.velocity_noise_rel must be finite and >= 0"});
  config = SensorConfig{};
  config.gnss.markov_sigma_enu_m = Eigen::Vector3d(0.3, 0.6, 0.3);  // the total is 0.5
  ExpectInputError([&] { WriteDatasetYaml(dir.File("dataset.yaml"), config); },
                   {"refusing to write: gnss.markov_sigma_enu_m[1] exceeds gnss.sigma_enu_m[1]"});
  EXPECT_EQ(dir.Listing(), "");
}

// ------------------------------------------------------------------ truth.yaml

TEST(TruthYaml, ReadsFlatNameValuePairs) {
  const std::map<std::string, double> truth = ReadTruthYaml(IoData("truth_values.yaml"));
  EXPECT_THAT(truth, ElementsAre(std::pair<const std::string, double>{"gyro_bias_x_dph", -0.012},
                                 std::pair<const std::string, double>{"heading_misalignment_deg", 1.0},
                                 std::pair<const std::string, double>{"ldv_lever_arm_y_m", -1.5},
                                 std::pair<const std::string, double>{"tilt_error_deg", 0.5}));
}

TEST(TruthYaml, RejectsNestedValue) {
  ExpectInputError([] { ReadTruthYaml(IoData("truth_nested.yaml")); },
                   {"truth_nested.yaml:3: ", "lever_arm must be a number"});
}

TEST(TruthYaml, RoundTripIsBitExact) {
  ScratchDir dir;
  std::mt19937_64 engine(12);
  std::map<std::string, double> truth;
  for (int i = 0; i < 100; ++i) {
    const std::uint64_t bits = engine();
    double value;
    std::memcpy(&value, &bits, sizeof value);
    if (std::isfinite(value)) truth["value_" + std::to_string(i) + "_deg"] = value;
  }
  truth["negative_zero_m"] = -0.0;
  WriteTruthYaml(dir.File("truth.yaml"), truth);
  const std::map<std::string, double> read = ReadTruthYaml(dir.File("truth.yaml"));
  ASSERT_EQ(read.size(), truth.size());
  for (const auto& [name, value] : truth) ASSERT_EQ(Bits(read.at(name)), Bits(value)) << name;
}

}  // namespace
}  // namespace ldvcal
