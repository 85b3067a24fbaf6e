// calibration.json (SPEC §5). nlohmann::json formats every leaf (shortest round-trip numbers,
// escaped strings) and parses; the layout is assembled here so that each parameter and each
// covariance row is one line a person can read.

#include "ldvcal/io/calibration_json.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/io/atomic_file.h"
#include "text_io.h"

namespace ldvcal {
namespace {

using Json = nlohmann::ordered_json;  // keeps the parameters in file order
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------- writing

std::string JsonNumber(double value) { return std::isfinite(value) ? Json(value).dump() : "null"; }

std::string JsonString(const std::string& text) {
  // Invalid UTF-8 (e.g. in a warning quoting a file name) is replaced rather than thrown on.
  return Json(text).dump(-1, ' ', false, Json::error_handler_t::replace);
}

// ", \"identified_as\": ..." where the result names one for the parameter, else nothing.
std::string IdentifiedAs(const CalibrationResult& result, const std::string& name) {
  const auto it = result.identified_as.find(name);
  return it == result.identified_as.end() ? std::string() : ", \"identified_as\": " + JsonString(it->second);
}

// The "joint" object of a joint calibration (docs/joint-calibration.md), nested at depth 1.
std::string JointJson(const JointCalibration& joint) {
  const auto number = [](double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); };
  const auto parameters = [&number](const std::vector<CalibrationParameter>& list) {
    Json out = Json::object();
    for (const CalibrationParameter& p : list) {
      out[p.name] = {{"value", number(p.value)}, {"sigma", number(p.sigma)}, {"observable", p.observable}};
    }
    return out;
  };
  const auto noise_model = [&number](const std::vector<NoiseModelValue>& list) {
    Json out = Json::object();
    for (const NoiseModelValue& v : list) {
      out[v.name] = {{"value", number(v.value)}, {"sigma", number(v.sigma)}, {"source", v.source}};
    }
    return out;
  };
  Json j = Json::object();
  j["per_drive"] = joint.per_drive;
  Json drives = Json::array();
  for (const JointDriveSummary& d : joint.drives) {
    Json residuals = Json::array();
    for (const JointDriveSummary::Residual& r : d.residuals) {
      residuals.push_back({{"sensor", r.sensor},
                           {"count", r.count},
                           {"rms_raw", number(r.rms_raw)},
                           {"unit", r.unit},
                           {"rms_normalised", number(r.rms_normalised)},
                           {"max_abs_normalised", number(r.max_abs_normalised)}});
    }
    drives.push_back({{"label", d.label},
                      {"distance_km", number(d.distance_km)},
                      {"gnss_epochs_used", d.gnss_epochs_used},
                      {"rejected_gnss_epochs", d.rejected_gnss_epochs},
                      {"alone", parameters(d.alone)},
                      {"joint", parameters(d.joint)},
                      {"residuals", residuals},
                      {"noise_model", noise_model(d.noise_model)}});
  }
  j["drives"] = drives;
  const JointAgreement& a = joint.agreement;
  Json per_parameter = Json::object();
  for (std::size_t i = 0; i < a.parameters.size(); ++i) {
    per_parameter[a.parameters[i]] = {{"chi2", number(a.chi2_per_parameter[i])},
                                      {"p_value", number(a.p_value_per_parameter[i])}};
  }
  j["agreement"] = {{"parameters", a.parameters},
                    {"chi2", number(a.chi2)},
                    {"dof", a.dof},
                    {"p_value", number(a.p_value)},
                    {"alpha", number(a.alpha)},
                    {"consistent", a.consistent},
                    {"per_parameter", per_parameter},
                    {"verdict", a.verdict}};
  std::string text = j.dump(2, ' ', false, Json::error_handler_t::replace);
  // Indent the nested lines by the two spaces of depth 1.
  std::string out;
  for (char c : text) {
    out += c;
    if (c == '\n') out += "  ";
  }
  return out;
}

// ---------------------------------------------------------------- reading

class JsonReader {
 public:
  explicit JsonReader(const std::string& source) : source_(source) {}

  // Printable: `where` holds key names from the file, which may hold newlines ("a\nb").
  InputError Error(const std::string& where, const std::string& problem) const {
    return InputError::In(source_, io_internal::Printable(where + " " + problem));
  }

  const Json& Member(const Json& object, const std::string& key, const std::string& where) const {
    const auto it = object.find(key);
    if (it == object.end()) throw InputError::In(source_, "missing " + io_internal::Printable(where));
    return *it;
  }

  const Json& Object(const Json& value, const std::string& where) const {
    if (!value.is_object()) throw Error(where, "must be an object");
    return value;
  }

