// The calibrate configuration file (docs/configuration.md). One table lists every key with its
// unit, its parser (file unit -> SI, range checked) and its formatter (SI -> file unit); the
// reader, the key list and the echo all walk that table, so that no key can be parsed without
// being echoed or documented in the list.

#include "ldvcal/config/calibrate_config.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"

namespace ldvcal {

SmootherOptions CalibrateSmootherDefaults() {
  SmootherOptions options;
  options.initialization = SmootherInitialization::kKalmanFilter;
  return options;
}

bool CalibrateConfig::IsValid(std::string* why) const {
  std::string reason;
  if (!smoother.IsValid(&reason)) {
    if (why != nullptr) *why = "smoother: " + reason;
    return false;
  }
  if (!kalman.IsValid(&reason)) {
    if (why != nullptr) *why = "kf: " + reason;
    return false;
  }
  return true;
}

namespace {

// Upper limit of smoother.node_interval_s (SmootherOptions::IsValid: the preintegration's
// first-order bias Jacobians are accurate over at most 10 s, docs/smoother.md).
constexpr double kMaxNodeIntervalS = 10.0;
// parts per million -> fraction (noise.*_scale_factor_ppm, as dataset.yaml's keys).
constexpr double kPpmToFraction = 1e-6;
// The echo of an optional error process that neither the dataset nor the file gives.
constexpr const char* kUnknown = "unknown";
// The echo of an optional bound that is not set (noise.gnss_sigma_floor_enu_m).
constexpr const char* kNone = "none";

std::string FormatNumber(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.10g", value);
  return buffer;
}

std::string FormatVector(const Eigen::Vector3d& v) {
  return "[" + FormatNumber(v.x()) + ", " + FormatNumber(v.y()) + ", " + FormatNumber(v.z()) + "]";
}

std::string FormatBool(bool value) { return value ? "true" : "false"; }

long LineOf(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? mark.line + 1 : 1;
}

// Typed, range-checked values of one file; every error names the file and the line.
class Reader {
 public:
  explicit Reader(const std::string& source) : source_(source) {}

  InputError Error(const YAML::Node& node, const std::string& problem) const {
    return InputError::At(source_, LineOf(node), problem);
  }

  double Number(const YAML::Node& value, const std::string& key) const {
    if (!value.IsScalar()) throw Error(value, key + " must be a number");
    const std::string& text = value.Scalar();
    errno = 0;
    char* end = nullptr;
    const double number = std::strtod(text.c_str(), &end);
    if (text.empty() || end == text.c_str() || *end != '\0' || errno == ERANGE) {
      throw Error(value, key + " must be a number, found '" + text + "'");
    }
    if (!std::isfinite(number)) throw Error(value, key + " must be finite, found '" + text + "'");
    return number;
  }

  // A number in (low, high] or (low, +inf) (low_open) / [low, ...) (!low_open).
  double Ranged(const YAML::Node& value, const std::string& key, double low, bool low_open,
                double high = HUGE_VAL) const {
    const double number = Number(value, key);
    const bool above = low_open ? number > low : number >= low;
    if (!above || number > high) {
      std::string range = std::string(low_open ? "(" : "[") + FormatNumber(low) + ", " +
                          (std::isinf(high) ? std::string("inf)") : FormatNumber(high) + "]");
      throw Error(value, key + " must be in " + range + ", found " + FormatNumber(number));
    }
    return number;
  }

  double Positive(const YAML::Node& value, const std::string& key) const {
    return Ranged(value, key, 0.0, /*low_open=*/true);
  }

  double NonNegative(const YAML::Node& value, const std::string& key) const {
    return Ranged(value, key, 0.0, /*low_open=*/false);
  }

  int Integer(const YAML::Node& value, const std::string& key, int low) const {
    const double number = Number(value, key);
    if (number != std::floor(number) || number < low || number > 1e9) {
      throw Error(value, key + " must be a whole number >= " + std::to_string(low) + ", found '" +
                             value.Scalar() + "'");
    }
    return static_cast<int>(number);
  }

  bool Flag(const YAML::Node& value, const std::string& key) const {
    if (value.IsScalar() && value.Scalar() == "true") return true;
    if (value.IsScalar() && value.Scalar() == "false") return false;
    throw Error(value, key + " must be true or false, found " + Quoted(value));
  }

  // One of `names`; returns its index.
  int Choice(const YAML::Node& value, const std::string& key, const std::vector<std::string>& names) const {
    if (value.IsScalar()) {
      for (size_t i = 0; i < names.size(); ++i) {
        if (value.Scalar() == names[i]) return static_cast<int>(i);
      }
    }
    std::string list;
    for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
    throw Error(value, key + " must be one of " + list + ", found " + Quoted(value));
  }

