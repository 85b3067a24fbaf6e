// calibration.json (SPEC §5): the keys as the SPEC fixes them, exact round trip, NaN as null,
// the SI calibration filled from the parameters, and the rejected inputs.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <stdexcept>

#include "io_test_util.h"
#include "ldvcal/core/units.h"
#include "ldvcal/io/calibration_json.h"

namespace ldvcal {
namespace {

using test::Bits;
using test::ExpectInputError;
using test::IoData;
using test::ScratchDir;
using ::testing::ElementsAre;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kDeg = 3.141592653589793 / 180.0;  // rad, written out independently

CalibrationResult SmootherResult() {
  CalibrationResult result;
  result.method = "smoother";
  result.parameters = {
      {"heading_misalignment_deg", 1.0021, 0.0012, true},
      {"tilt_error_deg", 0.9997, 0.0004, true},
      {"pitch_misalignment_deg", -0.31, 0.0021, true},
      {"roll_misalignment_deg", 0.02, kNaN, false},  // not observable on a flat drive
      {"tilt_error_beam1_deg", 1.0497, 0.0006, true},
      {"tilt_error_beam2_deg", 0.9497, 0.0006, true},
      {"ldv_lever_arm_x_m", 0.12, 0.05, true},
      {"ldv_lever_arm_y_m", -1.48, 0.03, true},
      {"ldv_lever_arm_z_m", -0.79, 0.04, true},
      {"ldv_time_offset_s", 0.0031, 0.0002, true},
  };
  result.covariance_names = {"heading_misalignment_deg", "tilt_error_deg"};
  result.covariance.resize(2, 2);
  result.covariance << 1.44e-06, -2.1e-08, -2.1e-08, 1.6e-07;
  result.runtime_s = 1.23;
  result.summary = {{"iterations", 12.0}, {"final_cost", 3456.789}, {"unused", kNaN}};
  result.warnings = {"roll_misalignment_deg is not observable (the drive is flat)", "quote \" and \\ and é"};
  result.identified_as["pitch_misalignment_deg"] =
      "pitch_misalignment_deg - (tilt_error_beam1_deg - tilt_error_beam2_deg)/2";
  result.assumptions = {"equal beam tilt errors", "LDV lever arm held at [0, 0.8, -0.3] m (given, not estimated)"};
  return result;
}

TEST(CalibrationJson, HasTheSpecKeys) {
  const nlohmann::json json = nlohmann::json::parse(CalibrationToJson(SmootherResult()));
  EXPECT_EQ(json["method"], "smoother");
  EXPECT_EQ(json["parameters"]["heading_misalignment_deg"]["value"], 1.0021);
  EXPECT_EQ(json["parameters"]["heading_misalignment_deg"]["sigma"], 0.0012);
  EXPECT_FALSE(json["parameters"]["heading_misalignment_deg"].contains("observable")) << "only where false";
  EXPECT_EQ(json["parameters"]["tilt_error_deg"]["value"], 0.9997);
  EXPECT_TRUE(json["parameters"]["roll_misalignment_deg"]["sigma"].is_null()) << "NaN sigma is null";
  EXPECT_EQ(json["parameters"]["roll_misalignment_deg"]["observable"], false);
  EXPECT_EQ(json["covariance"]["names"], nlohmann::json({"heading_misalignment_deg", "tilt_error_deg"}));
  EXPECT_EQ(json["covariance"]["matrix"], nlohmann::json({{1.44e-06, -2.1e-08}, {-2.1e-08, 1.6e-07}}));
  EXPECT_EQ(json["runtime_s"], 1.23);
  EXPECT_EQ(json["summary"]["iterations"], 12.0);
  EXPECT_TRUE(json["summary"]["unused"].is_null());
  EXPECT_EQ(json["warnings"][1], "quote \" and \\ and é");
}

// A joint calibration's "joint" object (docs/joint-calibration.md): written where set, nested
// valid JSON, NaN as null; the reader keeps reading the top level (what dead reckoning applies).
TEST(CalibrationJson, JointSectionIsWrittenAndTheTopLevelStillReads) {
  CalibrationResult result = SmootherResult();
  EXPECT_FALSE(nlohmann::json::parse(CalibrationToJson(result)).contains("joint"));
  JointCalibration joint;
  joint.per_drive = {"misalignment"};
  JointDriveSummary drive;
  drive.label = "runs/day1";
  drive.alone = {{"heading_misalignment_deg", 1.01, 0.002, true}, {"tilt_error_deg", 0.9996, kNaN, false}};
  drive.joint = drive.alone;
  drive.residuals = {{"gnss", "m", 2400, 0.42, 0.99, 4.1}};
  drive.noise_model = {{"gnss_markov_tau_s", 61.0, 4.0, "estimated"}};
  drive.distance_km = 81.5;
  joint.drives = {drive, drive};
  joint.drives[1].label = "runs/day2";
  joint.agreement.parameters = {"tilt_error_deg"};
  joint.agreement.chi2 = 0.5;
  joint.agreement.dof = 1;
  joint.agreement.p_value = 0.48;
  joint.agreement.chi2_per_parameter = {0.5};
  joint.agreement.p_value_per_parameter = {0.48};
  joint.agreement.verdict = "the 2 drives agree";
  result.joint = joint;
  const std::string text = CalibrationToJson(result);
  const nlohmann::json json = nlohmann::json::parse(text);
  EXPECT_EQ(json["joint"]["per_drive"], nlohmann::json({"misalignment"}));
  EXPECT_EQ(json["joint"]["drives"][1]["label"], "runs/day2");
  EXPECT_EQ(json["joint"]["drives"][0]["alone"]["heading_misalignment_deg"]["sigma"], 0.002);
  EXPECT_TRUE(json["joint"]["drives"][0]["alone"]["tilt_error_deg"]["sigma"].is_null());
  EXPECT_EQ(json["joint"]["drives"][0]["residuals"][0]["rms_normalised"], 0.99);
  EXPECT_EQ(json["joint"]["drives"][0]["noise_model"]["gnss_markov_tau_s"]["source"], "estimated");
  EXPECT_EQ(json["joint"]["agreement"]["dof"], 1);
  EXPECT_EQ(json["joint"]["agreement"]["consistent"], true);
  EXPECT_EQ(json["joint"]["agreement"]["per_parameter"]["tilt_error_deg"]["p_value"], 0.48);
  const CalibrationResult back = CalibrationFromJson(text, "joint.json");
  EXPECT_EQ(back.parameters.size(), result.parameters.size());
  EXPECT_EQ(Bits(back.Find("heading_misalignment_deg")->value), Bits(1.0021));
}

TEST(CalibrationJson, OneParameterAndOneMatrixRowPerLine) {
  const std::string text = CalibrationToJson(SmootherResult());
  EXPECT_THAT(text, ::testing::HasSubstr(
                        "\n    \"heading_misalignment_deg\": {\"value\": 1.0021, \"sigma\": 0.0012},\n"));
  EXPECT_THAT(text, ::testing::HasSubstr("\n      [1.44e-06, -2.1e-08],\n      [-2.1e-08, 1.6e-07]\n"));
}

TEST(CalibrationJson, RoundTripIsBitExactAndKeepsTheOrder) {
  ScratchDir dir;
  std::mt19937_64 engine(31);
  for (int trial = 0; trial < 20; ++trial) {
    CalibrationResult result = SmootherResult();
    for (CalibrationParameter& parameter : result.parameters) {
      std::uint64_t bits = engine();
      std::memcpy(&parameter.value, &bits, sizeof bits);
      if (!std::isfinite(parameter.value)) parameter.value = 1e-300;
      bits = engine() >> 2;  // positive, finite
      std::memcpy(&parameter.sigma, &bits, sizeof bits);
    }
    result.covariance = Eigen::Matrix2d::Random();
    result.runtime_s = std::ldexp(static_cast<double>(engine() >> 11), -40);
    WriteCalibrationJson(dir.File("calibration.json"), result);
    const CalibrationResult read = ReadCalibrationJson(dir.File("calibration.json"));
    ASSERT_EQ(read.method, result.method);
    ASSERT_EQ(read.parameters.size(), result.parameters.size());
    for (std::size_t i = 0; i < read.parameters.size(); ++i) {
      ASSERT_EQ(read.parameters[i].name, result.parameters[i].name) << "order must be kept";
      ASSERT_EQ(Bits(read.parameters[i].value), Bits(result.parameters[i].value));
      ASSERT_EQ(Bits(read.parameters[i].sigma), Bits(result.parameters[i].sigma));
      ASSERT_EQ(read.parameters[i].observable, result.parameters[i].observable);
    }
    ASSERT_EQ(read.covariance_names, result.covariance_names);
    ASSERT_EQ(read.covariance, result.covariance);
    ASSERT_EQ(Bits(read.runtime_s), Bits(result.runtime_s));
    ASSERT_EQ(read.summary.at("final_cost"), result.summary.at("final_cost"));
    ASSERT_TRUE(std::isnan(read.summary.at("unused")));
    ASSERT_EQ(read.warnings, result.warnings);
    ASSERT_EQ(read.assumptions, result.assumptions);
    ASSERT_EQ(read.identified_as, result.identified_as);
  }
  EXPECT_EQ(dir.Listing(), "calibration.json");
}

TEST(CalibrationJson, AssumptionsAndIdentifiedCombinationsAreWrittenOnlyWhereSet) {
  const nlohmann::json json = nlohmann::json::parse(CalibrationToJson(SmootherResult()));
  EXPECT_EQ(json["assumptions"], nlohmann::json({"equal beam tilt errors",
                                                 "LDV lever arm held at [0, 0.8, -0.3] m (given, not estimated)"}));
  EXPECT_EQ(json["parameters"]["pitch_misalignment_deg"]["identified_as"],
            "pitch_misalignment_deg - (tilt_error_beam1_deg - tilt_error_beam2_deg)/2");
  EXPECT_FALSE(json["parameters"]["heading_misalignment_deg"].contains("identified_as")) << "only where set";
  CalibrationResult none = SmootherResult();
  none.assumptions.clear();
  EXPECT_EQ(nlohmann::json::parse(CalibrationToJson(none))["assumptions"], nlohmann::json::array());
  // A file from before the key (tests/data/io/calibration_minimal.json) reads with none.
  EXPECT_TRUE(ReadCalibrationJson(IoData("calibration_minimal.json")).assumptions.empty());
}

TEST(CalibrationJson, RejectsAssumptionsThatAreNotStrings) {
  const std::string base = R"({"method": "kf", "parameters": {"heading_misalignment_deg": {"value": 1},
                               "tilt_error_deg": {"value": 1}}, )";
  EXPECT_THROW(CalibrationFromJson(base + R"("assumptions": "equal tilts"})", "mem"), InputError);
  EXPECT_THROW(CalibrationFromJson(base + R"("assumptions": [1]})", "mem"), InputError);
  const std::string identified = R"({"method": "kf", "parameters": {"heading_misalignment_deg": {"value": 1},
      "tilt_error_deg": {"value": 1, "identified_as": 2}}})";
  EXPECT_THROW(CalibrationFromJson(identified, "mem"), InputError);
  EXPECT_EQ(CalibrationFromJson(base + R"("assumptions": ["a", "b"]})", "mem").assumptions,
            (std::vector<std::string>{"a", "b"}));
}