  const Json& Array(const Json& value, const std::string& where) const {
    if (!value.is_array()) throw Error(where, "must be an array");
    return value;
  }

  double Number(const Json& value, const std::string& where) const {
    if (!value.is_number()) throw Error(where, "must be a number");
    const double number = value.get<double>();
    if (!std::isfinite(number)) throw Error(where, "must be finite");
    return number;
  }

  /// null stands for NaN (what the writer makes of a missing sigma).
  double NumberOrNull(const Json& value, const std::string& where) const {
    if (value.is_null()) return kNaN;
    if (!value.is_number()) throw Error(where, "must be a number or null");
    return value.get<double>();
  }

  std::string String(const Json& value, const std::string& where) const {
    if (!value.is_string()) throw Error(where, "must be a string");
    return value.get<std::string>();
  }

 private:
  const std::string& source_;
};

Json Parse(std::string_view text, const std::string& source) {
  // A callback catches duplicate keys, which the parser itself would silently merge.
  std::vector<std::set<std::string>> open_objects;
  const Json::parser_callback_t check_keys = [&](int /*depth*/, Json::parse_event_t event, Json& parsed) {
    if (event == Json::parse_event_t::object_start) {
      open_objects.emplace_back();
    } else if (event == Json::parse_event_t::object_end) {
      open_objects.pop_back();
    } else if (event == Json::parse_event_t::key) {
      const std::string key = parsed.get<std::string>();
      if (!open_objects.back().insert(key).second) {
        throw InputError::In(source, "duplicate key '" + io_internal::Printable(key) + "'");
      }
    }
    return true;
  };
  try {
    return Json::parse(text.begin(), text.end(), check_keys);
  } catch (const Json::parse_error& error) {
    const std::size_t end = std::min<std::size_t>(error.byte > 0 ? error.byte - 1 : 0, text.size());
    const long line = 1 + static_cast<long>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(end), '\n'));
    // what() is "[json.exception.parse_error.101] parse error at line L, column C: <problem>".
    std::string problem = error.what();
    const std::size_t column = problem.find("column ");
    const std::size_t colon = problem.find(": ", column == std::string::npos ? 0 : column);
    if (colon != std::string::npos) problem = problem.substr(colon + 2);
    throw InputError::At(source, line, "invalid JSON: " + io_internal::Printable(problem));
  } catch (const Json::exception& error) {
    // Not every parse failure is a parse_error: a number beyond the double range ("1e400") is
    // out_of_range.406 and used to escape as a non-InputError (found by fuzzing). It carries no
    // position, so the message names the file only. what() is "[json.exception.NAME] problem".
    std::string problem = error.what();
    const std::size_t bracket = problem.find("] ");
    if (bracket != std::string::npos) problem = problem.substr(bracket + 2);
    throw InputError::In(source, "invalid JSON: " + io_internal::Printable(problem));
  }
}

// The SI calibration dead reckoning applies, from the parameters in their file units.
LdvCalibration CalibrationFromParameters(const CalibrationResult& result, const std::string& source) {
  const auto value_or_zero = [&](const char* name) {
    const CalibrationParameter* parameter = result.Find(name);
    return parameter != nullptr ? parameter->value : 0.0;
  };
  LdvCalibration calibration;
  calibration.heading_misalignment_rad = value_or_zero("heading_misalignment_deg") * kDegToRad;
  calibration.pitch_misalignment_rad = value_or_zero("pitch_misalignment_deg") * kDegToRad;
  calibration.roll_misalignment_rad = value_or_zero("roll_misalignment_deg") * kDegToRad;
  const CalibrationParameter* beam1 = result.Find("tilt_error_beam1_deg");
  const CalibrationParameter* beam2 = result.Find("tilt_error_beam2_deg");
  if ((beam1 == nullptr) != (beam2 == nullptr)) {
    throw InputError::In(source, std::string("parameters has ") +
                                     (beam1 != nullptr ? "tilt_error_beam1_deg without tilt_error_beam2_deg"
                                                       : "tilt_error_beam2_deg without tilt_error_beam1_deg"));
  }
  const double mean_tilt_error_deg = value_or_zero("tilt_error_deg");
  calibration.tilt_error_beam1_rad = (beam1 != nullptr ? beam1->value : mean_tilt_error_deg) * kDegToRad;
  calibration.tilt_error_beam2_rad = (beam2 != nullptr ? beam2->value : mean_tilt_error_deg) * kDegToRad;
  calibration.lever_arm_b_m = Eigen::Vector3d(value_or_zero("ldv_lever_arm_x_m"), value_or_zero("ldv_lever_arm_y_m"),
                                              value_or_zero("ldv_lever_arm_z_m"));
  calibration.time_offset_s = value_or_zero("ldv_time_offset_s");
  return calibration;
}

}  // namespace

