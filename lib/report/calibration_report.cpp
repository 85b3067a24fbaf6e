// The calibration report: report.md, the figures' CSV data and gnuplot scripts, and the PNGs
// (docs/report.md). Each figure corresponds to one of the paper's (Wang et al. 2019): the filter
// convergence of Figs. 4 and 9, the LDV speeds of Fig. 7, the dead-reckoning errors of Figs. 8,
// 10 and 11; the track is the analogue of Fig. 6.

#include "ldvcal/report/calibration_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <optional>
#include <system_error>

#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/io/atomic_file.h"
#include "ldvcal/report/gnuplot.h"
#include "ldvcal/report/parameter_statistics.h"

namespace ldvcal::report {

bool ReportOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why != nullptr) *why = m;
    return false;
  };
  if (draw_figures && gnuplot_command.empty()) return fail("gnuplot_command must not be empty");
  if (!(ldv_closeup_s > 0.0)) return fail("ldv_closeup_s must be > 0");
  if (max_plot_points < 2) return fail("max_plot_points must be >= 2");
  std::string reason;
  if (!dead_reckoning.IsValid(&reason)) return fail("dead_reckoning: " + reason);
  if (!filter.IsValid(&reason)) return fail("filter: " + reason);
  return true;
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Turning is summed over windows of this length (s), so that vibration and gyro noise, which
// average out within a window, do not add up as if they were turns.
constexpr double kTurnWindowS = 10.0;
// The y range of a convergence zoom: this many 1-sigma either side of the final estimate.
constexpr double kZoomSigmas = 6.0;
// The top row of convergence.png shows the start of the drive up to kConvergenceWindows times
// the convergence time (at least kMinConvergenceWindowS), where the estimate comes within
// kConvergedFraction of its initial distance from the final value for good.
constexpr double kConvergedFraction = 0.1;
constexpr double kConvergenceWindows = 10.0;
constexpr double kMinConvergenceWindowS = 60.0;

