#include "smoother_outputs.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "ldvcal/core/units.h"
#include "ldvcal/estimation/beam_tilt_check.h"
#include "ldvcal/estimation/residual_whiteness.h"

namespace ldvcal::smoother {

namespace {

void AddParameter(CalibrationResult* r, const std::string& name, double value) {
  CalibrationParameter p;
  p.name = name;
  p.value = value;
  p.sigma = std::numeric_limits<double>::quiet_NaN();
  r->parameters.push_back(p);
}

/// The observability verdicts (no covariance, sigma above the threshold, or an LDV pair
/// correlated to ~1; an IMU scale factor left at its prior), each warning naming the parameter,
/// the reason and its sigma, for the CLI to print as it is.
void MarkObservability(const SmootherOptions& o, const std::vector<std::string>& kinds,
                       const std::vector<double>& prior_ppm, size_t num_ldv_params, bool have_cov,
                       bool optional_dropped, CalibrationResult* result) {
  CalibrationResult& res = *result;
  const size_t m = res.parameters.size();
  auto unit_of = [](const std::string& kind) {
    return kind == "angle" ? std::string("deg") : kind == "length" ? std::string("m") : kind == "time" ? std::string("s") : std::string();
  };
  char buf[256];
  // An IMU scale factor whose sigma stays above this share of its prior's is not determined by
  // the drive (a nuisance parameter: flagged, one summary line, not a warning each).
  constexpr double kScaleDeterminedFraction = 0.9;
  std::string undetermined_scales;
  for (size_t i = 0; i < m; ++i) {
    CalibrationParameter& p = res.parameters[i];
    if (kinds[i] == "scale") {
      p.observable = have_cov && std::isfinite(p.sigma) && p.sigma < kScaleDeterminedFraction * prior_ppm[i];
      if (!p.observable) undetermined_scales += (undetermined_scales.empty() ? "" : ", ") + p.name;
      continue;
    }
    const bool optional = p.name != "heading_misalignment_deg" && p.name != "tilt_error_deg" && kinds[i] != "bias";
    std::string reason;
    if (have_cov && optional && optional_dropped) {
      reason = "the covariance is rank deficient with it: no sigma";
    } else if (!have_cov || !std::isfinite(p.sigma)) {
      reason = "no covariance (rank deficient)";
    } else if (kinds[i] == "angle" && p.sigma > o.max_observable_sigma_deg) {
      std::snprintf(buf, sizeof(buf), "sigma %.3g deg > max_observable_sigma_deg %.3g", p.sigma, o.max_observable_sigma_deg);
      reason = buf;
    } else if (kinds[i] == "length" && p.sigma > o.max_observable_sigma_m) {
      std::snprintf(buf, sizeof(buf), "sigma %.3g m > max_observable_sigma_m %.3g", p.sigma, o.max_observable_sigma_m);
      reason = buf;
    } else if (kinds[i] == "time" && p.sigma > o.max_observable_sigma_s) {
      std::snprintf(buf, sizeof(buf), "sigma %.3g s > max_observable_sigma_s %.3g", p.sigma, o.max_observable_sigma_s);
      reason = buf;
    }
    if (reason.empty() && i < num_ldv_params) {
      for (size_t j = 0; j < num_ldv_params; ++j) {
        if (j == i) continue;
        // beam1/beam2 share the mean tilt by construction; compare only independent parameters.
        const bool beams = (p.name.rfind("tilt_error", 0) == 0) && (res.parameters[j].name.rfind("tilt_error", 0) == 0);
        if (beams) continue;
        const double rho = res.covariance(i, j) / (p.sigma * res.parameters[j].sigma);
        if (std::abs(rho) > o.max_abs_correlation) {
          std::snprintf(buf, sizeof(buf), "correlation %.5f with %s beyond max_abs_correlation %.4g", rho,
                        res.parameters[j].name.c_str(), o.max_abs_correlation);
          reason = buf;
          break;
        }
      }
    }
    if (!reason.empty()) {
      p.observable = false;
      std::snprintf(buf, sizeof(buf), "; sigma %.3g %s", p.sigma, unit_of(kinds[i]).c_str());
      res.warnings.push_back("smoother: " + p.name + " is not observable from this drive (" + reason +
                             (std::isfinite(p.sigma) && reason.rfind("sigma", 0) != 0 ? std::string(buf) : std::string()) +
                             ")");
    }
  }

  if (!undetermined_scales.empty()) {
    res.warnings.push_back("smoother: the drive does not determine these IMU scale factors beyond their prior "
                           "(sigma >= 90 % of the declared one): " + undetermined_scales);
  }

}

}  // namespace

void WriteParameters(const Parameters& x, const SmootherOptions& o, const StaticCovariance& sc, CalibrationResult* res_out) {
  CalibrationResult& res = *res_out;
  const int dim = sc.dim;
  const bool have_cov = sc.ok;
  const bool optional_dropped = sc.optional_dropped;
  const Eigen::MatrixXd& cov = sc.covariance;
  const std::string& covariance_message = sc.message;
  // The drive's static biases (constant, or the turn-on bias of a wander) are reported.
  const double* gyro_static = x.GyroStatic();
  const double* accel_static = x.AccelStatic();
  const bool const_bias = gyro_static != nullptr && accel_static != nullptr;
  // ---- Output parameters (SPEC §5 names, degrees) and their covariance. ----
  std::vector<Eigen::RowVectorXd> rows;  // d(output)/d(stacked ambient vector)
  std::vector<std::string> kinds;        // "angle", "length", "bias"
  auto add = [&](const std::string& name, double value, const Eigen::RowVectorXd& row, const std::string& kind) {
    AddParameter(&res, name, value);
    rows.push_back(row);
    kinds.push_back(kind);
  };
  auto unit_row = [&](int index, double scale) {
    Eigen::RowVectorXd r = Eigen::RowVectorXd::Zero(dim);
    r(index) = scale;
    return r;
  };
  add("heading_misalignment_deg", x.misalignment[0] * kRadToDeg, unit_row(0, kRadToDeg), "angle");
  add("tilt_error_deg", x.tilt[0] * kRadToDeg, unit_row(3, kRadToDeg), "angle");
  if (o.estimate_pitch_misalignment) {
    add("pitch_misalignment_deg", x.misalignment[1] * kRadToDeg, unit_row(1, kRadToDeg), "angle");
  }
  if (o.estimate_beam_tilts) {
    add("tilt_error_beam1_deg", (x.tilt[0] + x.tilt[1]) * kRadToDeg, unit_row(3, kRadToDeg) + unit_row(4, kRadToDeg),
        "angle");
    add("tilt_error_beam2_deg", (x.tilt[0] - x.tilt[1]) * kRadToDeg, unit_row(3, kRadToDeg) - unit_row(4, kRadToDeg),
        "angle");
  }
  int next = 5;
  if (o.estimate_lever_arm) {
    const char* axes[3] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) {
      add(std::string("ldv_lever_arm_") + axes[i] + "_m", x.lever[i], unit_row(next + i, 1.0), "length");
    }
    next += 3;
  }
  if (o.estimate_ldv_time_offset) {
    add("ldv_time_offset_s", x.time_offset[0], unit_row(next, 1.0), "time");
    next += 1;
  }
  const size_t num_ldv_params = res.parameters.size();
  if (const_bias) {
    const char* axes[3] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) {
      add(std::string("gyro_bias_") + axes[i] + "_dph", gyro_static[i] / kDphToRadps, unit_row(next + i, 1.0 / kDphToRadps),
          "bias");
    }
    for (int i = 0; i < 3; ++i) {
      add(std::string("accel_bias_") + axes[i] + "_ug", accel_static[i] / kMicroGToMps2,
          unit_row(next + 3 + i, 1.0 / kMicroGToMps2), "bias");
    }
    next += 6;
  }
  // IMU scale factors (ppm), where estimated; their prior sigma for the observability verdict.
  std::vector<double> prior_ppm(res.parameters.size(), 0.0);
  const struct {
    const char* name;
    bool on;
    const std::array<double, 3>* s;
    double prior;
  } scales[2] = {{"gyro_scale_factor_", x.scale_factors && x.sg_prior_sigma > 0.0, &x.sg, x.sg_prior_sigma},
                 {"accel_scale_factor_", x.scale_factors && x.sa_prior_sigma > 0.0, &x.sa, x.sa_prior_sigma}};
  for (const auto& sc_block : scales) {
    if (!sc_block.on) continue;
    const char* axes[3] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) {
      add(std::string(sc_block.name) + axes[i] + "_ppm", (*sc_block.s)[i] / kPpm, unit_row(next + i, 1.0 / kPpm),
          "scale");
      prior_ppm.push_back(sc_block.prior / kPpm);
    }
    next += 3;
  }
  const size_t m = res.parameters.size();
  Eigen::MatrixXd A(m, dim);
  for (size_t i = 0; i < m; ++i) A.row(i) = rows[i];
  for (const auto& p : res.parameters) res.covariance_names.push_back(p.name);
  if (have_cov) {
    res.covariance = A * cov * A.transpose();
    for (size_t i = 0; i < m; ++i) res.parameters[i].sigma = std::sqrt(std::max(0.0, res.covariance(i, i)));
    if (optional_dropped) {
      // Held for the covariance only: they have no sigma (not the 0 of a constant block).
      for (size_t i = 0; i < m; ++i) {
        const std::string& name = res.parameters[i].name;
        if (name == "heading_misalignment_deg" || name == "tilt_error_deg" || kinds[i] == "bias" ||
            kinds[i] == "scale") {
          continue;
        }
        res.parameters[i].sigma = std::numeric_limits<double>::quiet_NaN();
        res.covariance.row(i).setConstant(std::numeric_limits<double>::quiet_NaN());
        res.covariance.col(i).setConstant(std::numeric_limits<double>::quiet_NaN());
      }
    }
  } else {
    res.covariance = Eigen::MatrixXd::Constant(m, m, std::numeric_limits<double>::quiet_NaN());
    res.warnings.push_back("smoother: the covariance is rank deficient (" + covariance_message + "); no sigma is reported");
  }
  MarkObservability(o, kinds, prior_ppm, num_ldv_params, have_cov, optional_dropped, &res);

  res.calibration.heading_misalignment_rad = x.misalignment[0];
  res.calibration.pitch_misalignment_rad = x.misalignment[1];
  res.calibration.roll_misalignment_rad = x.misalignment[2];
  res.calibration.tilt_error_beam1_rad = x.tilt[0] + x.tilt[1];
  res.calibration.tilt_error_beam2_rad = x.tilt[0] - x.tilt[1];
  res.calibration.lever_arm_b_m = Vec(x.lever);
  res.calibration.time_offset_s = x.time_offset[0];
}