std::string CalibrationToJson(const CalibrationResult& result) {
  std::set<std::string> names;
  for (const CalibrationParameter& parameter : result.parameters) {
    if (!names.insert(parameter.name).second) {
      throw std::invalid_argument("CalibrationToJson: duplicate parameter '" + parameter.name + "'");
    }
  }
  std::set<std::string> noise_names;
  for (const NoiseModelValue& value : result.noise_model) {
    if (!noise_names.insert(value.name).second) {
      throw std::invalid_argument("CalibrationToJson: duplicate noise_model '" + value.name + "'");
    }
  }
  for (const ResidualWhiteness& whiteness : result.whiteness) {
    if (whiteness.lags_s.size() != whiteness.autocorrelation.size()) {
      throw std::invalid_argument("CalibrationToJson: residual_whiteness '" + whiteness.series + "' has " +
                                  std::to_string(whiteness.lags_s.size()) + " lags and " +
                                  std::to_string(whiteness.autocorrelation.size()) + " autocorrelations");
    }
  }
  const auto n = static_cast<Eigen::Index>(result.covariance_names.size());
  if (result.covariance.rows() != n || result.covariance.cols() != n) {
    throw std::invalid_argument("CalibrationToJson: covariance is " + std::to_string(result.covariance.rows()) + "x" +
                                std::to_string(result.covariance.cols()) + " but has " + std::to_string(n) + " names");
  }

  std::string text = "{\n  \"method\": " + JsonString(result.method) + ",\n  \"parameters\": {";
  for (std::size_t i = 0; i < result.parameters.size(); ++i) {
    const CalibrationParameter& parameter = result.parameters[i];
    text += (i == 0 ? "\n    " : ",\n    ") + JsonString(parameter.name) + ": {\"value\": " +
            JsonNumber(parameter.value) + ", \"sigma\": " + JsonNumber(parameter.sigma) +
            (parameter.observable ? "" : ", \"observable\": false") +
            IdentifiedAs(result, parameter.name) + "}";
  }
  text += result.parameters.empty() ? "},\n" : "\n  },\n";

  text += "  \"covariance\": {\n    \"names\": [";
  for (Eigen::Index i = 0; i < n; ++i) {
    text += (i == 0 ? "" : ", ") + JsonString(result.covariance_names[static_cast<std::size_t>(i)]);
  }
  text += "],\n    \"matrix\": [";
  for (Eigen::Index row = 0; row < n; ++row) {
    text += row == 0 ? "\n      [" : ",\n      [";
    for (Eigen::Index col = 0; col < n; ++col) {
      text += (col == 0 ? "" : ", ") + JsonNumber(result.covariance(row, col));
    }
    text += "]";
  }
  text += n == 0 ? "]\n  },\n" : "\n    ]\n  },\n";

  text += "  \"runtime_s\": " + JsonNumber(result.runtime_s) + ",\n  \"summary\": {";
  bool first = true;
  for (const auto& [name, value] : result.summary) {
    text += (first ? "\n    " : ",\n    ") + JsonString(name) + ": " + JsonNumber(value);
    first = false;
  }
  text += result.summary.empty() ? "},\n" : "\n  },\n";

  text += "  \"warnings\": [";
  for (std::size_t i = 0; i < result.warnings.size(); ++i) {
    text += (i == 0 ? "\n    " : ",\n    ") + JsonString(result.warnings[i]);
  }
  text += result.warnings.empty() ? "]" : "\n  ]";

  text += ",\n  \"assumptions\": [";
  for (std::size_t i = 0; i < result.assumptions.size(); ++i) {
    text += (i == 0 ? "\n    " : ",\n    ") + JsonString(result.assumptions[i]);
  }
  text += result.assumptions.empty() ? "]" : "\n  ]";

  // The noise model and the residual whiteness (smoother), only where there are any.
  if (!result.noise_model.empty()) {
    text += ",\n  \"noise_model\": {";
    for (std::size_t i = 0; i < result.noise_model.size(); ++i) {
      const NoiseModelValue& value = result.noise_model[i];
      text += (i == 0 ? "\n    " : ",\n    ") + JsonString(value.name) + ": {\"value\": " + JsonNumber(value.value) +
              ", \"sigma\": " + JsonNumber(value.sigma) + ", \"source\": " + JsonString(value.source) + "}";
    }
    text += "\n  }";
  }
  if (!result.whiteness.empty()) {
    const auto list = [](const std::vector<double>& values) {
      std::string out = "[";
      for (std::size_t i = 0; i < values.size(); ++i) out += (i == 0 ? "" : ", ") + JsonNumber(values[i]);
      return out + "]";
    };
    text += ",\n  \"residual_whiteness\": [";
    for (std::size_t i = 0; i < result.whiteness.size(); ++i) {
      const ResidualWhiteness& w = result.whiteness[i];
      text += (i == 0 ? "\n    " : ",\n    ") + std::string("{\"series\": ") + JsonString(w.series) +
              ", \"count\": " + std::to_string(w.count) +
              ", \"sample_interval_s\": " + JsonNumber(w.sample_interval_s) +
              ", \"lags_s\": " + list(w.lags_s) + ", \"autocorrelation\": " + list(w.autocorrelation) +
              ", \"effective_sample_size\": " + JsonNumber(w.effective_sample_size) +
              ", \"sigma_optimism_factor\": " + JsonNumber(w.sigma_optimism_factor) +
              ", \"white\": " + (w.white ? "true" : "false") + "}";
    }
    text += "\n  ]";
  }
  if (result.joint) text += ",\n  \"joint\": " + JointJson(*result.joint);
  text += "\n}\n";
  return text;
}

