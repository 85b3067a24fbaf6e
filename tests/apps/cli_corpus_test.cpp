// The bad-input corpus (tests/data/io) through the built `ldvcal` binary (issue #8 item 1): each
// corpus file is put into a small valid dataset in the place it belongs (imu.csv, ldv.csv,
// gnss.csv, a *.pos, dataset.yaml, truth.yaml; calibration.json for deadreckon), and the
// commands are run on it. For every file and command the contract of SPEC §4 holds:
//   - either exit status 0 and the outputs complete (calibration.json parses and has the SPEC
//     §5 keys; deadreckon's summary and errors), or
//   - a non-zero exit status, stderr exactly one line "ldvcal: error: FILE[:LINE]: reason", and
//     nothing (no output, no temporary) left in the --out location;
// and for every file whose problem the library tests pin down, the line names that file, line
// and reason. Accepted formats (CRLF line ends with a UTF-8 BOM) calibrate to the same numbers
// as the plain files. The base dataset is a 100 s drive simulated by `ldvcal simulate`, so a
// whole run takes a fraction of a second.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/cli_run.h"
#include "io/io_test_util.h"
#include "ldvcal/core/units.h"
#include "ldvcal/io/dataset.h"

namespace ldvcal {
namespace {

namespace fs = std::filesystem;
using test::IoData;
using test::ScratchDir;
using test::Slurp;
using test::Spit;
using ::testing::HasSubstr;
using ::testing::StartsWith;

// The base drive: 30 s standing still for the alignment, then speed-up, two turns, 100 s in
// all (10 000 IMU rows, 1.3 MB).
constexpr const char* kTinyScenario =
    "name: tiny\n"
    "description: \"CLI corpus tests: a 100 s drive\"\n"
    "profile:\n"
    "  - {type: stop, duration_s: 30}\n"
    "  - {type: speed, to_mps: 10, accel_mps2: 1.0, ramp_s: 2}\n"
    "  - {type: cruise, duration_s: 10}\n"
    "  - {type: turn, angle_deg: -90, rate_dps: 10, ramp_s: 2}\n"
    "  - {type: cruise, duration_s: 10}\n"
    "  - {type: turn, angle_deg: 90, rate_dps: 10, ramp_s: 2}\n"
    "  - {type: cruise, duration_s: 10}\n"
    "misalignment: {heading_deg: 1.0}\n"
    "ldv: {tilt_error_beam1_deg: 1.0, tilt_error_beam2_deg: 1.0}\n";

using Result = test::CliResult;
using test::RunCli;

// Entries of a directory (empty if it does not exist), sorted, for messages.
std::vector<std::string> Entries(const fs::path& dir) {
  std::vector<std::string> names;
  if (!fs::exists(dir)) return names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

struct CorpusEntry {
  const char* file;
  const char* role;      // where it goes in the dataset
  const char* expected;  // "FILE:LINE: reason" as the message must contain it; "" if the reader accepts it
};

// A scratch area with the base dataset simulated into base/ by the CLI itself.
class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    Spit(scratch_.File("tiny.yaml"), kTinyScenario);
    const Result r = RunCli(scratch_, "simulate --scenario " + scratch_.File("tiny.yaml") + " --seed 1 --out " +
                                       Base() + " --quiet");
    ASSERT_EQ(r.status, 0) << r.err;
    ASSERT_EQ(r.err, "");
  }

  std::string Base() const { return scratch_.File("base"); }

  // A copy of the base dataset named `name` with `corpus` (a file of tests/data/io) in place of
  // `role` (imu.csv, ldv.csv, gnss.csv, dataset.yaml, truth.yaml; rover.pos replaces gnss.csv).
  std::string DatasetWith(const std::string& name, const std::string& corpus, const std::string& role) {
    const fs::path dir = scratch_.path() / name;
    fs::remove_all(dir);
    fs::copy(Base(), dir);
    if (role == "rover.pos") fs::remove(dir / "gnss.csv");
    fs::copy_file(IoData(corpus), dir / role, fs::copy_options::overwrite_existing);
    return dir.string();
  }