std::string Num(double value, const char* format = "%.9g") {
  if (!std::isfinite(value)) return "nan";
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

// A number for a gnuplot script: gnuplot knows NaN (a curve it does not draw), not "nan".
std::string GpNum(double value) { return std::isfinite(value) ? Num(value) : std::string("NaN"); }

// A value to the resolution of its sigma (two significant digits of sigma, at most 9 decimals).
std::string ValueAtSigma(double value, double sigma) {
  int decimals = 6;
  if (std::isfinite(sigma) && sigma > 0.0) {
    decimals = std::clamp(1 - static_cast<int>(std::floor(std::log10(sigma))), 0, 9);
  }
  char format[16];
  std::snprintf(format, sizeof format, "%%.%df", decimals);
  return Num(value, format);
}

// The figure data and scripts being written; every file goes through AtomicFile.
class ReportWriter {
 public:
  explicit ReportWriter(std::string directory) : directory_(std::move(directory)) {}
  std::string Path(const std::string& name) const { return (std::filesystem::path(directory_) / name).string(); }
  void Write(const std::string& name, const std::string& contents) {
    WriteFileAtomically(Path(name), contents);
    files_.push_back(name);
  }
  const std::vector<std::string>& files() const { return files_; }

 private:
  std::string directory_;
  std::vector<std::string> files_;
};

size_t Stride(size_t n, int max_points) {
  return std::max<size_t>(1, (n + static_cast<size_t>(max_points) - 1) / static_cast<size_t>(max_points));
}

// gnuplot prologue shared by the scripts: CSV with a header line (skipped by `every ::1`).
std::string ScriptHeader(const std::string& png, const std::string& title) {
  return "# Written by ldvcal's report (docs/report.md); re-plot with: gnuplot " +
         png.substr(0, png.size() - 4) + ".gp\n"
         "set datafile separator ','\n"
         "set terminal pngcairo size " + std::to_string(kFigureWidthPx) + "," + std::to_string(kFigureHeightPx) +
         " font 'DejaVu Sans,10'\n"
         "set output '" + png + "'\n"
         "set grid\n"
         "set title \"" + title + "\"\n";
}

// ---- Inputs derived from the dataset ----

struct DriveFacts {
  double start_s = 0.0, static_end_s = 0.0, end_s = 0.0;
  /// Sum of |heading change| per kTurnWindowS after the static period, the rate at rest removed.
  double turning_deg = 0.0;
};

DriveFacts FactsOf(const Dataset& d) {
  DriveFacts f;
  f.start_s = d.imu.empty() ? 0.0 : d.imu.front().time_s;
  f.end_s = d.imu.empty() ? 0.0 : d.imu.back().time_s;
  f.static_end_s = d.config.alignment.static_end_s;
  // The rate the gyro about Z_b reads at rest (the Earth rate's Up part and the gyro bias) is
  // not turning: it is measured over the static period and removed.
  double static_angle = 0.0, static_time = 0.0, previous_s = f.start_s;
  for (const ImuSample& s : d.imu) {
    if (s.time_s > d.config.alignment.static_start_s && s.time_s <= f.static_end_s) {
      static_angle += static_cast<double>(s.dtheta_b_rad.z());
      static_time += s.time_s - previous_s;
    }
    previous_s = s.time_s;
  }
  const double rest_rate_radps = static_time > 0.0 ? static_angle / static_time : 0.0;
  double window_sum = 0.0, window_start = f.static_end_s;
  previous_s = f.start_s;
  for (const ImuSample& s : d.imu) {
    const double dt = s.time_s - previous_s;
    previous_s = s.time_s;
    if (s.time_s <= f.static_end_s) continue;
    // About Z_b: the yaw change, to first order on a level road.
    window_sum += static_cast<double>(s.dtheta_b_rad.z()) - rest_rate_radps * dt;
    if (s.time_s - window_start >= kTurnWindowS) {
      f.turning_deg += std::abs(window_sum) * kRadToDeg;
      window_sum = 0.0;
      window_start = s.time_s;
    }
  }
  f.turning_deg += std::abs(window_sum) * kRadToDeg;
  return f;
}

const CalibrationResult* SmootherResult(const CalibrationReportInputs& in) {
  if (in.result.method == "smoother") return &in.result;
  for (const CalibrationResult& r : in.other_results) {
    if (r.method == "smoother") return &r;
  }
  return nullptr;
}

std::optional<double> Truth(const Dataset& d, const std::string& name) {
  const auto it = d.truth_values.find(name);
  if (it == d.truth_values.end()) return std::nullopt;
  return it->second;
}

// ---- Figure 1: the track ----

std::string EnCsv(const std::string& comment, const std::vector<std::pair<double, Eigen::Vector3d>>& points,
                  size_t stride) {
  std::string csv = "# " + comment + "\ntime_s,east_m,north_m\n";
  for (size_t i = 0; i < points.size(); i += stride) {
    csv += Num(points[i].first) + "," + Num(points[i].second.x(), "%.4f") + "," + Num(points[i].second.y(), "%.4f") + "\n";
  }
  return csv;
}

std::string DrCsv(const std::string& label, const DeadReckoningResult& dr, const geodesy::LocalEnu& enu) {
  std::string csv = "# dead reckoning " + label +
                    ": DR antenna minus DGPS (error_*), and the DR IMU position (east_m, north_m) in the ENU "
                    "frame of the first DGPS fix, metres\n"
                    "time_s,distance_m,error_e_m,error_n_m,horizontal_error_m,east_m,north_m\n";
  for (size_t i = 0; i < dr.errors.size(); ++i) {
    const DeadReckoningErrorRow& r = dr.errors[i];
    Eigen::Vector3d en = Eigen::Vector3d::Constant(kNaN);
    if (i < dr.trajectory.size()) en = enu.Forward(dr.trajectory[i].position);
    csv += Num(r.time_s) + "," + Num(r.distance_m, "%.3f") + "," + Num(r.error_en_m.x(), "%.4f") + "," +
           Num(r.error_en_m.y(), "%.4f") + "," + Num(r.horizontal_error_m, "%.4f") + "," + Num(en.x(), "%.3f") + "," +
           Num(en.y(), "%.3f") + "\n";
  }
  return csv;
}

// ---- Figure 2: convergence ----

struct Range {
  double low = 0.0, high = 0.0;
};

// The y range of a whole-history panel: every estimate after the first row, the smoother's
// value and the truth, padded by a tenth.
Range FullRange(const std::vector<double>& estimates, const std::vector<double>& extras) {
  double low = HUGE_VAL, high = -HUGE_VAL;
  for (double v : estimates) {
    if (std::isfinite(v)) low = std::min(low, v), high = std::max(high, v);
  }
  for (double v : extras) {
    if (std::isfinite(v)) low = std::min(low, v), high = std::max(high, v);
  }
  if (!(high >= low)) return {-1.0, 1.0};
  const double pad = std::max(0.1 * (high - low), 1e-3);
  return {low - pad, high + pad};
}

// The end of the filter's convergence: the time after which the estimate stays within
// kConvergedFraction of its initial distance from the final value.
double ConvergedTime(const std::vector<KalmanHistoryRow>& history, bool heading) {
  if (history.empty()) return 0.0;
  auto value = [&](size_t i) { return heading ? history[i].heading_misalignment_rad : history[i].tilt_error_rad; };
  const double final_value = value(history.size() - 1);
  const double tolerance = kConvergedFraction * std::abs(value(0) - final_value);
  for (size_t i = history.size(); i-- > 0;) {
    if (std::abs(value(i) - final_value) > tolerance) return history[std::min(i + 1, history.size() - 1)].time_s;
  }
  return history.front().time_s;
}

// The zoom: kZoomSigmas of the larger final sigma about the final filter estimate, widened to
// show the smoother's value and the truth.
Range ZoomRange(double final_estimate, double final_sigma, const std::vector<double>& extras,
                const std::vector<double>& sigmas) {
  double half = kZoomSigmas * (std::isfinite(final_sigma) ? final_sigma : 0.0);
  for (double s : sigmas) {
    if (std::isfinite(s)) half = std::max(half, kZoomSigmas * s);
  }
  for (double v : extras) {
    if (std::isfinite(v)) half = std::max(half, 1.3 * std::abs(v - final_estimate));
  }
  half = std::max(half, 1e-5);
  if (!std::isfinite(final_estimate)) return {-1.0, 1.0};
  return {final_estimate - half, final_estimate + half};
}

// ---- Figure 3: LDV speed ----

struct LdvSpeeds {
  double time_s;
  double janus_mps, single_mps, calibrated_mps;
};

std::vector<LdvSpeeds> LdvSpeedSeries(const Dataset& d, const LdvCalibration& calibration) {
  std::vector<LdvSpeeds> out;
  out.reserve(d.ldv.samples.size());
  const LdvCalibration design;  // no tilt error: the LDV's raw output, as the paper's Fig. 7
  for (const LdvSample& s : d.ldv.samples) {
    Eigen::Vector3d janus, single, calibrated;
    const bool ok = CalibratedLdvVelocity_m(s, d.ldv.mode, d.config.ldv, design, LdvVelocityModel::kJanusSpeed, &janus) &&
                    CalibratedLdvVelocity_m(s, d.ldv.mode, d.config.ldv, design, LdvVelocityModel::kSingleBeam, &single) &&
                    CalibratedLdvVelocity_m(s, d.ldv.mode, d.config.ldv, calibration, LdvVelocityModel::kJanusSpeed,
                                            &calibrated);
    if (ok) out.push_back({s.time_s, janus.y(), single.y(), calibrated.y()});
  }
  return out;
}

double TruthSpeedAt(const Dataset& d, double time_s) {
  if (d.truth.empty()) return kNaN;
  auto it = std::lower_bound(d.truth.begin(), d.truth.end(), time_s,
                             [](const TruthSample& t, double x) { return t.time_s < x; });
  if (it == d.truth.end()) it = std::prev(it);
  return it->v_n_mps.norm();
}

// ---- report.md helpers ----

std::string Row(const std::vector<std::string>& cells) {
  std::string row = "|";
  for (const std::string& c : cells) row += " " + c + " |";
  return row + "\n";
}

// §3.1 of a joint calibration (docs/joint-calibration.md): each drive alone, and the agreement
// test of its alone estimates about the joint one.
std::string JointSection(const JointCalibration& joint) {
  std::string md = "\n### 3.1 Joint calibration of " + std::to_string(joint.drives.size()) + " drives\n\n";
  std::string per_drive;
  for (const std::string& b : joint.per_drive) per_drive += (per_drive.empty() ? "" : ", ") + b;
  md += "One problem over every drive: the LDV parameters shared" +
        (per_drive.empty() ? std::string() : " but " + per_drive + " (each drive its own; above, the last drive's)") +
        ", each drive its own trajectory, IMU biases and DGPS error model. Each drive alone:\n\n";
  std::vector<std::string> names;
  for (const CalibrationParameter& p : joint.drives.front().alone) {
    if (p.name.rfind("gyro_", 0) != 0 && p.name.rfind("accel_", 0) != 0) names.push_back(p.name);
  }
  std::vector<std::string> head = {"drive", "km", "DGPS RMS (normalised, joint)"};
  for (const std::string& n : names) head.push_back("`" + n + "` ± 1σ");
  md += Row(head) + Row(std::vector<std::string>(head.size(), "---"));
  for (const JointDriveSummary& d : joint.drives) {
    std::string gnss_rms;
    for (const JointDriveSummary::Residual& res : d.residuals) {
      if (res.sensor == "gnss") gnss_rms = Num(res.rms_normalised, "%.3f");
    }
    std::vector<std::string> row = {"`" + d.label + "`", Num(d.distance_km, "%.1f"), gnss_rms};
    for (const std::string& n : names) {
      std::string cell;
      for (const CalibrationParameter& p : d.alone) {
        if (p.name == n) cell = ValueAtSigma(p.value, p.sigma) + " ± " + Num(p.sigma, "%.3g");
      }
      row.push_back(cell);
    }
    md += Row(row);
  }
  const JointAgreement& a = joint.agreement;
  md += "\nAgreement test (χ² of the drives' alone estimates about the joint one, each with its own covariance; "
        "(drives − 1) × parameters degrees of freedom): χ² = " + Num(a.chi2, "%.4g") + " on " + std::to_string(a.dof) +
        " dof, p = " + Num(a.p_value, "%.3g") + " (level " + Num(a.alpha, "%.3g") + "). **" +
        (a.consistent ? std::string("Consistent") : std::string("NOT consistent")) + "**: " + a.verdict + ".\n";
  if (!a.parameters.empty()) {
    md += "\n" + Row({"parameter", "χ² over the drives", "p"}) + Row({"---", "---", "---"});
    for (size_t i = 0; i < a.parameters.size(); ++i) {
      md += Row({"`" + a.parameters[i] + "`", Num(a.chi2_per_parameter[i], "%.4g"), Num(a.p_value_per_parameter[i], "%.3g")});
    }
  }
  return md;
}

std::string FigureBlock(int number, const ReportFigure& f, const std::string& error) {
  std::string data;
  for (const std::string& file : f.data_files) data += (data.empty() ? "" : ", ") + ("`" + file + "`");
  std::string text;
  if (f.drawn) {
    text += "![Figure " + std::to_string(number) + "](" + f.png + ")\n\n";
  } else {
    text += "> Figure " + std::to_string(number) + " was not drawn" + (error.empty() ? "" : ": " + error) + ".\n\n";
  }
  text += "*Figure " + std::to_string(number) + ". " + f.caption + "* Data: " + data + "; script: `" + f.script +
          "`.\n\n";
  return text;
}

std::string DrRow(const std::string& label, const DeadReckoningSummary& s) {
  return Row({label, Num(s.max_horizontal_error_m, "%.2f"), Num(s.max_error_percent, "%.4f"),
              Num(s.max_error_time_s, "%.0f"), Num(s.final_horizontal_error_m, "%.2f"),
              Num(s.final_error_percent, "%.4f"), Num(s.distance_m / 1000.0, "%.2f")});
}

// ---- Noise model and residual whiteness (Figure 5) ----

// The value of `key` in a configuration echo (FormatConfigEcho: "  key = value   unit (origin)"),
// or "" when the echo does not have it.
std::string ConfigValue(const std::string& echo, const std::string& key) {
  const std::string needle = "  " + key + " = ";
  const size_t at = echo.find(needle);
  if (at == std::string::npos) return "";
  const size_t start = at + needle.size();
  const size_t end = echo.find_first_of(" \n", start);
  return echo.substr(start, end == std::string::npos ? std::string::npos : end - start);
}

// Where a configuration echo line says its value came from: the last "(...)" of the line that
// sets `key` ("config", "default" or "dataset.yaml", DescribeCalibrateConfig); empty when the echo
// does not have the key.
std::string ConfigOrigin(const std::string& echo, const std::string& key) {
  const size_t at = echo.find("  " + key + " = ");
  if (at == std::string::npos) return "";
  const size_t end = echo.find('\n', at);
  const std::string line = echo.substr(at, end == std::string::npos ? std::string::npos : end - at);
  const size_t open = line.rfind('(');
  const size_t close = line.rfind(')');
  if (open == std::string::npos || close == std::string::npos || close < open) return "";
  return line.substr(open + 1, close - open - 1);
}

// Who declared a sensor value the library reads from SensorConfig: `calibrate --config`'s
// noise.* key overrides dataset.yaml's before the smoother sees it, so only the echo can tell.
std::string DeclaredBy(const std::string& echo, const std::string& noise_key) {
  return ConfigOrigin(echo, noise_key) == "config" ? "calibrate --config " + noise_key : std::string("dataset.yaml");
}

const NoiseModelValue* FindNoise(const CalibrationResult& r, const std::string& name) {
  for (const NoiseModelValue& v : r.noise_model) {
    if (v.name == name) return &v;
  }
  return nullptr;
}

// True when the result modelled the correlated DGPS error (summary "gnss_markov", else a
// Gauss-Markov correlation time among the noise-model values).
bool GnssMarkov(const CalibrationResult& r) {
  const auto it = r.summary.find("gnss_markov");
  if (it != r.summary.end()) return it->second == 1.0;
  return FindNoise(r, "gnss_markov_tau_s") != nullptr;
}

// Median of the DGPS sigmas per ENU axis as read (gnss.csv, else dataset.yaml), m.
Eigen::Vector3d MedianGnssSigma(const Dataset& d) {
  Eigen::Vector3d median = Eigen::Vector3d::Constant(kNaN);
  if (d.gnss.empty()) return median;
  for (int a = 0; a < 3; ++a) {
    std::vector<double> v;
    v.reserve(d.gnss.size());
    for (const GnssSample& g : d.gnss) v.push_back(g.sigma_enu_m(a));
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    median(a) = v[v.size() / 2];
  }
  return median;
}

std::string EnuTriple(const Eigen::Vector3d& v, const char* format) {
  return Num(v.x(), format) + " / " + Num(v.y(), format) + " / " + Num(v.z(), format);
}

// One sentence: how the DGPS error was modelled, and why.
std::string GnssModelSentence(const CalibrationResult& r, const std::string& configuration_text) {
  if (r.noise_model.empty()) {
    return "The " + r.method + " method reports no noise-model values: it treats the DGPS error as white, "
           "independent from fix to fix, with the σ of gnss.csv (only the batch smoother can model a correlated "
           "part, docs/smoother.md §5.3).";
  }
  const NoiseModelValue* sigma_e = FindNoise(r, "gnss_markov_sigma_e_m");
  const std::string source = sigma_e != nullptr ? sigma_e->source : r.noise_model.front().source;
  const std::string configured = ConfigValue(configuration_text, "smoother.gnss_error_model");
  if (GnssMarkov(r)) {
    std::string text = "The DGPS error was modelled as **white + first-order Gauss–Markov** per ENU axis ";
    if (source == "dataset.yaml") {
      return text + "with the σ and τ declared in dataset.yaml (gnss.markov_sigma_enu_m, gnss.markov_tau_s): "
                    "declared, not estimated.";
    }
    if (source == "estimated") {
      text += "with its σ and τ (and the white part's σ) estimated from this drive by maximum likelihood "
              "(docs/smoother.md §5.3), ";
      if (configured == "gauss_markov") {
        return text + "because the configuration asks for that model (smoother.gnss_error_model = gauss_markov) "
                      "and dataset.yaml does not declare the correlated part.";
      }
      return text + "because dataset.yaml does not declare the correlated part and the white model's DGPS "
                    "residuals failed the whiteness test (smoother.gnss_error_model = auto).";
    }
    return text + "(values from: " + source + ").";
  }
  std::string text = "The DGPS error was modelled as **white**, independent from fix to fix with the σ of gnss.csv, ";
  if (source == "dataset.yaml") {
    return text + "because dataset.yaml declares no correlated part (gnss.markov_sigma_enu_m = 0).";
  }
  if (source.rfind("options", 0) == 0 || configured == "white") {
    return text + "because the configuration asks for it (smoother.gnss_error_model = white); the residuals were "
                  "not used to choose the model.";
  }
  if (source.find("pass the whiteness test") != std::string::npos) {
    return text + "because dataset.yaml does not declare a correlated part and the white model's DGPS residuals "
                  "passed the whiteness test (smoother.gnss_error_model = auto).";
  }
  return text + "(" + source + ").";
}

// What the smoother assumed of the IMU biases, from the configuration echo's smoother.bias_model
// (SmootherBiasModel) and, for "auto", what dataset.yaml (or calibrate --config) declares.
std::string BiasModelAssumption(const std::string& configuration_text, const ImuConfig& imu,
                                const CalibrationResult& r) {
  const std::string bias_model = ConfigValue(configuration_text, "smoother.bias_model");
  // A wander the smoother estimated where dataset.yaml leaves the instability unknown
  // (docs/smoother.md §3.3): its noise_model source says so.
  const auto estimated = [&r](const char* name) {
    const NoiseModelValue* v = FindNoise(r, name);
    return v != nullptr && v->source.rfind("estimated", 0) == 0;
  };
  const bool gyro_estimated = estimated("gyro_bias_instability_dph");
  const bool accel_estimated = estimated("accel_bias_instability_ug");
  const bool gyro =
      gyro_estimated || (imu.gyro_bias_instability_radps.has_value() && *imu.gyro_bias_instability_radps > 0.0);
  const bool accel =
      accel_estimated || (imu.accel_bias_instability_mps2.has_value() && *imu.accel_bias_instability_mps2 > 0.0);
  const std::string constant = "constant over the drive";
  const std::string markov =
      gyro_estimated || accel_estimated
          ? "the turn-on bias plus a first-order Gauss–Markov wander, its σ estimated from this drive where dataset.yaml "
            "does not declare the bias instability (noise_model; docs/smoother.md §3.3)"
          : "the turn-on bias plus a first-order Gauss–Markov wander with the bias instability and correlation time "
            "declared in " +
                DeclaredBy(configuration_text, gyro ? "noise.gyro_bias_instability_dph"
                                                    : "noise.accel_bias_instability_ug");
  if (bias_model == "constant") return constant + " (turn-on biases; smoother.bias_model = constant)";
  if (bias_model == "random_walk") {
    return "a random walk between the nodes with the configuration's densities (smoother.bias_model = random_walk)";
  }
  if (bias_model == "gauss_markov" || bias_model == "auto") {
    if (!gyro && !accel) {
      return constant + " (turn-on biases; smoother.bias_model = " + bias_model +
             ", dataset.yaml declares no bias instability and the drive showed none)";
    }
    const std::string which = gyro && accel ? "gyros and accelerometers" : gyro ? "gyros" : "accelerometers";
    return "for the " + which + ", " + markov + (gyro && accel ? "" : "; the others " + constant) +
           " (smoother.bias_model = " + bias_model + ")";
  }
  if (bias_model.empty()) return "as smoother.bias_model set them (not in the configuration echo of §2)";
  return "smoother.bias_model = " + bias_model;
}

// The series' lags, if every series has the same ones (to 1 %); else empty.
std::vector<double> CommonLags(const std::vector<ResidualWhiteness>& whiteness) {
  if (whiteness.empty()) return {};
  const std::vector<double>& lags = whiteness.front().lags_s;
  for (const ResidualWhiteness& w : whiteness) {
    if (w.lags_s.size() != lags.size()) return {};
    for (size_t k = 0; k < lags.size(); ++k) {
      if (!(std::abs(w.lags_s[k] - lags[k]) <= 0.01 * std::abs(lags[k]))) return {};
    }
  }
  return lags;
}

// ±2/sqrt(n): where the autocorrelation of n white samples lies about 95 % of the time.
double WhiteBand(const ResidualWhiteness& w) { return w.count > 0 ? 2.0 / std::sqrt(double(w.count)) : kNaN; }

bool IsGnssSeries(const std::string& series) { return series.rfind("gnss", 0) == 0; }

/// The assumptions every sigma and verdict of §4 rests on (the DGPS error model, the IMU bias
/// model, the scale factors, whiteness), as report.md's list under "Assumptions".
std::string AssumptionsOfTheSigmas(const CalibrationResult& r, const Dataset& d, const std::string& configuration_text,
                                   const std::string& qualification) {
  std::string md;
  const bool smoother_run = r.method == "smoother";
  md += "Assumptions of these σ and verdicts:\n\n";
  if (GnssMarkov(r)) {
    auto value = [&](const std::string& name) {
      const NoiseModelValue* v = FindNoise(r, name);
      return v != nullptr ? v->value : kNaN;
    };
    const NoiseModelValue* tau = FindNoise(r, "gnss_markov_tau_s");
    md += "- DGPS error: white + first-order Gauss–Markov per ENU axis, σ E / N / U = " +
          EnuTriple({value("gnss_markov_sigma_e_m"), value("gnss_markov_sigma_n_m"), value("gnss_markov_sigma_u_m")},
                    "%.3g") +
          " m, τ = " + Num(value("gnss_markov_tau_s"), "%.3g") + " s (" + (tau ? tau->source : std::string("?")) +
          "; §8).\n";
  } else {
    md += "- DGPS error: white, independent from fix to fix, with the σ of gnss.csv (median E / N / U " +
          EnuTriple(MedianGnssSigma(d), "%.3g") + " m)" +
          (smoother_run ? "; no correlated part (§8)" : "; the " + r.method + " method models no correlated part") +
          ".\n";
  }
  if (smoother_run) {
    md += "- IMU biases: " + BiasModelAssumption(configuration_text, d.config.imu, r) + ".\n";
  } else {
    md += "- IMU biases: constant over the drive (random constants of the " + r.method + " method).\n";
  }
  const ImuConfig& imu = d.config.imu;
  std::string given;
  if (imu.gyro_scale_factor) given += ", gyro " + Num(*imu.gyro_scale_factor * 1e6, "%.3g") + " ppm";
  if (imu.accel_scale_factor) given += ", accelerometer " + Num(*imu.accel_scale_factor * 1e6, "%.3g") + " ppm";
  // The smoother estimates the IMU scale factors dataset.yaml declares with their prior, and
  // those it leaves unknown with the loose one (its noise_model says which, per sensor).
  std::string priors;
  const auto add_prior = [&r, &priors, &configuration_text](const char* name, const char* sensor) {
    const NoiseModelValue* v = FindNoise(r, name);
    if (v == nullptr || v->source.find("estimated") == std::string::npos) return;
    const bool loose = v->source.rfind("unknown", 0) == 0;
    priors += std::string(priors.empty() ? "" : ", ") + sensor + " " + Num(v->value, "%.4g") + " ppm" +
              (loose ? " (not declared: smoother.unknown_scale_factor_prior_ppm)"
                     : " (declared in " + DeclaredBy(configuration_text, std::string("noise.") + name) + ")");
  };
  add_prior("gyro_scale_factor_ppm", "gyro");
  add_prior("accel_scale_factor_ppm", "accelerometer");
  if (smoother_run && !priors.empty()) {
    md += "- IMU scale factors: estimated as static parameters with zero-mean priors of 1σ " + priors +
          " (their σ are in the σ above); the LDV's scale beyond the tilt error: not modelled (taken as exact).\n";
  } else {
    md += "- Scale factors of the gyros, accelerometers and LDV: not modelled (taken as exact)" +
          (given.empty() ? std::string("") : "; dataset.yaml gives 1σ" + given + ", which the σ above do not include") +
          ".\n";
  }
  md += "- Every other sensor error white (IMU, LDV, and DGPS beyond the process above): " +
        std::string(r.whiteness.empty() ? "this method does not test its residuals (§9)."
                    : qualification.empty()
                        ? "every tested residual series passes (§9)."
                        : "the residual series of §9 that fail the whiteness test say it is not so for them.") +
        "\n\n";
  return md;
}

/// The dead reckonings of §7 and Figs. 1 and 4: before calibration (Janus, design tilt), after
/// it, and with the fore beam alone after it.
struct DeadReckonings {
  DeadReckoningOptions janus;  ///< the "before" run's options (its velocity model is §7's)
  DeadReckoningResult before, after, single;
};

/// What the report's figures and sections read, computed once.
struct ReportContext {
  const CalibrationReportInputs& in;
  const ReportOptions& options;
  const Dataset& d;
  DeadReckonings dr;
  std::vector<KalmanHistoryRow> history;  ///< the filter's, for Figs. 4/9
  std::string filter_method;
  DriveFacts facts;
  geodesy::LocalEnu enu;  ///< ENU frame of the first DGPS fix
};

/// The verdict's two parts, shared by §1, §4 and §9: the poorly observable parameters, and the
/// qualification when a residual series is correlated (a verdict holds under the noise model
/// stated in §8; docs/report.md "The verdict's qualification").
struct Verdict {
  std::vector<std::string> poorly;
  std::string qualification;
};

/// The figures in report order (1 track, 2 convergence, 3 LDV speed, 4 dead reckoning, 5 the
/// residuals' autocorrelation where the method tested them) and the first drawing error.
struct Figures {
  std::vector<ReportFigure> list;
  std::string error;
  std::string Block(int number) const { return FigureBlock(number, list[number - 1], error); }
};

/// Fig. 1 (the paper's Fig. 6): the track, DGPS against the dead reckonings before and after.
ReportFigure TrackFigure(const ReportContext& c, ReportWriter& out) {
  const CalibrationReportInputs& in = c.in;
  const ReportOptions& options = c.options;
  const Dataset& d = c.d;
  const DeadReckoningResult& dr_after = c.dr.after;
  const geodesy::LocalEnu& enu = c.enu;
  std::vector<std::pair<double, Eigen::Vector3d>> dgps, estimate;
  for (const GnssSample& g : d.gnss) dgps.emplace_back(g.time_s, enu.Forward({g.lat_rad, g.lon_rad, g.height_m}));
  for (const NavState& s : in.estimated_track) estimate.emplace_back(s.time_s, enu.Forward(s.position));
  out.Write("track_dgps.csv", EnCsv("DGPS antenna positions, ENU metres from the first fix", dgps,
                                    Stride(dgps.size(), options.max_plot_points)));
  ReportFigure f{"track.png", "track.gp", {"track_dgps.csv", "dr_before.csv", "dr_after.csv"}, "", false};
  std::string plot = "plot 'track_dgps.csv' every ::1 using ($2/1000):($3/1000) with lines lw 4 lc rgb '#1f77b4' "
                     "title 'DGPS (reference)'";
  if (!estimate.empty()) {
    out.Write("track_estimate.csv", EnCsv(in.result.method + ": estimated IMU positions at the nodes, ENU metres",
                                          estimate, Stride(estimate.size(), options.max_plot_points)));
    f.data_files.push_back("track_estimate.csv");
    plot += ", \\\n     'track_estimate.csv' every ::1 using ($2/1000):($3/1000) with lines lw 1.5 lc rgb "
            "'#ff7f0e' title '" + in.result.method + " estimate'";
  }
  plot += ", \\\n     'dr_before.csv' every ::1 using ($6/1000):($7/1000) with lines lw 2 dt 2 lc rgb '#d62728' "
          "title 'dead reckoning, before calibration'"
          ", \\\n     'dr_after.csv' every ::1 using ($6/1000):($7/1000) with lines lw 2 lc rgb '#2ca02c' "
          "title 'dead reckoning, after calibration'"
          ", \\\n     'track_dgps.csv' every ::1::1 using ($2/1000):($3/1000) with points pt 7 ps 2.5 lc rgb "
          "'black' title 'start'"
          ", \\\n     'dr_after.csv' every ::" + std::to_string(std::max<size_t>(dr_after.errors.size(), 1)) +
          "::" + std::to_string(std::max<size_t>(dr_after.errors.size(), 1)) +
          " using ($6/1000):($7/1000) with points pt 9 ps 2.5 lc rgb '#2ca02c' "
          "title 'end, after calibration'\n";
  // The right panel: a square about the DGPS end point, wide enough for the calibrated end.
  const Eigen::Vector3d end = dgps.back().second;
  const double half_km = std::max(3.0 * dr_after.summary.final_horizontal_error_m, 50.0) / 1000.0;
  auto range = [](double centre, double half) { return "[" + Num(centre - half) + ":" + Num(centre + half) + "]"; };
  std::string script = ScriptHeader("track.png", "") +
                       "unset title\nset multiplot layout 1,2 title \"Track: DGPS, and LDV + gyro dead reckoning "
                       "before and after calibration (" + in.result.method + ")\"\n"
                       "set xlabel 'East (km)'\nset ylabel 'North (km)'\nset size ratio -1\n"
                       "set key outside bottom center vertical maxrows 3\n"
                       "set title 'the whole drive'\n" + plot +
                       "set title sprintf('close-up of the end, %.0f m across', " + Num(2000.0 * half_km) + ")\n"
                       "unset key\n"
                       "set xrange " + range(end.x() / 1000.0, half_km) + "\nset yrange " +
                       range(end.y() / 1000.0, half_km) + "\n" + plot + "unset multiplot\n";
  out.Write("track.gp", script);
  f.caption = "Track of the drive in the East-North frame of the first DGPS fix: DGPS (the reference), "
              "the LDV + gyro dead reckoning from the end of the static alignment without calibration "
              "(red, dashed) and with the calibration (green)" +
              std::string(estimate.empty() ? "" : ", and the " + in.result.method + "'s estimated track") +
              "; on the right a close-up about the DGPS end point (the calibrated dead reckoning's end "
              "marked), as wide as three times its final error. The analogue of the paper's Fig. 6.";
  return f;
}

/// Fig. 2 (paper Figs. 4, 9): the filter's convergence of the heading misalignment and tilt error,
/// beside the smoother's estimate.
ReportFigure ConvergenceFigure(const ReportContext& c, ReportWriter& out) {
  const CalibrationReportInputs& in = c.in;
  const Dataset& d = c.d;
  const std::vector<KalmanHistoryRow>& history = c.history;
  const std::string& filter_method = c.filter_method;
  const DriveFacts& facts = c.facts;
  const CalibrationResult* smoother = SmootherResult(in);
  auto smoother_value = [&](const std::string& name, bool sigma) {
    const CalibrationParameter* p = smoother ? smoother->Find(name) : nullptr;
    return p ? (sigma ? p->sigma : p->value) : kNaN;
  };
  std::string csv = "# " + filter_method +
                    " filter history: LDV heading misalignment and mean tilt error with 1-sigma from P, "
                    "degrees (SPEC signs: heading > 0 = LDV forward axis counter-clockwise of the IMU's; "
                    "tilt error = true - design)\n"
                    "time_s,heading_misalignment_deg,heading_sigma_deg,tilt_error_deg,tilt_sigma_deg\n";
  std::vector<double> headings, tilts;
  for (size_t i = 0; i < history.size(); ++i) {
    const KalmanHistoryRow& h = history[i];
    csv += Num(h.time_s) + "," + Num(h.heading_misalignment_rad * kRadToDeg) + "," + Num(h.heading_sigma_rad * kRadToDeg) +
           "," + Num(h.tilt_error_rad * kRadToDeg) + "," + Num(h.tilt_sigma_rad * kRadToDeg) + "\n";
    if (i > 0) headings.push_back(h.heading_misalignment_rad * kRadToDeg), tilts.push_back(h.tilt_error_rad * kRadToDeg);
  }
  out.Write("convergence.csv", csv);
  const double sh = smoother_value("heading_misalignment_deg", false), ssh = smoother_value("heading_misalignment_deg", true);
  const double st = smoother_value("tilt_error_deg", false), sst = smoother_value("tilt_error_deg", true);
  const double th = Truth(d, "heading_misalignment_deg").value_or(kNaN), tt = Truth(d, "tilt_error_deg").value_or(kNaN);
  const KalmanHistoryRow last = history.empty() ? KalmanHistoryRow{} : history.back();
  const Range full_h = FullRange(headings, {sh, th}), full_t = FullRange(tilts, {st, tt});
  const Range zoom_h = ZoomRange(last.heading_misalignment_rad * kRadToDeg, last.heading_sigma_rad * kRadToDeg, {sh, th}, {ssh});
  const Range zoom_t = ZoomRange(last.tilt_error_rad * kRadToDeg, last.tilt_sigma_rad * kRadToDeg, {st, tt}, {sst});
  const double t0 = history.empty() ? facts.start_s : history.front().time_s;
  const double t1 = history.empty() ? facts.end_s : history.back().time_s;
  const bool have_smoother = std::isfinite(sh) && std::isfinite(st);
  auto window_end = [&](bool heading) {
    const double converged = ConvergedTime(history, heading);
    return std::min(t1, t0 + std::max(kConvergenceWindows * (converged - t0), kMinConvergenceWindowS));
  };
  const double start_end_h = window_end(true), start_end_t = window_end(false);
  const bool have_truth = std::isfinite(th) && std::isfinite(tt);

  std::string gp = ScriptHeader("convergence.png", "") +
                   "unset title\n"
                   "# the smoother's estimate and 1-sigma (NaN: no smoother result), the truth (NaN: unknown)\n"
                   "smoother_heading = " + GpNum(sh) + "\nsmoother_heading_sigma = " + GpNum(ssh) +
                   "\nsmoother_tilt = " + GpNum(st) + "\nsmoother_tilt_sigma = " + GpNum(sst) +
                   "\ntruth_heading = " + GpNum(th) + "\ntruth_tilt = " + GpNum(tt) + "\n" +
                   "set multiplot layout 3,2 title \"" + filter_method +
                   " filter convergence of (a) the heading misalignment and (b) the tilt error, ±1σ (paper Figs. 4, 9)" +
                   (have_smoother ? ", beside the batch smoother's estimate ±1σ" : "") + "\"\n" +
                   "set samples 2\nset format y '%g'\n"
                   "set style fill transparent solid 0.25 noborder\n"
                   "set xlabel 'time (s)'\n";
  auto panel = [&](const std::string& title, const std::string& ylabel, int value_col, int sigma_col,
                   const Range& range, double x_end, const std::string& sv, const std::string& ss,
                   const std::string& tv) {
    // The legend only where the curves leave room: bottom right of the start-of-drive panels.
    std::string p = "set title '" + title + "'\nset ylabel '" + ylabel + "'\nset yrange [" + Num(range.low) + ":" +
                    Num(range.high) + "]\nset xrange [" + Num(t0) + ":" + Num(x_end) + "]\n" +
                    (x_end < t1 ? "set key bottom right opaque box\n" : "unset key\n");
    const std::string v = "$" + std::to_string(value_col), s = "$" + std::to_string(sigma_col);
    p += "plot 'convergence.csv' every ::1 using 1:(" + v + "-" + s + "):(" + v + "+" + s +
         ") with filledcurves lc rgb '#1f77b4' title 'filter ±1σ', \\\n"
         "     '' every ::1 using 1:" + std::to_string(value_col) + " with lines lw 2 lc rgb '#1f77b4' title 'filter estimate'";
    if (have_smoother) {
      p += ", \\\n     '+' using 1:(" + sv + "-" + ss + "):(" + sv + "+" + ss +
           ") with filledcurves lc rgb '#ff7f0e' title 'smoother ±1σ', \\\n"
           "     " + sv + " with lines lw 2 lc rgb '#ff7f0e' title 'smoother estimate'";
    }
    if (have_truth) p += ", \\\n     " + tv + " with lines lw 1.5 dt 2 lc rgb 'black' title 'truth'";
    return p + "\n";
  };
  gp += panel("(a) heading misalignment φmψ, the first " + Num(start_end_h - t0, "%.0f") + " s", "φmψ (deg)", 2, 3,
              full_h, start_end_h, "smoother_heading", "smoother_heading_sigma", "truth_heading");
  gp += panel("(b) tilt error δθ, the first " + Num(start_end_t - t0, "%.0f") + " s", "δθ (deg)", 4, 5, full_t,
              start_end_t, "smoother_tilt", "smoother_tilt_sigma", "truth_tilt");
  gp += panel("(a) φmψ, whole drive, zoom on the final value", "φmψ (deg)", 2, 3, zoom_h, t1, "smoother_heading",
              "smoother_heading_sigma", "truth_heading");
  gp += panel("(b) δθ, whole drive, zoom on the final value", "δθ (deg)", 4, 5, zoom_t, t1, "smoother_tilt",
              "smoother_tilt_sigma", "truth_tilt");
  auto sigma_panel = [&](const std::string& title, int sigma_col, const std::string& ss) {
    std::string p = "set title '" + title + "'\nset ylabel '1σ (deg)'\nset logscale y\nset yrange [*:*]\n"
                    "set xrange [" + Num(t0) + ":" + Num(t1) + "]\nset key top right\n"
                    "plot 'convergence.csv' every ::1 using 1:" + std::to_string(sigma_col) +
                    " with lines lw 2 lc rgb '#1f77b4' title 'filter 1σ'";
    if (have_smoother) p += ", \\\n     " + ss + " with lines lw 2 lc rgb '#ff7f0e' title 'smoother 1σ'";
    return p + "\nunset logscale y\n";
  };
  gp += sigma_panel("(a) 1σ of φmψ", 3, "smoother_heading_sigma");
  gp += sigma_panel("(b) 1σ of δθ", 5, "smoother_tilt_sigma");
  gp += "unset multiplot\n";
  out.Write("convergence.gp", gp);
  return {"convergence.png", "convergence.gp", {"convergence.csv"},
          "The paper's filter (" + filter_method +
              ") estimating the LDV heading misalignment φmψ (left) and the mean beam tilt error δθ "
              "(right) over the drive, with its ±1σ band from the covariance P: the start of the drive "
              "where it converges (top), the whole drive zoomed on the final value (middle) and the "
              "1σ on a log scale (bottom)" +
              (have_smoother ? "; the batch smoother's estimate and ±1σ in orange" : "") +
              (have_truth ? "; the simulation's truth dashed" : "") +
              ". The paper's Figs. 4 (simulation) and 9 (experiment). Turns are where the heading "
              "misalignment's σ drops.",
          false};
}

/// Fig. 3 (paper Fig. 7): the LDV speed, the Janus pair against the fore beam alone.
ReportFigure LdvSpeedFigure(const ReportContext& c, ReportWriter& out) {
  const CalibrationReportInputs& in = c.in;
  const ReportOptions& options = c.options;
  const Dataset& d = c.d;
  const DriveFacts& facts = c.facts;
  const std::vector<LdvSpeeds> speeds = LdvSpeedSeries(d, in.result.calibration);
  const size_t stride = Stride(speeds.size(), options.max_plot_points);
  const std::string header =
      "time_s,janus_mps,single_beam_mps,janus_calibrated_mps,truth_speed_mps\n";
  std::string whole = "# LDV speed along Y_m: Janus pair (eq. 11) and fore beam alone (eq. 3) at the design tilt "
                      "(the raw output), and the Janus speed with the calibrated tilt; truth: |v| of the IMU "
                      "(simulation only, else nan)\n" + header;
  for (size_t i = 0; i < speeds.size(); i += stride) {
    const LdvSpeeds& s = speeds[i];
    whole += Num(s.time_s) + "," + Num(s.janus_mps, "%.5f") + "," + Num(s.single_mps, "%.5f") + "," +
             Num(s.calibrated_mps, "%.5f") + "," + Num(TruthSpeedAt(d, s.time_s), "%.5f") + "\n";
  }
  out.Write("ldv_speed.csv", whole);
  const double moving_end = speeds.empty() ? facts.end_s : speeds.back().time_s;
  const double c0 = std::max(facts.static_end_s, 0.5 * (facts.static_end_s + moving_end));
  const double c1 = std::min(moving_end, c0 + options.ldv_closeup_s);
  std::string closeup = "# the same at every sample, " + Num(c0, "%.1f") + "-" + Num(c1, "%.1f") + " s\n" + header;
  for (const LdvSpeeds& s : speeds) {
    if (s.time_s < c0 || s.time_s > c1) continue;
    closeup += Num(s.time_s) + "," + Num(s.janus_mps, "%.5f") + "," + Num(s.single_mps, "%.5f") + "," +
               Num(s.calibrated_mps, "%.5f") + "," + Num(TruthSpeedAt(d, s.time_s), "%.5f") + "\n";
  }
  out.Write("ldv_speed_closeup.csv", closeup);
  const bool frequencies = d.ldv.mode == LdvMode::kFrequencies;
  const std::string curves =
      " every ::1 using 1:3 with lines lw 1 lc rgb '#d62728' title 'single beam (fore, eq. 3), design tilt', \\\n"
      "     '' every ::1 using 1:2 with lines lw 2 lc rgb '#1f77b4' title 'Janus (eq. 11), design tilt', \\\n"
      "     '' every ::1 using 1:4 with lines lw 1.5 lc rgb '#2ca02c' title 'Janus, calibrated tilt'" +
      std::string(d.truth.empty() ? "" : ", \\\n     '' every ::1 using 1:5 with lines lw 1 dt 2 lc rgb 'black' "
                                         "title 'true speed (truth.csv)'") + "\n";
  out.Write("ldv_speed.gp", ScriptHeader("ldv_speed.png", "") +
                                "set multiplot layout 2,1 title \"LDV speed: Janus pair against the fore beam "
                                "alone (paper Fig. 7)\"\n"
                                "set xlabel 'time (s)'\nset ylabel 'speed (m/s)'\nset key bottom right opaque box\n"
                                "set autoscale xfix\n"
                                "set title 'the whole drive'\n"
                                "plot 'ldv_speed.csv'" + curves +
                                "set title sprintf('close-up, %g-%g s, every sample', " + Num(c0, "%.1f") + ", " +
                                Num(c1, "%.1f") + ")\n"
                                "plot 'ldv_speed_closeup.csv'" + curves + "unset multiplot\n");
  return {"ldv_speed.png", "ldv_speed.gp", {"ldv_speed.csv", "ldv_speed_closeup.csv"},
          std::string("LDV speed over the whole drive (top) and a close-up at every sample (bottom): the "
                      "fore beam alone at the design tilt (eq. 3, red), the Janus pair at the design "
                      "tilt (eq. 11, blue), which jolts move far less, and the Janus speed with the "
                      "calibrated tilt error (green)") +
              (d.truth.empty() ? "" : ", beside the true speed (dashed)") +
              (frequencies ? "" : ". This dataset gives a combined speed (v_mps), so the single-beam "
                                  "curve equals the Janus one") +
              ". The paper's Fig. 7.",
          false};
}

/// Fig. 4 (paper Figs. 8, 10, 11): the dead-reckoning errors against DGPS.
ReportFigure DeadReckoningFigure(const ReportContext& c, ReportWriter& out) {
  const CalibrationReportInputs& in = c.in;
  const DeadReckoningResult& dr_before = c.dr.before;
  const DeadReckoningResult& dr_after = c.dr.after;
  const DeadReckoningResult& dr_single = c.dr.single;
  const geodesy::LocalEnu& enu = c.enu;
  out.Write("dr_before.csv", DrCsv("before calibration (Janus, design tilt, no misalignment)", dr_before, enu));
  out.Write("dr_after.csv", DrCsv("after calibration (Janus, " + in.result.method + ")", dr_after, enu));
  out.Write("dr_single_beam.csv", DrCsv("single (fore) beam with the calibration (" + in.result.method + ")",
                                        dr_single, enu));
  auto panel = [](const std::string& title, const std::string& file, double max_m) {
    return "set title '" + title + " (max " + Num(max_m, "%.2f") + " m)'\n"
           "plot '" + file + "' every ::1 using 1:5 with lines lw 2 lc rgb 'black' title 'horizontal', \\\n"
           "     '' every ::1 using 1:3 with lines lw 1 lc rgb '#1f77b4' title 'East', \\\n"
           "     '' every ::1 using 1:4 with lines lw 1 lc rgb '#d62728' title 'North'\n";
  };
  out.Write("dead_reckoning_error.gp",
            ScriptHeader("dead_reckoning_error.png", "") +
                "set multiplot layout 2,2 title \"LDV + gyro dead reckoning minus DGPS (paper Figs. 8, 10, 11)\"\n"
                "set xlabel 'time (s)'\nset ylabel 'position error (m)'\nset key top left opaque box\n"
                "set autoscale xfix\n" +
                panel("before calibration (Fig. 8)", "dr_before.csv", dr_before.summary.max_horizontal_error_m) +
                panel("after calibration, Janus (Fig. 10)", "dr_after.csv", dr_after.summary.max_horizontal_error_m) +
                panel("after calibration, fore beam alone (Fig. 11)", "dr_single_beam.csv",
                      dr_single.summary.max_horizontal_error_m) +
                "set title 'horizontal error of all three, log scale'\nset logscale y\nset ylabel 'horizontal error (m)'\n"
                "plot 'dr_before.csv' every ::1 using 1:($5 > 0 ? $5 : NaN) with lines lw 2 dt 2 lc rgb '#d62728' "
                "title 'before', \\\n"
                "     'dr_after.csv' every ::1 using 1:($5 > 0 ? $5 : NaN) with lines lw 2 lc rgb '#2ca02c' "
                "title 'after (Janus)', \\\n"
                "     'dr_single_beam.csv' every ::1 using 1:($5 > 0 ? $5 : NaN) with lines lw 2 lc rgb "
                "'#9467bd' title 'after (single beam)'\n"
                "unset multiplot\n");
  return {"dead_reckoning_error.png", "dead_reckoning_error.gp",
          {"dr_before.csv", "dr_after.csv", "dr_single_beam.csv"},
          "Dead-reckoned position (LDV speed and gyros from the end of the static alignment) minus "
          "DGPS, East, North and horizontal, over time: before calibration (the paper's Fig. 8), "
          "after calibration with the Janus pair (Fig. 10), after calibration with the fore beam "
          "alone (Fig. 11), and the three horizontal errors on a log scale.",
          false};
}

/// Fig. 5: the autocorrelation of the normalised residuals at the lags of the whiteness test
/// (for a method that tested them).
ReportFigure WhitenessFigure(const ReportContext& c, ReportWriter& out) {
  const CalibrationReportInputs& in = c.in;
  const std::vector<ResidualWhiteness>& whiteness = in.result.whiteness;
  std::string csv = "# " + in.result.method +
                    ": autocorrelation of each normalised residual series at the solution, at the lags of the "
                    "whiteness test (ldvcal/estimation/residual_whiteness.h); band_2_over_sqrt_n = 2/sqrt(count), "
                    "the 95 % band of a white series\n"
                    "series,lag_s,autocorrelation,band_2_over_sqrt_n,count\n";
  double min_lag = HUGE_VAL, max_lag = 0.0;
  for (const ResidualWhiteness& w : whiteness) {
    for (size_t k = 0; k < w.lags_s.size(); ++k) {
      const double rho = k < w.autocorrelation.size() ? w.autocorrelation[k] : kNaN;
      csv += w.series + "," + Num(w.lags_s[k], "%.6g") + "," + Num(rho, "%.6f") + "," + Num(WhiteBand(w), "%.6f") +
             "," + std::to_string(w.count) + "\n";
      if (w.lags_s[k] > 0.0) min_lag = std::min(min_lag, w.lags_s[k]), max_lag = std::max(max_lag, w.lags_s[k]);
    }
  }
  out.Write("residual-autocorrelation.csv", csv);
  if (!(max_lag > 0.0)) min_lag = 1.0, max_lag = 100.0;
  const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2"};
  auto panel = [&](bool gnss, const std::string& title) {
    std::string p = "set title '" + title + "'\nplot ";
    bool first = true;
    int colour = 0;
    for (const ResidualWhiteness& w : whiteness) {
      if (IsGnssSeries(w.series) != gnss) continue;
      const std::string c = colours[colour++ % 7];
      const std::string pick = "(strcol(1) eq '" + w.series + "' ? ";
      p += std::string(first ? "" : ", \\\n     ") + "'residual-autocorrelation.csv' every ::1 using 2:" + pick +
           "$3 : NaN) with linespoints lw 2 pt 7 ps 1.2 lc rgb '" + c + "' title '" + w.series + ": ×" +
           Num(w.sigma_optimism_factor, "%.2f") + (w.white ? ", white" : ", NOT white") + "' noenhanced";
      p += ", \\\n     '' every ::1 using 2:" + pick + "$4 : NaN) with lines lw 1 dt 2 lc rgb '" + c + "' notitle";
      p += ", \\\n     '' every ::1 using 2:" + pick + "-$4 : NaN) with lines lw 1 dt 2 lc rgb '" + c + "' notitle";
      first = false;
    }
    return p + ", \\\n     NaN with lines lw 1 dt 2 lc rgb 'gray40' title '±2/√n (dashed)', \\\n     0 with lines lw 1 lc rgb 'black' notitle\n";
  };
  const bool have_gnss = std::any_of(whiteness.begin(), whiteness.end(),
                                     [](const ResidualWhiteness& w) { return IsGnssSeries(w.series); });
  const bool have_other = std::any_of(whiteness.begin(), whiteness.end(),
                                      [](const ResidualWhiteness& w) { return !IsGnssSeries(w.series); });
  std::string gp = ScriptHeader("residual-autocorrelation.png", "") + "unset title\n" +
                   "set multiplot layout " + std::to_string(int(have_gnss) + int(have_other)) +
                   ",1 title \"Autocorrelation of the normalised residuals at the solution (" + in.result.method +
                   "), with the ±2/√n band of a white series\"\n"
                   "set xlabel 'lag (s)'\nset ylabel 'autocorrelation'\nset logscale x\n"
                   "set xrange [" + Num(min_lag / 1.5) + ":" + Num(max_lag * 1.5) + "]\n"
                   "set yrange [*<-0.1:0.1<*]\nset key outside right top vertical Left reverse\n";
  if (have_gnss) gp += panel(true, "DGPS residuals per ENU axis");
  if (have_other) gp += panel(false, "LDV residuals");
  gp += "unset multiplot\n";
  out.Write("residual-autocorrelation.gp", gp);
  return {"residual-autocorrelation.png", "residual-autocorrelation.gp", {"residual-autocorrelation.csv"},
          "Autocorrelation of each normalised residual series of the " + in.result.method +
              " at the solution, at the lags its whiteness test reports (" +
              std::string(have_gnss ? "DGPS East, North and Up" : "") +
              (have_gnss && have_other ? " on top, " : "") + (have_other ? "the LDV below" : "") +
              "), with the ±2/√n band (dashed, n the series' count) inside which the autocorrelation "
              "of white noise lies 95 % of the time. A series well outside its band at the short lags "
              "is correlated: the σ it feeds are optimistic by about its σ optimism factor (legend; "
              "§9).",
          false};
}

/// §1. Summary: the verdict, the two main estimates, the dead reckonings and the drive.
std::string SummarySection(const ReportContext& c, const Verdict& v, const Figures& figures) {
  const CalibrationResult& r = c.in.result;
  const Dataset& d = c.d;
  const DeadReckoningResult& dr_before = c.dr.before;
  const DeadReckoningResult& dr_after = c.dr.after;
  const DeadReckoningResult& dr_single = c.dr.single;
  const DriveFacts& facts = c.facts;
  const std::vector<std::string>& poorly = v.poorly;
  const std::string& qualification = v.qualification;
  std::string md = "## 1. Summary\n\n";
  if (poorly.empty() && qualification.empty()) {
    md += "**Verdict: every estimated LDV parameter is observable on this drive.**\n\n";
  } else if (poorly.empty()) {
    md += "**Verdict: every estimated LDV parameter is observable on this drive under the stated noise model "
          "(§8); " + qualification + " (§9).**\n\n";
  } else {
    md += "**Verdict: POORLY OBSERVABLE parameters — do not use them:**\n\n";
    for (const std::string& w : poorly) md += "- " + w + "\n";
    md += "\n";
    if (!qualification.empty()) {
      md += "The other parameters are observable under the stated noise model (§8) only; " + qualification +
            " (§9).\n\n";
    }
  }
  for (const char* name : {"heading_misalignment_deg", "tilt_error_deg"}) {
    if (const CalibrationParameter* p = r.Find(name)) {
      md += "- " + std::string(name) + " = **" + ValueAtSigma(p->value, p->sigma) + " ± " + Num(p->sigma, "%.3g") +
            " " + ParameterUnit(name) + "** (1σ)\n";
    }
  }
  md += "- dead reckoning, max horizontal error: " + Num(dr_before.summary.max_horizontal_error_m, "%.2f") +
        " m before calibration, " + Num(dr_after.summary.max_horizontal_error_m, "%.2f") + " m after, " +
        Num(dr_single.summary.max_horizontal_error_m, "%.2f") + " m with the fore beam alone (paper §3.2: 253 m, "
        "5.2 m, 22 m)\n";
  md += "- drive: " + Num(facts.end_s - facts.start_s, "%.0f") + " s of IMU data, static alignment to " +
        Num(facts.static_end_s, "%.0f") + " s, " + Num(dr_after.summary.distance_m / 1000.0, "%.2f") +
        " km dead-reckoned, total turning " + Num(facts.turning_deg, "%.0f") +
        " deg (gyros after the alignment, rest rate removed), " +
        std::to_string(d.imu.size()) + " IMU / " + std::to_string(d.ldv.samples.size()) + " LDV (" +
        (d.ldv.mode == LdvMode::kFrequencies ? "f1, f2" : "v_mps") + ") / " + std::to_string(d.gnss.size()) +
        " DGPS samples\n\n";
  md += figures.Block(1);
  return md;
}

/// §2. Configuration: the echo of calibrate's settings, as given.
std::string ConfigurationSection(const ReportContext& c) {
  const CalibrationReportInputs& in = c.in;
  std::string md = "## 2. Configuration\n\n";
  if (in.configuration_text.empty()) {
    md += "Defaults (docs/configuration.md).\n\n";
  } else {
    md += "```\n" + in.configuration_text + (in.configuration_text.back() == '\n' ? "" : "\n") + "```\n\n";
  }
  return md;
}

/// §3. Calibration estimates with their σ, the truth where simulated, and the frames.
std::string EstimatesSection(const ReportContext& c, const Figures& figures) {
  const CalibrationResult& r = c.in.result;
  const Dataset& d = c.d;
  std::string md = "## 3. Calibration estimates\n\n";
  md += "Every estimate with its 1σ from the method's own covariance, in the unit of its name (SPEC §5).";
  const bool have_truth = !d.truth_values.empty();
  if (have_truth) md += " The truth is the simulation's (truth.yaml); error = estimate − truth.";
  md += "\n\n";
  std::vector<std::string> head = {"parameter", "estimate", "± 1σ", "unit", "observable"};
  if (have_truth) head.insert(head.end(), {"truth", "error", "error / σ"});
  head.push_back("sign convention");
  md += Row(head);
  md += Row(std::vector<std::string>(head.size(), "---"));
  for (const CalibrationParameter& p : r.parameters) {
    std::vector<std::string> row = {"`" + p.name + "`", ValueAtSigma(p.value, p.sigma), Num(p.sigma, "%.3g"),
                                    ParameterUnit(p.name), p.observable ? "yes" : "**no**"};
    if (have_truth) {
      const std::optional<double> t = Truth(d, p.name);
      row.push_back(t ? Num(*t, "%.6g") : "");
      row.push_back(t ? Num(p.value - *t, "%+.3g") : "");
      row.push_back(t && std::isfinite(p.sigma) && p.sigma > 0 ? Num((p.value - *t) / p.sigma, "%+.2f") : "");
    }
    row.push_back(SignConvention(p.name));
    md += Row(row);
  }
  if (!r.identified_as.empty() || !r.assumptions.empty()) md += "\n";
  for (const auto& [name, combination] : r.identified_as) {
    md += "- `" + name + "` is identified as " + combination + ".\n";
  }
  if (!r.assumptions.empty()) {
    // calibration.json "assumptions": what each parameter's name means rests on these.
    md += (r.identified_as.empty() ? "" : "\n") + std::string("Assumptions of the ") + r.method +
          " (calibration.json `assumptions`); each parameter is what its name says under them:\n\n";
    for (const std::string& a : r.assumptions) md += "- " + a + "\n";
  }
  if (r.joint) md += JointSection(*r.joint);
  md += "\nFrames (SPEC §2): n = East-North-Up; b = IMU body, X right, Y forward, Z up; m = LDV frame, Y_m along "
        "the direction of travel, beams in its Y-Z plane at the design angle θd = " +
        Num(d.config.ldv.design_tilt_rad * kRadToDeg, "%.3g") + " deg from Y_m (fore beam forward-down, aft beam "
        "aft-down). C_a_b takes b-vectors to a.\n\n";
  md += figures.Block(2);
  return md;
}

/// §4. Observability: each LDV parameter's verdict and the assumptions it rests on.
std::string ObservabilitySection(const ReportContext& c, const Verdict& v) {
  const CalibrationReportInputs& in = c.in;
  const CalibrationResult& r = c.in.result;
  const Dataset& d = c.d;
  const DriveFacts& facts = c.facts;
  const std::vector<std::string>& poorly = v.poorly;
  const std::string& qualification = v.qualification;
  std::string md = "## 4. Observability\n\n";
  md += "A parameter is reported observable when the method's covariance gives it a finite σ below the method's "
        "threshold and it is not correlated to ±1 with another LDV parameter (docs/report.md).\n\n";
  md += Row({"LDV parameter", "σ", "unit", "verdict"}) + Row({"---", "---", "---", "---"});
  for (const CalibrationParameter& p : r.parameters) {
    if (!IsLdvParameter(p.name)) continue;
    md += Row({"`" + p.name + "`", Num(p.sigma, "%.3g"), ParameterUnit(p.name),
               !p.observable           ? "**poorly observable**"
               : qualification.empty() ? "observable"
                                       : "observable under the stated noise model (σ likely optimistic, §9)"});
  }
  md += "\n";
  if (!qualification.empty()) {
    md += "**Qualified:** " + qualification + " (§9); the σ above, and the verdicts that rest on them, hold only "
          "if the noise model of §8 is right.\n\n";
  }
  if (!poorly.empty()) {
    for (const std::string& w : poorly) md += "- **warning:** " + w + "\n";
    md += "\n";
  }
  if (!r.warnings.empty()) {
    md += "Messages of the method:\n\n";
    for (const std::string& w : r.warnings) md += "- " + w + "\n";
    md += "\n";
  }
  md += "Excitation: " + Num(facts.turning_deg, "%.0f") +
        " deg of turning after the alignment (the heading misalignment is separated from the INS heading error "
        "by turns, the paper's §3.1).\n\n";
  md += AssumptionsOfTheSigmas(r, d, in.configuration_text, qualification);
  return md;
}

/// §5. Correlation matrix of the estimated parameters.
std::string CorrelationSection(const CalibrationResult& r) {
  std::string md = "## 5. Correlation matrix\n\n";
  const Eigen::MatrixXd rho = CorrelationMatrix(r);
  if (rho.rows() == 0 || rho.rows() != static_cast<Eigen::Index>(r.covariance_names.size())) {
    md += "The method reports no covariance.\n\n";
  } else {
    md += "ρ_ij = P_ij / (σ_i σ_j) of the estimated parameters (rows and columns in this order).\n\n";
    std::vector<std::string> h = {""};
    for (size_t j = 0; j < r.covariance_names.size(); ++j) h.push_back(std::to_string(j + 1));
    md += Row(h) + Row(std::vector<std::string>(h.size(), "---"));
    for (Eigen::Index i = 0; i < rho.rows(); ++i) {
      std::vector<std::string> row = {std::to_string(i + 1) + " `" + r.covariance_names[i] + "`"};
      for (Eigen::Index j = 0; j < rho.cols(); ++j) row.push_back(Num(rho(i, j), "%+.3f"));
      md += Row(row);
    }
    md += "\n";
  }
  return md;
}

/// §6. Residuals per sensor at the solution.
std::string ResidualsSection(const ReportContext& c, const Figures& figures) {
  const CalibrationReportInputs& in = c.in;
  const CalibrationResult& r = c.in.result;
  std::string md = "## 6. Residuals per sensor\n\n";
  if (in.residuals.empty()) {
    md += "The " + r.method + " method reports no residual statistics (the batch smoother does: run "
          "`--method smoother`). The dead-reckoning errors of §7 are an independent check of the LDV calibration "
          "against DGPS.\n\n";
  } else {
    md += "At the solution. Raw RMS in the sensor's unit; normalised = divided by its noise σ, so that an RMS "
          "near 1 means the noise model fits.\n\n";
    md += Row({"sensor", "blocks", "RMS (raw)", "unit", "RMS (normalised)", "max abs (normalised)"}) +
          Row({"---", "---", "---", "---", "---", "---"});
    for (const SensorResidualStatistics& s : in.residuals) {
      md += Row({s.sensor, std::to_string(s.count), Num(s.rms_raw, "%.4g"), s.unit, Num(s.rms_normalised, "%.3f"),
                 Num(s.max_abs_normalised, "%.2f")});
    }
    md += "\n";
  }
  md += figures.Block(3);
  return md;
}

/// §7. Dead reckoning before and after calibration.
std::string DeadReckoningSection(const ReportContext& c, const Figures& figures) {
  const CalibrationResult& r = c.in.result;
  const DeadReckoningResult& dr_before = c.dr.before;
  const DeadReckoningResult& dr_after = c.dr.after;
  const DeadReckoningResult& dr_single = c.dr.single;
  std::string md = "## 7. Dead reckoning\n\n";
  md += "LDV + gyro dead reckoning from the end of the static alignment (" +
        std::string(LdvVelocityModelName(c.dr.janus.velocity_model)) +
        " velocity model), compared with DGPS at every epoch; percentages of the distance travelled.\n\n";
  md += Row({"case", "max error (m)", "max (% of distance)", "at (s)", "final error (m)", "final (% of distance)",
             "distance (km)"}) +
        Row({"---", "---", "---", "---", "---", "---", "---"});
  md += DrRow("before calibration (Janus)", dr_before.summary);
  md += DrRow("after calibration (Janus, " + r.method + ")", dr_after.summary);
  md += DrRow("after calibration, fore beam alone", dr_single.summary);
  md += "\n";
  md += figures.Block(4);
  return md;
}

/// §8. Noise model: the values used and where they came from.
std::string NoiseModelSection(const ReportContext& c) {
  const CalibrationReportInputs& in = c.in;
  const CalibrationResult& r = c.in.result;
  const Dataset& d = c.d;
  std::string md = "## 8. Noise model\n\n";
  if (!r.noise_model.empty()) {
    md += "The noise-model values the " + r.method + " used, in the unit of their name; ± 1σ where estimated.\n\n";
    md += Row({"value", "estimate", "± 1σ", "unit", "source"}) + Row({"---", "---", "---", "---", "---"});
    for (const NoiseModelValue& v : r.noise_model) {
      const bool estimated = std::isfinite(v.sigma);
      md += Row({"`" + v.name + "`", estimated ? ValueAtSigma(v.value, v.sigma) : Num(v.value, "%.4g"),
                 estimated ? Num(v.sigma, "%.2g") : "–", ParameterUnit(v.name), v.source});
    }
    md += "\n";
  }
  md += GnssModelSentence(r, in.configuration_text) + " The DGPS σ per fix as read (the total, white and correlated "
        "together): median E / N / U " + EnuTriple(MedianGnssSigma(d), "%.3g") + " m.\n\n";
  return md;
}

/// §9. Residual whiteness: the autocorrelation test of each residual series.
std::string WhitenessSection(const ReportContext& c, const Verdict& v, const Figures& figures) {
  const CalibrationResult& r = c.in.result;
  const std::string& qualification = v.qualification;
  std::string md = "## 9. Residual whiteness\n\n";
  if (r.whiteness.empty()) {
    md += "The " + r.method + " method tests no residual whiteness (the batch smoother does: run `--method "
          "smoother`).\n\n";
  } else {
    md += "Each normalised residual series at the solution: its autocorrelation ρ at the test's lags (bold "
          "outside ±2/√n, the 95 % band of white noise), the effective sample size n_eff = n / (1 + 2 Σ ρ) and the "
          "**σ optimism factor** √(n / n_eff), by about which a σ fed by the series is too small if it is "
          "correlated (ldvcal/estimation/residual_whiteness.h); white = the factor is within the test's threshold (1.2 by "
          "default).\n\n";
    const std::vector<double> lags = CommonLags(r.whiteness);
    size_t max_lags = 0;
    for (const ResidualWhiteness& w : r.whiteness) max_lags = std::max(max_lags, w.lags_s.size());
    std::vector<std::string> h = {"series", "count", "Δt (s)"};
    for (size_t k = 0; k < max_lags; ++k) {
      h.push_back(lags.empty() ? "ρ, lag " + std::to_string(k + 1) : "ρ(" + Num(lags[k], "%.3g") + " s)");
    }
    h.insert(h.end(), {"n_eff", "σ optimism factor", "white"});
    md += Row(h) + Row(std::vector<std::string>(h.size(), "---"));
    for (const ResidualWhiteness& w : r.whiteness) {
      std::vector<std::string> row = {w.series, std::to_string(w.count), Num(w.sample_interval_s, "%.3g")};
      for (size_t k = 0; k < max_lags; ++k) {
        const double rho = k < w.autocorrelation.size() ? w.autocorrelation[k] : kNaN;
        std::string cell = k < w.lags_s.size() ? Num(rho, "%+.3f") : "";
        if (std::isfinite(rho) && std::abs(rho) > WhiteBand(w)) cell = "**" + cell + "**";
        if (lags.empty() && k < w.lags_s.size()) cell += " (" + Num(w.lags_s[k], "%.3g") + " s)";
        row.push_back(cell);
      }
      row.insert(row.end(), {Num(w.effective_sample_size, "%.0f"), Num(w.sigma_optimism_factor, "%.2f"),
                             w.white ? "yes" : "**no**"});
      md += Row(row);
    }
    md += "\n";
    const auto worst = r.summary.find("max_sigma_optimism_factor");
    if (worst != r.summary.end()) md += "Largest σ optimism factor: " + Num(worst->second, "%.2f") + ". ";
    md += qualification.empty()
              ? "Every series passed: the residuals give no sign that the σ of §3 are optimistic under the noise model "
                "of §8.\n\n"
              : "Not white: " + qualification + ". The σ of §3 that these residuals feed, and the observability "
                "verdict, hold only under the noise model of §8.\n\n";
    if (figures.list.size() > 4) md += figures.Block(5);
  }
  return md;
}

/// §10. Comparison of methods.
std::string ComparisonSection(const ReportContext& c) {
  const CalibrationReportInputs& in = c.in;
  const CalibrationResult& r = c.in.result;
  const Dataset& d = c.d;
  const bool have_truth = !d.truth_values.empty();
  std::string md = "## 10. Comparison of methods\n\n";
  if (in.other_results.empty()) {
    md += "Only " + r.method + " was run (`ldvcal demo` compares every method).\n\n";
  } else {
    md += Row({"method", "heading misalignment (deg)", "tilt error (deg)", "runtime (s)"}) +
          Row({"---", "---", "---", "---"});
    std::vector<const CalibrationResult*> all = {&r};
    for (const CalibrationResult& o : in.other_results) all.push_back(&o);
    for (const CalibrationResult* c : all) {
      auto cell = [&](const char* name) {
        const CalibrationParameter* p = c->Find(name);
        if (p == nullptr) return std::string("-");
        return ValueAtSigma(p->value, p->sigma) + (std::isfinite(p->sigma) ? " ± " + Num(p->sigma, "%.3g") : "") +
               (p->observable ? "" : " (poorly observable)");
      };
      md += Row({c->method, cell("heading_misalignment_deg"), cell("tilt_error_deg"), Num(c->runtime_s, "%.2f")});
    }
    if (have_truth) {
      md += Row({"truth", Num(Truth(d, "heading_misalignment_deg").value_or(kNaN), "%.6g"),
                 Num(Truth(d, "tilt_error_deg").value_or(kNaN), "%.6g"), ""});
    }
    md += "\n";
  }
  return md;
}

/// §11. Files written beside report.md.
std::string FilesSection(const ReportWriter& out) {
  std::string md = "## 11. Files\n\n";
  md += "Every figure is drawn by gnuplot from the CSV files beside this report; re-plot one with "
        "`gnuplot NAME.gp` in this directory.\n\n";
  for (const std::string& f : out.files()) md += "- `" + f + "`\n";
  md += "\n";
  return md;
}
}  // namespace