  Eigen::Vector3d Vector3(const YAML::Node& value, const std::string& key, bool positive,
                          bool non_negative = false) const {
    if (!value.IsSequence() || value.size() != 3) {
      throw Error(value, key + " must be a list of 3 numbers, e.g. [0, 0.8, -0.3]");
    }
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) {
      const std::string element = key + "[" + std::to_string(i) + "]";
      v[i] = positive       ? Positive(value[i], element)
             : non_negative ? NonNegative(value[i], element)
                            : Number(value[i], element);
    }
    return v;
  }

 private:
  static std::string Quoted(const YAML::Node& value) {
    return value.IsScalar() ? "'" + value.Scalar() + "'" : std::string("a non-scalar value");
  }
  const std::string& source_;
};

using Parse = std::function<void(const Reader&, const YAML::Node&, const std::string&, CalibrateConfig*)>;
// The effective value in the file's unit; `dataset` is the dataset's sensor description.
using Format = std::function<std::string(const CalibrateConfig&, const SensorConfig&)>;

struct KeySpec {
  const char* key;
  const char* unit;
  Parse parse;
  Format format;
  // For the `noise` and `lever_arms` keys: true when the configuration overrides the dataset.
  std::function<bool(const CalibrateConfig&)> overrides_dataset;
};

const std::vector<std::string> kInitializationNames = {"kf", "dgps"};
const std::vector<std::string> kBiasModelNames = {"constant", "random_walk", "gauss_markov", "auto"};
const SmootherBiasModel kBiasModels[] = {SmootherBiasModel::kConstant, SmootherBiasModel::kRandomWalk,
                                         SmootherBiasModel::kGaussMarkov, SmootherBiasModel::kAuto};
const std::vector<std::string> kLossNames = {"none", "huber", "cauchy"};
const std::vector<std::string> kGnssModelNames = {"white", "gauss_markov", "auto"};

// The table. The order is docs/configuration.md's.
const std::vector<KeySpec>& Specs() {
  static const std::vector<KeySpec> specs = [] {
    std::vector<KeySpec> s;
    auto flag = [&s](const char* key, bool SmootherOptions::*field) {
      s.push_back({key, "-",
                   [field](const Reader& r, const YAML::Node& v, const std::string& k, CalibrateConfig* c) {
                     c->smoother.*field = r.Flag(v, k);
                   },
                   [field](const CalibrateConfig& c, const SensorConfig&) { return FormatBool(c.smoother.*field); },
                   nullptr});
    };
    // estimate: what the smoother estimates besides the heading misalignment and the mean tilt
    // error (always estimated).
    flag("estimate.pitch_misalignment", &SmootherOptions::estimate_pitch_misalignment);
    flag("estimate.beam_tilts", &SmootherOptions::estimate_beam_tilts);
    flag("estimate.lever_arm", &SmootherOptions::estimate_lever_arm);
    flag("estimate.ldv_time_offset", &SmootherOptions::estimate_ldv_time_offset);

    // A positive SI number of the smoother (or filter) stored with a scale from the file unit.
    auto smoother_number = [&s](const char* key, const char* unit, double SmootherOptions::*field, double scale,
                                double high) {
      s.push_back({key, unit,
                   [field, scale, high](const Reader& r, const YAML::Node& v, const std::string& k, CalibrateConfig* c) {
                     c->smoother.*field = r.Ranged(v, k, 0.0, true, high) * scale;
                   },
                   [field, scale](const CalibrateConfig& c, const SensorConfig&) {
                     return FormatNumber(c.smoother.*field / scale);
                   },
                   nullptr});
    };
    auto smoother_integer = [&s](const char* key, int SmootherOptions::*field, int low) {
      s.push_back({key, "-",
                   [field, low](const Reader& r, const YAML::Node& v, const std::string& k, CalibrateConfig* c) {
                     c->smoother.*field = r.Integer(v, k, low);
                   },
                   [field](const CalibrateConfig& c, const SensorConfig&) { return std::to_string(c.smoother.*field); },
                   nullptr});
    };
    smoother_number("smoother.node_interval_s", "s", &SmootherOptions::node_interval_s, 1.0, kMaxNodeIntervalS);
    s.push_back({"smoother.initialization", "-",
                 [](const Reader& r, const YAML::Node& v, const std::string& k, CalibrateConfig* c) {
                   c->smoother.initialization = r.Choice(v, k, kInitializationNames) == 0
                                                    ? SmootherInitialization::kKalmanFilter
                                                    : SmootherInitialization::kDgpsMechanization;
                 },
                 [](const CalibrateConfig& c, const SensorConfig&) {
                   return kInitializationNames[c.smoother.initialization == SmootherInitialization::kKalmanFilter ? 0 : 1];
                 },
                 nullptr});
    s.push_back({"smoother.bias_model", "-",
                 [](const Reader& r, const YAML::Node& v, const std::string& k, CalibrateConfig* c) {
                   c->smoother.bias_model = kBiasModels[r.Choice(v, k, kBiasModelNames)];
                 },
                 [](const CalibrateConfig& c, const SensorConfig&) {
                   size_t i = 0;
                   while (kBiasModels[i] != c.smoother.bias_model) ++i;
                   return kBiasModelNames[i];
                 },
                 nullptr});
    smoother_number("smoother.bias_wander_test_level", "-", &SmootherOptions::bias_wander_test_level, 1.0, 0.5);
    smoother_number("smoother.bias_wander_tau_s", "s", &SmootherOptions::bias_wander_default_tau_s, 1.0, HUGE_VAL);
    flag("smoother.wander_sigma_uncertainty", &SmootherOptions::wander_sigma_uncertainty);
    smoother_number("smoother.gyro_bias_random_walk_radps_per_sqrts", "rad/s/sqrt(s)",
                    &SmootherOptions::gyro_bias_random_walk_radpsps, 1.0, HUGE_VAL);
    smoother_number("smoother.accel_bias_random_walk_mps2_per_sqrts", "m/s^2/sqrt(s)",
                    &SmootherOptions::accel_bias_random_walk_mpspsps, 1.0, HUGE_VAL);
    flag("smoother.bias_prior", &SmootherOptions::use_bias_prior);
    smoother_number("smoother.side_slip_sigma_mps", "m/s", &SmootherOptions::side_slip_sigma_mps, 1.0, HUGE_VAL);
    // >= 0 (0 switches the unknown scale factors off), so not smoother_number's > 0.
    s.push_back({"smoother.unknown_scale_factor_prior_ppm", "ppm",
                 [](const Reader& r, const YAML::Node& v, const std::string& k, CalibrateConfig* c) {
                   c->smoother.unknown_scale_factor_prior_ppm = r.Ranged(v, k, 0.0, false);
                 },
                 [](const CalibrateConfig& c, const SensorConfig&) {
                   return FormatNumber(c.smoother.unknown_scale_factor_prior_ppm);
                 },
                 nullptr});
    s.push_back({"smoother.robust_loss", "-",
                 [](const Reader& r, const YAML::Node& v, const std::string& k, CalibrateConfig* c) {
                   const RobustLoss losses[] = {RobustLoss::kNone, RobustLoss::kHuber, RobustLoss::kCauchy};
                   c->smoother.gnss_loss = losses[r.Choice(v, k, kLossNames)];
                 },
                 [](const CalibrateConfig& c, const SensorConfig&) {
                   return kLossNames[c.smoother.gnss_loss == RobustLoss::kNone    ? 0
                                     : c.smoother.gnss_loss == RobustLoss::kHuber ? 1
                                                                                  : 2];
                 },
                 nullptr});
    smoother_number("smoother.robust_loss_scale", "sigma", &SmootherOptions::gnss_loss_scale, 1.0, HUGE_VAL);
    s.push_back({"smoother.gnss_error_model", "-",
                 [](const Reader& r, const YAML::Node& v, const std::string& k, CalibrateConfig* c) {
                   const SmootherGnssModel models[] = {SmootherGnssModel::kWhite, SmootherGnssModel::kGaussMarkov,
                                                       SmootherGnssModel::kAuto};
                   c->smoother.gnss_model = models[r.Choice(v, k, kGnssModelNames)];
                 },
                 [](const CalibrateConfig& c, const SensorConfig&) {
                   return kGnssModelNames[c.smoother.gnss_model == SmootherGnssModel::kWhite         ? 0
                                          : c.smoother.gnss_model == SmootherGnssModel::kGaussMarkov ? 1
                                                                                                     : 2];
                 },
                 nullptr});
    smoother_number("smoother.outlier_threshold", "sigma", &SmootherOptions::gnss_outlier_threshold, 1.0, HUGE_VAL);
    smoother_integer("smoother.max_outlier_passes", &SmootherOptions::max_outlier_passes, 1);
    smoother_number("smoother.zero_velocity_sigma_mps", "m/s", &SmootherOptions::zero_velocity_sigma_mps, 1.0,
                    HUGE_VAL);
    smoother_number("smoother.zero_rotation_sigma_rad", "rad", &SmootherOptions::zero_rotation_sigma_rad, 1.0,
                    HUGE_VAL);
    flag("smoother.use_detected_stops", &SmootherOptions::use_detected_stops);
    smoother_integer("smoother.max_iterations", &SmootherOptions::max_iterations, 0);
    smoother_integer("smoother.threads", &SmootherOptions::num_threads, 1);
    smoother_number("smoother.max_observable_sigma_deg", "deg", &SmootherOptions::max_observable_sigma_deg, 1.0,
                    HUGE_VAL);
    smoother_number("smoother.max_observable_sigma_m", "m", &SmootherOptions::max_observable_sigma_m, 1.0, HUGE_VAL);
    smoother_number("smoother.max_abs_correlation", "-", &SmootherOptions::max_abs_correlation, 1.0, 1.0);

    // kf: the paper's filter (methods kf and kf-veldiff, and the smoother's default start).
    auto kf_number = [&s](const char* key, const char* unit, double KalmanOptions::*field, double scale,
                          bool zero_allowed) {
      s.push_back({key, unit,
                   [field, scale, zero_allowed](const Reader& r, const YAML::Node& v, const std::string& k,
                                                CalibrateConfig* c) {
                     c->kalman.*field = r.Ranged(v, k, 0.0, !zero_allowed) * scale;
                   },
                   [field, scale](const CalibrateConfig& c, const SensorConfig&) {
                     return FormatNumber(c.kalman.*field / scale);
                   },
                   nullptr});
    };
    kf_number("kf.update_interval_s", "s", &KalmanOptions::update_interval_s, 1.0, false);
    s.push_back({"kf.dgps_window_samples", "-",
                 [](const Reader& r, const YAML::Node& v, const std::string& k, CalibrateConfig* c) {
                   c->kalman.dgps_window_samples = r.Integer(v, k, 1);
                 },
                 [](const CalibrateConfig& c, const SensorConfig&) { return std::to_string(c.kalman.dgps_window_samples); },
                 nullptr});
    kf_number("kf.initial_heading_misalignment_sigma_deg", "deg", &KalmanOptions::initial_heading_misalignment_sigma_rad,
              kDegToRad, false);
    kf_number("kf.initial_tilt_error_sigma_deg", "deg", &KalmanOptions::initial_tilt_error_sigma_rad, kDegToRad, false);
    kf_number("kf.ldv_cross_track_sigma_mps", "m/s", &KalmanOptions::ldv_cross_track_sigma_mps, 1.0, true);
    kf_number("kf.height_smoothing_window_s", "s", &KalmanOptions::height_smoothing_window_s, 1.0, true);
    s.push_back({"kf.veldiff_use_dgps_position", "-",
                 [](const Reader& r, const YAML::Node& v, const std::string& k, CalibrateConfig* c) {
                   c->kalman.veldiff_use_dgps_position = r.Flag(v, k);
                 },
                 [](const CalibrateConfig& c, const SensorConfig&) { return FormatBool(c.kalman.veldiff_use_dgps_position); },
                 nullptr});
    kf_number("kf.history_interval_s", "s", &KalmanOptions::history_interval_s, 1.0, true);
    // Not the paper's method: ZUPTs in the stops found in the data (KalmanOptions).
    s.push_back({"kf.zupt_at_detected_stops", "-",
                 [](const Reader& r, const YAML::Node& v, const std::string& k, CalibrateConfig* c) {
                   c->kalman.zupt_at_detected_stops = r.Flag(v, k);
                 },
                 [](const CalibrateConfig& c, const SensorConfig&) { return FormatBool(c.kalman.zupt_at_detected_stops); },
                 nullptr});
    kf_number("kf.zupt_sigma_mps", "m/s", &KalmanOptions::zupt_sigma_mps, 1.0, false);

    // joint: several drives in one problem (calibrate DIR1 DIR2 ..., joint_smoother.h).
    s.push_back({"joint.per_drive", "-",
                 [](const Reader& r, const YAML::Node& v, const std::string& k, CalibrateConfig* c) {
                   std::string names;
                   for (int b = 0; b < 4; ++b) names += (b == 0 ? "" : ", ") + std::string(JointBlockName(JointBlock(b)));
                   if (!v.IsSequence()) throw r.Error(v, k + " must be a list of blocks, e.g. [misalignment] (of " + names + ")");
                   c->joint.per_drive.clear();
                   for (size_t i = 0; i < v.size(); ++i) {
                     JointBlock block;
                     if (!v[i].IsScalar() || !JointBlockFromName(v[i].Scalar(), &block)) {
                       throw r.Error(v[i], k + "[" + std::to_string(i) + "] must be one of " + names);
                     }
                     if (std::find(c->joint.per_drive.begin(), c->joint.per_drive.end(), block) != c->joint.per_drive.end()) {
                       throw r.Error(v[i], k + " names " + v[i].Scalar() + " twice");
                     }
                     c->joint.per_drive.push_back(block);
                   }
                 },
                 [](const CalibrateConfig& c, const SensorConfig&) {
                   std::string list;
                   for (JointBlock b : c.joint.per_drive) list += (list.empty() ? "" : ", ") + std::string(JointBlockName(b));
                   return "[" + list + "]";
                 },
                 nullptr});
    s.push_back({"joint.agreement_alpha", "-",
                 [](const Reader& r, const YAML::Node& v, const std::string& k, CalibrateConfig* c) {
                   c->joint.agreement_alpha = r.Ranged(v, k, 0.0, true, 0.5);
                 },
                 [](const CalibrateConfig& c, const SensorConfig&) { return FormatNumber(c.joint.agreement_alpha); },
                 nullptr});

    // noise: overrides of dataset.yaml, same keys and units as there (SPEC §3).
    auto noise = [&s](const char* key, const char* unit, std::optional<double> SensorOverrides::*field, double scale,
                      std::function<double(const SensorConfig&)> dataset_value) {
      s.push_back({key, unit,
                   [field, scale](const Reader& r, const YAML::Node& v, const std::string& k, CalibrateConfig* c) {
                     c->overrides.*field = r.Positive(v, k) * scale;
                   },
                   [field, scale, dataset_value](const CalibrateConfig& c, const SensorConfig& d) {
                     return FormatNumber((c.overrides.*field ? *(c.overrides.*field) : dataset_value(d)) / scale);
                   },
                   [field](const CalibrateConfig& c) { return (c.overrides.*field).has_value(); }});
    };
    noise("noise.gyro_bias_dph", "deg/h", &SensorOverrides::gyro_bias_radps, kDphToRadps,
          [](const SensorConfig& d) { return d.imu.gyro_bias_radps; });
    noise("noise.gyro_arw_dpsh", "deg/sqrt(h)", &SensorOverrides::gyro_arw_radpsqrts, kDpshToRadpss,
          [](const SensorConfig& d) { return d.imu.gyro_arw_radpsqrts; });
    noise("noise.accel_bias_ug", "micro-g", &SensorOverrides::accel_bias_mps2, kMicroGToMps2,
          [](const SensorConfig& d) { return d.imu.accel_bias_mps2; });
    noise("noise.accel_vrw_ugpsHz", "micro-g/sqrt(Hz)", &SensorOverrides::accel_vrw_mpspsqrts, kUgpsHzToMpsps,
          [](const SensorConfig& d) { return d.imu.accel_vrw_mpspsqrts; });
    noise("noise.ldv_velocity_noise_mps", "m/s", &SensorOverrides::ldv_velocity_noise_mps, 1.0,
          [](const SensorConfig& d) { return d.ldv.velocity_noise_mps; });
    auto vector = [&s](const char* key, std::optional<Eigen::Vector3d> SensorOverrides::*field, bool positive,
                       std::function<Eigen::Vector3d(const SensorConfig&)> dataset_value) {
      s.push_back({key, "m",
                   [field, positive](const Reader& r, const YAML::Node& v, const std::string& k, CalibrateConfig* c) {
                     c->overrides.*field = r.Vector3(v, k, positive);
                   },
                   [field, dataset_value](const CalibrateConfig& c, const SensorConfig& d) {
                     return FormatVector(c.overrides.*field ? *(c.overrides.*field) : dataset_value(d));
                   },
                   [field](const CalibrateConfig& c) { return (c.overrides.*field).has_value(); }});
    };
    vector("noise.gnss_sigma_enu_m", &SensorOverrides::gnss_sigma_enu_m, true,
           [](const SensorConfig& d) { return d.gnss.sigma_enu_m; });
    s.push_back({"noise.gnss_sigma_scale", "-",
                 [](const Reader& r, const YAML::Node& v, const std::string& k, CalibrateConfig* c) {
                   c->overrides.gnss_sigma_scale = r.Positive(v, k);
                 },
                 [](const CalibrateConfig& c, const SensorConfig&) {
                   return FormatNumber(c.overrides.gnss_sigma_scale.value_or(1.0));
                 },
                 [](const CalibrateConfig& c) { return c.overrides.gnss_sigma_scale.has_value(); }});
    s.push_back({"noise.gnss_sigma_floor_enu_m", "m",
                 [](const Reader& r, const YAML::Node& v, const std::string& k, CalibrateConfig* c) {
                   c->overrides.gnss_sigma_floor_enu_m = r.Vector3(v, k, /*positive=*/true);
                 },
                 [](const CalibrateConfig& c, const SensorConfig&) {
                   return c.overrides.gnss_sigma_floor_enu_m ? FormatVector(*c.overrides.gnss_sigma_floor_enu_m)
                                                             : std::string(kNone);
                 },
                 nullptr});
    // The optional error processes (SPEC §3): the dataset's value may be unknown, echoed so.
    // `positive`: a correlation time (> 0); otherwise a sigma or scale factor (>= 0).
    auto optional_noise = [&s](const char* key, const char* unit, std::optional<double> SensorOverrides::*field,
                               double scale, bool positive,
                               std::function<std::optional<double>(const SensorConfig&)> dataset_value) {
      s.push_back({key, unit,
                   [field, scale, positive](const Reader& r, const YAML::Node& v, const std::string& k,
                                            CalibrateConfig* c) {
                     c->overrides.*field = (positive ? r.Positive(v, k) : r.NonNegative(v, k)) * scale;
                   },
                   [field, scale, dataset_value](const CalibrateConfig& c, const SensorConfig& d) {
                     const std::optional<double> value = c.overrides.*field ? c.overrides.*field : dataset_value(d);
                     return value ? FormatNumber(*value / scale) : std::string(kUnknown);
                   },
                   [field](const CalibrateConfig& c) { return (c.overrides.*field).has_value(); }});
    };
    s.push_back({"noise.gnss_markov_sigma_enu_m", "m",
                 [](const Reader& r, const YAML::Node& v, const std::string& k, CalibrateConfig* c) {
                   c->overrides.gnss_markov_sigma_enu_m = r.Vector3(v, k, /*positive=*/false, /*non_negative=*/true);
                 },
                 [](const CalibrateConfig& c, const SensorConfig& d) {
                   const std::optional<Eigen::Vector3d>& override_value = c.overrides.gnss_markov_sigma_enu_m;
                   const std::optional<Eigen::Vector3d>& value =
                       override_value ? override_value : d.gnss.markov_sigma_enu_m;
                   return value ? FormatVector(*value) : std::string(kUnknown);
                 },
                 [](const CalibrateConfig& c) { return c.overrides.gnss_markov_sigma_enu_m.has_value(); }});
    optional_noise("noise.gnss_markov_tau_s", "s", &SensorOverrides::gnss_markov_tau_s, 1.0, true,
                   [](const SensorConfig& d) { return d.gnss.markov_tau_s; });
    optional_noise("noise.gyro_bias_instability_dph", "deg/h", &SensorOverrides::gyro_bias_instability_radps,
                   kDphToRadps, false, [](const SensorConfig& d) { return d.imu.gyro_bias_instability_radps; });
    optional_noise("noise.accel_bias_instability_ug", "micro-g", &SensorOverrides::accel_bias_instability_mps2,
                   kMicroGToMps2, false, [](const SensorConfig& d) { return d.imu.accel_bias_instability_mps2; });
    optional_noise("noise.bias_correlation_s", "s", &SensorOverrides::bias_correlation_s, 1.0, true,
                   [](const SensorConfig& d) { return d.imu.bias_correlation_s; });
    optional_noise("noise.gyro_scale_factor_ppm", "ppm", &SensorOverrides::gyro_scale_factor, kPpmToFraction, false,
                   [](const SensorConfig& d) { return d.imu.gyro_scale_factor; });
    optional_noise("noise.accel_scale_factor_ppm", "ppm", &SensorOverrides::accel_scale_factor, kPpmToFraction, false,
                   [](const SensorConfig& d) { return d.imu.accel_scale_factor; });
    optional_noise("noise.ldv_velocity_noise_rel", "-", &SensorOverrides::ldv_velocity_noise_rel, 1.0, false,
                   [](const SensorConfig& d) { return d.ldv.velocity_noise_rel; });
    // lever_arms: in the IMU body frame b (X right, Y forward, Z up, SPEC §2).
    vector("lever_arms.ldv_b_m", &SensorOverrides::ldv_lever_arm_b_m, false,
           [](const SensorConfig& d) { return d.ldv.lever_arm_b_m; });
    vector("lever_arms.gnss_b_m", &SensorOverrides::gnss_lever_arm_b_m, false,
           [](const SensorConfig& d) { return d.gnss.lever_arm_b_m; });
    return s;
  }();
  return specs;
}

const KeySpec* FindSpec(const std::string& key) {
  for (const KeySpec& spec : Specs()) {
    if (key == spec.key) return &spec;
  }
  return nullptr;
}

bool KnownSection(const std::string& section) {
  for (const KeySpec& spec : Specs()) {
    const std::string key = spec.key;
    if (key.compare(0, section.size() + 1, section + ".") == 0) return true;
  }
  return false;
}

std::string SectionList() {
  std::string list;
  std::set<std::string> seen;
  for (const KeySpec& spec : Specs()) {
    const std::string key = spec.key;
    const std::string section = key.substr(0, key.find('.'));
    if (seen.insert(section).second) list += (list.empty() ? "" : ", ") + section;
  }
  return list;
}

}  // namespace

