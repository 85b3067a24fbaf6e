// The plausibility checks (ldvcal/inspection/inspect.h) on a short simulated drive
// (tests/data/inspection/short.yaml): the clean drive passes every check; each fault of the
// plausibility corpus (plausibility_corpus.h) is caught by its check, as an error (or the
// warning the corpus says) whose one line names the file and the likely cause; and every
// built-in and stress scenario, shortened, passes with no error and no warning beyond the
// fault it was built to have.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "inspection/plausibility_corpus.h"
#include "ldvcal/inspection/inspect.h"
#include "ldvcal/sim/scenario.h"
#include "ldvcal/sim/simulate.h"

namespace ldvcal {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

const Dataset& ShortDrive() {
  static const Dataset dataset =
      sim::Simulate(sim::LoadScenario(std::string(LDVCAL_TEST_DATA_DIR) + "/inspection/short.yaml"), 1);
  return dataset;
}

std::string Describe(const InspectionReport& r) {
  std::string text;
  for (const CheckResult& c : r.checks) text += std::string(CheckStatusName(c.status)) + " " + c.message + "\n";
  return text;
}

TEST(Inspection, CleanShortDrivePassesEveryCheck) {
  const InspectionReport r = InspectDataset(ShortDrive());
  EXPECT_EQ(r.Worst(), CheckStatus::kOk) << Describe(r);
  // Every group ran, and the checks that can decide on this drive did (not "not determinable").
  for (const char* name : {"imu_coverage", "ldv_coverage", "gnss_coverage", "static_window_motion",
                           "imu_rotation_rate_at_rest", "imu_specific_force_at_rest", "imu_axes_at_rest",
                           "earth_rate_direction_at_rest", "imu_axes_in_motion", "imu_yaw_rate_sign",
                           "ldv_speed_against_gnss", "ldv_beam_order", "ldv_dropouts", "ldv_imu_time_offset",
                           "gnss_ldv_time_offset", "gnss_sigma_at_rest", "gnss_track_noise", "gnss_height_units",
                           "gnss_lever_arm", "static_periods"}) {
    const CheckResult* c = r.Find(name);
    ASSERT_NE(c, nullptr) << name;
    if (std::string(name) != "gnss_lever_arm") {
      EXPECT_THAT(c->message, ::testing::Not(HasSubstr("not determinable"))) << c->message;
    }
  }
}

TEST(Inspection, MeasuresWhatTheSimulationPutIn) {
  const InspectionReport r = InspectDataset(ShortDrive());
  auto value = [&r](const std::string& check, const std::string& name) {
    for (const CheckValue& v : r.Find(check)->values) {
      if (v.name == name) return v.value;
    }
    ADD_FAILURE() << check << "." << name;
    return 0.0;
  };
  // The Earth's rate at rest (gyro bias 0.01 deg/h of 15.04 deg/h) and gravity (50 micro-g).
  EXPECT_NEAR(value("imu_rotation_rate_at_rest", "ratio_to_earth_rate"), 1.0, 0.01);
  EXPECT_NEAR(value("imu_specific_force_at_rest", "ratio_to_gravity"), 1.0, 1e-4);
  EXPECT_NEAR(value("earth_rate_direction_at_rest", "earth_rate_elevation"), 28.2, 0.5);
  // The beams' 1 deg tilt error read from the LDV/DGPS speed ratio (the pitch misalignment
  // and jolts move it by a few hundredths).
  EXPECT_NEAR(value("ldv_speed_against_gnss", "equivalent_tilt_error"), 1.0, 0.1);
  EXPECT_NEAR(value("ldv_beam_order", "gain"), 1.0, 0.3);
  EXPECT_NEAR(value("imu_yaw_rate_sign", "gain"), 1.0, 0.02);
  EXPECT_NEAR(value("ldv_imu_time_offset", "time_offset"), 0.0, 0.05);
  EXPECT_NEAR(value("gnss_height_units", "height_gain"), 1.0, 0.2);
  EXPECT_NEAR(value("gnss_sigma_at_rest", "scatter_E"), 0.5, 0.1);
  EXPECT_EQ(value("static_periods", "stops"), 2.0);
}

TEST(Inspection, EveryCorpusFaultIsCaughtByItsCheckWithOneLine) {
  for (const test::PlausibilityCase& fault : test::PlausibilityCorpus()) {
    SCOPED_TRACE(fault.name);
    Dataset d = ShortDrive();
    fault.transform(&d);
    const InspectionReport r = InspectDataset(d);
    const CheckResult* c = r.Find(fault.check);
    ASSERT_NE(c, nullptr);
    EXPECT_EQ(c->status, fault.status) << Describe(r);
    EXPECT_THAT(c->message, HasSubstr(fault.fragment)) << c->message;
    EXPECT_EQ(c->message.find('\n'), std::string::npos);
    EXPECT_THAT(c->message, StartsWith(c->file + ": "));
    if (fault.status == CheckStatus::kError) {
      // The first error (what `calibrate` prints) is this one: no earlier check misreads the fault.
      ASSERT_FALSE(r.WithStatus(CheckStatus::kError).empty());
      EXPECT_EQ(r.WithStatus(CheckStatus::kError).front()->name, fault.check) << Describe(r);
    } else {
      EXPECT_TRUE(r.WithStatus(CheckStatus::kError).empty()) << Describe(r);
    }
  }
}

TEST(Inspection, ExpectedUnitAndAxisFaultsOfTheDeclarationToo) {
  // The same data declared FRD while they are RFU: the mapping turns Z down.
  Dataset d = ShortDrive();
  d.config.imu.axes = ImuAxes::kFRD;
  const Eigen::Matrix3d C_b_a = RfuFromImuAxes(ImuAxes::kFRD);
  for (ImuSample& s : d.imu) {  // a signed permutation: exact in float too
    s.dtheta_b_rad = (C_b_a * s.dtheta_b_rad.cast<double>()).cast<SampleScalar>();
    s.dvel_b_mps = (C_b_a * s.dvel_b_mps.cast<double>()).cast<SampleScalar>();
  }
  const InspectionReport r = InspectDataset(d);
  ASSERT_NE(r.Find("imu_axes_at_rest"), nullptr);
  EXPECT_EQ(r.Find("imu_axes_at_rest")->status, CheckStatus::kError);
  EXPECT_THAT(r.Find("imu_axes_at_rest")->message, HasSubstr("declared FRD"));
}

TEST(Inspection, MessagesNameTheFilesGiven) {
  InspectionOptions options;
  options.files = FilesOf("/data/drive7");
  Dataset d = ShortDrive();
  for (ImuSample& s : d.imu) s.dtheta_b_rad *= kRadToDeg;
  const InspectionReport r = InspectDataset(d, options);
  EXPECT_THAT(r.WithStatus(CheckStatus::kError).front()->message,
              StartsWith("/data/drive7/imu.csv: rotation rate at rest 0.2"));
  EXPECT_THAT(r.WithStatus(CheckStatus::kError).front()->message, HasSubstr("the Earth's rate at 28.2 N"));
}

TEST(Inspection, TooFewImuRowsIsOneErrorAndNothingElse) {
  const InspectionReport r = InspectDataset(Dataset{});
  ASSERT_EQ(r.checks.size(), 1u);
  EXPECT_EQ(r.checks[0].status, CheckStatus::kError);
  EXPECT_THAT(r.checks[0].message, StartsWith("imu.csv: fewer than two IMU rows"));
}

TEST(Inspection, TimesInMillisecondsAreAnErrorWithoutAHugeGrid) {
  Dataset d = ShortDrive();  // 232 s; in ms it spans 2.3e5 "s", a coarser grid, the rate check fails
  for (ImuSample& s : d.imu) s.time_s *= 1000.0;
  for (LdvSample& s : d.ldv.samples) s.time_s *= 1000.0;
  for (GnssSample& g : d.gnss) g.time_s *= 1000.0;
  d.config.alignment.static_end_s *= 1000.0;
  const InspectionReport r = InspectDataset(d);
  ASSERT_NE(r.Find("imu_coverage"), nullptr);
  EXPECT_EQ(r.Find("imu_coverage")->status, CheckStatus::kError);
  EXPECT_THAT(r.Find("imu_coverage")->message, HasSubstr("time_s not in seconds?"));
}

// A scenario cut short for the test: the static start and every longer segment at most 60 s,
// and at most 12 segments (at most about 8 minutes).
sim::Scenario Shortened(sim::Scenario s) {
  std::vector<sim::DriveSegment> kept;
  for (sim::DriveSegment seg : s.drive.segments) {
    if (kept.size() >= 12) break;
    if (seg.duration_s > 60.0) seg.duration_s = 60.0;
    if (seg.distance_m > 1000.0) seg.distance_m = 1000.0;
    kept.push_back(seg);
  }
  s.drive.segments = kept;
  return s;
}

// The warnings a scenario was built to earn: its fault, found (not false warnings).
const std::map<std::string, std::set<std::string>> kExpectedWarnings = {
    {"stress-gnss-outliers", {"gnss_track_noise"}},
    {"stress-ldv-dropouts", {"ldv_dropouts"}},
    {"stress-gnss-outage", {"gnss_coverage"}},
};

TEST(Inspection, BuiltInAndStressScenariosShortenedPassWithoutFalseWarnings) {
  std::vector<std::string> scenarios = sim::BuiltInScenarioNames();
  for (const auto& entry : std::filesystem::directory_iterator(LDVCAL_SCENARIO_DIR)) {
    const std::string stem = entry.path().stem().string();
    if (stem.rfind("stress-", 0) == 0) scenarios.push_back(entry.path().string());
  }
  std::sort(scenarios.begin(), scenarios.end());
  ASSERT_GE(scenarios.size(), 10u);
  for (const std::string& name : scenarios) {
    SCOPED_TRACE(name);
    const sim::Scenario scenario = Shortened(sim::LoadScenario(name));
    const Dataset d = sim::Simulate(scenario, 7);
    const InspectionReport r = InspectDataset(d);
    EXPECT_TRUE(r.WithStatus(CheckStatus::kError).empty()) << Describe(r);
    const auto expected = kExpectedWarnings.find(scenario.name);
    for (const CheckResult* w : r.WithStatus(CheckStatus::kWarning)) {
      const bool earned = expected != kExpectedWarnings.end() && expected->second.count(w->name) > 0;
      EXPECT_TRUE(earned) << "false warning: " << w->message;
    }
  }
}

}  // namespace
}  // namespace ldvcal