namespace {

std::string Format(const char* format, double a, double b = 0.0, double c = 0.0) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), format, a, b, c);
  return buf;
}

std::string Vector_m(const Eigen::Vector3d& v) { return Format("[%.4g, %.4g, %.4g] m", v.x(), v.y(), v.z()); }

// The bias model of one sensor, as Parameters resolved it from the options and dataset.yaml.
std::string BiasAssumption(const char* sensor, bool wander, size_t blocks, double prior_sigma, const char* unit,
                           bool prior) {
  std::string text = std::string(sensor) + " bias: ";
  if (wander) {
    text += "turn-on bias plus a first-order Gauss-Markov wander (dataset.yaml bias instability)";
  } else if (blocks == 1) {
    text += "one constant (turn-on) bias for the whole drive";
  } else {
    text += "a random walk between nodes (bias_model random_walk)";
  }
  if (prior) text += Format(", zero-mean prior of 1-sigma %.4g ", prior_sigma) + unit + " (dataset.yaml)";
  return text;
}

}  // namespace

void WriteAssumptions(const Dataset& d, const SmootherOptions& o, const Parameters& x, CalibrationResult* res) {
  std::vector<std::string>& a = res->assumptions;
  const bool frequencies = d.ldv.mode == LdvMode::kFrequencies;
  // The LDV's geometry (docs/smoother.md §8.2): the beams' directions in b are fixed by heading,
  // roll, the mean tilt and the bisector pitch p - h.
  if (!o.estimate_beam_tilts) {
    if (o.estimate_pitch_misalignment && frequencies) {
      a.push_back("equal beam tilt errors (tilt_error_beam1 = tilt_error_beam2 = tilt_error_deg): the beams "
                  "determine only their bisector's pitch p - (tilt_error_beam1 - tilt_error_beam2)/2, reported "
                  "as pitch_misalignment_deg (docs/smoother.md 8.2)");
      res->identified_as["pitch_misalignment_deg"] =
          "pitch_misalignment_deg - (tilt_error_beam1_deg - tilt_error_beam2_deg)/2: the pitch of the beams' "
          "bisector in the IMU frame; the LDV's pitch misalignment only if the beam tilts are equal";
    } else {
      a.push_back("equal beam tilt errors (tilt_error_beam1 = tilt_error_beam2 = tilt_error_deg)");
    }
  }
  if (!o.estimate_pitch_misalignment) {
    a.push_back(Format("pitch misalignment held at %.4g deg (estimate.pitch_misalignment off)",
                       x.misalignment[1] * kRadToDeg));
  }
  a.push_back(Format("roll misalignment held at %.4g deg (not estimated: the beams lie in the Y-Z plane of m "
                     "and see it only to second order)",
                     x.misalignment[2] * kRadToDeg));
  a.push_back(Format("no side-slip: the vehicle moves along Y_m (1-sigma %.3g m/s per LDV epoch), so "
                     "heading_misalignment_deg is the direction of travel in the IMU frame",
                     o.side_slip_sigma_mps));
  a.push_back(Format("LDV wavelength %.6g nm and design tilt %.6g deg as given: an error in either shows as "
                     "tilt_error_deg (the speed scale)",
                     d.config.ldv.wavelength_m * 1e9, d.config.ldv.design_tilt_rad * kRadToDeg));
  if (!o.estimate_lever_arm) {
    a.push_back("LDV lever arm held at " + Vector_m(Vec(x.lever)) + " in b (given, not estimated)");
  }
  a.push_back("DGPS antenna lever arm held at " + Vector_m(d.config.gnss.lever_arm_b_m) + " in b (given, not estimated)");
  if (!o.estimate_ldv_time_offset) {
    a.push_back(Format("LDV time offset held at %.4g s (not estimated)", x.time_offset[0]));
  }
  a.push_back(BiasAssumption("gyro", x.gyro_wander, x.bg.size(), d.config.imu.gyro_bias_radps / kDphToRadps, "deg/h",
                             o.use_bias_prior));
  a.push_back(BiasAssumption("accelerometer", x.accel_wander, x.ba.size(),
                             d.config.imu.accel_bias_mps2 / kMicroGToMps2, "micro-g", o.use_bias_prior));
  const struct {
    const char* sensor;
    double prior;
    bool loose;
  } scales[2] = {{"gyro", x.sg_prior_sigma, x.sg_prior_loose}, {"accelerometer", x.sa_prior_sigma, x.sa_prior_loose}};
  for (const auto& sc : scales) {
    if (sc.loose) {
      a.push_back(std::string(sc.sensor) +
                  Format(" scale factors not declared in dataset.yaml: estimated with a loose zero-mean prior of "
                         "1-sigma %.4g ppm (smoother.unknown_scale_factor_prior_ppm)",
                         sc.prior / kPpm));
    } else if (x.scale_factors && sc.prior > 0.0) {
      a.push_back(std::string(sc.sensor) + Format(" scale factors estimated with a zero-mean prior of 1-sigma %.4g ppm "
                                                  "(dataset.yaml)",
                                                  sc.prior / kPpm));
    } else {
      a.push_back(std::string(sc.sensor) + " scale factors 0 (" +
                  (o.estimate_scale_factors ? "not declared in dataset.yaml" : "estimate.scale_factors off") + ")");
    }
  }
}