const std::vector<ConfigKey>& CalibrateConfigKeys() {
  static const std::vector<ConfigKey> keys = [] {
    std::vector<ConfigKey> k;
    for (const KeySpec& spec : Specs()) k.push_back({spec.key, spec.unit});
    return k;
  }();
  return keys;
}

CalibrateConfig ReadCalibrateConfig(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw InputError::In(path, "cannot open");
  std::ostringstream text;
  text << file.rdbuf();
  return ParseCalibrateConfig(text.str(), path);
}

CalibrateConfig ParseCalibrateConfig(std::string_view text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(std::string(text));
  } catch (const YAML::Exception& error) {
    throw InputError::At(source, error.mark.line >= 0 ? error.mark.line + 1 : 1, "invalid YAML: " + error.msg);
  }
  const Reader reader(source);
  CalibrateConfig config;
  config.source = source;
  if (!root || root.IsNull()) return config;  // an empty file: every default
  if (!root.IsMap()) throw reader.Error(root, "expected the sections " + SectionList());

  std::set<std::string> seen;
  YAML::Node markov_sigma_node;  // for the line of the check against the total sigma
  for (const auto& section_entry : root) {
    const YAML::Node& section_key = section_entry.first;
    if (!section_key.IsScalar()) throw reader.Error(section_key, "keys must be plain names");
    const std::string section = section_key.Scalar();
    if (!KnownSection(section)) {
      throw reader.Error(section_key, "unknown section '" + section + "' (expected " + SectionList() + ")");
    }
    if (!seen.insert(section).second) throw reader.Error(section_key, "duplicate section '" + section + "'");
    const YAML::Node& body = section_entry.second;
    if (body.IsNull()) continue;
    if (!body.IsMap()) throw reader.Error(body, "'" + section + "' must be a mapping of keys");
    for (const auto& entry : body) {
      if (!entry.first.IsScalar()) throw reader.Error(entry.first, "keys must be plain names");
      const std::string key = section + "." + entry.first.Scalar();
      const KeySpec* spec = FindSpec(key);
      if (spec == nullptr) throw reader.Error(entry.first, "unknown key '" + key + "'");
      if (!seen.insert(key).second) throw reader.Error(entry.first, "duplicate key '" + key + "'");
      spec->parse(reader, entry.second, key, &config);
      config.keys_from_file.push_back(key);
      if (key == "noise.gnss_markov_sigma_enu_m") markov_sigma_node = entry.second;
    }
  }
  // The Gauss-Markov part of the DGPS error cannot exceed the total (SPEC §3) where the file
  // gives both. An override of one against the dataset's other is not checked here: the totals
  // that count are gnss.csv's sigma columns, row by row, which this file never sees.
  const SensorOverrides& o = config.overrides;
  if (o.gnss_markov_sigma_enu_m && o.gnss_sigma_enu_m) {
    for (int axis = 0; axis < 3; ++axis) {
      if ((*o.gnss_markov_sigma_enu_m)[axis] > (*o.gnss_sigma_enu_m)[axis]) {
        const std::string index = "[" + std::to_string(axis) + "]";
        throw reader.Error(markov_sigma_node[axis],
                           "noise.gnss_markov_sigma_enu_m" + index + " " +
                               FormatNumber((*o.gnss_markov_sigma_enu_m)[axis]) + " exceeds noise.gnss_sigma_enu_m" +
                               index + " " + FormatNumber((*o.gnss_sigma_enu_m)[axis]) +
                               " (the total 1-sigma, white and correlated together)");
      }
    }
  }
  // Every range is checked per key above; this catches what needs two keys together.
  std::string why;
  if (!config.IsValid(&why)) throw InputError::In(source, why);
  return config;
}