  // An empty output directory for one run.
  fs::path OutDir(const std::string& name) {
    const fs::path dir = scratch_.path() / ("out_" + name);
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
  }

  // The SPEC §4 contract for one run whose outputs go into `out_dir` (they alone are there).
  // `expected` (if not empty): the run must fail, naming this "FILE:LINE: reason" fragment.
  void ExpectContract(const Result& r, const fs::path& out_dir, const std::string& what,
                      const std::vector<std::string>& expected, const std::vector<std::string>& outputs) {
    SCOPED_TRACE(what);
    if (r.status == 0) {
      EXPECT_TRUE(expected.empty()) << "accepted, but the corpus expects: " << expected.front();
      // Warnings (poorly observable parameters, ignored keys) may be printed, nothing else.
      for (const std::string& line : r.ErrLines()) EXPECT_THAT(line, HasSubstr(": warning: ")) << r.err;
      for (const std::string& o : outputs) {
        const fs::path file = out_dir / o;
        ASSERT_TRUE(fs::exists(file)) << o << " missing after exit 0";
        if (file.extension() == ".json") {
          const nlohmann::json j = nlohmann::json::parse(Slurp(file.string()), nullptr, false);
          EXPECT_FALSE(j.is_discarded()) << o << " is not complete JSON";
          if (o == "calibration.json") {
            EXPECT_TRUE(j["parameters"].contains("heading_misalignment_deg"));
            EXPECT_TRUE(j["parameters"].contains("tilt_error_deg"));
          }
        }
      }
      return;
    }
    const std::vector<std::string> lines = r.ErrLines();
    ASSERT_EQ(lines.size(), 1u) << "stderr must be one line:\n" << r.err;
    EXPECT_THAT(lines[0], StartsWith("ldvcal: error: "));
    for (const std::string& fragment : expected) EXPECT_THAT(lines[0], HasSubstr(fragment));
    EXPECT_THAT(Entries(out_dir), ::testing::IsEmpty()) << "left behind after a failure";
  }

  // calibrate --method kf and fixed-point on `dataset`; deadreckon with a good calibration.
  void ExpectAllCommands(const std::string& dataset, const std::string& what,
                         const std::vector<std::string>& expected) {
    for (const std::string method : {"kf", "fixed-point"}) {
      const fs::path out = OutDir(method);
      const Result r = RunCli(scratch_, "calibrate " + dataset + " --method " + method + " --out " +
                                         (out / "calibration.json").string() + " --quiet");
      std::vector<std::string> outputs = {"calibration.json"};
      if (std::string(method) == "kf") outputs.push_back("calibration_history.csv");
      ExpectContract(r, out, what + " calibrate --method " + method, expected, outputs);
    }
    const fs::path dr = scratch_.path() / "out_dr";
    fs::remove_all(dr);
    const Result r = RunCli(scratch_, "deadreckon " + dataset + " --calibration " + IoData("calibration_minimal.json") +
                                       " --out " + dr.string() + " --quiet");
    ExpectContract(r, dr, what + " deadreckon", expected, {"deadreckon_summary.json", "deadreckon_errors.csv"});
  }

  void RunEntries(const std::vector<CorpusEntry>& entries, bool rejected, const std::string& prefix) {
    int ran = 0;
    for (const CorpusEntry& e : entries) {
      if (std::string(e.file).rfind(prefix, 0) != 0) continue;
      ++ran;
      const std::string dataset = DatasetWith(fs::path(e.file).stem().string(), e.file, e.role);
      std::vector<std::string> expected;
      if (rejected) expected = {dataset + "/" + e.expected};
      if (rejected && std::string(e.expected) == "invalid YAML") {
        expected = {dataset + "/dataset.yaml:", "invalid YAML"};
      }
      ExpectAllCommands(dataset, e.file, expected);
    }
    EXPECT_GT(ran, 0) << prefix;
  }

