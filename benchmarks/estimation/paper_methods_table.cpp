// The tables of docs/results.md "Paper methods (A, B, C)": the paper's Table 1 beside ours, a
// Monte Carlo of each method's error on paper-sim, the alignment's heading against its limit,
// and dead reckoning on paper-drive before and after calibration. Markdown on stdout.
//
//   ./build/benchmarks/estimation/paper_methods_table [--seeds N] [--threads T] [--no-random-biases] [--no-drive]
//
// The Monte Carlo tables come from ldvcal::evaluation::RunMonteCarlo (errors against the truth
// and against the 14-state model's value, evaluation/monte_carlo.h).
//
// Everything is simulated here (ldvcal::sim), seeds 1..N; nothing is read from disk.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "ldvcal/core/units.h"
#include "ldvcal/estimation/fixed_point_calibrator.h"
#include "ldvcal/estimation/kalman_calibrator.h"
#include "ldvcal/evaluation/consistency.h"
#include "ldvcal/evaluation/monte_carlo.h"
#include "ldvcal/geodesy/earth.h"
#include "ldvcal/ins/dead_reckoning.h"
#include "ldvcal/math/rotation.h"
#include "ldvcal/sim/scenario.h"
#include "ldvcal/sim/simulate.h"

namespace {

using namespace ldvcal;

struct Estimate {
  double heading_deg, heading_sigma_deg, tilt_deg, tilt_sigma_deg, runtime_s;
};

Estimate FromResult(const CalibrationResult& r) {
  return {r.Find("heading_misalignment_deg")->value, r.Find("heading_misalignment_deg")->sigma,
          r.Find("tilt_error_deg")->value, r.Find("tilt_error_deg")->sigma, r.runtime_s};
}

// The three methods of paper Table 1, and C without any DGPS (as the paper's ref. [13]).
struct Methods {
  Estimate a, b, c, c_no_dgps;
  AlignmentResult alignment;
};

Methods RunMethods(const Dataset& data) {
  Methods m;
  KalmanRun run_a = RunKalmanCalibration(data);
  m.a = FromResult(run_a.result);
  m.alignment = run_a.alignment;
  m.b = FromResult(CalibrateFixedPoint(data));
  KalmanOptions c;
  c.variant = KalmanVariant::kVelocityDifferenceC;
  m.c = FromResult(RunKalmanCalibration(data, c).result);
  c.veldiff_use_dgps_position = false;
  m.c_no_dgps = FromResult(RunKalmanCalibration(data, c).result);
  return m;
}

// Yaw error of the alignment at its end (deg) and the yaw error that the true East gyro bias
// predicts, +eps_E / (Omega cos L) (deg).
void AlignmentYaw(const Dataset& data, const AlignmentResult& a, double* error_deg, double* predicted_deg) {
  *error_deg = NAN;
  for (const TruthSample& t : data.truth) {
    if (std::abs(t.time_s - a.state.time_s) < 1e-6) {
      *error_deg = WrapToPi(EulerFromQuaternion(a.state.q_n_b).yaw_rad - t.yaw_rad) * kRadToDeg;
      const Eigen::Vector3d eps_b(data.truth_values.at("gyro_bias_x_dph"), data.truth_values.at("gyro_bias_y_dph"),
                                  data.truth_values.at("gyro_bias_z_dph"));
      const Eigen::Matrix3d C_n_b = DcmFromEuler({t.roll_rad, t.pitch_rad, t.yaw_rad});
      const double eps_east = (C_n_b * eps_b).x() * kDphToRadps;
      *predicted_deg = eps_east / (geodesy::kEarthRate_radps * std::cos(t.lat_rad)) * kRadToDeg;
      return;
    }
  }
}

// Errors of each method against the truth and against the value its 14-state model can
// represent (ldvcal/evaluation/monte_carlo.h ReferenceValues), over seeds 1..N.
void PrintMonteCarlo(const char* title, const sim::Scenario& scenario, int seeds, int threads) {
  using namespace evaluation;
  MonteCarloOptions options;
  options.runs = seeds;
  options.threads = threads;
  options.methods = {Method::kKalman, Method::kFixedPoint, Method::kKalmanVelocityDifference};
  const MonteCarloResult abc = RunMonteCarlo(scenario, options);
  options.methods = {Method::kKalmanVelocityDifference};
  options.kalman.veldiff_use_dgps_position = false;  // "C without DGPS" (the paper's ref. [13])
  const MonteCarloResult c_no_dgps = RunMonteCarlo(scenario, options);

  struct Row {
    const char* label;
    const MonteCarloResult* result;
    Method method;
  };
  const Row rows[] = {{"A `kf`", &abc, Method::kKalman},
                      {"B `fixed-point`", &abc, Method::kFixedPoint},
                      {"C `kf-veldiff`", &abc, Method::kKalmanVelocityDifference},
                      {"C without DGPS", &c_no_dgps, Method::kKalmanVelocityDifference}};
  auto find = [](const Row& row, const std::string& name) -> const ParameterStatistics& {
    for (const ParameterStatistics& p : row.result->parameters) {
      if (p.method == row.method && p.parameter == name) return p;
    }
    throw std::runtime_error("no statistics for " + name);
  };
  const ParameterStatistics& h0 = find(rows[0], "heading_misalignment_deg");
  const ParameterStatistics& t0 = find(rows[0], "tilt_error_deg");
  std::printf("\n#### %s, %d seeds\n\n", title, seeds);
  std::printf("Truth (SPEC): heading %.5f deg, tilt %.5f deg; what the 14-state model can represent (pitch %.2f, roll "
              "%.2f deg misalignment folded in): heading %.5f deg, tilt %.5f deg.\n\n",
              h0.truth, t0.truth, scenario.misalignment.pitch_rad * kRadToDeg, scenario.misalignment.roll_rad * kRadToDeg,
              h0.reference, t0.reference);
  std::printf("| method | heading error: mean | RMS | vs model value: mean | RMS | mean sigma | NEES | tilt error: mean | "
              "RMS | vs model value: mean | RMS | mean sigma | NEES | runtime |\n");
  std::printf("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  for (const Row& row : rows) {
    const ParameterStatistics& h = find(row, "heading_misalignment_deg");
    const ParameterStatistics& t = find(row, "tilt_error_deg");
    double runtime = 0.0;
    for (const MethodStatistics& m : row.result->methods) {
      if (m.method == row.method) runtime = m.mean_wall_time_s;
    }
    std::printf("| %s | %+.5f | %.5f | %+.5f | %.5f | %.5f | %.2f | %+.6f | %.6f | %+.6f | %.6f | %.6f | %.2f | %.2f s |\n",
                row.label, h.truth_mean_error, h.truth_rms_error, h.errors.mean_error, h.errors.rms_error,
                h.errors.mean_sigma, h.errors.nees, t.truth_mean_error, t.truth_rms_error, t.errors.mean_error,
                t.errors.rms_error, t.errors.mean_sigma, t.errors.nees, runtime);
  }
  const Interval band = MeanNeesInterval(seeds, 1);
  std::printf("\nAngles in degrees. NEES = mean of ((estimate - model value) / reported sigma)^2: 1 when the sigma "
              "describes the spread (95 %% band for %d seeds: [%.2f, %.2f]).\n",
              seeds, band.lower, band.upper);
}

// The alignment alone over many seeds: the drive cut after its leading stops (the alignment
// sees only them; the sensor errors of a seed do not depend on the drive).
void PrintAlignment(const char* name, sim::Scenario scenario, int seeds) {
  std::vector<sim::DriveSegment> stops;
  for (const sim::DriveSegment& segment : scenario.drive.segments) {
    if (segment.type != sim::SegmentType::kStop) break;
    stops.push_back(segment);
  }
  stops.back().duration_s += 1.0;  // a little after the static period
  scenario.drive.segments = stops;
  std::vector<double> yaw_errors, residuals, sigmas;
  double limit = 0.0, sigma = 0.0, lat = 0.0;
  for (int seed = 1; seed <= seeds; ++seed) {
    const Dataset data = sim::Simulate(scenario, seed);
    const AlignmentResult a = AlignDataset(data);
    double error = 0.0, predicted = 0.0;
    AlignmentYaw(data, a, &error, &predicted);
    yaw_errors.push_back(error);
    residuals.push_back(error - predicted);
    sigmas.push_back(a.heading_sigma_rad * kRadToDeg);
    limit = a.heading_limit_rad * kRadToDeg;
    sigma = a.heading_sigma_rad * kRadToDeg;
    lat = a.state.position.lat_rad * kRadToDeg;
  }
  const evaluation::ErrorStatistics yaw = evaluation::ComputeErrorStatistics(yaw_errors, sigmas);
  const evaluation::ErrorStatistics residual = evaluation::ComputeErrorStatistics(residuals, sigmas);
  std::printf("| %s | %d | %.1f | %.5f | %.5f | %.5f | %+.5f | %.5f | %.2f |\n", name, seeds, lat, limit, sigma,
              yaw.rms_error, residual.mean_error, residual.rms_error, yaw.nees);
}

void PrintDeadReckoningRow(const char* label, const DeadReckoningSummary& s) {
  std::printf("| %s | %.1f | %.2f | %.4f | %.2f | %.4f |\n", label, s.distance_m / 1000.0, s.max_horizontal_error_m,
              s.max_error_percent, s.final_horizontal_error_m, s.final_error_percent);
}

}  // namespace

