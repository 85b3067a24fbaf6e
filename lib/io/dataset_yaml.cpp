// dataset.yaml (the sensor description, SPEC §3) and truth.yaml (flat name: value pairs).
// yaml-cpp parses; every scalar is then read with the same strict number parser as the CSV
// files, and every problem is reported with the line yaml-cpp's Mark gives.

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/io/atomic_file.h"
#include "ldvcal/io/dataset.h"
#include "text_io.h"

namespace ldvcal {
namespace {

using io_internal::FormatDouble;
using io_internal::FormatInFileUnit;

// The beam tilt from Y_m must lie strictly between 0 and 90 deg for a Janus pair that sees both
// the forward and the vertical velocity (SPEC §2: f1, f2 use cos and sin of theta).
constexpr double kMaxDesignTiltDeg = 90.0;
// parts per million -> fraction (the scale-factor keys *_ppm).
constexpr double kPpmToFraction = 1e-6;

long LineOf(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? mark.line + 1 : 1;
}

YAML::Node LoadYaml(std::string_view text, const std::string& path) {
  try {
    return YAML::Load(std::string(text));
  } catch (const YAML::Exception& error) {
    throw InputError::At(path, error.mark.line >= 0 ? error.mark.line + 1 : 1,
                         "invalid YAML: " + io_internal::Printable(error.msg));  // it may quote a newline
  }
}

// Reads typed values out of one YAML file, naming the file and line in every error.
class YamlValues {
 public:
  explicit YamlValues(const std::string& path) : path_(path) {}

  // Printable: problems quote keys and values, which may hold newlines ("a\nb" in quotes).
  InputError Error(const YAML::Node& node, const std::string& problem) const {
    return InputError::At(path_, LineOf(node), io_internal::Printable(problem));
  }

  std::string Key(const YAML::Node& key) const {
    if (!key.IsScalar()) throw Error(key, "keys must be plain names");
    return key.Scalar();
  }

  double Number(const YAML::Node& value, const std::string& key) const {
    if (!value.IsScalar()) throw Error(value, key + " must be a number");
    const std::string_view text = io_internal::Trim(value.Scalar());
    double number = 0.0;
    switch (io_internal::ParseDouble(text, &number)) {
      case io_internal::NumberStatus::kOk:
        return number;
      case io_internal::NumberStatus::kEmpty:
        throw Error(value, key + " must be a number, found nothing");
      case io_internal::NumberStatus::kNotANumber:
        throw Error(value, key + " must be a number, found '" + std::string(text) + "'");
      case io_internal::NumberStatus::kNotFinite:
        throw Error(value, key + " must be finite, found '" + std::string(text) + "'");
    }
    return number;
  }

  double Positive(const YAML::Node& value, const std::string& key) const {
    const double number = Number(value, key);
    if (!(number > 0.0)) throw Error(value, key + " must be > 0, found " + FormatDouble(number));
    return number;
  }

  // The optional error-process figures (SPEC §3): 0 is allowed (known to be absent).
  double NonNegative(const YAML::Node& value, const std::string& key) const {
    const double number = Number(value, key);
    if (!(number >= 0.0)) throw Error(value, key + " must be >= 0, found " + FormatDouble(number));
    return number;
  }

  enum class Sign { kAny, kPositive, kNonNegative };

  Eigen::Vector3d Vector3(const YAML::Node& value, const std::string& key, bool positive) const {
    return Vector3(value, key, positive ? Sign::kPositive : Sign::kAny);
  }

  Eigen::Vector3d Vector3(const YAML::Node& value, const std::string& key, Sign sign) const {
    if (!value.IsSequence() || value.size() != 3) {
      throw Error(value, key + " must be a list of 3 numbers, e.g. [0.5, 0.5, 0.5]");
    }
    Eigen::Vector3d vector;
    for (int i = 0; i < 3; ++i) {
      const std::string element = key + "[" + std::to_string(i) + "]";
      vector[i] = sign == Sign::kPositive      ? Positive(value[i], element)
                  : sign == Sign::kNonNegative ? NonNegative(value[i], element)
                                               : Number(value[i], element);
    }
    return vector;
  }

