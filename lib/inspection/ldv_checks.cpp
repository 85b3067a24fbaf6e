// The LDV against the DGPS and the IMU: its speed against the DGPS speed (wavelength, design
// tilt, frequency unit), the order of its beams (the sign of the Janus pitch term, paper eq.
// 10, against the IMU's pitch), and its dropouts while moving.

#include <algorithm>
#include <cmath>

#include "checks.h"
#include "ldvcal/inspection/thresholds.h"

namespace ldvcal::inspection {
namespace {

bool Near(double ratio, double factor) { return std::abs(ratio / factor - 1.0) < kUnitFactorTolerance; }

// Laser lines an LDV is built on, m: the frequency-doubled Nd:YAG green of the paper, HeNe
// red, the 780-850 nm diodes, Nd:YAG and the 1550 nm telecom band.
constexpr double kLaserLines_m[] = {532e-9, 632.8e-9, 780e-9, 850e-9, 1064e-9, 1550e-9};

void CheckSpeedScale(const Context& c, std::vector<CheckResult>* out) {
  const Dataset& d = *c.dataset;
  const bool frequencies = d.ldv.mode == LdvMode::kFrequencies;
  double sum_ldv = 0, sum_gnss = 0;
  int bins = 0;
  for (int k = 0; k < c.grid_size; ++k) {
    const double v = c.GnssSpeed(k), u = c.ldv_speed_mps[k];
    if (!(v > kMinRatioSpeed_mps) || !std::isfinite(u)) continue;
    sum_ldv += u, sum_gnss += v, ++bins;
  }
  const std::string name = "ldv_speed_against_gnss";
  if (bins < 20) {
    out->push_back(Make(name, CheckStatus::kOk, c.files.ldv, "LDV speed against the DGPS speed not determinable: no moving LDV samples"));
    return;
  }
  const double ratio = sum_ldv / sum_gnss;
  const double design = d.config.ldv.design_tilt_rad;
  // The ratio as a tilt error of both beams: cos(theta_d + delta) = ratio cos(theta_d) (eq. 11
  // computed with theta_d while the beams are at theta_d + delta).
  const double x = ratio * std::cos(design);
  const double tilt_error = x < 1.0 ? std::acos(x) - design : -design;
  std::vector<CheckValue> values = {{"speed_ratio", ratio, "-"},
                                    {"equivalent_tilt_error", tilt_error * kRadToDeg, "deg"},
                                    {"bins", static_cast<double>(bins), "-"}};
  const std::string finding =
      Format("%s speed %.4gx the DGPS speed while moving (as a beam tilt error of the declared %.4g deg design: %+.2f deg)",
             frequencies ? "LDV (eq. 11)" : "LDV v_mps", ratio, design * kRadToDeg, tilt_error * kRadToDeg);
  if (std::abs(tilt_error) <= kMaxTiltErrorWarning_rad) {
    out->push_back(Make(name, CheckStatus::kOk, c.files.ldv, finding, values));
    return;
  }
  std::string cause;
  if (frequencies) {
    if (Near(ratio, 1e-3)) cause = "f1_hz/f2_hz in kHz, not Hz?";
    else if (Near(ratio, 1e-6)) cause = "f1_hz/f2_hz in MHz, not Hz?";
    else if (Near(ratio, 1e3)) cause = "frequencies in mHz?";
    else {
      // The wavelength that would make the ratio 1 (the speed is proportional to it).
      const double lambda = d.config.ldv.wavelength_m;
      const double implied = lambda / ratio;
      std::string line;
      for (double l : kLaserLines_m) {
        if (std::abs(implied / l - 1.0) < 0.08 && std::abs(l / lambda - 1.0) > 0.01) line = Format(" (%.1f nm would fit)", l * 1e9);
      }
      cause = Format("ldv.wavelength_m %.1f nm%s or ldv.design_tilt_deg %.4g deg wrong in dataset.yaml?", lambda * 1e9,
                     line.c_str(), design * kRadToDeg);
    }
  } else {
    if (Near(ratio, 3.6)) cause = "v_mps in km/h, not m/s?";
    else if (Near(ratio, 2.23694)) cause = "v_mps in mph, not m/s?";
    else if (Near(ratio, 1.0 / 3.6)) cause = "v_mps too small by 3.6 (km/h converted twice?)";
    else cause = "v_mps scale or unit wrong?";
  }
  const CheckStatus status = std::abs(tilt_error) > kMaxTiltErrorError_rad || x >= 1.0 ? CheckStatus::kError : CheckStatus::kWarning;
  out->push_back(Make(name, status, c.files.ldv, finding + ": " + cause, values));
}

void CheckBeamOrder(const Context& c, std::vector<CheckResult>* out) {
  const std::string name = "ldv_beam_order";
  if (c.dataset->ldv.mode != LdvMode::kFrequencies) {
    out->push_back(Make(name, CheckStatus::kOk, c.files.ldv, "beam order not applicable: ldv.csv holds the combined speed v_mps"));
    return;
  }
  // The IMU's pitch (rotation about body +X, nose up > 0) and the Janus pitch term, high-passed
  // alike. Eq. 10: Delta theta' = (f1 - f2) / ((f1 + f2) tan theta_d) = -v_z/v_y in m, which is
  // +theta when the body pitches up by theta over a level road; swapped beams reverse it. The
  // lever-arm term (-q l_y / v) is in quadrature with theta and drops out of the correlation.
  const int n = c.grid_size;
  std::vector<double> theta(n, kNaN);
  double integral = 0.0;
  for (int k = 0; k < n; ++k) {
    if (std::isfinite(c.omega_b_radps[k].x())) integral += c.omega_b_radps[k].x() * c.grid_dt_s;
    theta[k] = integral;
  }
  std::vector<double> pitch(n, kNaN);
  for (int k = 0; k < n; ++k) {
    if (std::isfinite(c.ldv_pitch_rad[k]) && c.GnssSpeed(k) > kMinRatioSpeed_mps) pitch[k] = c.ldv_pitch_rad[k];
  }
  const int w = static_cast<int>(std::lround(kPitchHighPass_s / c.grid_dt_s));
  const std::vector<double> theta_low = MovingAverage(theta, w), pitch_low = MovingAverage(pitch, w);
  double sxx = 0, sxy = 0, syy = 0;
  int bins = 0;
  for (int k = 0; k < n; ++k) {
    if (!std::isfinite(pitch[k]) || !std::isfinite(pitch_low[k]) || !std::isfinite(theta_low[k])) continue;
    const double x = theta[k] - theta_low[k], y = pitch[k] - pitch_low[k];
    sxx += x * x, sxy += x * y, syy += y * y, ++bins;
  }
  const double correlation = sxx > 0 && syy > 0 ? sxy / std::sqrt(sxx * syy) : 0.0;
  const double gain = sxx > 0 ? sxy / sxx : 0.0;
  std::vector<CheckValue> values = {{"gain", gain, "-"}, {"correlation", correlation, "-"},
                                    {"imu_pitch_rms", bins > 0 ? std::sqrt(sxx / bins) * kRadToDeg : 0.0, "deg"}};
  const std::string finding =
      Format("the Janus pitch term (f1 - f2)/((f1 + f2) tan theta_d) follows the IMU's high-passed pitch with gain %.2f "
             "(correlation %.2f)", gain, correlation);
  if (bins < 100 || std::abs(correlation) < kMinBeamCorrelation) {
    out->push_back(Make(name, CheckStatus::kOk, c.files.ldv,
                        Format("beam order not determinable: too little pitch motion (correlation %.2f)", correlation),
                        values));
  } else if (gain < 0.0) {
    out->push_back(Make(name, CheckStatus::kError, c.files.ldv,
                        finding + ": f1 and f2 swapped? (f1 must be the fore beam, f2 the aft beam)", values));
  } else if (gain < 0.5 || gain > 1.5) {
    out->push_back(Make(name, CheckStatus::kWarning, c.files.ldv,
                        finding + " (expected 1): ldv.design_tilt_deg wrong, or the LDV not rigidly mounted?", values));
  } else {
    out->push_back(Make(name, CheckStatus::kOk, c.files.ldv, finding + ": beam 1 fore, beam 2 aft", values));
  }
}

void CheckDropouts(const Context& c, std::vector<CheckResult>* out) {
  const Dataset& d = *c.dataset;
  const std::string name = "ldv_dropouts";
  if (!std::isfinite(c.ldv_period_s)) {
    out->push_back(Make(name, CheckStatus::kOk, c.files.ldv, "dropouts not determinable: fewer than two LDV rows"));
    return;
  }
  double moving_s = 0;
  long rows = 0, usable = 0;
  for (int k = 0; k < c.grid_size; ++k) {
    if (!c.Moving(k)) continue;
    moving_s += c.grid_dt_s;
    rows += c.ldv_rows[k];
    usable += c.ldv_usable[k];
  }
  long beam1_only_lost = 0, beam2_only_lost = 0;
  if (d.ldv.mode == LdvMode::kFrequencies) {
    for (const LdvSample& s : d.ldv.samples) {
      const int k = c.GridIndex(s.time_s);
      if (k < 0 || k >= c.grid_size || !c.Moving(k)) continue;
      if (s.f1_hz <= 0.0 && s.f2_hz > 0.0) ++beam1_only_lost;
      if (s.f2_hz <= 0.0 && s.f1_hz > 0.0) ++beam2_only_lost;
    }
  }
  if (moving_s <= 0.0) {
    out->push_back(Make(name, CheckStatus::kOk, c.files.ldv, "dropouts not determinable: the DGPS shows no motion"));
    return;
  }
  const double expected = moving_s / c.ldv_period_s;
  const double lost = std::clamp(1.0 - usable / expected, 0.0, 1.0);
  const double missing = std::clamp(1.0 - rows / expected, 0.0, 1.0);
  std::vector<CheckValue> values = {{"lost_fraction", lost, "-"},
                                    {"rows_missing_fraction", missing, "-"},
                                    {"beam1_only_lost", beam1_only_lost / expected, "-"},
                                    {"beam2_only_lost", beam2_only_lost / expected, "-"},
                                    {"moving_time", moving_s, "s"}};
  const std::string finding =
      Format("%.1f %% of the %.0f s moving without a usable LDV sample (rows missing %.1f %%, beam 1 alone lost %.2f %%, "
             "beam 2 alone %.2f %%)",
             100.0 * lost, moving_s, 100.0 * missing, 100.0 * beam1_only_lost / expected, 100.0 * beam2_only_lost / expected);
  if (lost <= kMaxDropoutFraction) {
    out->push_back(Make(name, CheckStatus::kOk, c.files.ldv, finding, values));
  } else {
    out->push_back(Make(name, CheckStatus::kWarning, c.files.ldv,
                        finding + ": the calibration loses that share of the LDV (wet road, dirty window, logger?)", values));
  }
}

}  // namespace

void CheckLdv(const Context& c, std::vector<CheckResult>* out) {
  CheckSpeedScale(c, out);
  CheckBeamOrder(c, out);
  CheckDropouts(c, out);
}

}  // namespace ldvcal::inspection