TEST(CalibrationJson, NanSigmaComesBackAsNan) {
  const CalibrationResult read = CalibrationFromJson(CalibrationToJson(SmootherResult()), "mem");
  EXPECT_TRUE(std::isnan(read.Find("roll_misalignment_deg")->sigma));
  EXPECT_FALSE(read.Find("roll_misalignment_deg")->observable);
}

TEST(CalibrationJson, FillsTheSiCalibrationFromTheParameters) {
  const LdvCalibration c = CalibrationFromJson(CalibrationToJson(SmootherResult()), "mem").calibration;
  EXPECT_NEAR(c.heading_misalignment_rad, 1.0021 * kDeg, 1e-17);
  EXPECT_NEAR(c.pitch_misalignment_rad, -0.31 * kDeg, 1e-17);
  EXPECT_NEAR(c.roll_misalignment_rad, 0.02 * kDeg, 1e-18);
  EXPECT_NEAR(c.tilt_error_beam1_rad, 1.0497 * kDeg, 1e-17) << "per-beam values win over the mean";
  EXPECT_NEAR(c.tilt_error_beam2_rad, 0.9497 * kDeg, 1e-17);
  EXPECT_EQ(c.lever_arm_b_m, Eigen::Vector3d(0.12, -1.48, -0.79));
  EXPECT_EQ(c.time_offset_s, 0.0031);
}

