// Faulty data that must still calibrate (issue #8 item 4): for seeds 1..S, simulate paper-sim
// clean and with each fault, with the SAME seed (each fault has its own random stream, so the
// IMU, LDV and DGPS noise is identical bit for bit: docs/scenarios.md "Faults"), run the batch
// smoother and the paper's filter (method A) on both, and tabulate per fault case
//   - (estimate_faulty - truth_faulty) - (estimate_clean - truth_clean) of the heading
//     misalignment and of the mean tilt error, in units of the method's clean 1-sigma (mean
//     over seeds and largest magnitude);
//   - DGPS epochs the smoother rejected, on the faulty and on the clean data, the outliers
//     injected, and how many of those the smoother's solution flags (residual check below);
//   - for the large misalignment, the error against the truth in units of the method's own
//     sigma and whether the smoother's solver converged.
// A program, not a benchmark: usage
//   fault_table [--seeds S] [--first-seed N] [--scenario-dir DIR]
// The stress scenarios are read from DIR (default: the source tree's scenarios/).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "ldvcal/core/units.h"
#include "ldvcal/estimation/kalman_calibrator.h"
#include "ldvcal/estimation/smoother.h"
#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/sim/scenario.h"
#include "ldvcal/sim/simulate.h"

namespace {

using ldvcal::CalibrationResult;
using ldvcal::Dataset;
using ldvcal::sim::Scenario;

// The limit of this machine's share: 2 threads (RULES.md).
constexpr int kThreads = 2;

struct Case {
  std::string name;
  std::string what;
  Scenario scenario;
};

struct Estimate {
  double heading_error_deg = 0.0, heading_sigma_deg = 0.0;
  double tilt_error_deg = 0.0, tilt_sigma_deg = 0.0;
};

Estimate ErrorOf(const CalibrationResult& r, const Dataset& d) {
  Estimate e;
  const ldvcal::CalibrationParameter* h = r.Find("heading_misalignment_deg");
  const ldvcal::CalibrationParameter* t = r.Find("tilt_error_deg");
  e.heading_error_deg = h->value - d.truth_values.at("heading_misalignment_deg");
  e.heading_sigma_deg = h->sigma;
  e.tilt_error_deg = t->value - d.truth_values.at("tilt_error_deg");
  e.tilt_sigma_deg = t->sigma;
  return e;
}

// The antenna position of the smoothed track at time t: cubic Hermite interpolation of the
// node positions with the node velocities (exact for a cubic path; the 2 s node spacing and
// paper-sim's 1 m/s^2 manoeuvres leave millimetres), attitude by slerp, plus C_n_b l_b.
// Returns the DGPS residual (fix - antenna) per ENU axis normalised by the fix's sigma.
bool NormalisedResidual(const std::vector<ldvcal::NavState>& track, const ldvcal::GnssSample& fix,
                        const Eigen::Vector3d& lever_b_m, Eigen::Vector3d* normalised) {
  const auto it = std::upper_bound(track.begin(), track.end(), fix.time_s,
                                   [](double t, const ldvcal::NavState& s) { return t < s.time_s; });
  if (it == track.begin() || it == track.end()) return false;
  const ldvcal::NavState& a = *(it - 1);
  const ldvcal::NavState& b = *it;
  const double h = b.time_s - a.time_s;
  const double s = (fix.time_s - a.time_s) / h;
  const ldvcal::geodesy::LocalEnu local(a.position);
  const Eigen::Vector3d pb = local.Forward(b.position);
  // Hermite basis h10, h01, h11; the h00 term vanishes, node a being the frame's origin.
  const double h10 = s * s * s - 2 * s * s + s, h01 = -2 * s * s * s + 3 * s * s, h11 = s * s * s - s * s;
  const Eigen::Vector3d p = h10 * h * a.v_n_mps + h01 * pb + h11 * h * b.v_n_mps;
  const Eigen::Quaterniond q = a.q_n_b.slerp(s, b.q_n_b);
  const Eigen::Vector3d antenna = p + q * lever_b_m;
  const Eigen::Vector3d measured = local.Forward({fix.lat_rad, fix.lon_rad, fix.height_m});
  *normalised = (measured - antenna).cwiseQuotient(fix.sigma_enu_m);
  return true;
}

struct Stats {
  std::vector<double> values;
  double Mean() const {
    double s = 0.0;
    for (double v : values) s += v;
    return values.empty() ? NAN : s / static_cast<double>(values.size());
  }
  double MaxAbs() const {
    double m = 0.0;
    for (double v : values) m = std::max(m, std::abs(v));
    return m;
  }
};

struct Tally {
  Stats smoother_heading, smoother_tilt, kf_heading, kf_tilt;
  // Against the truth, in the method's own sigma (for the large misalignment).
  Stats smoother_heading_z, smoother_tilt_z, kf_heading_z, kf_tilt_z;
  int injected = 0, rejected_faulty = 0, rejected_clean = 0, caught = 0, flagged = 0;
  int not_converged = 0;
  double smoother_s = 0.0, kf_s = 0.0;
};

double Seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  int seeds = 10;
  int first_seed = 1;
  std::string dir = LDVCAL_SCENARIO_DIR;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seeds" && i + 1 < argc) {
      seeds = std::stoi(argv[++i]);
    } else if (a == "--first-seed" && i + 1 < argc) {
      first_seed = std::stoi(argv[++i]);
    } else if (a == "--scenario-dir" && i + 1 < argc) {
      dir = argv[++i];
    } else {
      std::fprintf(stderr, "usage: fault_table [--seeds S] [--first-seed N] [--scenario-dir DIR]\n");
      return 2;
    }
  }
  const Scenario clean = ldvcal::sim::LoadScenario("paper-sim");
  std::vector<Case> cases = {
      {"gnss-outliers", "2 % of DGPS epochs off by 5-50 m", ldvcal::sim::LoadScenario(dir + "/stress-gnss-outliers.yaml")},
      {"gnss-outage", "no DGPS 1700-2000 s (5 min, through a turn)", ldvcal::sim::LoadScenario(dir + "/stress-gnss-outage.yaml")},
      {"ldv-dropouts", "10 % LDV rows missing, 0.2 s bursts", ldvcal::sim::LoadScenario(dir + "/stress-ldv-dropouts.yaml")},
      {"ldv-dropouts-zero", "the same rows kept as f1 = f2 = 0", ldvcal::sim::LoadScenario(dir + "/stress-ldv-dropouts.yaml")},
      {"large-misalignment", "heading 5 deg, tilt error 3 deg", ldvcal::sim::LoadScenario(dir + "/stress-large-misalignment.yaml")},
  };
  cases[3].scenario.ldv.dropouts.mode = ldvcal::sim::LdvDropoutMode::kZero;

  ldvcal::SmootherOptions smoother_options;
  smoother_options.num_threads = kThreads;
  ldvcal::sim::SimulationOptions sim_options;
  sim_options.threads = kThreads;

  std::map<std::string, Tally> tally;
  for (int seed = first_seed; seed < first_seed + seeds; ++seed) {
    ldvcal::sim::SimulationReport clean_report;
    const Dataset clean_data = ldvcal::sim::Simulate(clean, static_cast<std::uint64_t>(seed), {}, &clean_report, sim_options);
    auto t0 = std::chrono::steady_clock::now();
    const ldvcal::SmootherRun clean_smoother = ldvcal::RunSmoother(clean_data, smoother_options);
    const double clean_smoother_s = Seconds(t0);
    t0 = std::chrono::steady_clock::now();
    const ldvcal::KalmanRun clean_kf = ldvcal::RunKalmanCalibration(clean_data);
    const double clean_kf_s = Seconds(t0);
    const Estimate cs = ErrorOf(clean_smoother.result, clean_data), ck = ErrorOf(clean_kf.result, clean_data);
    Tally& c = tally["clean"];
    c.smoother_heading_z.values.push_back(cs.heading_error_deg / cs.heading_sigma_deg);
    c.smoother_tilt_z.values.push_back(cs.tilt_error_deg / cs.tilt_sigma_deg);
    c.kf_heading_z.values.push_back(ck.heading_error_deg / ck.heading_sigma_deg);
    c.kf_tilt_z.values.push_back(ck.tilt_error_deg / ck.tilt_sigma_deg);
    c.rejected_faulty += clean_smoother.summary.rejected_gnss_epochs;
    c.rejected_clean += clean_smoother.summary.rejected_gnss_epochs;
    c.not_converged += clean_smoother.summary.converged ? 0 : 1;
    c.smoother_s += clean_smoother_s;
    c.kf_s += clean_kf_s;
    std::printf("seed %2d clean              smoother heading %+.5f (%.5f) tilt %+.6f (%.6f) rejected %d | kf heading "
                "%+.5f (%.5f) tilt %+.5f (%.5f)\n",
                seed, cs.heading_error_deg, cs.heading_sigma_deg, cs.tilt_error_deg, cs.tilt_sigma_deg,
                clean_smoother.summary.rejected_gnss_epochs, ck.heading_error_deg, ck.heading_sigma_deg,
                ck.tilt_error_deg, ck.tilt_sigma_deg);
    std::fflush(stdout);

    for (const Case& fc : cases) {
      ldvcal::sim::SimulationReport report;
      const Dataset data = ldvcal::sim::Simulate(fc.scenario, static_cast<std::uint64_t>(seed), {}, &report, sim_options);
      t0 = std::chrono::steady_clock::now();
      const ldvcal::SmootherRun s = ldvcal::RunSmoother(data, smoother_options);
      const double smoother_s = Seconds(t0);
      t0 = std::chrono::steady_clock::now();
      const ldvcal::KalmanRun k = ldvcal::RunKalmanCalibration(data);
      const double kf_s = Seconds(t0);
      const Estimate fs = ErrorOf(s.result, data), fk = ErrorOf(k.result, data);
      Tally& t = tally[fc.name];
      t.smoother_heading.values.push_back((fs.heading_error_deg - cs.heading_error_deg) / cs.heading_sigma_deg);
      t.smoother_tilt.values.push_back((fs.tilt_error_deg - cs.tilt_error_deg) / cs.tilt_sigma_deg);
      t.kf_heading.values.push_back((fk.heading_error_deg - ck.heading_error_deg) / ck.heading_sigma_deg);
      t.kf_tilt.values.push_back((fk.tilt_error_deg - ck.tilt_error_deg) / ck.tilt_sigma_deg);
      t.smoother_heading_z.values.push_back(fs.heading_error_deg / fs.heading_sigma_deg);
      t.smoother_tilt_z.values.push_back(fs.tilt_error_deg / fs.tilt_sigma_deg);
      t.kf_heading_z.values.push_back(fk.heading_error_deg / fk.heading_sigma_deg);
      t.kf_tilt_z.values.push_back(fk.tilt_error_deg / fk.tilt_sigma_deg);
      t.rejected_faulty += s.summary.rejected_gnss_epochs;
      t.rejected_clean += clean_smoother.summary.rejected_gnss_epochs;
      t.injected += static_cast<int>(report.gnss_outlier_indices.size());
      t.not_converged += s.summary.converged ? 0 : 1;
      t.smoother_s += smoother_s;
      t.kf_s += kf_s;
      // Which DGPS epochs the smoother's solution puts beyond its own rejection threshold: the
      // smoother reports only how many it rejected, not which (SmootherSummary), so the
      // injected ones are found by this residual check against the smoothed track.
      std::vector<bool> injected(data.gnss.size(), false);
      for (const std::size_t i : report.gnss_outlier_indices) injected[i] = true;
      int caught = 0, flagged = 0;
      for (std::size_t i = 0; i < data.gnss.size(); ++i) {
        Eigen::Vector3d r;
        if (!NormalisedResidual(s.trajectory, data.gnss[i], data.config.gnss.lever_arm_b_m, &r)) continue;
        if (r.norm() > smoother_options.gnss_outlier_threshold) {
          ++flagged;
          if (injected[i]) ++caught;
        }
      }
      t.caught += caught;
      t.flagged += flagged;
      std::printf("seed %2d %-18s smoother heading %+.5f (%.5f) tilt %+.6f (%.6f) rejected %d (injected %zu, "
                  "flagged %d, caught %d)%s | kf heading %+.5f (%.5f) tilt %+.5f (%.5f)\n",
                  seed, fc.name.c_str(), fs.heading_error_deg, fs.heading_sigma_deg, fs.tilt_error_deg,
                  fs.tilt_sigma_deg, s.summary.rejected_gnss_epochs, report.gnss_outlier_indices.size(), flagged,
                  caught, s.summary.converged ? "" : " NOT CONVERGED", fk.heading_error_deg, fk.heading_sigma_deg,
                  fk.tilt_error_deg, fk.tilt_sigma_deg);
      std::fflush(stdout);
    }
  }

  std::printf("\nFaulty - clean, same seed, in units of the clean 1-sigma of each method (mean over seeds, "
              "largest |.|); %d seeds (%d..%d)\n\n",
              seeds, first_seed, first_seed + seeds - 1);
  std::printf("| case | fault | smoother d(heading)/sigma mean, max | smoother d(tilt)/sigma mean, max | "
              "filter d(heading)/sigma mean, max | filter d(tilt)/sigma mean, max | DGPS rejected by smoother "
              "(clean data) | injected outliers | injected flagged at the solution |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  for (const Case& fc : cases) {
    const Tally& t = tally[fc.name];
    std::printf("| %s | %s | %+.2f, %.2f | %+.2f, %.2f | %+.2f, %.2f | %+.2f, %.2f | %d (%d) | %d | %d |\n",
                fc.name.c_str(), fc.what.c_str(), t.smoother_heading.Mean(), t.smoother_heading.MaxAbs(),
                t.smoother_tilt.Mean(), t.smoother_tilt.MaxAbs(), t.kf_heading.Mean(), t.kf_heading.MaxAbs(),
                t.kf_tilt.Mean(), t.kf_tilt.MaxAbs(), t.rejected_faulty, t.rejected_clean, t.injected, t.caught);
  }
  std::printf("\nError against the truth in units of the method's own 1-sigma (mean, largest |.|)\n\n");
  std::printf("| case | smoother heading | smoother tilt | smoother runs not converged | filter heading | filter tilt |\n");
  std::printf("|---|---|---|---|---|---|\n");
  std::vector<std::string> names = {"clean"};
  for (const Case& fc : cases) names.push_back(fc.name);
  for (const std::string& n : names) {
    const Tally& t = tally[n];
    std::printf("| %s | %+.2f, %.2f | %+.2f, %.2f | %d | %+.2f, %.2f | %+.2f, %.2f |\n", n.c_str(),
                t.smoother_heading_z.Mean(), t.smoother_heading_z.MaxAbs(), t.smoother_tilt_z.Mean(),
                t.smoother_tilt_z.MaxAbs(), t.not_converged, t.kf_heading_z.Mean(), t.kf_heading_z.MaxAbs(),
                t.kf_tilt_z.Mean(), t.kf_tilt_z.MaxAbs());
  }
  std::printf("\nmean wall time per run (2 threads): ");
  for (const std::string& n : names) {
    const Tally& t = tally[n];
    std::printf("%s smoother %.1f s, filter %.1f s; ", n.c_str(), t.smoother_s / seeds, t.kf_s / seeds);
  }
  std::printf("\n");
  return 0;
}