  ScratchDir scratch_;
};

// The corpus files the readers reject, with the file name the dataset gives them, the line and
// the reason (the same as tests/io pins down for the readers).
const std::vector<CorpusEntry> kRejected = {
    {"imu_empty.csv", "imu.csv", "imu.csv:1: no header line and no data rows"},
    {"imu_empty_field.csv", "imu.csv", "imu.csv:2: field 3 (dtheta_y_rad) is empty"},
    {"imu_extra_column.csv", "imu.csv", "imu.csv:1: unexpected extra column 'temperature_c'"},
    {"imu_header_only.csv", "imu.csv", "imu.csv:3: no data rows"},
    {"imu_misnamed_column.csv", "imu.csv", "imu.csv:2: column 4 is 'dtheta_z_deg', expected 'dtheta_z_rad'"},
    {"imu_missing_column.csv", "imu.csv", "imu.csv:1: missing column 'dvel_z_mps'"},
    {"imu_nonfinite_number.csv", "imu.csv", "imu.csv:3: field 4 (dtheta_z_rad) 'nan' is not finite"},
    {"imu_out_of_range_number.csv", "imu.csv", "imu.csv:3: field 5 (dvel_x_mps) '1e400' is not finite"},
    {"imu_time_decreasing.csv", "imu.csv", "imu.csv:4: time 12.2 s is not after previous 12.3 s"},
    {"imu_time_not_increasing.csv", "imu.csv", "imu.csv:4: time 12.3 s is not after previous 12.3 s"},
    {"imu_unparsable_number.csv", "imu.csv", "imu.csv:3: field 6 (dvel_y_mps) '-0.00x34' is not a number"},
    {"imu_wrong_field_count.csv", "imu.csv", "imu.csv:3: expected 7 fields"},
    {"ldv_missing_column.csv", "ldv.csv", "ldv.csv:1: missing column 'f2_hz'"},
    {"ldv_negative_frequency.csv", "ldv.csv", "ldv.csv:3: f2_hz -12.5 is negative"},
    {"gnss_latitude_out_of_range.csv", "gnss.csv", "gnss.csv:2: lat_deg 95.1 is outside [-90, 90]"},
    {"gnss_negative_sigma.csv", "gnss.csv", "gnss.csv:2: sigma_u_m -0.5 is not > 0"},
    {"gnss_zero_sigma.csv", "gnss.csv", "gnss.csv:3: sigma_n_m 0 is not > 0"},
    {"rtklib_dms.pos", "rover.pos", "rover.pos:25: latitude is in deg-min-sec"},
    {"rtklib_ecef.pos", "rover.pos", "rover.pos:2: positions are ECEF x/y/z"},
    {"rtklib_geodetic.pos", "rover.pos", "rover.pos:24: positions are 'WGS84/geodetic'"},
    {"rtklib_negative_sigma.pos", "rover.pos", "rover.pos:27: sdu(m) -0.0152 is negative"},
    {"rtklib_time_not_increasing.pos", "rover.pos", "rover.pos:28: time 172801 s is not after previous 172801 s"},
    {"rtklib_header_only.pos", "rover.pos", "rover.pos:26: no data rows"},
    {"rtklib_no_header.pos", "rover.pos", "rover.pos:1: data before the column header line"},
    {"dataset_bad_axes.yaml", "dataset.yaml", "dataset.yaml:3: imu.axes must be one of RFU, FRD, FLU, found 'XYZ'"},
    {"dataset_bad_lever_arm.yaml", "dataset.yaml", "dataset.yaml:2: ldv.lever_arm_b_m must be a list of 3 numbers"},
    {"dataset_duplicate_key.yaml", "dataset.yaml", "dataset.yaml:4: duplicate key 'ldv.design_tilt_deg'"},
    {"dataset_negative_noise.yaml", "dataset.yaml", "dataset.yaml:2: imu.gyro_arw_dpsh must be > 0, found -0.001"},
    {"dataset_negative_sigma_enu.yaml", "dataset.yaml", "dataset.yaml:2: gnss.sigma_enu_m[1] must be > 0, found -0.5"},
    {"dataset_non_finite.yaml", "dataset.yaml", "dataset.yaml:2: ldv.velocity_noise_mps must be finite, found 'nan'"},
    {"dataset_non_numeric.yaml", "dataset.yaml", "dataset.yaml:3: imu.accel_bias_ug must be a number, found 'fifty'"},
    {"dataset_static_reversed.yaml", "dataset.yaml", "dataset.yaml:3: alignment.static_end_s 780 is before"},
    {"dataset_syntax_error.yaml", "dataset.yaml", "invalid YAML"},
    {"dataset_tilt_out_of_range.yaml", "dataset.yaml", "dataset.yaml:2: ldv.design_tilt_deg must be in (0, 90), found 110"},
    {"dataset_zero_sigma.yaml", "dataset.yaml", "dataset.yaml:3: gnss.sigma_m must be > 0, found 0"},
    {"truth_nested.yaml", "truth.yaml", "truth.yaml:3: lever_arm must be a number"},
};

// Corpus files the readers accept: in a dataset they may still make a command fail (two rows
// of IMU data cover none of the drive, GNSS from another week...), but only by the contract.
const std::vector<CorpusEntry> kReaderAccepts = {
    {"imu_crlf_bom.csv", "imu.csv", ""},
    {"ldv_frequencies.csv", "ldv.csv", ""},
    {"ldv_speed.csv", "ldv.csv", ""},
    {"gnss_no_sigma.csv", "gnss.csv", ""},
    {"rtklib_gpst.pos", "rover.pos", ""},
    {"rtklib_jst.pos", "rover.pos", ""},
    {"rtklib_utc.pos", "rover.pos", ""},
    {"rtklib_utc_leap_second.pos", "rover.pos", ""},
    {"rtklib_week_rollover.pos", "rover.pos", ""},
    {"rtklib_week_tow.pos", "rover.pos", ""},
    {"dataset_comments_only.yaml", "dataset.yaml", ""},
    {"dataset_full.yaml", "dataset.yaml", ""},
    {"dataset_sigma_m_only.yaml", "dataset.yaml", ""},
    {"dataset_unknown_key.yaml", "dataset.yaml", ""},
    {"truth_values.yaml", "truth.yaml", ""},
};

TEST_F(Cli, RejectedImuFilesFailWithOneLineNamingFileLineAndReason) { RunEntries(kRejected, true, "imu_"); }
TEST_F(Cli, RejectedLdvAndGnssFilesFailWithOneLineNamingFileLineAndReason) {
  RunEntries(kRejected, true, "ldv_");
  RunEntries(kRejected, true, "gnss_");
}
TEST_F(Cli, RejectedRtklibFilesFailWithOneLineNamingFileLineAndReason) { RunEntries(kRejected, true, "rtklib_"); }
TEST_F(Cli, RejectedYamlFilesFailWithOneLineNamingFileLineAndReason) {
  RunEntries(kRejected, true, "dataset_");
  RunEntries(kRejected, true, "truth_");
}
TEST_F(Cli, FilesTheReadersAcceptKeepTheContractInADataset) {
  RunEntries(kReaderAccepts, false, "");
}

TEST_F(Cli, SensorFileCoveringNoneOfTheDriveFailsWithOneLine) {
  ExpectAllCommands(IoData("dataset_ldv_outside"), "dataset_ldv_outside",
                    {"dataset_ldv_outside/ldv.csv: covers none of the drive"});
}

TEST_F(Cli, MissingSensorFilesFailWithOneLine) {
  for (const std::string file : {"imu.csv", "ldv.csv", "gnss.csv"}) {
    const fs::path dir = scratch_.path() / ("without_" + file);
    fs::copy(Base(), dir);
    fs::remove(dir / file);
    ExpectAllCommands(dir.string(), "without " + file, {file});
  }
}

TEST_F(Cli, BadCalibrationFilesFailDeadreckonWithOneLine) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"calibration_syntax_error.json", "calibration_syntax_error.json:5: "},
      {"calibration_missing_tilt.json", "calibration_missing_tilt.json: missing parameters.tilt_error_deg"}};
  for (const auto& [file, expected] : bad) {
    const fs::path dr = scratch_.path() / "out_dr";
    fs::remove_all(dr);
    const Result r = RunCli(scratch_, "deadreckon " + Base() + " --calibration " + IoData(file) + " --out " + dr.string() +
                                       " --quiet");
    ExpectContract(r, dr, file, {expected}, {});
  }
}