int main(int argc, char** argv) {
  int seeds = 20;
  bool random_biases = true, drive = true, alignment_only = false;
  int threads = 1;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--seeds") && i + 1 < argc) seeds = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--no-random-biases")) random_biases = false;
    else if (!std::strcmp(argv[i], "--no-drive")) drive = false;
    else if (!std::strcmp(argv[i], "--alignment-only")) alignment_only = true;
    else if (!std::strcmp(argv[i], "--threads") && i + 1 < argc) threads = std::atoi(argv[++i]);
    else {
      std::fprintf(stderr, "usage: %s [--seeds N] [--threads T] [--no-random-biases] [--no-drive] [--alignment-only]\n", argv[0]);
      return 2;
    }
  }
  const auto start = std::chrono::steady_clock::now();

  // The static alignment's heading over seeds, against its limit (docs/alignment.md).
  std::printf("#### Alignment heading (static period only, seeds 1..%d)\n\n", seeds);
  std::printf("| scenario | seeds | latitude (deg) | limit sigma_eps/(Omega cos L) (deg) | reported sigma (deg) | "
              "RMS yaw error (deg) | mean (error - eps_E/(Omega cos L)) (deg) | RMS of it (deg) | NEES |\n");
  std::printf("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  {
    sim::Scenario drawn = sim::PaperSimScenario();
    drawn.imu.gyro_bias_radps.reset();
    drawn.imu.accel_bias_mps2.reset();
    PrintAlignment("paper-sim, biases drawn per seed", drawn, seeds);
    PrintAlignment("paper-sim as specified (0.01 deg/h on each axis)", sim::PaperSimScenario(), seeds);
    PrintAlignment("paper-drive (0.003 deg/h, drawn per seed)", sim::PaperDriveScenario(), seeds);
  }
  std::printf("\nYaw error = aligned yaw - true yaw at the end of the static period; eps_E = (C_n_b eps_b)_E from "
              "truth.yaml; NEES = mean (yaw error / reported sigma)^2.\n\n");
  if (alignment_only) return 0;

  // Table 1: paper-sim, seed 1.
  const sim::Scenario paper_sim = sim::PaperSimScenario();
  {
    const Dataset data = sim::Simulate(paper_sim, 1);
    const Methods m = RunMethods(data);
    std::printf("#### Table 1 (paper-sim, seed 1)\n\n");
    std::printf("| parameter | phi_m_psi (deg) | dtheta (deg) |\n| --- | ---: | ---: |\n");
    std::printf("| set value | 1 | 1 |\n");
    std::printf("| paper: final value of A | 1.0033 | 0.9998 |\n");
    std::printf("| paper: final value of B | 1.0389 | 0.9988 |\n");
    std::printf("| paper: final value of C | 1.0047 | 0.9932 |\n");
    const Estimate* e[4] = {&m.a, &m.b, &m.c, &m.c_no_dgps};
    const char* names[4] = {"ours: A `kf`", "ours: B `fixed-point`", "ours: C `kf-veldiff`",
                            "ours: C without DGPS"};
    for (int k = 0; k < 4; ++k) {
      std::printf("| %s | %.4f ± %.4f | %.4f ± %.5f |\n", names[k], e[k]->heading_deg, e[k]->heading_sigma_deg,
                  e[k]->tilt_deg, e[k]->tilt_sigma_deg);
    }
  }

  PrintMonteCarlo("Monte Carlo, paper-sim as specified (biases fixed at the paper's values)", paper_sim, seeds, threads);
  if (random_biases) {
    sim::Scenario drawn = paper_sim;
    drawn.imu.gyro_bias_radps.reset();
    drawn.imu.accel_bias_mps2.reset();
    PrintMonteCarlo("Monte Carlo, paper-sim with the biases drawn per seed from their 1-sigma", drawn, seeds, threads);
  }

  if (drive) {
    const Dataset data = sim::Simulate(sim::PaperDriveScenario(), 1);
    const KalmanRun a = RunKalmanCalibration(data);
    const CalibrationResult b = CalibrateFixedPoint(data);
    KalmanOptions c_options;
    c_options.variant = KalmanVariant::kVelocityDifferenceC;
    const CalibrationResult c = RunKalmanCalibration(data, c_options).result;
    std::printf("\n#### Dead reckoning on paper-drive (seed 1)\n\n");
    std::printf("Calibration found (true: heading -0.31209 deg, tilt 0.60414 deg; pitch misalignment 0.25 deg not "
                "estimated): A %.5f ± %.5f / %.5f ± %.5f deg; B %.5f ± %.5f / %.5f ± %.5f deg; C %.5f ± %.5f / "
                "%.5f ± %.5f deg.\n\n",
                FromResult(a.result).heading_deg, FromResult(a.result).heading_sigma_deg, FromResult(a.result).tilt_deg,
                FromResult(a.result).tilt_sigma_deg, FromResult(b).heading_deg, FromResult(b).heading_sigma_deg,
                FromResult(b).tilt_deg, FromResult(b).tilt_sigma_deg, FromResult(c).heading_deg,
                FromResult(c).heading_sigma_deg, FromResult(c).tilt_deg, FromResult(c).tilt_sigma_deg);
    double yaw_error = 0.0, predicted = 0.0;
    AlignmentYaw(data, a.alignment, &yaw_error, &predicted);
    std::printf("Alignment: yaw error %+.5f deg, predicted by the true East gyro bias %+.5f deg, reported sigma %.5f "
                "deg, limit %.5f deg.\n\n",
                yaw_error, predicted, a.alignment.heading_sigma_rad * kRadToDeg, a.alignment.heading_limit_rad * kRadToDeg);
    std::printf("| dead reckoning | distance (km) | max error (m) | max (%% of distance) | final error (m) | final (%%) |\n");
    std::printf("| --- | ---: | ---: | ---: | ---: | ---: |\n");
    DeadReckoningOptions janus, single;
    single.velocity_model = LdvVelocityModel::kSingleBeam;
    PrintDeadReckoningRow("before calibration (Janus, eq. 11)", DeadReckon(data, LdvCalibration{}, janus).summary);
    PrintDeadReckoningRow("after A `kf` (Janus)", DeadReckon(data, a.result.calibration, janus).summary);
    PrintDeadReckoningRow("after B `fixed-point` (Janus)", DeadReckon(data, b.calibration, janus).summary);
    PrintDeadReckoningRow("after C `kf-veldiff` (Janus)", DeadReckon(data, c.calibration, janus).summary);
    PrintDeadReckoningRow("single beam (eq. 3), after A", DeadReckon(data, a.result.calibration, single).summary);
    LdvCalibration truth;
    truth.heading_misalignment_rad = data.truth_values.at("heading_misalignment_deg") * kDegToRad;
    truth.pitch_misalignment_rad = data.truth_values.at("pitch_misalignment_deg") * kDegToRad;
    truth.roll_misalignment_rad = data.truth_values.at("roll_misalignment_deg") * kDegToRad;
    truth.tilt_error_beam1_rad = data.truth_values.at("tilt_error_beam1_deg") * kDegToRad;
    truth.tilt_error_beam2_rad = data.truth_values.at("tilt_error_beam2_deg") * kDegToRad;
    PrintDeadReckoningRow("true calibration (Janus)", DeadReckon(data, truth, janus).summary);
    std::printf("\nPaper (real drive, 55.4 km): before calibration 253 m, after 5.2 m, single beam 22 m (max errors).\n");
  }
  std::fprintf(stderr, "total %.0f s\n", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return 0;
}
