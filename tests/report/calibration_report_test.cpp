// The whole report on a short simulated drive (tests/data/estimation/kf_short.yaml: 200 s
// static, two 90 deg turns, 1 deg heading misalignment and tilt error): report.md has every
// section, every figure is a PNG well above the size of an empty plot, the data files hold
// their columns, and the numbers in them show what the figures claim (the filter converges,
// calibration shrinks the dead-reckoning error, the calibrated speed matches the truth).

#include "ldvcal/report/calibration_report.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "ldvcal/core/error.h"
#include "ldvcal/estimation/kalman_calibrator.h"
#include "ldvcal/estimation/smoother.h"
#include "ldvcal/report/gnuplot.h"
#include "ldvcal/sim/scenario.h"
#include "ldvcal/sim/simulate.h"

namespace ldvcal::report {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using ::testing::StartsWith;

namespace fs = std::filesystem;

bool HaveGnuplot() { return std::system("command -v gnuplot > /dev/null 2>&1") == 0; }

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// The CSV's column header (the first line not starting with '#') and its data rows.
struct Csv {
  std::string header;
  std::vector<std::vector<double>> rows;
};

Csv ReadCsv(const fs::path& path) {
  Csv csv;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (csv.header.empty()) {
      csv.header = line;
      continue;
    }
    std::vector<double> row;
    std::stringstream cells(line);
    std::string cell;
    while (std::getline(cells, cell, ',')) row.push_back(std::strtod(cell.c_str(), nullptr));
    csv.rows.push_back(row);
  }
  return csv;
}

struct Shared {
  Dataset dataset;
  CalibrationReportInputs inputs;
  fs::path root;
};

class ReportOnShortDrive : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    shared_ = new Shared;
    shared_->root = fs::temp_directory_path() / ("ldvcal_report_test_" + std::to_string(getpid()));
    fs::remove_all(shared_->root);
    shared_->dataset =
        sim::Simulate(sim::LoadScenario(std::string(LDVCAL_TEST_DATA_DIR) + "/estimation/kf_short.yaml"), 3);
    SmootherOptions smoother;
    smoother.initialization = SmootherInitialization::kKalmanFilter;
    const SmootherRun run = RunSmoother(shared_->dataset, smoother);
    CalibrationReportInputs& in = shared_->inputs;
    in.dataset = &shared_->dataset;
    in.dataset_label = "kf_short.yaml, seed 3";
    in.command_line = "calibration_report_test";
    in.result = run.result;
    in.residuals = run.residuals;
    in.estimated_track = run.trajectory;
    in.configuration_text = "configuration (defaults)\n  smoother.node_interval_s = 2 s\n";
    // No filter history: the report runs method A itself.
    outcome_ = new ReportOutcome(WriteCalibrationReport(Dir().string(), in));
  }
  static void TearDownTestSuite() {
    fs::remove_all(shared_->root);
    delete outcome_;
    delete shared_;
  }
  static fs::path Dir() { return shared_->root / "report"; }

  static Shared* shared_;
  static ReportOutcome* outcome_;
};
Shared* ReportOnShortDrive::shared_ = nullptr;
ReportOutcome* ReportOnShortDrive::outcome_ = nullptr;