// deadreckon --initial-attitude trajectory: the trajectory file (by default <stem>_trajectory.csv
// beside the calibration) missing, corrupt, or another place's gives one line naming it (and the
// line); one parked in another heading, a warning; a good one (the simulation's truth.csv) is
// used and the summary says so.
TEST_F(Cli, DeadreckonFromATrajectoryNamesABadTrajectoryFile) {
  const fs::path calibration = scratch_.path() / "cal.json";
  fs::copy_file(IoData("calibration_minimal.json"), calibration, fs::copy_options::overwrite_existing);
  const std::string truth_csv = (fs::path(Base()) / "truth.csv").string();
  const auto run = [&](const std::string& extra, const fs::path& dr) {
    return RunCli(scratch_, "deadreckon " + Base() + " --calibration " + calibration.string() + " --out " +
                                dr.string() + " --quiet --initial-attitude trajectory" + extra);
  };
  const fs::path dr = OutDir("dr_trajectory");
  fs::remove_all(dr);
  ExpectContract(run("", dr), dr, "no cal_trajectory.csv", {"cal_trajectory.csv: no trajectory file"}, {});

  // Line 5 of a copy of truth.csv (header, then rows from line 2) made unreadable.
  std::string text = Slurp(truth_csv);
  std::size_t line_start = 0;
  for (int line = 1; line < 5; ++line) line_start = text.find('\n', line_start) + 1;
  text.replace(line_start, text.find('\n', line_start) - line_start, "0.05,28.2,oops,50,0,0,0,0,0,0");
  const fs::path bad = scratch_.path() / "bad_trajectory.csv";
  Spit(bad.string(), text);
  ExpectContract(run(" --trajectory " + bad.string(), dr), dr, "corrupt trajectory", {"bad_trajectory.csv:5: "}, {});

  // Another drive's: the truth moved 0.01 deg North (1.1 km).
  const fs::path moved = scratch_.path() / "cal_trajectory.csv";
  std::vector<TruthSample> truth = ReadTruthCsv(truth_csv);
  for (TruthSample& s : truth) s.lat_rad += 0.01 * kDegToRad;
  WriteTruthCsv(moved.string(), truth);
  ExpectContract(run("", dr), dr, "another drive's", {"cal_trajectory.csv: the trajectory is ", "not this drive's?"}, {});

  const Result good = run(" --trajectory " + truth_csv, dr);
  ExpectContract(good, dr, "truth.csv", {}, {"deadreckon_summary.json", "deadreckon_errors.csv"});
  ASSERT_EQ(good.status, 0) << good.err;
  const nlohmann::json summary = nlohmann::json::parse(Slurp((dr / "deadreckon_summary.json").string()));
  EXPECT_EQ(summary["initial_attitude"]["source"], "trajectory");
  EXPECT_EQ(summary["initial_attitude"]["trajectory_file"], truth_csv);
  EXPECT_TRUE(summary["initial_attitude"]["heading_sigma_deg"].is_null());

  // Another drive from the same parking place, its vehicle parked 5 deg further left: accepted
  // with a warning naming the file (the alignment's heading sigma on this 30-s stop is 0.67 deg).
  truth = ReadTruthCsv(truth_csv);
  for (TruthSample& s : truth) s.yaw_rad += 5.0 * kDegToRad;
  WriteTruthCsv(moved.string(), truth);
  fs::remove_all(dr);
  const Result turned = run("", dr);
  ExpectContract(turned, dr, "parked elsewhere", {}, {"deadreckon_summary.json", "deadreckon_errors.csv"});
  EXPECT_THAT(turned.err, HasSubstr("warning: " + moved.string() + ": its heading at the start is "));
  EXPECT_THAT(turned.err, HasSubstr("not this drive's trajectory?"));

  fs::remove_all(dr);
  const Result stray = RunCli(scratch_, "deadreckon " + Base() + " --calibration " + calibration.string() + " --out " +
                                            dr.string() + " --quiet --trajectory " + truth_csv);
  ExpectContract(stray, dr, "--trajectory alone", {"--trajectory is used only with --initial-attitude trajectory"}, {});
}