TEST(CalibrationJson, MeanTiltErrorAloneAppliesToBothBeams) {
  const CalibrationResult read = ReadCalibrationJson(IoData("calibration_minimal.json"));
  EXPECT_EQ(read.method, "kf");
  EXPECT_NEAR(read.calibration.heading_misalignment_rad, 1.0021 * kDeg, 1e-17);
  EXPECT_NEAR(read.calibration.tilt_error_beam1_rad, 0.9997 * kDeg, 1e-17);
  EXPECT_EQ(read.calibration.tilt_error_beam1_rad, read.calibration.tilt_error_beam2_rad);
  EXPECT_EQ(read.calibration.pitch_misalignment_rad, 0.0);
  EXPECT_EQ(read.calibration.lever_arm_b_m, Eigen::Vector3d::Zero());
  EXPECT_EQ(read.covariance(0, 0), 1.44e-06);
  EXPECT_EQ(read.runtime_s, 1.23);
  EXPECT_TRUE(read.summary.empty());
}

TEST(CalibrationJson, RejectsSyntaxErrorWithItsLine) {
  ExpectInputError([] { ReadCalibrationJson(IoData("calibration_syntax_error.json")); },
                   {"calibration_syntax_error.json:5: ", "invalid JSON"});
}

TEST(CalibrationJson, RejectsMissingTiltError) {
  ExpectInputError([] { ReadCalibrationJson(IoData("calibration_missing_tilt.json")); },
                   {"calibration_missing_tilt.json: ", "missing parameters.tilt_error_deg"});
}