TEST_F(ReportOnShortDrive, ReportMdHasEverySection) {
  const std::string md = ReadText(Dir() / "report.md");
  EXPECT_THAT(md, StartsWith("# ldvcal calibration report\n"));
  for (const char* heading : {"## 1. Summary", "## 2. Configuration",
                              "## 3. Calibration estimates", "## 4. Observability", "## 5. Correlation matrix",
                              "## 6. Residuals per sensor", "## 7. Dead reckoning", "## 8. Noise model",
                              "## 9. Residual whiteness", "## 10. Comparison of methods", "## 11. Files"}) {
    EXPECT_THAT(md, HasSubstr(std::string("\n") + heading + "\n")) << heading;
  }
  // Estimates with sigma, units and sign conventions; the verdict; the sensors; the config echo.
  EXPECT_THAT(md, HasSubstr("| `heading_misalignment_deg` |"));
  EXPECT_THAT(md, HasSubstr("counter-clockwise"));
  EXPECT_THAT(md, HasSubstr("| deg |"));
  EXPECT_THAT(md, HasSubstr("**Verdict:"));
  for (const char* sensor : {"| imu_rotation |", "| ldv |", "| gnss |"}) EXPECT_THAT(md, HasSubstr(sensor));
  EXPECT_THAT(md, HasSubstr("smoother.node_interval_s = 2 s"));
  EXPECT_THAT(md, HasSubstr("1 `heading_misalignment_deg` | +1.000 |"));  // the correlation diagonal
  // The smoother's noise model and whiteness tests, and the assumptions of the verdict.
  EXPECT_THAT(md, HasSubstr("| `gnss_markov_sigma_e_m` |"));
  EXPECT_THAT(md, HasSubstr("The DGPS error was modelled as **"));
  for (const char* series : {"| gnss_east |", "| gnss_north |", "| gnss_up |"}) EXPECT_THAT(md, HasSubstr(series));
  EXPECT_THAT(md, HasSubstr("σ optimism factor"));
  EXPECT_THAT(md, HasSubstr("Assumptions of these σ and verdicts"));
  // dataset.yaml declares no IMU scale factor: the smoother estimates them with the loose prior.
  EXPECT_THAT(md, HasSubstr("IMU scale factors: estimated as static parameters with zero-mean priors of 1σ gyro 1000 "
                            "ppm (not declared: smoother.unknown_scale_factor_prior_ppm), accelerometer 1000 ppm"));
  // The drive's excitation: two 90 deg turns (the Earth rate, 0.14 deg/min here, removed).
  std::smatch turning;
  ASSERT_TRUE(std::regex_search(md, turning, std::regex("total turning ([0-9]+) deg")));
  EXPECT_NEAR(std::stod(turning[1].str()), 180.0, 2.0);
  // Each figure referenced with its caption and its paper figure.
  if (outcome_->figure_error.empty()) {
    for (const char* png : {"(track.png)", "(convergence.png)", "(ldv_speed.png)", "(dead_reckoning_error.png)",
                            "(residual-autocorrelation.png)"}) {
      EXPECT_THAT(md, HasSubstr(png));
    }
  }
  for (const char* paper : {"Figs. 4 (simulation) and 9", "Fig. 7", "Fig. 8", "Fig. 10", "Fig. 11"}) {
    EXPECT_THAT(md, HasSubstr(paper));
  }
}

// Width and height from the PNG's IHDR chunk (big-endian, bytes 16-23).
void PngSize(const std::string& bytes, uint32_t* width, uint32_t* height) {
  auto be32 = [&](size_t at) {
    return (uint32_t(uint8_t(bytes[at])) << 24) | (uint32_t(uint8_t(bytes[at + 1])) << 16) |
           (uint32_t(uint8_t(bytes[at + 2])) << 8) | uint32_t(uint8_t(bytes[at + 3]));
  };
  *width = be32(16);
  *height = be32(20);
}

// The size of an empty gnuplot PNG with `panels` empty plots (axes, no data), same terminal.
uintmax_t EmptyPlotBytes(const fs::path& dir, int panels) {
  const std::string name = "empty_" + std::to_string(panels);
  std::ofstream gp(dir / (name + ".gp"));
  gp << "set terminal pngcairo size " << kFigureWidthPx << "," << kFigureHeightPx << " font 'DejaVu Sans,10'\n"
     << "set output '" << name << ".png'\nset grid\nset multiplot layout " << (panels > 2 ? 3 : panels) << ","
     << (panels > 2 ? 2 : 1) << "\n";
  for (int i = 0; i < panels; ++i) gp << "plot [0:1][0:1] NaN notitle\n";
  gp << "unset multiplot\n";
  gp.close();
  EXPECT_TRUE(RunGnuplot("gnuplot", dir.string(), name + ".gp").ok);
  return fs::file_size(dir / (name + ".png"));
}