void ApplyBeamTiltCheck(const Dataset& d, const SmootherOptions& o, CalibrationResult* res) {
  const BeamTiltCheck check = CheckBeamTilts(d.ldv, d.config.ldv.wavelength_m, d.config.ldv.design_tilt_rad,
                                             res->calibration.mean_tilt_error_rad(), o.beam_tilt_check);
  if (!check.available) return;
  res->summary["beam_tilt_check_half_difference_deg"] = check.half_difference_rad * kRadToDeg;
  res->summary["beam_tilt_check_sigma_deg"] = check.sigma_rad * kRadToDeg;
  res->summary["beam_tilt_check_samples"] = check.samples;
  // With the beam tilts estimated the smoother already reports the pair unobservable; the numbers
  // are in summary.
  if (!check.unequal || o.estimate_beam_tilts) return;
  const double h_deg = check.half_difference_rad * kRadToDeg;
  const double mean_deg = res->calibration.mean_tilt_error_rad() * kRadToDeg;
  std::string text = "smoother: " + UnequalTiltsMessage(check);
  CalibrationParameter* pitch = nullptr;
  for (auto& p : res->parameters) {
    if (p.name == "pitch_misalignment_deg") pitch = &p;
  }
  if (pitch != nullptr) {
    pitch->observable = false;
    text += Format(". pitch_misalignment_deg (%.5g deg) is the beams' bisector pitch, not the LDV's pitch; if the "
                   "vehicle travels along Y_m on average, the pitch misalignment is %.4g deg",
                   pitch->value, pitch->value + h_deg) +
            Format(" and the tilt errors %.4g (fore) and %.4g (aft) deg", mean_deg + h_deg, mean_deg - h_deg);
  } else {
    text += Format(". tilt_error_deg is their mean; if the vehicle travels along Y_m on average the tilt errors are "
                   "%.4g (fore) and %.4g (aft) deg",
                   mean_deg + h_deg, mean_deg - h_deg);
  }
  res->warnings.push_back(text);
}