void ApplyDataOverrides(const SensorOverrides& o, std::vector<GnssSample>* gnss) {
  for (GnssSample& g : *gnss) {
    if (o.gnss_sigma_scale) g.sigma_enu_m *= *o.gnss_sigma_scale;
    if (o.gnss_sigma_floor_enu_m) g.sigma_enu_m = g.sigma_enu_m.cwiseMax(*o.gnss_sigma_floor_enu_m);
  }
}

void ApplyDataOverrides(const SensorOverrides& o, Dataset* dataset) {
  // noise.gnss_sigma_enu_m means "the sigma where the file gives none" (SPEC §3 gnss.sigma_enu_m),
  // and the reader put dataset.yaml's there: replace it. Where the file gives one, it stays.
  if (o.gnss_sigma_enu_m && !dataset->gnss_sigma_per_fix) {
    for (GnssSample& g : dataset->gnss) g.sigma_enu_m = *o.gnss_sigma_enu_m;
  }
  ApplyDataOverrides(o, &dataset->gnss);
}

GnssSigmaOverrideEffect GnssSigmaOverrideEffectOn(const SensorOverrides& o, const Dataset& dataset) {
  GnssSigmaOverrideEffect e;
  e.fixes = dataset.gnss.size();
  e.sigma_enu_applies = o.gnss_sigma_enu_m.has_value() && !dataset.gnss_sigma_per_fix;
  if (!o.gnss_sigma_floor_enu_m) return e;
  for (const GnssSample& g : dataset.gnss) {
    Eigen::Vector3d sigma = e.sigma_enu_applies ? *o.gnss_sigma_enu_m : g.sigma_enu_m;
    if (o.gnss_sigma_scale) sigma *= *o.gnss_sigma_scale;
    if ((sigma.array() < o.gnss_sigma_floor_enu_m->array()).any()) ++e.raised_by_floor;
  }
  return e;
}