TEST_F(ReportOnShortDrive, EveryFigureIsANonEmptyPng) {
  if (!HaveGnuplot()) GTEST_SKIP() << "gnuplot is not installed (CI installs gnuplot-nox)";
  ASSERT_TRUE(outcome_->figure_error.empty()) << outcome_->figure_error;
  ASSERT_EQ(outcome_->figures.size(), 5u);
  const fs::path scratch = shared_->root / "empty";
  fs::create_directories(scratch);
  // track, convergence, ldv_speed, dead_reckoning_error, residual-autocorrelation (DGPS, LDV)
  const int panels[] = {2, 6, 2, 4, 2};
  const char* names[] = {"track.png", "convergence.png", "ldv_speed.png", "dead_reckoning_error.png",
                         "residual-autocorrelation.png"};
  for (size_t i = 0; i < 5; ++i) {
    const ReportFigure& f = outcome_->figures[i];
    EXPECT_EQ(f.png, names[i]);
    EXPECT_TRUE(f.drawn) << f.png;
    const std::string bytes = ReadText(Dir() / f.png);
    ASSERT_GT(bytes.size(), 24u) << f.png;
    EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << f.png;
    uint32_t width = 0, height = 0;
    PngSize(bytes, &width, &height);
    EXPECT_EQ(width, uint32_t(kFigureWidthPx)) << f.png;
    EXPECT_EQ(height, uint32_t(kFigureHeightPx)) << f.png;
    // Curves, legends and titles add far more than the empty axes weigh (measured with gnuplot
    // 5.4: empty 2-panel 18 kB against the track's 61 kB; empty 6-panel 27 kB against the
    // convergence's 120 kB; empty 4-panel 19 kB against the dead reckoning's 330 kB).
    const uintmax_t empty = EmptyPlotBytes(scratch, panels[i]);
    EXPECT_GT(bytes.size(), 2 * empty) << f.png << " is hardly bigger than an empty plot (" << empty << " bytes)";
    EXPECT_TRUE(fs::exists(Dir() / f.script)) << f.script;
    for (const std::string& data : f.data_files) EXPECT_TRUE(fs::exists(Dir() / data)) << data;
  }
}

TEST_F(ReportOnShortDrive, DataFilesHoldTheirColumns) {
  const struct {
    const char* file;
    const char* header;
  } expected[] = {
      {"track_dgps.csv", "time_s,east_m,north_m"},
      {"track_estimate.csv", "time_s,east_m,north_m"},
      {"convergence.csv", "time_s,heading_misalignment_deg,heading_sigma_deg,tilt_error_deg,tilt_sigma_deg"},
      {"ldv_speed.csv", "time_s,janus_mps,single_beam_mps,janus_calibrated_mps,truth_speed_mps"},
      {"ldv_speed_closeup.csv", "time_s,janus_mps,single_beam_mps,janus_calibrated_mps,truth_speed_mps"},
      {"dr_before.csv", "time_s,distance_m,error_e_m,error_n_m,horizontal_error_m,east_m,north_m"},
      {"dr_after.csv", "time_s,distance_m,error_e_m,error_n_m,horizontal_error_m,east_m,north_m"},
      {"dr_single_beam.csv", "time_s,distance_m,error_e_m,error_n_m,horizontal_error_m,east_m,north_m"},
      {"residual-autocorrelation.csv", "series,lag_s,autocorrelation,band_2_over_sqrt_n,count"},
  };
  for (const auto& e : expected) {
    const Csv csv = ReadCsv(Dir() / e.file);
    EXPECT_EQ(csv.header, e.header) << e.file;
    ASSERT_GT(csv.rows.size(), 10u) << e.file;
    const size_t columns = std::count(csv.header.begin(), csv.header.end(), ',') + 1;
    for (const auto& row : csv.rows) ASSERT_EQ(row.size(), columns) << e.file;
  }
}