std::vector<SensorResidualStatistics> ResidualStatistics(const BuiltProblem& built, const Dataset& d) {
  const ceres::Problem& P = *built.problem;
  auto accumulate = [](SensorResidualStatistics* s, double raw, double normalised) {
    s->rms_raw += raw * raw;
    s->rms_normalised += normalised * normalised;
    s->max_abs_normalised = std::max(s->max_abs_normalised, std::abs(normalised));
  };
  SensorResidualStatistics imu_rot{"imu_rotation", "rad"}, imu_vel{"imu_velocity", "m/s"}, imu_pos{"imu_position", "m"};
  for (const auto& f : built.imu) {
    double white[9];
    double cost = 0.0;
    P.EvaluateResidualBlock(f.id, false, &cost, white, nullptr);
    const Eigen::Matrix<double, 9, 1> raw = f.factor->RawResidual(f.blocks.data());
    for (int i = 0; i < 9; ++i) {
      SensorResidualStatistics* s = i < 3 ? &imu_rot : (i < 6 ? &imu_vel : &imu_pos);
      accumulate(s, raw(i), white[i]);
    }
  }
  for (auto* s : {&imu_rot, &imu_vel, &imu_pos}) s->count = static_cast<int>(built.imu.size());
  SensorResidualStatistics ldv_stats{"ldv", d.ldv.mode == LdvMode::kFrequencies ? "Hz" : "m/s"};
  SensorResidualStatistics lateral_stats{"ldv_lateral", "m/s"};
  int ldv_components = 0;
  for (const auto& l : built.ldv) {
    double white[3] = {0.0, 0.0, 0.0};
    double cost = 0.0;
    P.EvaluateResidualBlock(l.id, false, &cost, white, nullptr);
    for (int i = 0; i < l.n_res; ++i) {
      // Only the measured quantities; the lateral pseudo-measurement goes to ldv_lateral.
      if (l.sigma_mean[i] <= 0.0 || i == l.n_res - 1) continue;
      accumulate(&ldv_stats, white[i] * l.sigma_mean[i], white[i]);
      ++ldv_components;
    }
    const int lat = l.n_res - 1;
    if (l.sigma_mean[lat] > 0.0) accumulate(&lateral_stats, white[lat] * l.sigma_mean[lat], white[lat]);
  }
  lateral_stats.count = static_cast<int>(built.ldv.size());
  ldv_stats.count = static_cast<int>(built.ldv.size());
  SensorResidualStatistics gnss_stats{"gnss", "m"};
  for (const auto& g : built.gnss) {
    for (size_t f = 0; f < g.fixes.size(); ++f) {
      const Eigen::Vector3d white = g.factor->RawResidual(f, g.blocks.data());
      for (int i = 0; i < 3; ++i) accumulate(&gnss_stats, white(i) * g.WhiteSigma(f, d)(i), white(i));
    }
  }
  gnss_stats.count = built.gnss_fixes;
  auto finish = [](SensorResidualStatistics* s, int components) {
    if (components == 0) return;
    s->rms_raw = std::sqrt(s->rms_raw / components);
    s->rms_normalised = std::sqrt(s->rms_normalised / components);
  };
  for (auto* s : {&imu_rot, &imu_vel, &imu_pos}) finish(s, 3 * s->count);
  finish(&ldv_stats, ldv_components);
  finish(&lateral_stats, lateral_stats.count);
  finish(&gnss_stats, 3 * gnss_stats.count);
  return {imu_rot, imu_vel, imu_pos, ldv_stats, lateral_stats, gnss_stats};
}