// CRLF line ends and a UTF-8 byte-order mark on every file (a Windows logger): accepted, and
// the calibration is the same, bit for bit, as from the plain files.
TEST_F(Cli, CrlfAndBomDatasetCalibratesToTheSameNumbers) {
  const fs::path windows = scratch_.path() / "windows";
  fs::copy(Base(), windows);
  for (const auto& e : fs::directory_iterator(windows)) {
    const std::string text = Slurp(e.path().string());
    std::string crlf = "\xEF\xBB\xBF";
    for (const char c : text) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
    Spit(e.path().string(), crlf);
  }
  ASSERT_THAT(Slurp((windows / "imu.csv").string()), StartsWith("\xEF\xBB\xBF"));
  for (const std::string method : {"kf", "fixed-point"}) {
    SCOPED_TRACE(method);
    const fs::path plain_out = OutDir("plain"), windows_out = OutDir("windows");
    const Result plain = RunCli(scratch_, "calibrate " + Base() + " --method " + method + " --out " +
                                           (plain_out / "c.json").string() + " --quiet");
    const Result crlf = RunCli(scratch_, "calibrate " + windows.string() + " --method " + method + " --out " +
                                          (windows_out / "c.json").string() + " --quiet");
    ASSERT_EQ(plain.status, 0) << plain.err;
    ASSERT_EQ(crlf.status, 0) << crlf.err;
    nlohmann::json a = nlohmann::json::parse(Slurp((plain_out / "c.json").string()));
    nlohmann::json b = nlohmann::json::parse(Slurp((windows_out / "c.json").string()));
    a.erase("runtime_s");
    b.erase("runtime_s");
    EXPECT_EQ(a["parameters"], b["parameters"]);
    if (std::string(method) == "kf") {  // the filter on this 100 s drive: 1 deg to 0.002 deg (1 sigma)
      EXPECT_NEAR(b["parameters"]["heading_misalignment_deg"]["value"].get<double>(), 1.0, 0.01);
    }
  }
  const fs::path dr = scratch_.path() / "dr_windows";
  const Result r = RunCli(scratch_, "deadreckon " + windows.string() + " --calibration " +
                                     IoData("calibration_minimal.json") + " --out " + dr.string() + " --quiet");
  ExpectContract(r, dr, "deadreckon CRLF", {}, {"deadreckon_summary.json", "deadreckon_errors.csv"});
  EXPECT_EQ(r.status, 0) << r.err;
}