TEST_F(ReportOnShortDrive, TheDataShowWhatTheCaptionsSay) {
  // Convergence (Figs. 4, 9): the filter's sigma shrinks by orders of magnitude from its 3 deg prior
  // and its final heading estimate is within 4 sigma of the smoother's... and of the truth (1 deg).
  const Csv conv = ReadCsv(Dir() / "convergence.csv");
  const auto& first = conv.rows.front();
  const auto& last = conv.rows.back();
  EXPECT_LT(last[2], first[2] / 100.0);
  EXPECT_LT(last[4], first[4] / 100.0);
  EXPECT_NEAR(last[1], 1.0, 4.0 * last[2]);
  EXPECT_NEAR(last[3], 1.0, 4.0 * last[4] + 1e-3);

  // Dead reckoning (Figs. 8, 10): 1 deg of heading misalignment over ~6 km is ~100 m across the
  // track; the calibration removes almost all of it.
  EXPECT_GT(outcome_->dead_reckoning_before.max_horizontal_error_m, 30.0);
  EXPECT_LT(outcome_->dead_reckoning_after.max_horizontal_error_m,
            outcome_->dead_reckoning_before.max_horizontal_error_m / 5.0);
  const Csv after = ReadCsv(Dir() / "dr_after.csv");
  double max_after = 0.0;
  for (const auto& row : after.rows) max_after = std::max(max_after, row[4]);
  EXPECT_NEAR(max_after, outcome_->dead_reckoning_after.max_horizontal_error_m,
              0.5 * outcome_->dead_reckoning_after.max_horizontal_error_m);

  // LDV speed (Fig. 7): the raw Janus speed reads low by ~tan(70 deg) x 1 deg = 4.8 %; with the
  // calibrated tilt it matches the true speed to the LDV noise.
  const Csv closeup = ReadCsv(Dir() / "ldv_speed_closeup.csv");
  double raw_error = 0.0, calibrated_error = 0.0, speed = 0.0;
  for (const auto& row : closeup.rows) {
    raw_error += row[1] - row[4];
    calibrated_error += row[3] - row[4];
    speed += row[4];
  }
  const double n = static_cast<double>(closeup.rows.size());
  EXPECT_NEAR(raw_error / speed, -std::tan(70.0 * M_PI / 180.0) * (1.0 * M_PI / 180.0), 0.005);
  EXPECT_LT(std::abs(calibrated_error / n), 0.01);  // m/s
}

TEST_F(ReportOnShortDrive, MissingGnuplotIsAClearErrorNotACrash) {
  ReportOptions options;
  options.gnuplot_command = "/nonexistent/gnuplot";
  const fs::path dir = shared_->root / "no_gnuplot";
  fs::create_directories(dir);
  std::ofstream(dir / "track.png") << "a figure of an earlier report";  // must not survive
  const ReportOutcome outcome = WriteCalibrationReport(dir.string(), shared_->inputs, options);
  EXPECT_THAT(outcome.figure_error, StartsWith("gnuplot not found"));
  for (const ReportFigure& f : outcome.figures) {
    EXPECT_FALSE(f.drawn);
    EXPECT_FALSE(fs::exists(dir / f.png)) << f.png;
    EXPECT_TRUE(fs::exists(dir / f.script)) << f.script;  // the reader can still plot
  }
  const std::string md = ReadText(dir / "report.md");
  EXPECT_THAT(md, HasSubstr("Figure 2 was not drawn: gnuplot not found"));
  EXPECT_THAT(md, HasSubstr("## 11. Files"));
}

TEST_F(ReportOnShortDrive, FailingGnuplotIsReported) {
  ReportOptions options;
  options.gnuplot_command = "false";  // exits 1 like a gnuplot that rejects its script
  const ReportOutcome outcome = WriteCalibrationReport((shared_->root / "failing").string(), shared_->inputs, options);
  EXPECT_THAT(outcome.figure_error, HasSubstr("failed (exit status 1)"));
}

TEST_F(ReportOnShortDrive, PoorlyObservableParametersAreTheVerdict) {
  CalibrationReportInputs inputs = shared_->inputs;
  for (CalibrationParameter& p : inputs.result.parameters) {
    if (p.name == "heading_misalignment_deg") p.observable = false;
  }
  ReportOptions options;
  options.draw_figures = false;
  const ReportOutcome outcome = WriteCalibrationReport((shared_->root / "poor").string(), inputs, options);
  EXPECT_TRUE(outcome.figure_error.empty());
  const std::string md = ReadText(fs::path(outcome.report_path));
  EXPECT_THAT(md, HasSubstr("**Verdict: POORLY OBSERVABLE parameters"));
  EXPECT_THAT(md, HasSubstr("heading_misalignment_deg is poorly observable on this drive (smoother)"));
  EXPECT_THAT(md, HasSubstr("**poorly observable**"));
}