namespace {

/// TestWhiteness with the series' own scale: normalised residuals of RMS r whose mean's variance
/// is n / n_eff times the white one make a sigma optimistic by r sqrt(n / n_eff), not by
/// sqrt(n / n_eff) alone; a series far below its sigma (noise-free data, a pessimistic sigma)
/// cannot make it optimistic however correlated it is.
ResidualWhiteness TestScaledWhiteness(const std::string& name, const std::vector<double>& t,
                                      const std::vector<double>& values) {
  const WhitenessOptions options;
  ResidualWhiteness w = TestWhiteness(name, t, values, options);
  double sum2 = 0.0;
  for (double v : values) sum2 += v * v;
  const double rms = values.empty() ? 1.0 : std::sqrt(sum2 / double(values.size()));
  w.sigma_optimism_factor = std::max(1.0, rms * w.sigma_optimism_factor);
  w.white = w.sigma_optimism_factor <= options.optimism_threshold;
  return w;
}

}  // namespace

std::vector<ResidualWhiteness> ResidualWhitenessTests(const BuiltProblem& built, const NodeLayout& layout,
                                                      const Dataset& d) {
  std::vector<ResidualWhiteness> out;
  // DGPS: the whitened residual of each used fix (with the modelled correlated error removed),
  // per ENU axis, in time order (the blocks are in node order, the fixes in time order).
  std::vector<double> t_gnss;
  std::vector<double> gnss[3];
  for (const auto& g : built.gnss) {
    for (size_t f = 0; f < g.fixes.size(); ++f) {
      const Eigen::Vector3d white = g.factor->RawResidual(f, g.blocks.data());
      t_gnss.push_back(d.gnss[g.fixes[f]].time_s);
      for (int i = 0; i < 3; ++i) gnss[i].push_back(white(i));
    }
  }
  const char* axes[3] = {"gnss_east", "gnss_north", "gnss_up"};
  for (int i = 0; i < 3; ++i) {
    if (t_gnss.size() > 2) out.push_back(TestScaledWhiteness(axes[i], t_gnss, gnss[i]));
  }
  // LDV: the whitened interval-mean residual of each beam (or of the speed), at node k.
  const ceres::Problem& P = *built.problem;
  std::vector<double> t_ldv[2], ldv[2];
  for (const auto& l : built.ldv) {
    double white[3] = {0.0, 0.0, 0.0};
    double cost = 0.0;
    P.EvaluateResidualBlock(l.id, false, &cost, white, nullptr);
    for (int i = 0; i + 1 < l.n_res && i < 2; ++i) {
      if (l.sigma_mean[i] <= 0.0) continue;
      t_ldv[i].push_back(layout.time_s[l.node]);
      ldv[i].push_back(white[i]);
    }
  }
  const bool speed = d.ldv.mode == LdvMode::kCombinedSpeed;
  const char* beams[2] = {speed ? "ldv_speed" : "ldv_beam1", "ldv_beam2"};
  for (int i = 0; i < 2; ++i) {
    if (t_ldv[i].size() > 2) out.push_back(TestScaledWhiteness(beams[i], t_ldv[i], ldv[i]));
  }
  return out;
}

}  // namespace ldvcal::smoother