// simulate with a bad scenario file: one line naming the file, line and reason, and no dataset
// directory created.
TEST_F(Cli, SimulateRejectsBadScenariosWithOneLineAndWritesNothing) {
  const std::string profile = "profile:\n  - {type: stop, duration_s: 10}\n";
  const std::vector<std::pair<std::string, std::vector<std::string>>> bad = {
      {profile + "gnss:\n  outliers: {fraction: 0.1, size_m: 3}\n", {"bad.yaml:4: gnss.outliers.size_m: unknown key"}},
      {profile + "ldv:\n  dropouts: {fraction: 0.1, mode: gone}\n", {"bad.yaml:4: ldv.dropouts.mode: expected missing or zero"}},
      {profile + "gnss:\n  outages:\n    - {start_s: 5, duration_s: -1}\n", {"bad.yaml:5: gnss.outages[0].duration_s: must be positive"}},
      {"profile: [\n", {"bad.yaml:", "bad YAML"}},
      {profile + "imu: {rate_hz: 0}\n", {"bad.yaml:3: imu.rate_hz: must be positive"}},
      {profile + "misalignment: {heading_deg: 20}\n", {"bad.yaml: misalignment angles must be within +-10 deg"}},
  };
  for (const auto& [text, expected] : bad) {
    Spit(scratch_.File("bad.yaml"), text);
    const fs::path out = scratch_.path() / "sim_out";
    fs::remove_all(out);
    const Result r = RunCli(scratch_, "simulate --scenario " + scratch_.File("bad.yaml") + " --seed 1 --out " + out.string());
    ExpectContract(r, out, expected.front(), expected, {});
    EXPECT_NE(r.status, 0);
    EXPECT_FALSE(fs::exists(out));
  }
  const Result r = RunCli(scratch_, "simulate --scenario no-such-scenario --seed 1 --out " + scratch_.File("x"));
  ExpectContract(r, scratch_.path() / "x", "unknown scenario", {"unknown scenario 'no-such-scenario'"}, {});
}

