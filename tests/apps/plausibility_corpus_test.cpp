// The plausibility corpus (tests/inspection/plausibility_corpus.h, issue #14) through the built
// `ldvcal` binary: each fault, put into a short simulated drive (tests/data/inspection/
// short.yaml) and written as a dataset directory, makes `calibrate` stop before any output with
// one line "ldvcal: error: DIR/FILE: finding: likely cause?" (or, for a warning case, calibrate
// with the warning on stderr and in calibration.json), and `inspect` exit 2 with the check in
// its JSON. The clean drive calibrates without a warning from the checks; --no-inspect skips
// them. And the configuration tells the truth about the DGPS sigma keys (issue #14 item 5).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "inspection/plausibility_corpus.h"
#include "apps/cli_run.h"
#include "io/io_test_util.h"
#include "ldvcal/io/dataset.h"
#include "ldvcal/sim/scenario.h"
#include "ldvcal/sim/simulate.h"

namespace ldvcal {
namespace {

namespace fs = std::filesystem;
using test::ScratchDir;
using test::Slurp;
using test::Spit;
using ::testing::HasSubstr;
using ::testing::StartsWith;

using Result = test::CliResult;
using test::RunCli;

const Dataset& ShortDrive() {
  static const Dataset dataset =
      sim::Simulate(sim::LoadScenario(std::string(LDVCAL_TEST_DATA_DIR) + "/inspection/short.yaml"), 1);
  return dataset;
}

class PlausibilityCli : public ::testing::Test {
 protected:
  std::string Write(const std::string& name, const Dataset& d) {
    const std::string dir = scratch_.File(name);
    WriteDataset(dir, d);
    return dir;
  }
  fs::path OutDir(const std::string& name) {
    const fs::path dir = scratch_.path() / ("out_" + name);
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
  }
  ScratchDir scratch_;
};

TEST_F(PlausibilityCli, CleanDriveCalibratesWithoutAWarningFromTheChecks) {
  const std::string dir = Write("clean", ShortDrive());
  const fs::path out = OutDir("clean");
  const Result r = RunCli(scratch_, "calibrate " + dir + " --method kf --out " + (out / "c.json").string() + " --quiet");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const Result inspect = RunCli(scratch_, "inspect " + dir + " --json " + (out / "inspect.json").string());
  EXPECT_EQ(inspect.status, 0) << inspect.out;
  const nlohmann::json j = nlohmann::json::parse(Slurp((out / "inspect.json").string()));
  EXPECT_EQ(j["status"], "ok");
  EXPECT_GE(j["checks"].size(), 20u);
  EXPECT_THAT(inspect.out, HasSubstr("0 warnings, 0 errors"));
}

TEST_F(PlausibilityCli, EveryCorpusFaultStopsCalibrateWithOneLineAndInspectWithItsCheck) {
  int cases = 0;
  for (const test::PlausibilityCase& fault : test::PlausibilityCorpus()) {
    SCOPED_TRACE(fault.name);
    ++cases;
    Dataset d = ShortDrive();
    fault.transform(&d);
    const std::string dir = Write(fault.name, d);
    const fs::path out = OutDir(fault.name);
    const std::string json = (out / "calibration.json").string();
    const Result r = RunCli(scratch_, "calibrate " + dir + " --method kf --out " + json + " --quiet");
    const std::vector<std::string> lines = r.ErrLines();
    if (fault.status == CheckStatus::kError) {
      EXPECT_NE(r.status, 0);
      ASSERT_EQ(lines.size(), 1u) << r.err;
      EXPECT_THAT(lines[0], StartsWith("ldvcal: error: " + dir + "/"));
      EXPECT_THAT(lines[0], HasSubstr(fault.fragment));
      EXPECT_TRUE(fs::is_empty(out)) << "calibrate wrote output for an implausible dataset";
    } else {
      ASSERT_EQ(r.status, 0) << r.err;
      ASSERT_FALSE(lines.empty());
      EXPECT_THAT(lines[0], StartsWith("ldvcal calibrate: warning: " + dir + "/"));
      EXPECT_THAT(lines[0], HasSubstr(fault.fragment));
      const nlohmann::json c = nlohmann::json::parse(Slurp(json));
      ASSERT_TRUE(c.contains("warnings")) << c.dump();
      EXPECT_THAT(c["warnings"][0].get<std::string>(), HasSubstr(fault.fragment));
    }
    const std::string report = (out / "inspect.json").string();
    const Result inspect = RunCli(scratch_, "inspect " + dir + " --quiet --json " + report);
    EXPECT_EQ(inspect.status, fault.status == CheckStatus::kError ? 2 : 0) << inspect.err;
    const nlohmann::json j = nlohmann::json::parse(Slurp(report));
    bool found = false;
    for (const nlohmann::json& check : j["checks"]) {
      if (check["name"] != fault.check) continue;
      found = true;
      EXPECT_EQ(check["status"], CheckStatusName(fault.status));
      EXPECT_THAT(check["message"].get<std::string>(), HasSubstr(fault.fragment));
    }
    EXPECT_TRUE(found) << fault.check;
  }
  EXPECT_GE(cases, 10);
}

// The smoother's start from the filter runs beside the checks (apps/ldvcal/cmd_calibrate.cpp):
// a failed check abandons it and stops with the line the filter's sequential path gives, nothing
// written; a warning comes first on stderr and in calibration.json, as there.
TEST_F(PlausibilityCli, SmootherStopsWithTheSameLineAsTheFilterWhileItsStartRunsBesideTheChecks) {
  for (const test::PlausibilityCase& fault : test::PlausibilityCorpus()) {
    SCOPED_TRACE(fault.name);
    Dataset d = ShortDrive();
    fault.transform(&d);
    const std::string dir = Write(fault.name, d);
    const fs::path out = OutDir(fault.name);
    const std::string kf_json = (out / "kf.json").string(), smoother_json = (out / "smoother.json").string();
    const Result kf = RunCli(scratch_, "calibrate " + dir + " --method kf --out " + kf_json + " --quiet");
    const Result smoother = RunCli(scratch_, "calibrate " + dir + " --method smoother --out " + smoother_json + " --quiet");
    if (fault.status == CheckStatus::kError) {
      EXPECT_NE(smoother.status, 0);
      EXPECT_EQ(smoother.status, kf.status);
      EXPECT_EQ(smoother.err, kf.err);
      EXPECT_TRUE(fs::is_empty(out)) << "calibrate wrote output for an implausible dataset";
    } else {
      ASSERT_EQ(smoother.status, 0) << smoother.err;
      ASSERT_FALSE(smoother.ErrLines().empty());
      EXPECT_EQ(smoother.ErrLines()[0], kf.ErrLines()[0]);
      const nlohmann::json c = nlohmann::json::parse(Slurp(smoother_json));
      ASSERT_TRUE(c.contains("warnings")) << c.dump();
      EXPECT_THAT(c["warnings"][0].get<std::string>(), HasSubstr(fault.fragment));
    }
  }
}

TEST_F(PlausibilityCli, NoInspectCalibratesAnImplausibleDatasetAsItIs) {
  Dataset d = ShortDrive();
  for (ImuSample& s : d.imu) s.dtheta_b_rad *= kRadToDeg;
  const std::string dir = Write("degrees", d);
  const fs::path out = OutDir("degrees");
  const Result r = RunCli(scratch_, "calibrate " + dir + " --method fixed-point --no-inspect --out " +
                                        (out / "c.json").string() + " --quiet");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(out / "c.json"));
}

TEST_F(PlausibilityCli, GnssSigmaKeysSayWhereTheyApply) {
  const std::string dir = Write("sigma", ShortDrive());  // gnss.csv with sigma columns
  const std::string config = scratch_.File("sigma.yaml");
  // The case: a total sigma where every fix has its own: echoed as not applied, warned.
  Spit(config, "noise:\n  gnss_sigma_enu_m: [10, 10, 16]\n");
  fs::path out = OutDir("sigma_enu");
  Result r = RunCli(scratch_, "calibrate " + dir + " --method fixed-point --config " + config + " --out " +
                                  (out / "c.json").string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("noise.gnss_sigma_enu_m = [10, 10, 16]"));
  EXPECT_THAT(r.err, HasSubstr("(config, NOT APPLIED: " + dir + "/gnss.csv has per-fix sigma columns"));
  EXPECT_THAT(r.err, HasSubstr("ldvcal calibrate: warning: " + config + ": noise.gnss_sigma_enu_m not applied"));
  const nlohmann::json c = nlohmann::json::parse(Slurp((out / "c.json").string()));
  EXPECT_THAT(c.dump(), HasSubstr("noise.gnss_sigma_enu_m not applied"));

  // Without sigma columns it applies, to every fix.
  const std::string no_sigma = scratch_.File("sigma_no_columns");
  fs::copy(dir, no_sigma);
  std::string gnss = "time_s,lat_deg,lon_deg,height_m\n";
  {
    const std::string text = Slurp(dir + "/gnss.csv");
    size_t at = text.find('\n', text.find("time_s")) + 1;
    while (at < text.size()) {
      const size_t end = text.find('\n', at);
      std::string line = text.substr(at, end - at);
      for (int i = 0; i < 3; ++i) line = line.substr(0, line.rfind(','));
      gnss += line + "\n";
      at = end + 1;
    }
  }
  Spit(no_sigma + "/gnss.csv", gnss);
  out = OutDir("sigma_enu_applied");
  r = RunCli(scratch_, "calibrate " + no_sigma + " --method fixed-point --config " + config + " --out " +
                           (out / "c.json").string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("(config, applied to all 2320 fixes (" + no_sigma + "/gnss.csv has no sigma columns)"));
  EXPECT_THAT(r.err, ::testing::Not(HasSubstr("not applied")));

  // The floor, echoed with the fixes it raised; the scale with all.
  Spit(config, "noise:\n  gnss_sigma_scale: 2\n  gnss_sigma_floor_enu_m: [1.5, 0.5, 0.5]\n");
  out = OutDir("floor");
  r = RunCli(scratch_, "calibrate " + dir + " --method fixed-point --config " + config + " --out " +
                           (out / "c.json").string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("noise.gnss_sigma_scale = 2"));
  EXPECT_THAT(r.err, HasSubstr("(config, applied to all 2320 fixes)"));
  EXPECT_THAT(r.err, HasSubstr("noise.gnss_sigma_floor_enu_m = [1.5, 0.5, 0.5]"));
  EXPECT_THAT(r.err, HasSubstr("(config, raised 2320 of 2320 fixes)"));  // 2 x 0.5 = 1 < 1.5 east
}

}  // namespace
}  // namespace ldvcal