// A residual series of the whiteness test, built directly.
ResidualWhiteness Series(const std::string& name, int count, double rho1, double factor) {
  ResidualWhiteness w;
  w.series = name;
  w.count = count;
  w.sample_interval_s = 1.0;
  w.lags_s = {1.0, 10.0, 30.0, 60.0};
  w.autocorrelation = {rho1, 0.5 * rho1, 0.2 * rho1, 0.0};
  w.effective_sample_size = count / (factor * factor);
  w.sigma_optimism_factor = factor;
  w.white = factor <= 1.2;
  return w;
}

// The shared smoother result with the given whiteness tests (and all LDV parameters observable).
CalibrationReportInputs WithWhiteness(const CalibrationReportInputs& shared, std::vector<ResidualWhiteness> tests) {
  CalibrationReportInputs inputs = shared;
  for (CalibrationParameter& p : inputs.result.parameters) p.observable = true;
  inputs.result.whiteness = std::move(tests);
  double worst = 1.0;
  for (const ResidualWhiteness& w : inputs.result.whiteness) worst = std::max(worst, w.sigma_optimism_factor);
  inputs.result.summary["max_sigma_optimism_factor"] = worst;
  return inputs;
}

std::string ReportText(const fs::path& dir, const CalibrationReportInputs& inputs, bool draw = false) {
  ReportOptions options;
  options.draw_figures = draw;
  const ReportOutcome outcome = WriteCalibrationReport(dir.string(), inputs, options);
  EXPECT_TRUE(outcome.figure_error.empty()) << outcome.figure_error;
  return ReadText(fs::path(outcome.report_path));
}

TEST_F(ReportOnShortDrive, TheVerdictIsQualifiedWhenAResidualSeriesIsCorrelated) {
  const CalibrationReportInputs inputs =
      WithWhiteness(shared_->inputs, {Series("gnss_east", 600, 0.02, 1.0), Series("gnss_north", 600, 0.01, 1.0),
                                      Series("gnss_up", 600, 0.85, 2.3), Series("ldv_beam1", 300, 0.0, 1.0)});
  const bool draw = HaveGnuplot();
  const fs::path dir = shared_->root / "correlated";
  const std::string md = ReportText(dir, inputs, draw);
  EXPECT_THAT(md, HasSubstr("**Verdict: every estimated LDV parameter is observable on this drive under the stated "
                            "noise model (§8); the gnss_up residuals are correlated: σ likely optimistic by ~2.3× "
                            "(§9).**"));
  EXPECT_THAT(md, Not(HasSubstr("**Verdict: every estimated LDV parameter is observable on this drive.**")));
  // §4: no bare "observable" in the verdict column, and the qualification beside the table.
  EXPECT_THAT(md, HasSubstr("| observable under the stated noise model (σ likely optimistic, §9) |"));
  EXPECT_THAT(md, Not(HasSubstr("| deg | observable |")));
  EXPECT_THAT(md, HasSubstr("**Qualified:** the gnss_up residuals are correlated"));
  // §9: the row of the failed series, its autocorrelation outside 2/sqrt(600) = 0.082 in bold.
  EXPECT_THAT(md, HasSubstr("| gnss_up | 600 | 1 | **+0.850** | **+0.425** | **+0.170** | +0.000 | 113 | 2.30 | "
                            "**no** |"));
  EXPECT_THAT(md, HasSubstr("| gnss_east | 600 | 1 | +0.020 | +0.010 | +0.004 | +0.000 | 600 | 1.00 | yes |"));
  EXPECT_THAT(md, HasSubstr("Largest σ optimism factor: 2.30."));
  // The figure's data: every series at each lag, with its band.
  const Csv csv = ReadCsv(dir / "residual-autocorrelation.csv");
  ASSERT_EQ(csv.rows.size(), 16u);
  EXPECT_NEAR(csv.rows[8][2], 0.85, 1e-9);                    // gnss_up at 1 s
  EXPECT_NEAR(csv.rows[8][3], 2.0 / std::sqrt(600.0), 1e-6);  // its ±2/sqrt(n)
  const std::string gp = ReadText(dir / "residual-autocorrelation.gp");
  EXPECT_THAT(gp, HasSubstr("strcol(1) eq 'gnss_up'"));
  EXPECT_THAT(gp, HasSubstr("NOT white"));
  if (draw) {
    const std::string png = ReadText(dir / "residual-autocorrelation.png");
    ASSERT_GT(png.size(), 1000u);
    EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
    EXPECT_THAT(md, HasSubstr("![Figure 5](residual-autocorrelation.png)"));
  }
}