SensorConfig ApplySensorOverrides(const SensorOverrides& o, SensorConfig sensors) {
  if (o.gyro_bias_radps) sensors.imu.gyro_bias_radps = *o.gyro_bias_radps;
  if (o.gyro_arw_radpsqrts) sensors.imu.gyro_arw_radpsqrts = *o.gyro_arw_radpsqrts;
  if (o.accel_bias_mps2) sensors.imu.accel_bias_mps2 = *o.accel_bias_mps2;
  if (o.accel_vrw_mpspsqrts) sensors.imu.accel_vrw_mpspsqrts = *o.accel_vrw_mpspsqrts;
  if (o.ldv_velocity_noise_mps) sensors.ldv.velocity_noise_mps = *o.ldv_velocity_noise_mps;
  if (o.gnss_sigma_enu_m) sensors.gnss.sigma_enu_m = *o.gnss_sigma_enu_m;
  if (o.gnss_markov_sigma_enu_m) sensors.gnss.markov_sigma_enu_m = *o.gnss_markov_sigma_enu_m;
  if (o.gnss_markov_tau_s) sensors.gnss.markov_tau_s = *o.gnss_markov_tau_s;
  if (o.gyro_bias_instability_radps) sensors.imu.gyro_bias_instability_radps = *o.gyro_bias_instability_radps;
  if (o.accel_bias_instability_mps2) sensors.imu.accel_bias_instability_mps2 = *o.accel_bias_instability_mps2;
  if (o.bias_correlation_s) sensors.imu.bias_correlation_s = *o.bias_correlation_s;
  if (o.gyro_scale_factor) sensors.imu.gyro_scale_factor = *o.gyro_scale_factor;
  if (o.accel_scale_factor) sensors.imu.accel_scale_factor = *o.accel_scale_factor;
  if (o.ldv_velocity_noise_rel) sensors.ldv.velocity_noise_rel = *o.ldv_velocity_noise_rel;
  if (o.ldv_lever_arm_b_m) sensors.ldv.lever_arm_b_m = *o.ldv_lever_arm_b_m;
  if (o.gnss_lever_arm_b_m) sensors.gnss.lever_arm_b_m = *o.gnss_lever_arm_b_m;
  return sensors;
}