void WriteCalibrationJson(const std::string& path, const CalibrationResult& result) {
  WriteFileAtomically(path, CalibrationToJson(result));
}

CalibrationResult ReadCalibrationJson(const std::string& path) {
  return CalibrationFromJson(io_internal::ReadWholeFile(path), path);
}

CalibrationResult CalibrationFromJson(std::string_view text, const std::string& source) {
  const Json root = Parse(text, source);
  const JsonReader reader(source);
  reader.Object(root, "the document");
  CalibrationResult result;
  result.method = reader.String(reader.Member(root, "method", "\"method\""), "method");

  const Json& parameters = reader.Object(reader.Member(root, "parameters", "\"parameters\""), "parameters");
  for (const auto& [name, entry] : parameters.items()) {
    const std::string where = "parameters." + name;
    reader.Object(entry, where);
    CalibrationParameter parameter;
    parameter.name = name;
    const Json& value = reader.Member(entry, "value", where + ".value");
    if (value.is_null()) throw reader.Error(where + ".value", "is null (the method gave no estimate)");
    parameter.value = reader.Number(value, where + ".value");
    const auto sigma = entry.find("sigma");
    parameter.sigma = sigma == entry.end() ? kNaN : reader.NumberOrNull(*sigma, where + ".sigma");
    const auto observable = entry.find("observable");
    if (observable != entry.end()) {
      if (!observable->is_boolean()) throw reader.Error(where + ".observable", "must be true or false");
      parameter.observable = observable->get<bool>();
    }
    const auto identified_as = entry.find("identified_as");
    if (identified_as != entry.end()) result.identified_as[name] = reader.String(*identified_as, where + ".identified_as");
    result.parameters.push_back(parameter);
  }
  // SPEC §5: these two are always there.
  for (const char* required : {"heading_misalignment_deg", "tilt_error_deg"}) {
    if (result.Find(required) == nullptr) throw InputError::In(source, std::string("missing parameters.") + required);
  }

  const auto covariance = root.find("covariance");
  if (covariance != root.end()) {
    reader.Object(*covariance, "covariance");
    const Json& names = reader.Array(reader.Member(*covariance, "names", "covariance.names"), "covariance.names");
    for (std::size_t i = 0; i < names.size(); ++i) {
      result.covariance_names.push_back(reader.String(names[i], "covariance.names[" + std::to_string(i) + "]"));
    }
    const Json& matrix = reader.Array(reader.Member(*covariance, "matrix", "covariance.matrix"), "covariance.matrix");
    const std::size_t n = names.size();
    if (matrix.size() != n) {
      throw reader.Error("covariance.matrix", "has " + std::to_string(matrix.size()) + " rows for " +
                                                  std::to_string(n) + " names");
    }
    // Every row is checked before the n x n matrix is allocated: n names and n empty rows take
    // a few bytes each in the file, n^2 doubles do not (found in review for the fuzzing work: a
    // 1.4 MB file with 200000 names and empty rows asked for 320 GB and threw std::bad_alloc).
    for (std::size_t row = 0; row < n; ++row) {
      const std::string where = "covariance.matrix[" + std::to_string(row) + "]";
      const Json& values = reader.Array(matrix[row], where);
      if (values.size() != n) {
        throw reader.Error(where, "has " + std::to_string(values.size()) + " entries for " + std::to_string(n) + " names");
      }
    }
    result.covariance.resize(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
    for (std::size_t row = 0; row < n; ++row) {
      const std::string where = "covariance.matrix[" + std::to_string(row) + "]";
      const Json& values = matrix[row];
      for (std::size_t col = 0; col < n; ++col) {
        result.covariance(static_cast<Eigen::Index>(row), static_cast<Eigen::Index>(col)) =
            reader.NumberOrNull(values[col], where + "[" + std::to_string(col) + "]");
      }
    }
  }

  const auto runtime = root.find("runtime_s");
  if (runtime != root.end()) result.runtime_s = reader.NumberOrNull(*runtime, "runtime_s");

  const auto summary = root.find("summary");
  if (summary != root.end()) {
    for (const auto& [name, value] : reader.Object(*summary, "summary").items()) {
      result.summary[name] = reader.NumberOrNull(value, "summary." + name);
    }
  }
  const auto warnings = root.find("warnings");
  if (warnings != root.end()) {
    const Json& list = reader.Array(*warnings, "warnings");
    for (std::size_t i = 0; i < list.size(); ++i) {
      result.warnings.push_back(reader.String(list[i], "warnings[" + std::to_string(i) + "]"));
    }
  }

  const auto assumptions = root.find("assumptions");
  if (assumptions != root.end()) {
    const Json& list = reader.Array(*assumptions, "assumptions");
    for (std::size_t i = 0; i < list.size(); ++i) {
      result.assumptions.push_back(reader.String(list[i], "assumptions[" + std::to_string(i) + "]"));
    }
  }

  const auto noise_model = root.find("noise_model");
  if (noise_model != root.end()) {
    for (const auto& [name, entry] : reader.Object(*noise_model, "noise_model").items()) {
      const std::string where = "noise_model." + name;
      reader.Object(entry, where);
      NoiseModelValue value;
      value.name = name;
      value.value = reader.NumberOrNull(reader.Member(entry, "value", where + ".value"), where + ".value");
      const auto sigma = entry.find("sigma");
      value.sigma = sigma == entry.end() ? kNaN : reader.NumberOrNull(*sigma, where + ".sigma");
      const auto source_key = entry.find("source");
      if (source_key != entry.end()) value.source = reader.String(*source_key, where + ".source");
      result.noise_model.push_back(value);
    }
  }
  const auto whiteness = root.find("residual_whiteness");
  if (whiteness != root.end()) {
    const Json& list = reader.Array(*whiteness, "residual_whiteness");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string where = "residual_whiteness[" + std::to_string(i) + "]";
      const Json& entry = reader.Object(list[i], where);
      ResidualWhiteness w;
      w.series = reader.String(reader.Member(entry, "series", where + ".series"), where + ".series");
      const Json& count = reader.Member(entry, "count", where + ".count");
      if (!count.is_number_integer() || count.get<std::int64_t>() < 0 ||
          count.get<std::int64_t>() > std::numeric_limits<int>::max()) {
        throw reader.Error(where + ".count", "must be a whole number >= 0");
      }
      w.count = static_cast<int>(count.get<std::int64_t>());
      const auto numbers = [&](const char* key) {
        std::vector<double> values;
        const std::string at = where + "." + key;
        const Json& array = reader.Array(reader.Member(entry, key, at), at);
        for (std::size_t k = 0; k < array.size(); ++k) {
          values.push_back(reader.NumberOrNull(array[k], at + "[" + std::to_string(k) + "]"));
        }
        return values;
      };
      w.lags_s = numbers("lags_s");
      w.autocorrelation = numbers("autocorrelation");
      if (w.lags_s.size() != w.autocorrelation.size()) {
        throw reader.Error(where + ".autocorrelation", "has " + std::to_string(w.autocorrelation.size()) +
                                                           " values for " + std::to_string(w.lags_s.size()) + " lags");
      }
      const auto number = [&](const char* key) {
        const std::string at = where + "." + key;
        return reader.NumberOrNull(reader.Member(entry, key, at), at);
      };
      w.sample_interval_s = number("sample_interval_s");
      w.effective_sample_size = number("effective_sample_size");
      w.sigma_optimism_factor = number("sigma_optimism_factor");
      const Json& white = reader.Member(entry, "white", where + ".white");
      if (!white.is_boolean()) throw reader.Error(where + ".white", "must be true or false");
      w.white = white.get<bool>();
      result.whiteness.push_back(w);
    }
  }

  result.calibration = CalibrationFromParameters(result, source);
  return result;
}

}  // namespace ldvcal
