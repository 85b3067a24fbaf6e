#include "ldvcal/evaluation/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <utility>

namespace ldvcal::evaluation {
namespace {

using Json = nlohmann::ordered_json;

std::string Csv(double value) {
  if (!std::isfinite(value)) return "nan";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.10g", value);
  return buffer;
}

Json JsonNumber(double value) { return std::isfinite(value) ? Json(value) : Json(nullptr); }

// Markdown number: `digits` significant digits, "—" for NaN.
std::string Md(double value, int digits = 3, bool sign = false) {
  if (!std::isfinite(value)) return "—";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, sign ? "%+.*g" : "%.*g", digits, value);
  return buffer;
}

std::string Percent(double share) {
  if (!std::isfinite(share)) return "—";
  char buffer[16];
  std::snprintf(buffer, sizeof buffer, "%.0f %%", 100.0 * share);
  return buffer;
}

std::string Band(const Interval& i) { return "[" + Md(i.lower) + ", " + Md(i.upper) + "]"; }

bool HaveCrlb(const MonteCarloResult& result) {
  for (const ParameterStatistics& p : result.parameters) {
    if (std::isfinite(p.crlb_sigma)) return true;
  }
  return false;
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool IsNoiseModelSigmaKey(const std::string& key) {
  return key.size() > kNoiseModelSigmaSuffix.size() &&
         key.compare(key.size() - kNoiseModelSigmaSuffix.size(), std::string::npos, kNoiseModelSigmaSuffix) == 0;
}

// The noise-model values over the runs (where any run has one): per method and name, the mean
// and the spread of the value, the mean reported sigma of an estimated one. The spread against
// the mean sigma says whether the estimator's own sigma is honest; the mean against the
// scenario's value, its bias.
std::string NoiseModelMarkdown(const MonteCarloResult& result) {
  struct Sums {
    int n = 0, n_sigma = 0;
    double sum = 0.0, sum2 = 0.0, sum_sigma = 0.0;
  };
  std::map<std::pair<std::string, std::string>, Sums> sums;  // (method, name)
  for (const MethodRunRecord& rec : result.runs) {
    if (!rec.ok) continue;
    for (const auto& [key, value] : rec.summary) {
      if (key.rfind(kNoiseModelPrefix, 0) != 0 || IsNoiseModelSigmaKey(key) || !std::isfinite(value)) continue;
      Sums& s = sums[{MethodName(rec.method), key.substr(kNoiseModelPrefix.size())}];
      ++s.n;
      s.sum += value;
      s.sum2 += value * value;
      const auto sigma = rec.summary.find(key + kNoiseModelSigmaSuffix);
      if (sigma != rec.summary.end() && std::isfinite(sigma->second)) {
        ++s.n_sigma;
        s.sum_sigma += sigma->second;
      }
    }
  }
  if (sums.empty()) return "";
  std::string md = "\n| method | noise-model value | runs | mean | spread | mean σ (estimated) |\n"
                   "| --- | --- | ---: | ---: | ---: | ---: |\n";
  for (const auto& [key, s] : sums) {
    const double mean = s.sum / s.n;
    const double spread = s.n > 1 ? std::sqrt(std::max(0.0, (s.sum2 - s.n * mean * mean) / (s.n - 1))) : kNaN;
    md += "| " + key.first + " | " + key.second + " | " + std::to_string(s.n) + " | " + Md(mean) + " | " + Md(spread) +
          " | " + (s.n_sigma > 0 ? Md(s.sum_sigma / s.n_sigma) : std::string("–")) + " |\n";
  }
  md += "\nNoise-model values: what each run's smoother used (calibration.json `noise_model`; given or estimated, "
        "noise_model.csv per run); spread = their sample standard deviation over the runs.\n";
  return md;
}

}  // namespace

std::string RunsCsv(const MonteCarloResult& result) {
  std::string csv = "# ldvcal montecarlo, scenario " + result.scenario +
                    ": every run; error = estimate - reference (the value the method's model can "
                    "represent, docs/evaluation.md); units in the parameter names\n"
                    "seed,method,parameter,estimate,sigma,truth,reference,error,observable\n";
  for (const MethodRunRecord& rec : result.runs) {
    if (!rec.ok) continue;
    for (const ParameterRecord& p : rec.parameters) {
      csv += std::to_string(rec.seed) + "," + MethodName(rec.method) + "," + p.name + "," + Csv(p.estimate) + "," +
             Csv(p.sigma) + "," + Csv(p.truth) + "," + Csv(p.reference) + "," + Csv(p.error()) + "," +
             (p.observable ? "1" : "0") + "\n";
    }
  }
  return csv;
}

std::string SummaryCsv(const MonteCarloResult& result) {
  std::string csv =
      "# ldvcal montecarlo, scenario " + result.scenario +
      ": statistics per method and parameter (docs/evaluation.md); errors against the reference\n"
      "method,parameter,runs,excluded_runs,truth,reference,mean_error,rms_error,spread,mean_sigma,rms_sigma,"
      "sigma_ratio,sigma_ratio_95_lower,sigma_ratio_95_upper,within_1sigma,within_2sigma,nees,nees_95_lower,"
      "nees_95_upper,truth_mean_error,truth_rms_error,crlb_sigma,efficiency\n";
  for (const ParameterStatistics& p : result.parameters) {
    const ErrorStatistics& e = p.errors;
    csv += std::string(MethodName(p.method)) + "," + p.parameter + "," + std::to_string(e.runs) + "," +
           std::to_string(p.excluded_runs) + "," + Csv(p.truth) + "," + Csv(p.reference) + "," + Csv(e.mean_error) +
           "," + Csv(e.rms_error) + "," + Csv(e.spread) + "," + Csv(e.mean_sigma) + "," + Csv(e.rms_sigma) + "," +
           Csv(e.sigma_ratio) + "," + Csv(e.sigma_ratio_95.lower) + "," + Csv(e.sigma_ratio_95.upper) + "," +
           Csv(e.within_1sigma) + "," + Csv(e.within_2sigma) + "," + Csv(e.nees) + "," + Csv(e.nees_95.lower) + "," +
           Csv(e.nees_95.upper) + "," + Csv(p.truth_mean_error) + "," + Csv(p.truth_rms_error) + "," +
           Csv(p.crlb_sigma) + "," + Csv(p.efficiency) + "\n";
  }
  return csv;
}

std::string SummaryJson(const MonteCarloResult& result, const std::string& command) {
  Json j;
  j["command"] = command;
  j["scenario"] = result.scenario;
  j["runs"] = result.options.runs;
  j["first_seed"] = result.options.first_seed;
  j["threads"] = result.options.threads;
  j["wall_time_s"] = result.wall_time_s;
  Json methods = Json::array();
  for (const MethodStatistics& m : result.methods) {
    Json mj;
    mj["method"] = MethodName(m.method);
    mj["runs_ok"] = m.runs_ok;
    mj["runs_failed"] = m.runs_failed;
    mj["mean_wall_time_s"] = JsonNumber(m.mean_wall_time_s);
    mj["joint_nees"] = {{"parameters", m.joint_parameters},
                        {"dimension", m.joint.dimension},
                        {"runs", m.joint.runs},
                        {"mean", JsonNumber(m.joint.mean)},
                        {"bounds_95", {JsonNumber(m.joint.bounds_95.lower), JsonNumber(m.joint.bounds_95.upper)}}};
    Json failures = Json::array();
    for (const MethodRunRecord& rec : result.runs) {
      if (rec.method == m.method && !rec.ok) failures.push_back({{"seed", rec.seed}, {"error", rec.failure}});
    }
    mj["failures"] = failures;
    methods.push_back(mj);
  }
  j["methods"] = methods;
  Json params = Json::array();
  for (const ParameterStatistics& p : result.parameters) {
    const ErrorStatistics& e = p.errors;
    params.push_back({{"method", MethodName(p.method)},
                      {"parameter", p.parameter},
                      {"runs", e.runs},
                      {"excluded_runs", p.excluded_runs},
                      {"truth", JsonNumber(p.truth)},
                      {"reference", JsonNumber(p.reference)},
                      {"mean_error", JsonNumber(e.mean_error)},
                      {"rms_error", JsonNumber(e.rms_error)},
                      {"spread", JsonNumber(e.spread)},
                      {"mean_sigma", JsonNumber(e.mean_sigma)},
                      {"rms_sigma", JsonNumber(e.rms_sigma)},
                      {"sigma_ratio", JsonNumber(e.sigma_ratio)},
                      {"sigma_ratio_95", {JsonNumber(e.sigma_ratio_95.lower), JsonNumber(e.sigma_ratio_95.upper)}},
                      {"within_1sigma", JsonNumber(e.within_1sigma)},
                      {"within_2sigma", JsonNumber(e.within_2sigma)},
                      {"nees", JsonNumber(e.nees)},
                      {"nees_95", {JsonNumber(e.nees_95.lower), JsonNumber(e.nees_95.upper)}},
                      {"truth_mean_error", JsonNumber(p.truth_mean_error)},
                      {"truth_rms_error", JsonNumber(p.truth_rms_error)},
                      {"crlb_sigma", JsonNumber(p.crlb_sigma)},
                      {"efficiency", JsonNumber(p.efficiency)}});
  }
  j["parameters"] = params;
  return j.dump(2) + "\n";
}

std::string SummaryMarkdown(const MonteCarloResult& result, const std::string& command) {
  const bool crlb = HaveCrlb(result);
  const MonteCarloOptions& o = result.options;
  std::string md = "#### Monte Carlo: " + result.scenario + ", " + std::to_string(o.runs) + " runs (seeds " +
                   std::to_string(o.first_seed) + "–" + std::to_string(o.first_seed + o.runs - 1) + ")\n\n";
  if (!command.empty()) md += "`" + command + "`\n\n";
  md += "| method | parameter | runs | reference | truth | mean error | RMS error | mean σ | spread | σ / spread "
        "[95 %] | ≤ 1σ | ≤ 2σ | NEES [95 %]";
  md += crlb ? " | CRLB σ | CRLB σ / RMS |\n" : " |\n";
  md += "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---:";
  md += crlb ? " | ---: | ---: |\n" : " |\n";
  for (const ParameterStatistics& p : result.parameters) {
    const ErrorStatistics& e = p.errors;
    std::string runs = std::to_string(e.runs);
    if (p.excluded_runs > 0) runs += " (+" + std::to_string(p.excluded_runs) + " unobs.)";
    md += "| " + std::string(MethodName(p.method)) + " | " + p.parameter + " | " + runs + " | " + Md(p.reference, 7) +
          " | " + Md(p.truth, 7) + " | " + Md(e.mean_error, 3, true) + " | " + Md(e.rms_error) + " | " +
          Md(e.mean_sigma) + " | " + Md(e.spread) + " | " + Md(e.sigma_ratio) + " " + Band(e.sigma_ratio_95) + " | " +
          Percent(e.within_1sigma) + " | " + Percent(e.within_2sigma) + " | " + Md(e.nees) + " " + Band(e.nees_95);
    md += crlb ? " | " + Md(p.crlb_sigma) + " | " + Md(p.efficiency) + " |\n" : " |\n";
  }
  md += "\n| method | runs ok | failed | mean run time | joint NEES (dimension) [95 %] | joint parameters |\n"
        "| --- | ---: | ---: | ---: | ---: | --- |\n";
  for (const MethodStatistics& m : result.methods) {
    std::string names;
    for (const std::string& n : m.joint_parameters) names += (names.empty() ? "" : ", ") + n;
    md += "| " + std::string(MethodName(m.method)) + " | " + std::to_string(m.runs_ok) + " | " +
          std::to_string(m.runs_failed) + " | " + Md(m.mean_wall_time_s) + " s | " + Md(m.joint.mean) + " (" +
          std::to_string(m.joint.dimension) + ") " + Band(m.joint.bounds_95) + " | " + names + " |\n";
  }
  md += "\nError = estimate − reference (the value the method's model can represent; for kf, kf-veldiff and "
        "fixed-point the heading and tilt with the pitch/roll misalignment folded in, docs/evaluation.md). "
        "σ / spread = RMS reported σ over the sample standard deviation of the errors; NEES = mean (error/σ)²; "
        "[95 %] = where a correct σ lands with probability 0.95 for this many runs";
  md += crlb ? "; CRLB σ = the Cramér–Rao bound for the smoother's noise model (ldvcal/evaluation/crlb.h).\n"
             : ".\n";
  md += NoiseModelMarkdown(result);
  return md;
}

std::string NoiseModelCsv(const MonteCarloResult& result) {
  std::string csv = "# ldvcal montecarlo, scenario " + result.scenario +
                    ": the noise-model values each run used (calibration.json noise_model; estimated ones with "
                    "their sigma)\nseed,method,name,value,sigma\n";
  for (const MethodRunRecord& rec : result.runs) {
    if (!rec.ok) continue;
    for (const auto& [key, value] : rec.summary) {
      if (key.rfind(kNoiseModelPrefix, 0) != 0 || IsNoiseModelSigmaKey(key)) continue;
      const auto sigma = rec.summary.find(key + kNoiseModelSigmaSuffix);
      csv += std::to_string(rec.seed) + "," + MethodName(rec.method) + "," + key.substr(kNoiseModelPrefix.size()) +
             "," + Csv(value) + "," + Csv(sigma == rec.summary.end() ? kNaN : sigma->second) + "\n";
    }
  }
  return csv;
}

}  // namespace ldvcal::evaluation