std::vector<ConfigEntry> DescribeCalibrateConfig(const CalibrateConfig& config, const SensorConfig& dataset) {
  const std::set<std::string> from_file(config.keys_from_file.begin(), config.keys_from_file.end());
  std::vector<ConfigEntry> entries;
  for (const KeySpec& spec : Specs()) {
    std::string origin = from_file.count(spec.key) != 0 ? "config" : "default";
    if (spec.overrides_dataset && !spec.overrides_dataset(config)) origin = "dataset.yaml";
    entries.push_back({spec.key, spec.format(config, dataset), spec.unit, origin});
  }
  return entries;
}

namespace {

std::string GnssFileName(const Dataset& dataset) {
  return dataset.gnss_path.empty() ? std::string("the GNSS file") : dataset.gnss_path;
}

}  // namespace

std::vector<ConfigEntry> DescribeCalibrateConfig(const CalibrateConfig& config, const Dataset& dataset) {
  std::vector<ConfigEntry> entries = DescribeCalibrateConfig(config, dataset.config);
  const SensorOverrides& o = config.overrides;
  const GnssSigmaOverrideEffect effect = GnssSigmaOverrideEffectOn(o, dataset);
  const std::string all = std::to_string(effect.fixes);
  for (ConfigEntry& e : entries) {
    if (e.key == "noise.gnss_sigma_enu_m" && o.gnss_sigma_enu_m) {
      e.origin = effect.sigma_enu_applies
                     ? "config, applied to all " + all + " fixes (" + GnssFileName(dataset) + " has no sigma columns)"
                     : "config, NOT APPLIED: " + GnssFileName(dataset) +
                           " has per-fix sigma columns (noise.gnss_sigma_scale, noise.gnss_sigma_floor_enu_m act on them)";
    } else if (e.key == "noise.gnss_sigma_scale" && o.gnss_sigma_scale) {
      e.origin = "config, applied to all " + all + " fixes";
    } else if (e.key == "noise.gnss_sigma_floor_enu_m" && o.gnss_sigma_floor_enu_m) {
      e.origin = "config, raised " + std::to_string(effect.raised_by_floor) + " of " + all + " fixes";
    }
  }
  return entries;
}

std::vector<std::string> NotAppliedConfigKeys(const CalibrateConfig& config, const Dataset& dataset) {
  std::vector<std::string> lines;
  if (config.overrides.gnss_sigma_enu_m && dataset.gnss_sigma_per_fix) {
    lines.push_back(config.source + ": noise.gnss_sigma_enu_m not applied: " + GnssFileName(dataset) +
                    " gives every fix its own sigma (to reweight them use noise.gnss_sigma_scale or "
                    "noise.gnss_sigma_floor_enu_m)");
  }
  return lines;
}

std::string FormatConfigEcho(const CalibrateConfig& config, const std::vector<ConfigEntry>& entries) {
  std::string text = "configuration (" + config.source + "; units in the third column):\n";
  size_t width = 0;
  for (const ConfigEntry& e : entries) width = std::max(width, e.key.size() + 3 + e.value.size());
  for (const ConfigEntry& e : entries) {
    std::string line = "  " + e.key + " = " + e.value;
    line.resize(std::max(line.size(), width + 3), ' ');
    std::string unit = e.unit;
    unit.resize(std::max<size_t>(unit.size(), 17), ' ');
    text += line + " " + unit + " (" + e.origin + ")\n";
  }
  return text;
}

}  // namespace ldvcal
