// `ldvcal demo` (SPEC §4, the README's first command) through the built binary, on the 3.9-min
// `tiny` drive of tests/data/evaluation (the built-in paper-sim drive takes ~9 s in Release and
// runs the same code; it is run by hand before every submission, docs/results.md "The demo").
// What the demo promises: every method's row of Table 1 with estimate ± σ and its error against
// truth.yaml, dead reckoning before and after calibration, with --out every method's
// calibration.json and the report, without --out nothing written, and a bad scenario one line
// on stderr and a failure.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>

#include "apps/cli_run.h"
#include "io/io_test_util.h"

namespace ldvcal {
namespace {

namespace fs = std::filesystem;
using test::ScratchDir;
using test::Slurp;
using ::testing::HasSubstr;

const std::string kTinyScenario = std::string(LDVCAL_TEST_DATA_DIR) + "/evaluation/tiny.yaml";

// One method's row of Table 1: "LABEL  h ± σh (err eh)  t ± σt (err et)", degrees.
struct TableRow {
  double heading_deg = NAN, heading_sigma_deg = NAN, heading_error_deg = NAN;
  double tilt_deg = NAN, tilt_sigma_deg = NAN, tilt_error_deg = NAN;
};

// The row of `label` in the demo's stdout; fails the test if it is missing or malformed.
TableRow FindRow(const std::string& out, const std::string& label) {
  const std::string number = R"(([-+]?[0-9.]+))";
  const std::string column = number + " ± " + number + R"( \(err )" + number + R"(\))";
  const std::regex pattern("  " + std::regex_replace(label, std::regex(R"([()])"), R"(\$&)") + " +" + column +
                           " +" + column);
  std::smatch m;
  TableRow row;
  if (!std::regex_search(out, m, pattern)) {
    ADD_FAILURE() << "no row '" << label << "' in:\n" << out;
    return row;
  }
  row = {std::stod(m[1]), std::stod(m[2]), std::stod(m[3]), std::stod(m[4]), std::stod(m[5]), std::stod(m[6])};
  return row;
}

// The final dead-reckoning error, % of distance, of the row starting with `label`.
double FinalDeadReckoningPercent(const std::string& out, const std::string& label) {
  const std::regex pattern("  " + label + R"( +max +[0-9.]+ m \([0-9.]+ %\) +final +[0-9.]+ m \(([0-9.]+) %\))");
  std::smatch m;
  if (!std::regex_search(out, m, pattern)) {
    ADD_FAILURE() << "no dead-reckoning row '" << label << "' in:\n" << out;
    return NAN;
  }
  return std::stod(m[1]);
}

TEST(DemoCli, RunsEveryMethodAndDeadReckonsWithTheirResults) {
  ScratchDir scratch;
  const std::string out_dir = scratch.File("out");
  const test::CliResult r =
      test::RunCli(scratch, "demo --scenario " + kTinyScenario + " --seed 1 --out " + out_dir + " --quiet");
  ASSERT_EQ(r.status, 0) << r.err;

  // Every method has its row, and each error is its estimate against the set value 1° (tiny.yaml)
  // to the printed digits.
  for (const char* label : {"ours A (kf)", "ours B (fixed-point)", "ours C (kf-veldiff)", "ours: batch smoother"}) {
    const TableRow row = FindRow(r.out, label);
    EXPECT_NEAR(row.heading_error_deg, row.heading_deg - 1.0, 1.5e-5) << label;
    EXPECT_NEAR(row.tilt_error_deg, row.tilt_deg - 1.0, 1.5e-5) << label;
    EXPECT_GT(row.heading_sigma_deg, 0.0) << label;
    EXPECT_GT(row.tilt_sigma_deg, 0.0) << label;
  }
  // The smoother's answer within 3σ of the truth (seed 1: 0.3σ heading, 0.6σ tilt, session 11).
  const TableRow smoother = FindRow(r.out, "ours: batch smoother");
  EXPECT_LT(std::abs(smoother.heading_error_deg), 3.0 * smoother.heading_sigma_deg);
  EXPECT_LT(std::abs(smoother.tilt_error_deg), 3.0 * smoother.tilt_sigma_deg);

  // Calibration takes most of the dead-reckoning error away: uncorrected, 1° of tilt is a scale
  // error of tan 70° × 1° ≈ 4.8 % along track (paper eq. 12) and 1° of heading 1.7 % across; the
  // calibrated rows keep what the 60-s alignment and the gyro drift leave (seed 1: 4.2 % → 0.12 %).
  const double before = FinalDeadReckoningPercent(r.out, R"(before calibration \(Janus\))");
  EXPECT_GT(before, 1.0);
  EXPECT_LT(FinalDeadReckoningPercent(r.out, R"(after: batch smoother)"), before / 10.0);
  EXPECT_LT(FinalDeadReckoningPercent(r.out, R"(after: method A \(kf\))"), before / 10.0);

  // --out: the dataset, every method's calibration.json (the printed smoother row is its file's
  // value) and the report.
  for (const char* file : {"imu.csv", "ldv.csv", "gnss.csv", "dataset.yaml", "truth.yaml"}) {
    EXPECT_TRUE(fs::exists(fs::path(out_dir) / file)) << file;
  }
  for (const char* method : {"kf", "fixed-point", "kf-veldiff", "smoother"}) {
    const fs::path path = fs::path(out_dir) / ("calibration_" + std::string(method) + ".json");
    ASSERT_TRUE(fs::exists(path)) << path;
    const nlohmann::json json = nlohmann::json::parse(Slurp(path.string()));
    EXPECT_EQ(json.at("method").get<std::string>(), method);
    if (std::string(method) == "smoother") {
      EXPECT_NEAR(json.at("parameters").at("heading_misalignment_deg").at("value").get<double>(),
                  smoother.heading_deg, 5e-6);
    }
  }
  EXPECT_THAT(Slurp((fs::path(out_dir) / "report" / "report.md").string()), HasSubstr("heading"));
  EXPECT_THAT(r.out, HasSubstr("wrote the calibration report"));
}

// Restores the working directory when it goes out of scope.
class WorkingDirectory {
 public:
  explicit WorkingDirectory(const fs::path& path) : previous_(fs::current_path()) { fs::current_path(path); }
  ~WorkingDirectory() { fs::current_path(previous_); }
  WorkingDirectory(const WorkingDirectory&) = delete;
  WorkingDirectory& operator=(const WorkingDirectory&) = delete;

 private:
  fs::path previous_;
};

TEST(DemoCli, WithoutOutWritesNothing) {
  ScratchDir scratch;
  const fs::path cwd = scratch.File("cwd");
  fs::create_directories(cwd);
  test::CliResult r;
  {
    WorkingDirectory in(cwd);
    r = test::RunCli(scratch, "demo --scenario " + kTinyScenario + " --seed 2 --quiet");
  }
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("ours: batch smoother"));
  EXPECT_TRUE(fs::is_empty(cwd));
}

TEST(DemoCli, AMissingScenarioIsOneLineAndAFailure) {
  ScratchDir scratch;
  const std::string missing = scratch.File("no-such-scenario.yaml");
  const test::CliResult r = test::RunCli(scratch, "demo --scenario " + missing + " --quiet");
  EXPECT_NE(r.status, 0);
  ASSERT_EQ(r.ErrLines().size(), 1u) << r.err;
  EXPECT_THAT(r.err, HasSubstr("no-such-scenario.yaml"));
}

}  // namespace
}  // namespace ldvcal