TEST(CalibrationJson, RejectsMistypedValues) {
  const std::string head = R"({"method": "kf", "parameters": {"heading_misalignment_deg": )";
  ExpectInputError([&] { CalibrationFromJson(head + R"({"value": "1.0"}, "tilt_error_deg": {"value": 1}}})", "c.json"); },
                   {"c.json: parameters.heading_misalignment_deg.value must be a number"});
  ExpectInputError([&] { CalibrationFromJson(head + R"({"value": null}, "tilt_error_deg": {"value": 1}}})", "c.json"); },
                   {"c.json: parameters.heading_misalignment_deg.value is null"});
  ExpectInputError(
      [&] { CalibrationFromJson(head + R"({"value": 1, "observable": 0}, "tilt_error_deg": {"value": 1}}})", "c.json"); },
      {"parameters.heading_misalignment_deg.observable must be true or false"});
  ExpectInputError([] { CalibrationFromJson(R"({"parameters": {}})", "c.json"); }, {"c.json: missing \"method\""});
  ExpectInputError([] { CalibrationFromJson(R"([1, 2])", "c.json"); }, {"c.json: the document must be an object"});
}

TEST(CalibrationJson, RejectsCovarianceOfTheWrongSize) {
  const std::string text = R"({"method": "kf", "parameters": {"heading_misalignment_deg": {"value": 1},
      "tilt_error_deg": {"value": 1}}, "covariance": {"names": ["a", "b"], "matrix": [[1, 0], [0]]}})";
  ExpectInputError([&] { CalibrationFromJson(text, "c.json"); }, {"c.json: covariance.matrix[1] has 1 entries for 2 names"});
}

TEST(CalibrationJson, RejectsOneBeamTiltWithoutTheOther) {
  const std::string text = R"({"method": "kf", "parameters": {"heading_misalignment_deg": {"value": 1},
      "tilt_error_deg": {"value": 1}, "tilt_error_beam1_deg": {"value": 1.1}}})";
  ExpectInputError([&] { CalibrationFromJson(text, "c.json"); },
                   {"c.json: parameters has tilt_error_beam1_deg without tilt_error_beam2_deg"});
}

TEST(CalibrationJson, RejectsDuplicateKeys) {
  const std::string text = R"({"method": "kf", "parameters": {"heading_misalignment_deg": {"value": 1},
      "tilt_error_deg": {"value": 1}, "tilt_error_deg": {"value": 2}}})";
  ExpectInputError([&] { CalibrationFromJson(text, "c.json"); }, {"c.json: duplicate key 'tilt_error_deg'"});
}