// Bad command lines are bad input too: one line, non-zero exit, nothing written; --help is not.
TEST_F(Cli, BadCommandLinesFailWithOneLine) {
  const fs::path out = scratch_.path() / "cl_out";
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"calibrate " + Base() + " --method bogus --out " + (out / "c.json").string(), "--method: bogus not in"},
      {"calibrate " + Base() + " --out " + (out / "c.json").string(), "--method is required"},
      {"calibrate " + scratch_.File("no_such_dir") + " --method kf --out " + (out / "c.json").string(), "no_such_dir"},
      {"simulate --scenario tiny --out " + out.string(), "--seed is required"},
      {"frobnicate", "A subcommand is required"},
      {"", "subcommand"},
  };
  for (const auto& [args, expected] : bad) {
    fs::remove_all(out);
    const Result r = RunCli(scratch_, args);
    EXPECT_NE(r.status, 0) << args;
    ExpectContract(r, out, args, {expected}, {});
  }
  const Result help = RunCli(scratch_, "calibrate --help");
  EXPECT_EQ(help.status, 0);
  EXPECT_THAT(help.out, HasSubstr("--method"));
}

// A fault scenario through the CLI: the dropped LDV rows are absent from ldv.csv, the outage
// epochs from gnss.csv, and truth.yaml counts what was put in.
TEST_F(Cli, SimulateWritesTheFaultsOfAScenario) {
  std::string text = kTinyScenario;
  text += "gnss:\n  outages:\n    - {start_s: 40, duration_s: 10}\n";
  text.replace(text.find("ldv: {"), 6, "ldv: {dropouts: {fraction: 0.2, mean_burst_s: 0.1, mode: missing}, ");
  Spit(scratch_.File("faulty.yaml"), text);
  const std::string out = scratch_.File("faulty");
  const Result r = RunCli(scratch_, "simulate --scenario " + scratch_.File("faulty.yaml") + " --seed 1 --out " + out + " --quiet");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto rows = [](const std::string& path) {
    const std::string t = Slurp(path);
    return static_cast<long>(std::count(t.begin(), t.end(), '\n'));
  };
  const long base_ldv = rows(Base() + "/ldv.csv"), faulty_ldv = rows(out + "/ldv.csv");
  const long base_gnss = rows(Base() + "/gnss.csv"), faulty_gnss = rows(out + "/gnss.csv");
  const std::string truth = Slurp(out + "/truth.yaml");
  EXPECT_EQ(base_gnss - faulty_gnss, 100);  // 10 s at 10 Hz
  EXPECT_THAT(truth, HasSubstr("gnss_outage_epochs: 100"));
  EXPECT_THAT(truth, HasSubstr("ldv_dropped_samples: " + std::to_string(base_ldv - faulty_ldv)));
  EXPECT_GT(base_ldv - faulty_ldv, 1000);  // ~20 % of 10 000
  EXPECT_LT(base_ldv - faulty_ldv, 3000);
}

}  // namespace
}  // namespace ldvcal