ReportOutcome WriteCalibrationReport(const std::string& directory, const CalibrationReportInputs& in,
                                     const ReportOptions& options, ProgressCallback progress) {
  const auto report = [&](double f) {
    if (progress) progress(f);
  };
  if (in.dataset == nullptr) throw InputError("report: no dataset given");
  std::string why;
  if (!options.IsValid(&why)) throw InputError("report options: " + why);
  const Dataset& d = *in.dataset;
  if (d.gnss.empty()) throw InputError("report: the dataset has no DGPS data");
  std::error_code error;
  std::filesystem::create_directories(directory, error);
  if (error) throw InputError::In(directory, "cannot create directory: " + error.message());
  ReportWriter out(directory);
  ReportOutcome outcome;
  outcome.report_path = out.Path("report.md");
  report(0.0);

  // ---- Dead reckoning: before (no calibration), after, and the fore beam alone (Figs. 8, 10, 11).
  DeadReckonings dr;
  dr.janus = options.dead_reckoning;
  dr.janus.velocity_model = LdvVelocityModel::kJanusSpeed;
  dr.janus.lever_arm_source = LeverArmSource::kDataset;
  DeadReckoningOptions calibrated = dr.janus;
  // The lever arm is the calibration's only if it estimated one (as `ldvcal deadreckon` does).
  if (in.result.Find("ldv_lever_arm_x_m") != nullptr) calibrated.lever_arm_source = LeverArmSource::kCalibration;
  // The smoother's gyro bias, where the calibration has one, frees the alignment from its
  // turn-on-bias heading limit (docs/alignment.md §5), as `ldvcal deadreckon` does by default.
  UseCalibratedGyroBias(in.result, &calibrated);
  DeadReckoningOptions single = calibrated;
  single.velocity_model = LdvVelocityModel::kSingleBeam;
  dr.before = DeadReckon(d, LdvCalibration{}, dr.janus);
  report(0.15);
  dr.after = DeadReckon(d, in.result.calibration, calibrated);
  report(0.3);
  dr.single = DeadReckon(d, in.result.calibration, single);
  report(0.45);
  outcome.dead_reckoning_before = dr.before.summary;
  outcome.dead_reckoning_after = dr.after.summary;
  outcome.dead_reckoning_single_beam = dr.single.summary;


  // ---- The filter history for Figs. 4/9.
  std::vector<KalmanHistoryRow> history = in.filter_history;
  std::string filter_method = in.filter_method.empty() ? "kf" : in.filter_method;
  if (history.empty()) {
    KalmanOptions filter = options.filter;
    filter.variant = KalmanVariant::kPaperA;
    filter_method = KalmanMethodName(filter.variant);
    history = RunKalmanCalibration(d, filter, [&](double f) { report(0.45 + 0.4 * f); }).history;
  }
  report(0.85);

  const GnssSample& g0 = d.gnss.front();
  const ReportContext c{in, options, d, std::move(dr), std::move(history), filter_method, FactsOf(d),
                        geodesy::LocalEnu({g0.lat_rad, g0.lon_rad, g0.height_m})};

  // ---- Figure data and scripts, then drawn.
  Figures figures;
  figures.list = {TrackFigure(c, out), ConvergenceFigure(c, out), LdvSpeedFigure(c, out), DeadReckoningFigure(c, out)};
  if (!in.result.whiteness.empty()) figures.list.push_back(WhitenessFigure(c, out));
  report(0.9);

  if (options.draw_figures) {
    for (ReportFigure& f : figures.list) {
      // A PNG left from an earlier report must not pass for this one's.
      std::error_code stale;
      std::filesystem::remove(out.Path(f.png), stale);
      const GnuplotStatus status = RunGnuplot(options.gnuplot_command, directory, f.script);
      std::error_code size_error;
      const auto bytes = std::filesystem::file_size(out.Path(f.png), size_error);
      f.drawn = status.ok && !size_error && bytes > 0;
      if (!f.drawn && figures.error.empty()) {
        figures.error = status.ok ? f.script + " ran but wrote no " + f.png : status.message;
      }
      if (!status.ok && status.message.rfind("gnuplot not found", 0) == 0) break;  // no point trying the rest
    }
  }
  outcome.figure_error = figures.error;
  report(0.97);

  // ---- report.md, section by section.
  const CalibrationResult& r = in.result;
  const Verdict verdict{PoorlyObservableWarnings(r), WhitenessQualification(r)};
  std::string md = "# ldvcal calibration report\n\n";
  if (!in.command_line.empty()) md += "Produced by `" + in.command_line + "`.\n\n";
  md += "Dataset: `" + in.dataset_label + "`. Method: **" + r.method + "** (" + Num(r.runtime_s, "%.2f") + " s).\n\n";
  md += SummarySection(c, verdict, figures) + ConfigurationSection(c) + EstimatesSection(c, figures) +
        ObservabilitySection(c, verdict) + CorrelationSection(r) + ResidualsSection(c, figures) +
        DeadReckoningSection(c, figures) + NoiseModelSection(c) + WhitenessSection(c, verdict, figures) +
        ComparisonSection(c) + FilesSection(out);
  out.Write("report.md", md);
  outcome.figures = figures.list;
  report(1.0);
  return outcome;
}

}  // namespace ldvcal::report
