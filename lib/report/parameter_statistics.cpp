// Correlations, units, sign conventions and observability warnings of calibration parameters.
// The conventions are SPEC §2's; the excitation each parameter needs is docs/smoother.md's and
// docs/kalman-filter.md's observability discussion in one line.

#include "ldvcal/report/parameter_statistics.h"

#include <cmath>
#include <cstdio>
#include <limits>

namespace ldvcal::report {
namespace {

bool EndsWith(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() && text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

bool StartsWith(const std::string& text, const std::string& prefix) { return text.rfind(prefix, 0) == 0; }

// What motion makes the parameter observable, for the warning.
std::string Excitation(const std::string& name) {
  if (StartsWith(name, "heading_misalignment")) {
    return "it is separated from the INS heading error only by turns: use a drive with turns";
  }
  if (StartsWith(name, "pitch_misalignment") || StartsWith(name, "tilt_error_beam")) {
    // docs/smoother.md 8.2: the beams' directions in b depend on them only through
    // pitch - (tilt_error_beam1 - tilt_error_beam2) / 2, however the vehicle moves. A combined
    // speed (ldv.csv's v_mps) is the Janus sum, in which a pitch cancels to first order (paper
    // eqs. 8-12): it sees the pitch misalignment only as cos(p) and through the body's vertical
    // velocity at the LDV.
    return "the beams see only the pitch minus half their tilt difference, told apart only by the direction "
           "of travel (the beam tilt check); a combined speed (v_mps) sees the pitch only to second order";
  }
  if (StartsWith(name, "tilt_error")) return "it needs distance driven at speed against DGPS";
  if (StartsWith(name, "ldv_lever_arm")) return "it needs turns and changes of speed";
  if (StartsWith(name, "ldv_time_offset")) return "it needs accelerations and decelerations";
  return "the drive does not excite it";
}

}  // namespace

Eigen::MatrixXd CorrelationMatrix(const CalibrationResult& result) {
  const Eigen::MatrixXd& P = result.covariance;
  if (P.rows() == 0 || P.rows() != P.cols()) return {};
  const Eigen::Index n = P.rows();
  Eigen::MatrixXd rho(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) {
      const double vi = P(i, i), vj = P(j, j);
      const bool usable = std::isfinite(vi) && std::isfinite(vj) && vi > 0.0 && vj > 0.0 && std::isfinite(P(i, j));
      rho(i, j) = usable ? P(i, j) / std::sqrt(vi * vj) : std::numeric_limits<double>::quiet_NaN();
    }
  }
  return rho;
}

std::string ParameterUnit(const std::string& name) {
  if (EndsWith(name, "_deg")) return "deg";
  if (EndsWith(name, "_dph")) return "deg/h";
  if (EndsWith(name, "_ug")) return "micro-g";
  if (EndsWith(name, "_m")) return "m";
  if (EndsWith(name, "_s")) return "s";
  return "";
}

std::string SignConvention(const std::string& name) {
  if (StartsWith(name, "heading_misalignment")) {
    return "C_b_m = Rz(heading) Rx(pitch) Ry(roll); > 0: the LDV forward axis Y_m points counter-clockwise "
           "(left) of the IMU forward axis Y_b, seen from above";
  }
  if (StartsWith(name, "pitch_misalignment")) {
    return "rotation of m about X_b (Rx in C_b_m); > 0: the LDV forward axis Y_m points above the IMU's Y_b";
  }
  if (StartsWith(name, "roll_misalignment")) {
    return "rotation of m about Y (Ry in C_b_m); > 0: the LDV's right axis X_m points below X_b";
  }
  if (name == "tilt_error_deg") {
    return "mean of the two beams, true minus design beam angle from Y_m (theta_d); > 0 makes the "
           "uncorrected Janus speed (eq. 11) read low by about tan(theta_d) x tilt error";
  }
  if (StartsWith(name, "tilt_error_beam1")) return "fore beam, true minus design angle from Y_m";
  if (StartsWith(name, "tilt_error_beam2")) return "aft beam, true minus design angle from Y_m";
  if (StartsWith(name, "ldv_lever_arm")) {
    return "LDV origin in the IMU body frame b (X right, Y forward, Z up), from the IMU origin";
  }
  if (StartsWith(name, "ldv_time_offset")) return "> 0: an LDV sample stamped t was measured at t - offset";
  if (StartsWith(name, "gyro_bias")) return "turn-on gyro bias in b: sensed rate = true rate + bias";
  if (StartsWith(name, "accel_bias")) return "turn-on accelerometer bias in b: sensed force = true force + bias";
  return "";
}

bool IsLdvParameter(const std::string& name) {
  return StartsWith(name, "heading_misalignment") || StartsWith(name, "pitch_misalignment") ||
         StartsWith(name, "roll_misalignment") || StartsWith(name, "tilt_error") ||
         StartsWith(name, "ldv_lever_arm") || StartsWith(name, "ldv_time_offset");
}

std::vector<std::string> PoorlyObservableWarnings(const CalibrationResult& result) {
  std::vector<std::string> warnings;
  for (const CalibrationParameter& p : result.parameters) {
    if (p.observable || !IsLdvParameter(p.name)) continue;
    char numbers[128];
    if (std::isfinite(p.sigma)) {
      std::snprintf(numbers, sizeof numbers, "%.6g ± %.3g %s (1σ)", p.value, p.sigma, ParameterUnit(p.name).c_str());
    } else {
      std::snprintf(numbers, sizeof numbers, "%.6g %s, no σ (the covariance is singular)", p.value,
                    ParameterUnit(p.name).c_str());
    }
    const auto identified = result.identified_as.find(p.name);
    if (identified != result.identified_as.end()) {
      // The value is right for what it is (e.g. the beams' directions that dead reckoning
      // applies), just not the parameter its name says.
      warnings.push_back(p.name + " is not determined on this drive (" + result.method + "): " + numbers + " is " +
                         identified->second + ". Do not read it as " + p.name + ".");
      continue;
    }
    warnings.push_back(p.name + " is poorly observable on this drive (" + result.method + "): " + numbers + "; " +
                       Excitation(p.name) + ". Do not use this value.");
  }
  return warnings;
}

std::vector<ResidualWhiteness> CorrelatedResiduals(const CalibrationResult& result) {
  std::vector<ResidualWhiteness> correlated;
  for (const ResidualWhiteness& w : result.whiteness) {
    if (!w.white) correlated.push_back(w);
  }
  return correlated;
}

std::string WhitenessQualification(const CalibrationResult& result) {
  const std::vector<ResidualWhiteness> correlated = CorrelatedResiduals(result);
  if (correlated.empty()) return "";
  auto factor = [](double f) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "~%.2g×", f);
    return std::string(buffer);
  };
  std::string names;
  for (size_t i = 0; i < correlated.size(); ++i) {
    if (i > 0) names += i + 1 == correlated.size() ? " and " : ", ";
    names += correlated[i].series;
  }
  std::string text = "the " + names + " residuals are correlated: σ likely optimistic by ";
  if (correlated.size() == 1) return text + factor(correlated.front().sigma_optimism_factor);
  for (size_t i = 0; i < correlated.size(); ++i) {
    text += (i > 0 ? ", " : "") + factor(correlated[i].sigma_optimism_factor) + " (" + correlated[i].series + ")";
  }
  return text;
}

}  // namespace ldvcal::report