 private:
  const std::string& path_;
};

ImuAxes ParseAxes(const YamlValues& values, const YAML::Node& value) {
  if (value.IsScalar()) {
    for (ImuAxes axes : {ImuAxes::kRFU, ImuAxes::kFRD, ImuAxes::kFLU}) {
      if (value.Scalar() == ImuAxesName(axes)) return axes;
    }
  }
  const std::string found = value.IsScalar() ? "'" + value.Scalar() + "'" : "a non-scalar value";
  throw values.Error(value, "imu.axes must be one of RFU, FRD, FLU, found " + found);
}

// What the reader would reject in `config` (SI), or empty: the writer refuses the same.
std::string ConfigProblem(const SensorConfig& config) {
  struct Check {
    const char* key;
    double value;
  };
  const Check positive[] = {
      {"imu.gyro_bias_dph", config.imu.gyro_bias_radps},
      {"imu.gyro_arw_dpsh", config.imu.gyro_arw_radpsqrts},
      {"imu.accel_bias_ug", config.imu.accel_bias_mps2},
      {"imu.accel_vrw_ugpsHz", config.imu.accel_vrw_mpspsqrts},
      {"ldv.wavelength_m", config.ldv.wavelength_m},
      {"ldv.velocity_noise_mps", config.ldv.velocity_noise_mps},
      {"gnss.sigma_enu_m[0]", config.gnss.sigma_enu_m.x()},
      {"gnss.sigma_enu_m[1]", config.gnss.sigma_enu_m.y()},
      {"gnss.sigma_enu_m[2]", config.gnss.sigma_enu_m.z()},
  };
  for (const Check& check : positive) {
    if (!(check.value > 0.0) || !std::isfinite(check.value)) {
      return std::string(check.key) + " must be finite and > 0";
    }
  }
  // The optional error processes (SPEC §3), where set.
  struct OptionalCheck {
    const char* key;
    const std::optional<double>& value;
    bool positive;  // a correlation time; otherwise >= 0
  };
  const Eigen::Vector3d no_markov = Eigen::Vector3d::Zero();
  const Eigen::Vector3d& markov = config.gnss.markov_sigma_enu_m ? *config.gnss.markov_sigma_enu_m : no_markov;
  const std::optional<double> markov_axes[] = {
      config.gnss.markov_sigma_enu_m ? std::optional<double>(markov.x()) : std::nullopt,
      config.gnss.markov_sigma_enu_m ? std::optional<double>(markov.y()) : std::nullopt,
      config.gnss.markov_sigma_enu_m ? std::optional<double>(markov.z()) : std::nullopt,
  };
  const OptionalCheck optional[] = {
      {"imu.gyro_bias_instability_dph", config.imu.gyro_bias_instability_radps, false},
      {"imu.accel_bias_instability_ug", config.imu.accel_bias_instability_mps2, false},
      {"imu.bias_correlation_s", config.imu.bias_correlation_s, true},
      {"imu.gyro_scale_factor_ppm", config.imu.gyro_scale_factor, false},
      {"imu.accel_scale_factor_ppm", config.imu.accel_scale_factor, false},
      {"ldv.velocity_noise_rel", config.ldv.velocity_noise_rel, false},
      {"gnss.markov_sigma_enu_m[0]", markov_axes[0], false},
      {"gnss.markov_sigma_enu_m[1]", markov_axes[1], false},
      {"gnss.markov_sigma_enu_m[2]", markov_axes[2], false},
      {"gnss.markov_tau_s", config.gnss.markov_tau_s, true},
  };
  for (const OptionalCheck& check : optional) {
    if (!check.value) continue;
    const double value = *check.value;
    if (!std::isfinite(value) || (check.positive ? !(value > 0.0) : !(value >= 0.0))) {
      return std::string(check.key) + (check.positive ? " must be finite and > 0" : " must be finite and >= 0");
    }
  }
  for (int axis = 0; axis < 3; ++axis) {
    if (config.gnss.markov_sigma_enu_m && markov[axis] > config.gnss.sigma_enu_m[axis]) {
      return "gnss.markov_sigma_enu_m[" + std::to_string(axis) + "] exceeds gnss.sigma_enu_m[" +
             std::to_string(axis) + "] (the total 1-sigma)";
    }
  }
  const double tilt_deg = config.ldv.design_tilt_rad * kRadToDeg;
  if (!(tilt_deg > 0.0 && tilt_deg < kMaxDesignTiltDeg)) return "ldv.design_tilt_deg must be in (0, 90)";
  if (!config.ldv.lever_arm_b_m.allFinite() || !config.gnss.lever_arm_b_m.allFinite()) {
    return "lever arms must be finite";
  }
  if (!std::isfinite(config.alignment.static_start_s) || !std::isfinite(config.alignment.static_end_s) ||
      !(config.alignment.static_end_s >= config.alignment.static_start_s)) {
    return "alignment.static_end_s must be finite and not before alignment.static_start_s";
  }
  return {};
}

std::string FlowVector(const Eigen::Vector3d& v) {
  return "[" + FormatDouble(v.x()) + ", " + FormatDouble(v.y()) + ", " + FormatDouble(v.z()) + "]";
}

// "  key: value" padded so that the comments line up.
void AppendEntry(std::string* text, const std::string& key, const std::string& value,
                 const char* comment) {
  constexpr std::size_t kCommentColumn = 30;
  std::string entry = "  " + key + ": " + value;
  if (comment != nullptr) {
    entry.resize(std::max(entry.size() + 1, kCommentColumn), ' ');
    entry += "# ";
    entry += comment;
  }
  *text += entry + "\n";
}

}  // namespace

SensorConfig ReadDatasetYaml(const std::string& path, std::vector<std::string>* warnings) {
  return ParseDatasetYaml(io_internal::ReadWholeFile(path), path, warnings);
}

SensorConfig ParseDatasetYaml(std::string_view text, const std::string& path, std::vector<std::string>* warnings) {
  const YAML::Node root = LoadYaml(text, path);
  const YamlValues values(path);
  SensorConfig config;
  if (!root || root.IsNull()) return config;  // an empty file: every default
  if (!root.IsMap()) throw values.Error(root, "expected the sections imu, ldv, gnss, alignment");

  const auto warn = [&](const std::string& key) {
    if (warnings != nullptr) warnings->push_back(path + ": unknown key '" + io_internal::Printable(key) + "' ignored");
  };
  std::set<std::string> seen;
  const auto first_time = [&](const YAML::Node& node, const std::string& key) {
    if (!seen.insert(key).second) throw values.Error(node, "duplicate key '" + key + "'");
  };

  std::optional<double> sigma_m;
  std::optional<Eigen::Vector3d> sigma_enu_m;
  YAML::Node markov_sigma_node;  // for the line of the check against the total sigma
  long static_end_line = 0;
  for (const auto& section_entry : root) {
    const std::string section = values.Key(section_entry.first);
    first_time(section_entry.first, section);
    const YAML::Node& body = section_entry.second;
    const bool known = section == "imu" || section == "ldv" || section == "gnss" || section == "alignment";
    if (!known) {
      warn(section);
      continue;
    }
    if (body.IsNull()) continue;
    if (!body.IsMap()) throw values.Error(body, "'" + section + "' must be a mapping of keys");
    for (const auto& entry : body) {
      const std::string key = section + "." + values.Key(entry.first);
      first_time(entry.first, key);
      const YAML::Node& value = entry.second;
      if (key == "imu.axes") {
        config.imu.axes = ParseAxes(values, value);
      } else if (key == "imu.gyro_bias_dph") {
        config.imu.gyro_bias_radps = values.Positive(value, key) * kDphToRadps;
      } else if (key == "imu.gyro_arw_dpsh") {
        config.imu.gyro_arw_radpsqrts = values.Positive(value, key) * kDpshToRadpss;
      } else if (key == "imu.accel_bias_ug") {
        config.imu.accel_bias_mps2 = values.Positive(value, key) * kMicroGToMps2;
      } else if (key == "imu.accel_vrw_ugpsHz") {
        config.imu.accel_vrw_mpspsqrts = values.Positive(value, key) * kUgpsHzToMpsps;
      } else if (key == "imu.gyro_bias_instability_dph") {
        config.imu.gyro_bias_instability_radps = values.NonNegative(value, key) * kDphToRadps;
      } else if (key == "imu.accel_bias_instability_ug") {
        config.imu.accel_bias_instability_mps2 = values.NonNegative(value, key) * kMicroGToMps2;
      } else if (key == "imu.bias_correlation_s") {
        config.imu.bias_correlation_s = values.Positive(value, key);
      } else if (key == "imu.gyro_scale_factor_ppm") {
        config.imu.gyro_scale_factor = values.NonNegative(value, key) * kPpmToFraction;
      } else if (key == "imu.accel_scale_factor_ppm") {
        config.imu.accel_scale_factor = values.NonNegative(value, key) * kPpmToFraction;
      } else if (key == "ldv.wavelength_m") {
        config.ldv.wavelength_m = values.Positive(value, key);
      } else if (key == "ldv.design_tilt_deg") {
        const double tilt_deg = values.Number(value, key);
        if (!(tilt_deg > 0.0 && tilt_deg < kMaxDesignTiltDeg)) {
          throw values.Error(value, key + " must be in (0, 90), found " + FormatDouble(tilt_deg));
        }
        config.ldv.design_tilt_rad = tilt_deg * kDegToRad;
      } else if (key == "ldv.velocity_noise_mps") {
        config.ldv.velocity_noise_mps = values.Positive(value, key);
      } else if (key == "ldv.velocity_noise_rel") {
        config.ldv.velocity_noise_rel = values.NonNegative(value, key);
      } else if (key == "ldv.lever_arm_b_m") {
        config.ldv.lever_arm_b_m = values.Vector3(value, key, /*positive=*/false);
      } else if (key == "gnss.lever_arm_b_m") {
        config.gnss.lever_arm_b_m = values.Vector3(value, key, /*positive=*/false);
      } else if (key == "gnss.sigma_m") {
        sigma_m = values.Positive(value, key);
      } else if (key == "gnss.sigma_enu_m") {
        sigma_enu_m = values.Vector3(value, key, /*positive=*/true);
      } else if (key == "gnss.markov_sigma_enu_m") {
        config.gnss.markov_sigma_enu_m = values.Vector3(value, key, YamlValues::Sign::kNonNegative);
        markov_sigma_node = value;
      } else if (key == "gnss.markov_tau_s") {
        config.gnss.markov_tau_s = values.Positive(value, key);
      } else if (key == "alignment.static_start_s") {
        config.alignment.static_start_s = values.Number(value, key);
      } else if (key == "alignment.static_end_s") {
        config.alignment.static_end_s = values.Number(value, key);
        static_end_line = LineOf(value);
      } else {
        warn(key);
      }
    }
  }
  // sigma_enu_m overrides sigma_m (SPEC §3); sigma_m alone sets all three axes.
  if (sigma_enu_m) {
    config.gnss.sigma_enu_m = *sigma_enu_m;
  } else if (sigma_m) {
    config.gnss.sigma_enu_m = Eigen::Vector3d::Constant(*sigma_m);
  }
  // The Gauss-Markov part cannot exceed the total it is part of (SPEC §3), where the file gives
  // both; against the defaults it is not checked (gnss.csv's own sigma columns are the totals).
  if (config.gnss.markov_sigma_enu_m && (sigma_enu_m || sigma_m)) {
    const char* total_key = sigma_enu_m ? "gnss.sigma_enu_m" : "gnss.sigma_m";
    for (int axis = 0; axis < 3; ++axis) {
      const double markov = (*config.gnss.markov_sigma_enu_m)[axis];
      const double total = config.gnss.sigma_enu_m[axis];
      if (markov > total) {
        const std::string index = "[" + std::to_string(axis) + "]";
        throw values.Error(markov_sigma_node[axis],
                           "gnss.markov_sigma_enu_m" + index + " " + FormatDouble(markov) + " exceeds " + total_key +
                               (sigma_enu_m ? index : std::string()) + " " + FormatDouble(total) +
                               " (the total 1-sigma, white and correlated together)");
      }
    }
  }
  if (!(config.alignment.static_end_s >= config.alignment.static_start_s)) {
    throw InputError::At(path, static_end_line > 0 ? static_end_line : 1,
                         "alignment.static_end_s " + FormatDouble(config.alignment.static_end_s) +
                             " is before alignment.static_start_s " +
                             FormatDouble(config.alignment.static_start_s));
  }
  return config;
}

void WriteDatasetYaml(const std::string& path, const SensorConfig& config) {
  const std::string problem = ConfigProblem(config);
  if (!problem.empty()) throw InputError::In(path, "refusing to write: " + problem);
  std::string text = "# ldvcal dataset description (SPEC §3); the unit of each value is in its key.\n";
  text += "imu:\n";
  AppendEntry(&text, "axes", ImuAxesName(config.imu.axes), "body axes of imu.csv: RFU, FRD or FLU");
  AppendEntry(&text, "gyro_bias_dph", FormatInFileUnit(config.imu.gyro_bias_radps, kDphToRadps),
              "1-sigma turn-on bias, deg/h");
  AppendEntry(&text, "gyro_arw_dpsh", FormatInFileUnit(config.imu.gyro_arw_radpsqrts, kDpshToRadpss),
              "angle random walk, deg/sqrt(h)");
  AppendEntry(&text, "accel_bias_ug", FormatInFileUnit(config.imu.accel_bias_mps2, kMicroGToMps2),
              "1-sigma turn-on bias, micro-g");
  AppendEntry(&text, "accel_vrw_ugpsHz", FormatInFileUnit(config.imu.accel_vrw_mpspsqrts, kUgpsHzToMpsps),
              "velocity random walk, micro-g/sqrt(Hz)");
  // The optional error processes only where known (absent means unknown, SPEC §3).
  const auto optional_entry = [&text](const char* key, const std::optional<double>& si, double unit_to_si,
                                      const char* comment) {
    if (si) AppendEntry(&text, key, FormatInFileUnit(*si, unit_to_si), comment);
  };
  optional_entry("gyro_bias_instability_dph", config.imu.gyro_bias_instability_radps, kDphToRadps,
                 "1-sigma Gauss-Markov bias wander, deg/h");
  optional_entry("accel_bias_instability_ug", config.imu.accel_bias_instability_mps2, kMicroGToMps2,
                 "1-sigma Gauss-Markov bias wander, micro-g");
  optional_entry("bias_correlation_s", config.imu.bias_correlation_s, 1.0, "its correlation time, s");
  optional_entry("gyro_scale_factor_ppm", config.imu.gyro_scale_factor, kPpmToFraction,
                 "1-sigma scale factor error, ppm");
  optional_entry("accel_scale_factor_ppm", config.imu.accel_scale_factor, kPpmToFraction,
                 "1-sigma scale factor error, ppm");
  text += "ldv:\n";
  AppendEntry(&text, "wavelength_m", FormatDouble(config.ldv.wavelength_m), nullptr);
  AppendEntry(&text, "design_tilt_deg", FormatInFileUnit(config.ldv.design_tilt_rad, kDegToRad),
              "beam angle from Y_m, both beams");
  AppendEntry(&text, "velocity_noise_mps", FormatDouble(config.ldv.velocity_noise_mps),
              "1-sigma, per combined-speed sample");
  optional_entry("velocity_noise_rel", config.ldv.velocity_noise_rel, 1.0,
                 "per-beam noise proportional to the frequency");
  AppendEntry(&text, "lever_arm_b_m", FlowVector(config.ldv.lever_arm_b_m), "LDV origin in the IMU body frame");
  text += "gnss:\n";
  AppendEntry(&text, "lever_arm_b_m", FlowVector(config.gnss.lever_arm_b_m), "antenna in the IMU body frame");
  AppendEntry(&text, "sigma_m", FormatDouble(config.gnss.sigma_enu_m.x()), "used only without sigma_enu_m");
  AppendEntry(&text, "sigma_enu_m", FlowVector(config.gnss.sigma_enu_m),
              "1-sigma E, N, U where gnss.csv has no sigma columns");
  if (config.gnss.markov_sigma_enu_m) {
    AppendEntry(&text, "markov_sigma_enu_m", FlowVector(*config.gnss.markov_sigma_enu_m),
                "Gauss-Markov part of the total, E, N, U");
  }
  optional_entry("markov_tau_s", config.gnss.markov_tau_s, 1.0, "its correlation time, s");
  text += "alignment:\n";
  AppendEntry(&text, "static_start_s", FormatDouble(config.alignment.static_start_s),
              "the vehicle stands still from here ...");
  AppendEntry(&text, "static_end_s", FormatDouble(config.alignment.static_end_s), "... to here");
  WriteFileAtomically(path, text);
}

std::map<std::string, double> ReadTruthYaml(const std::string& path) {
  return ParseTruthYaml(io_internal::ReadWholeFile(path), path);
}

std::map<std::string, double> ParseTruthYaml(std::string_view text, const std::string& path) {
  const YAML::Node root = LoadYaml(text, path);
  const YamlValues values(path);
  std::map<std::string, double> truth;
  if (!root || root.IsNull()) return truth;
  if (!root.IsMap()) throw values.Error(root, "expected flat 'name: value' pairs");
  for (const auto& entry : root) {
    const std::string name = values.Key(entry.first);
    if (truth.count(name) != 0) throw values.Error(entry.first, "duplicate key '" + name + "'");
    truth[name] = values.Number(entry.second, name);
  }
  return truth;
}

void WriteTruthYaml(const std::string& path, const std::map<std::string, double>& values) {
  std::string text = "# True values of the simulation (SPEC §3), units in the names.\n";
  for (const auto& [name, value] : values) {
    const bool plain_name = !name.empty() && std::all_of(name.begin(), name.end(), [](char c) {
      return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_';
    });
    if (!plain_name) throw InputError::In(path, "refusing to write key '" + name + "' (use [A-Za-z0-9_])");
    if (!std::isfinite(value)) throw InputError::In(path, "refusing to write non-finite " + name);
    text += name + ": " + FormatDouble(value) + "\n";
  }
  WriteFileAtomically(path, text);
}

}  // namespace ldvcal