TEST(CalibrationJson, WriterRefusesAResultItCannotWriteFaithfully) {
  CalibrationResult result = SmootherResult();
  result.covariance.resize(3, 3);
  EXPECT_THROW(CalibrationToJson(result), std::invalid_argument);
  result = SmootherResult();
  result.parameters.push_back(result.parameters.front());
  EXPECT_THROW(CalibrationToJson(result), std::invalid_argument);
}

TEST(CalibrationJson, EmptyCollectionsAreValidJson) {
  CalibrationResult result;
  result.method = "kf";
  result.parameters = {{"heading_misalignment_deg", 1.0, 0.1, true}, {"tilt_error_deg", 0.5, 0.1, true}};
  const std::string text = CalibrationToJson(result);
  const nlohmann::json json = nlohmann::json::parse(text);
  EXPECT_TRUE(json["covariance"]["matrix"].empty());
  EXPECT_TRUE(json["summary"].empty());
  EXPECT_TRUE(json["warnings"].empty());
  EXPECT_THAT(CalibrationFromJson(text, "mem").covariance_names, ElementsAre());
  // The noise model and the whiteness tests only where there are any.
  EXPECT_FALSE(json.contains("noise_model"));
  EXPECT_FALSE(json.contains("residual_whiteness"));
}

// ------------------------------------------------------------------ noise_model, residual_whiteness

CalibrationResult WithNoiseModelAndWhiteness() {
  CalibrationResult result = SmootherResult();
  result.noise_model = {
      {"gnss_markov_sigma_e_m", 0.31, 0.02, "estimated"},
      {"gnss_markov_tau_s", 60.0, kNaN, "dataset.yaml"},
      {"gyro_bias_instability_dph", 0.002, kNaN, "config"},
  };
  ResidualWhiteness east;
  east.series = "gnss_east";
  east.count = 5201;
  east.sample_interval_s = 1.0;
  east.lags_s = {1.0, 10.0, 30.0, 60.0};
  east.autocorrelation = {0.91, 0.42, 0.08, kNaN};  // no pair at 60 s
  east.effective_sample_size = 412.5;
  east.sigma_optimism_factor = 3.551;
  east.white = false;
  ResidualWhiteness beam;
  beam.series = "ldv_beam1";
  beam.count = 3;  // too short to test: white by definition
  beam.sample_interval_s = 0.2;
  beam.lags_s = {};
  beam.autocorrelation = {};
  beam.effective_sample_size = 3.0;
  result.whiteness = {east, beam};
  return result;
}

TEST(CalibrationJson, WritesTheNoiseModelAndTheResidualWhiteness) {
  const std::string text = CalibrationToJson(WithNoiseModelAndWhiteness());
  const nlohmann::json json = nlohmann::json::parse(text);
  // SPEC §5 keys keep their meaning.
  EXPECT_EQ(json["method"], "smoother");
  EXPECT_EQ(json["parameters"]["tilt_error_deg"]["value"], 0.9997);
  EXPECT_EQ(json["runtime_s"], 1.23);
  const nlohmann::json& noise = json["noise_model"];
  ASSERT_EQ(noise.size(), 3u);
  EXPECT_EQ(noise["gnss_markov_sigma_e_m"]["value"], 0.31);
  EXPECT_EQ(noise["gnss_markov_sigma_e_m"]["sigma"], 0.02);
  EXPECT_EQ(noise["gnss_markov_sigma_e_m"]["source"], "estimated");
  EXPECT_TRUE(noise["gnss_markov_tau_s"]["sigma"].is_null()) << "NaN sigma is null";
  EXPECT_EQ(noise["gnss_markov_tau_s"]["source"], "dataset.yaml");
  const nlohmann::json& whiteness = json["residual_whiteness"];
  ASSERT_TRUE(whiteness.is_array());
  ASSERT_EQ(whiteness.size(), 2u);
  EXPECT_EQ(whiteness[0]["series"], "gnss_east");
  EXPECT_EQ(whiteness[0]["count"], 5201);
  EXPECT_EQ(whiteness[0]["sample_interval_s"], 1.0);
  EXPECT_EQ(whiteness[0]["lags_s"], nlohmann::json({1.0, 10.0, 30.0, 60.0}));
  EXPECT_EQ(whiteness[0]["autocorrelation"][0], 0.91);
  EXPECT_TRUE(whiteness[0]["autocorrelation"][3].is_null()) << "NaN is null";
  EXPECT_EQ(whiteness[0]["effective_sample_size"], 412.5);
  EXPECT_EQ(whiteness[0]["sigma_optimism_factor"], 3.551);
  EXPECT_EQ(whiteness[0]["white"], false);
  EXPECT_EQ(whiteness[1]["white"], true);
  EXPECT_TRUE(whiteness[1]["lags_s"].empty());
  // One noise-model value and one series per line.
  EXPECT_THAT(text, ::testing::HasSubstr(
                        "\n    \"gnss_markov_tau_s\": {\"value\": 60.0, \"sigma\": null, \"source\": \"dataset.yaml\"},\n"));
  EXPECT_THAT(text, ::testing::HasSubstr("\n    {\"series\": \"gnss_east\", \"count\": 5201, "));
}