TEST_F(ReportOnShortDrive, TheVerdictIsPlainWhenEveryResidualSeriesIsWhite) {
  const CalibrationReportInputs inputs =
      WithWhiteness(shared_->inputs, {Series("gnss_east", 600, 0.02, 1.0), Series("gnss_north", 600, 0.01, 1.05),
                                      Series("gnss_up", 600, -0.03, 1.0), Series("ldv_beam1", 300, 0.0, 1.0)});
  const std::string md = ReportText(shared_->root / "white", inputs);
  EXPECT_THAT(md, HasSubstr("**Verdict: every estimated LDV parameter is observable on this drive.**"));
  EXPECT_THAT(md, Not(HasSubstr("under the stated noise model (§8);")));
  EXPECT_THAT(md, Not(HasSubstr("**Qualified:**")));
  EXPECT_THAT(md, HasSubstr("| deg | observable |"));  // §4, unqualified
  EXPECT_THAT(md, HasSubstr("Every series passed"));
}

TEST_F(ReportOnShortDrive, APoorlyObservableVerdictIsQualifiedToo) {
  CalibrationReportInputs inputs =
      WithWhiteness(shared_->inputs, {Series("gnss_east", 600, 0.9, 3.1), Series("gnss_up", 600, 0.02, 1.0)});
  for (CalibrationParameter& p : inputs.result.parameters) {
    if (p.name == "heading_misalignment_deg") p.observable = false;
  }
  const std::string md = ReportText(shared_->root / "poor_correlated", inputs);
  EXPECT_THAT(md, HasSubstr("**Verdict: POORLY OBSERVABLE parameters"));
  EXPECT_THAT(md, HasSubstr("The other parameters are observable under the stated noise model (§8) only; the "
                            "gnss_east residuals are correlated: σ likely optimistic by ~3.1× (§9)."));
}

TEST_F(ReportOnShortDrive, TheNoiseModelSectionSaysWhatWasAssumedAndWhy) {
  // Estimated Gauss-Markov values (the white model's residuals failed the test).
  CalibrationReportInputs inputs = shared_->inputs;
  const double given = std::numeric_limits<double>::quiet_NaN();
  inputs.result.noise_model = {{"gnss_markov_sigma_e_m", 0.271, 0.013, "estimated"},
                               {"gnss_markov_sigma_n_m", 0.296, 0.014, "estimated"},
                               {"gnss_markov_sigma_u_m", 0.529, 0.026, "estimated"},
                               {"gnss_markov_tau_s", 55.89, 5.19, "estimated"},
                               {"gnss_white_sigma_e_m", 0.3028, 0.0010, "estimated"}};
  inputs.result.summary["gnss_markov"] = 1.0;
  std::string md = ReportText(shared_->root / "noise_estimated", inputs);
  EXPECT_THAT(md, HasSubstr("| `gnss_markov_tau_s` | 55.9 | 5.2 | s | estimated |"));
  EXPECT_THAT(md, HasSubstr("| `gnss_markov_sigma_u_m` | 0.529 | 0.026 | m | estimated |"));
  EXPECT_THAT(md, HasSubstr("| `gnss_white_sigma_e_m` | 0.3028 | 0.001 | m | estimated |"));
  EXPECT_THAT(md, HasSubstr("modelled as **white + first-order Gauss–Markov** per ENU axis with its σ and τ"));
  EXPECT_THAT(md, HasSubstr("failed the whiteness test"));
  EXPECT_THAT(md, HasSubstr("- DGPS error: white + first-order Gauss–Markov per ENU axis, σ E / N / U = 0.271 / "
                            "0.296 / 0.529 m, τ = 55.9 s (estimated; §8)."));
  EXPECT_THAT(md, HasSubstr("- IMU biases: "));
  inputs.configuration_text = "configuration (test)\n  smoother.bias_model = constant   -   (default)\n";
  EXPECT_THAT(ReportText(shared_->root / "bias_constant", inputs),
              HasSubstr("- IMU biases: constant over the drive (turn-on biases; smoother.bias_model = constant)."));

  // Declared in dataset.yaml: given values, no sigma.
  inputs.result.noise_model = {{"gnss_markov_sigma_e_m", 0.3, given, "dataset.yaml"},
                               {"gnss_markov_tau_s", 60.0, given, "dataset.yaml"}};
  md = ReportText(shared_->root / "noise_declared", inputs);
  EXPECT_THAT(md, HasSubstr("| `gnss_markov_tau_s` | 60 | – | s | dataset.yaml |"));
  EXPECT_THAT(md, HasSubstr("declared in dataset.yaml (gnss.markov_sigma_enu_m, gnss.markov_tau_s): declared, not "
                            "estimated."));

  // White because the white model's residuals passed the test.
  const std::string passed = "white model: the DGPS residuals pass the whiteness test";
  inputs.result.noise_model = {{"gnss_markov_sigma_e_m", 0.0, given, passed},
                               {"gnss_markov_sigma_n_m", 0.0, given, passed},
                               {"gnss_markov_sigma_u_m", 0.0, given, passed}};
  inputs.result.summary["gnss_markov"] = 0.0;
  md = ReportText(shared_->root / "noise_white", inputs);
  EXPECT_THAT(md, HasSubstr("| `gnss_markov_sigma_e_m` | 0 | – | m | " + passed + " |"));
  EXPECT_THAT(md, HasSubstr("modelled as **white**"));
  EXPECT_THAT(md, HasSubstr("white model's DGPS residuals passed the whiteness test"));
  EXPECT_THAT(md, HasSubstr("- DGPS error: white, independent from fix to fix"));
}