TEST(CalibrationJson, NoiseModelAndWhitenessRoundTripBitExactly) {
  ScratchDir dir;
  std::mt19937_64 engine(32);
  for (int trial = 0; trial < 20; ++trial) {
    CalibrationResult result = WithNoiseModelAndWhiteness();
    const auto random_double = [&engine] {
      const std::uint64_t bits = engine() >> 2;  // positive, finite
      double value;
      std::memcpy(&value, &bits, sizeof value);
      return value;
    };
    for (NoiseModelValue& value : result.noise_model) {
      value.value = random_double();
      if (!std::isnan(value.sigma)) value.sigma = random_double();
    }
    for (ResidualWhiteness& w : result.whiteness) {
      w.count = static_cast<int>(engine() % 100000);
      w.sample_interval_s = random_double();
      for (double& lag : w.lags_s) lag = random_double();
      for (double& rho : w.autocorrelation) rho = std::isnan(rho) ? rho : std::ldexp(static_cast<double>(engine() >> 11), -53);
      w.effective_sample_size = random_double();
      w.sigma_optimism_factor = random_double();
    }
    WriteCalibrationJson(dir.File("calibration.json"), result);
    const CalibrationResult read = ReadCalibrationJson(dir.File("calibration.json"));
    ASSERT_EQ(read.noise_model.size(), result.noise_model.size());
    for (std::size_t i = 0; i < result.noise_model.size(); ++i) {
      ASSERT_EQ(read.noise_model[i].name, result.noise_model[i].name) << "order must be kept";
      ASSERT_EQ(Bits(read.noise_model[i].value), Bits(result.noise_model[i].value));
      ASSERT_EQ(std::isnan(read.noise_model[i].sigma), std::isnan(result.noise_model[i].sigma));
      if (!std::isnan(result.noise_model[i].sigma)) {
        ASSERT_EQ(Bits(read.noise_model[i].sigma), Bits(result.noise_model[i].sigma));
      }
      ASSERT_EQ(read.noise_model[i].source, result.noise_model[i].source);
    }
    ASSERT_EQ(read.whiteness.size(), result.whiteness.size());
    for (std::size_t i = 0; i < result.whiteness.size(); ++i) {
      const ResidualWhiteness& a = read.whiteness[i];
      const ResidualWhiteness& b = result.whiteness[i];
      ASSERT_EQ(a.series, b.series);
      ASSERT_EQ(a.count, b.count);
      ASSERT_EQ(Bits(a.sample_interval_s), Bits(b.sample_interval_s));
      ASSERT_EQ(a.lags_s.size(), b.lags_s.size());
      for (std::size_t k = 0; k < b.lags_s.size(); ++k) ASSERT_EQ(Bits(a.lags_s[k]), Bits(b.lags_s[k]));
      ASSERT_EQ(a.autocorrelation.size(), b.autocorrelation.size());
      for (std::size_t k = 0; k < b.autocorrelation.size(); ++k) {
        ASSERT_EQ(std::isnan(a.autocorrelation[k]), std::isnan(b.autocorrelation[k]));
        if (!std::isnan(b.autocorrelation[k])) {
          ASSERT_EQ(Bits(a.autocorrelation[k]), Bits(b.autocorrelation[k]));
        }
      }
      ASSERT_EQ(Bits(a.effective_sample_size), Bits(b.effective_sample_size));
      ASSERT_EQ(Bits(a.sigma_optimism_factor), Bits(b.sigma_optimism_factor));
      ASSERT_EQ(a.white, b.white);
    }
    // The rest of the file as before.
    ASSERT_EQ(read.parameters.size(), result.parameters.size());
    ASSERT_EQ(read.warnings, result.warnings);
    ASSERT_EQ(read.assumptions, result.assumptions);
    ASSERT_EQ(read.identified_as, result.identified_as);
  }
}

TEST(CalibrationJson, RejectsMistypedNoiseModelAndWhiteness) {
  const std::string head = R"({"method": "smoother", "parameters": {"heading_misalignment_deg": {"value": 1},
      "tilt_error_deg": {"value": 1}}, )";
  ExpectInputError([&] { CalibrationFromJson(head + R"("noise_model": [1]})", "c.json"); },
                   {"c.json: noise_model must be an object"});
  ExpectInputError([&] { CalibrationFromJson(head + R"("noise_model": {"tau_s": {"sigma": 1}}})", "c.json"); },
                   {"c.json: missing noise_model.tau_s.value"});
  ExpectInputError([&] { CalibrationFromJson(head + R"("noise_model": {"tau_s": {"value": 1, "source": 2}}})", "c.json"); },
                   {"c.json: noise_model.tau_s.source must be a string"});
  const std::string entry = R"({"series": "gnss_up", "count": 10, "sample_interval_s": 1, "lags_s": [1, 10],
      "autocorrelation": [0.1, null], "effective_sample_size": 9.5, "sigma_optimism_factor": 1.02, "white": true})";
  // A complete entry reads.
  EXPECT_EQ(CalibrationFromJson(head + R"("residual_whiteness": [)" + entry + "]}", "c.json").whiteness.at(0).count, 10);
  const auto with = [&](const std::string& from, const std::string& to) {
    std::string text = entry;
    text.replace(text.find(from), from.size(), to);
    return head + R"("residual_whiteness": [)" + text + "]}";
  };
  ExpectInputError([&] { CalibrationFromJson(head + R"("residual_whiteness": {}})", "c.json"); },
                   {"c.json: residual_whiteness must be an array"});
  ExpectInputError([&] { CalibrationFromJson(with(R"("count": 10)", R"("count": 10.5)"), "c.json"); },
                   {"c.json: residual_whiteness[0].count must be a whole number >= 0"});
  ExpectInputError([&] { CalibrationFromJson(with(R"("count": 10)", R"("count": -1)"), "c.json"); },
                   {"residual_whiteness[0].count must be a whole number >= 0"});
  ExpectInputError([&] { CalibrationFromJson(with(R"([0.1, null])", R"([0.1])"), "c.json"); },
                   {"c.json: residual_whiteness[0].autocorrelation has 1 values for 2 lags"});
  ExpectInputError([&] { CalibrationFromJson(with(R"("white": true)", R"("white": 1)"), "c.json"); },
                   {"c.json: residual_whiteness[0].white must be true or false"});
  ExpectInputError([&] { CalibrationFromJson(with(R"("series": "gnss_up", )", ""), "c.json"); },
                   {"c.json: missing residual_whiteness[0].series"});
  ExpectInputError([&] { CalibrationFromJson(with(R"([1, 10])", R"([1, "10"])"), "c.json"); },
                   {"c.json: residual_whiteness[0].lags_s[1] must be a number or null"});
}

TEST(CalibrationJson, WriterRefusesInconsistentNoiseModelOrWhiteness) {
  CalibrationResult result = WithNoiseModelAndWhiteness();
  result.noise_model.push_back(result.noise_model.front());
  EXPECT_THROW(CalibrationToJson(result), std::invalid_argument);
  result = WithNoiseModelAndWhiteness();
  result.whiteness.front().autocorrelation.pop_back();
  EXPECT_THROW(CalibrationToJson(result), std::invalid_argument);
}

}  // namespace
}  // namespace ldvcal