TEST_F(ReportOnShortDrive, TheAssumptionsSayWhoDeclaredAScaleFactor) {
  // calibrate --config's noise.* keys override dataset.yaml before the smoother sees them, so the
  // noise model's source cannot tell them apart: the configuration echo's origin column does.
  CalibrationReportInputs inputs = shared_->inputs;
  const double given = std::numeric_limits<double>::quiet_NaN();
  inputs.result.noise_model = {{"gyro_scale_factor_ppm", 7.0, given, "dataset.yaml (estimated with this prior)"},
                               {"accel_scale_factor_ppm", 45.0, given, "dataset.yaml (estimated with this prior)"}};
  inputs.configuration_text =
      "configuration (test)\n"
      "  noise.gyro_scale_factor_ppm = 7                 ppm   (config)\n"
      "  noise.accel_scale_factor_ppm = 45               ppm   (dataset.yaml)\n";
  const std::string md = ReportText(shared_->root / "scale_declared", inputs);
  EXPECT_THAT(md, HasSubstr("zero-mean priors of 1σ gyro 7 ppm (declared in calibrate --config "
                            "noise.gyro_scale_factor_ppm), accelerometer 45 ppm (declared in dataset.yaml)"));
}

TEST_F(ReportOnShortDrive, AMethodWithoutWhitenessTestsSaysSo) {
  CalibrationReportInputs inputs = shared_->inputs;
  inputs.result.method = "kf";
  inputs.result.noise_model.clear();
  inputs.result.whiteness.clear();
  inputs.residuals.clear();
  ReportOptions options;
  options.draw_figures = false;
  const ReportOutcome outcome = WriteCalibrationReport((shared_->root / "kf").string(), inputs, options);
  EXPECT_EQ(outcome.figures.size(), 4u);  // no autocorrelation figure
  const std::string md = ReadText(fs::path(outcome.report_path));
  EXPECT_THAT(md, HasSubstr("## 9. Residual whiteness\n\nThe kf method tests no residual whiteness"));
  EXPECT_THAT(md, HasSubstr("The kf method reports no noise-model values"));
  EXPECT_FALSE(fs::exists(shared_->root / "kf" / "residual-autocorrelation.gp"));
}

TEST(ReportOptions, RejectsUnusableSettings) {
  ReportOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.max_plot_points = 1;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_THAT(why, HasSubstr("max_plot_points"));
  o = ReportOptions{};
  o.ldv_closeup_s = 0.0;
  EXPECT_FALSE(o.IsValid(&why));
  CalibrationReportInputs no_dataset;
  EXPECT_THROW(WriteCalibrationReport("/tmp/unused", no_dataset), InputError);
}

}  // namespace
}  // namespace ldvcal::report
