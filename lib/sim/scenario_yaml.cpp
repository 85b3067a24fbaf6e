// Scenario files: YAML in the units their keys name, converted to SI once here
// (docs/scenarios.md describes the format key by key).

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

#include "ldvcal/core/error.h"
#include "ldvcal/sim/scenario.h"

namespace ldvcal::sim {
namespace {

// Unit factors of the file format: file value * factor = SI value.
constexpr double kDphFactor = kDphToRadps;
constexpr double kDpshFactor = kDpshToRadpss;
constexpr double kUgFactor = kMicroGToMps2;
constexpr double kUgpsHzFactor = kUgpsHzToMpsps;
constexpr double kDegPerG = kDegToRad / kStandardGravity_mps2;
constexpr double kPpmFactor = 1e-6;

enum class Range { kAny, kPositive, kNonNegative };

// A YAML mapping being read: each key read is marked, and Finish() rejects the others, so a
// misspelt key is an error rather than a silently ignored setting.
class Section {
 public:
  Section(const YAML::Node& node, const std::string& source, std::string name)
      : node_(node), source_(source), name_(std::move(name)) {
    if (!node_.IsMap()) throw Error(node_, name_ + ": expected a mapping of key: value");
  }

  InputError Error(const YAML::Node& at, const std::string& problem) const {
    const YAML::Mark mark = at.Mark();
    const long line = mark.is_null() ? Line() : mark.line + 1;
    return InputError::At(source_, line, problem);
  }
  long Line() const {
    const YAML::Mark mark = node_.Mark();
    return mark.is_null() ? 1 : mark.line + 1;
  }

  bool Has(const char* key) const { return static_cast<bool>(node_[key]); }

  YAML::Node Get(const char* key) {
    used_.insert(key);
    const YAML::Node& node = node_;  // const access never inserts the key
    return node[key];
  }

  double Number(const char* key, double fallback_si, double to_si, Range range = Range::kAny) {
    const YAML::Node value = Get(key);
    if (!value) return fallback_si;
    return ToSi(value, key, to_si, range);
  }

  Eigen::Vector3d Vector(const char* key, const Eigen::Vector3d& fallback_si, double to_si) {
    const YAML::Node value = Get(key);
    if (!value) return fallback_si;
    return ToVector(value, key, to_si);
  }

  std::optional<Eigen::Vector3d> OptionalVector(const char* key, double to_si) {
    const YAML::Node value = Get(key);
    if (!value || value.IsNull()) return std::nullopt;
    return ToVector(value, key, to_si);
  }

  long Integer(const char* key, long fallback, long min, long max) {
    const YAML::Node value = Get(key);
    if (!value) return fallback;
    long result = 0;
    try {
      result = value.as<long>();
    } catch (const YAML::Exception&) {
      throw Error(value, Qualified(key) + ": expected an integer");
    }
    if (result < min || result > max) {
      throw Error(value, Qualified(key) + ": must be between " + std::to_string(min) + " and " +
                             std::to_string(max));
    }
    return result;
  }

  std::uint64_t Seed(const char* key, std::uint64_t fallback) {
    const YAML::Node value = Get(key);
    if (!value) return fallback;
    try {
      return value.as<std::uint64_t>();
    } catch (const YAML::Exception&) {
      throw Error(value, Qualified(key) + ": expected a non-negative integer");
    }
  }

  std::string Text(const char* key, const std::string& fallback) {
    const YAML::Node value = Get(key);
    if (!value) return fallback;
    if (!value.IsScalar()) throw Error(value, Qualified(key) + ": expected text");
    return value.as<std::string>();
  }

  bool Flag(const char* key, bool fallback) {
    const YAML::Node value = Get(key);
    if (!value) return fallback;
    try {
      return value.as<bool>();
    } catch (const YAML::Exception&) {
      throw Error(value, Qualified(key) + ": expected true or false");
    }
  }

  double ToSi(const YAML::Node& value, const std::string& key, double to_si, Range range) const {
    double x = 0.0;
    if (!value.IsScalar()) throw Error(value, Qualified(key) + ": expected a number");
    try {
      x = value.as<double>();
    } catch (const YAML::Exception&) {
      throw Error(value, Qualified(key) + ": expected a number, got '" + value.Scalar() + "'");
    }
    if (!std::isfinite(x)) throw Error(value, Qualified(key) + ": must be finite");
    if (range == Range::kPositive && !(x > 0.0)) throw Error(value, Qualified(key) + ": must be positive");
    if (range == Range::kNonNegative && !(x >= 0.0)) throw Error(value, Qualified(key) + ": must be >= 0");
    return x * to_si;
  }

  Eigen::Vector3d ToVector(const YAML::Node& value, const std::string& key, double to_si) const {
    if (!value.IsSequence() || value.size() != 3) {
      throw Error(value, Qualified(key) + ": expected a list of 3 numbers [x, y, z]");
    }
    Eigen::Vector3d v;
    for (std::size_t i = 0; i < 3; ++i) v[static_cast<Eigen::Index>(i)] = ToSi(value[i], key, to_si, Range::kAny);
    return v;
  }

  void Finish() const {
    for (const auto& item : node_) {
      const std::string key = item.first.as<std::string>();
      if (used_.count(key) == 0) throw Error(item.first, Qualified(key) + ": unknown key");
    }
  }

  std::string Qualified(const std::string& key) const { return name_.empty() ? key : name_ + "." + key; }
  const std::string& name() const { return name_; }

 private:
  YAML::Node node_;
  std::string source_;
  std::string name_;
  std::set<std::string> used_;
};

DriveSegment ReadSegment(const YAML::Node& node, const std::string& source, std::size_t index) {
  Section s(node, source, "profile[" + std::to_string(index) + "]");
  const std::string type = s.Text("type", "");
  DriveSegment seg;
  if (type == "stop") {
    seg.type = SegmentType::kStop;
    seg.duration_s = s.Number("duration_s", 0.0, 1.0, Range::kPositive);
    if (!s.Has("duration_s")) throw s.Error(node, s.Qualified("duration_s") + ": required for a stop");
  } else if (type == "cruise") {
    seg.type = SegmentType::kCruise;
    seg.duration_s = s.Number("duration_s", 0.0, 1.0, Range::kPositive);
    seg.distance_m = s.Number("distance_m", 0.0, 1.0, Range::kPositive);
    if (s.Has("duration_s") == s.Has("distance_m")) {
      throw s.Error(node, s.name() + ": a cruise needs exactly one of duration_s, distance_m");
    }
  } else if (type == "speed") {
    seg.type = SegmentType::kSpeed;
    if (!s.Has("to_mps")) throw s.Error(node, s.Qualified("to_mps") + ": required for a speed change");
    seg.speed_mps = s.Number("to_mps", 0.0, 1.0, Range::kNonNegative);
    seg.accel_mps2 = s.Number("accel_mps2", seg.accel_mps2, 1.0, Range::kPositive);
    seg.ramp_s = s.Number("ramp_s", seg.ramp_s, 1.0, Range::kPositive);
  } else if (type == "turn") {
    seg.type = SegmentType::kTurn;
    if (!s.Has("angle_deg")) throw s.Error(node, s.Qualified("angle_deg") + ": required for a turn");
    seg.angle_rad = s.Number("angle_deg", 0.0, kDegToRad);
    seg.yaw_rate_radps = s.Number("rate_dps", seg.yaw_rate_radps, kDegToRad, Range::kPositive);
    seg.ramp_s = s.Number("ramp_s", seg.ramp_s, 1.0, Range::kPositive);
  } else {
    throw s.Error(node["type"] ? node["type"] : node,
                  s.Qualified("type") + ": expected stop, cruise, speed or turn, got '" + type + "'");
  }
  s.Finish();
  return seg;
}

Scenario Parse(const YAML::Node& root, const std::string& source) {
  if (!root || root.IsNull()) throw InputError::In(source, "empty scenario");
  Section top(root, source, "");
  Scenario sc;
  sc.name = top.Text("name", "");
  sc.description = top.Text("description", "");
  sc.perfect_sensors = top.Flag("perfect_sensors", false);
  sc.declare_error_processes = top.Flag("declare_error_processes", false);

  RoadDrive& d = sc.drive;
  if (const YAML::Node node = top.Get("start")) {
    Section s(node, source, "start");
    d.start.lat_rad = s.Number("lat_deg", d.start.lat_rad, kDegToRad);
    d.start.lon_rad = s.Number("lon_deg", d.start.lon_rad, kDegToRad);
    d.start.height_m = s.Number("height_m", d.start.height_m, 1.0);
    d.start_yaw_rad = s.Number("yaw_deg", d.start_yaw_rad, kDegToRad);
    d.start_speed_mps = s.Number("speed_mps", d.start_speed_mps, 1.0, Range::kNonNegative);
    s.Finish();
  }

  const YAML::Node profile = top.Get("profile");
  if (!profile) throw InputError::At(source, top.Line(), "profile: required (the list of drive segments)");
  if (!profile.IsSequence() || profile.size() == 0) {
    throw top.Error(profile, "profile: expected a non-empty list of segments");
  }
  std::vector<long> segment_lines;
  for (std::size_t i = 0; i < profile.size(); ++i) {
    d.segments.push_back(ReadSegment(profile[i], source, i));
    segment_lines.push_back(profile[i].Mark().line + 1);
  }

  std::vector<long> grade_lines;
  long road_line = top.Line();
  if (const YAML::Node node = top.Get("road")) {
    Section s(node, source, "road");
    road_line = s.Line();
    d.start_grade_rad = std::atan(s.Number("start_grade_percent", 100.0 * std::tan(d.start_grade_rad), 0.01));
    if (const YAML::Node grades = s.Get("grade")) {
      if (!grades.IsSequence()) throw s.Error(grades, "road.grade: expected a list");
      for (std::size_t i = 0; i < grades.size(); ++i) {
        Section g(grades[i], source, "road.grade[" + std::to_string(i) + "]");
        GradeChange change;
        change.at_m = g.Number("at_m", 0.0, 1.0, Range::kNonNegative);
        change.grade_rad = std::atan(g.Number("grade_percent", 0.0, 0.01));
        change.length_m = g.Number("length_m", change.length_m, 1.0, Range::kPositive);
        if (!g.Has("at_m") || !g.Has("grade_percent")) {
          throw g.Error(grades[i], "road.grade[" + std::to_string(i) + "]: at_m and grade_percent are required");
        }
        g.Finish();
        d.grade_changes.push_back(change);
        grade_lines.push_back(grades[i].Mark().line + 1);
      }
    }
    s.Finish();
  }

  if (const YAML::Node node = top.Get("vehicle")) {
    Section s(node, source, "vehicle");
    d.body.pitch_per_accel_rad_per_mps2 =
        s.Number("pitch_gradient_deg_per_g", d.body.pitch_per_accel_rad_per_mps2, kDegPerG);
    d.body.roll_per_lateral_accel_rad_per_mps2 =
        s.Number("roll_gradient_deg_per_g", d.body.roll_per_lateral_accel_rad_per_mps2, kDegPerG);
    s.Finish();
  }

  if (const YAML::Node node = top.Get("jolts")) {
    Section s(node, source, "jolts");
    JoltOptions& j = d.jolts;
    j.pitch_rms_rad = s.Number("pitch_rms_deg", j.pitch_rms_rad, kDegToRad, Range::kNonNegative);
    j.roll_rms_rad = s.Number("roll_rms_deg", j.roll_rms_rad, kDegToRad, Range::kNonNegative);
    j.heave_rms_m = s.Number("heave_rms_m", j.heave_rms_m, 1.0, Range::kNonNegative);
    if (const YAML::Node band = s.Get("band_hz")) {
      if (!band.IsSequence() || band.size() != 2) {
        throw s.Error(band, "jolts.band_hz: expected [min, max] in Hz");
      }
      j.min_frequency_hz = s.ToSi(band[0], "band_hz", 1.0, Range::kPositive);
      j.max_frequency_hz = s.ToSi(band[1], "band_hz", 1.0, Range::kPositive);
      if (j.max_frequency_hz < j.min_frequency_hz) throw s.Error(band, "jolts.band_hz: max below min");
    }
    j.components = static_cast<int>(s.Integer("components", j.components, 1, 64));
    j.full_speed_mps = s.Number("full_speed_mps", j.full_speed_mps, 1.0, Range::kPositive);
    j.seed = s.Seed("seed", j.seed);
    s.Finish();
  }

  if (const YAML::Node node = top.Get("misalignment")) {
    Section s(node, source, "misalignment");
    sc.misalignment.heading_rad = s.Number("heading_deg", 0.0, kDegToRad);
    sc.misalignment.pitch_rad = s.Number("pitch_deg", 0.0, kDegToRad);
    sc.misalignment.roll_rad = s.Number("roll_deg", 0.0, kDegToRad);
    s.Finish();
  }

  if (const YAML::Node node = top.Get("imu")) {
    Section s(node, source, "imu");
    ImuScenario& m = sc.imu;
    m.rate_hz = s.Number("rate_hz", m.rate_hz, 1.0, Range::kPositive);
    m.gyro_bias_sigma_radps = s.Number("gyro_bias_dph", m.gyro_bias_sigma_radps, kDphFactor, Range::kNonNegative);
    m.gyro_bias_radps = s.OptionalVector("gyro_bias_true_dph", kDphFactor);
    m.gyro_arw_radpsqrts = s.Number("gyro_arw_dpsh", m.gyro_arw_radpsqrts, kDpshFactor, Range::kNonNegative);
    m.accel_bias_sigma_mps2 = s.Number("accel_bias_ug", m.accel_bias_sigma_mps2, kUgFactor, Range::kNonNegative);
    m.accel_bias_mps2 = s.OptionalVector("accel_bias_true_ug", kUgFactor);
    m.accel_vrw_mpspsqrts = s.Number("accel_vrw_ugpsHz", m.accel_vrw_mpspsqrts, kUgpsHzFactor, Range::kNonNegative);
    m.gyro_bias_instability_radps =
        s.Number("gyro_bias_instability_dph", m.gyro_bias_instability_radps, kDphFactor, Range::kNonNegative);
    m.accel_bias_instability_mps2 =
        s.Number("accel_bias_instability_ug", m.accel_bias_instability_mps2, kUgFactor, Range::kNonNegative);
    m.bias_correlation_s = s.Number("bias_correlation_s", m.bias_correlation_s, 1.0, Range::kNonNegative);
    if ((m.gyro_bias_instability_radps > 0.0 || m.accel_bias_instability_mps2 > 0.0) && !(m.bias_correlation_s > 0.0)) {
      throw s.Error(s.Has("bias_correlation_s") ? node["bias_correlation_s"] : node,
                    "imu.bias_correlation_s: must be positive where a bias instability is given");
    }
    m.gyro_scale_factor_sigma = s.Number("gyro_scale_factor_ppm", m.gyro_scale_factor_sigma, kPpmFactor, Range::kNonNegative);
    m.gyro_scale_factor = s.OptionalVector("gyro_scale_factor_true_ppm", kPpmFactor);
    m.accel_scale_factor_sigma =
        s.Number("accel_scale_factor_ppm", m.accel_scale_factor_sigma, kPpmFactor, Range::kNonNegative);
    m.accel_scale_factor = s.OptionalVector("accel_scale_factor_true_ppm", kPpmFactor);
    s.Finish();
  }

  if (const YAML::Node node = top.Get("ldv")) {
    Section s(node, source, "ldv");
    LdvScenario& l = sc.ldv;
    l.wavelength_m = s.Number("wavelength_m", l.wavelength_m, 1.0, Range::kPositive);
    l.design_tilt_rad = s.Number("design_tilt_deg", l.design_tilt_rad, kDegToRad, Range::kPositive);
    l.tilt_error_beam1_rad = s.Number("tilt_error_beam1_deg", l.tilt_error_beam1_rad, kDegToRad);
    l.tilt_error_beam2_rad = s.Number("tilt_error_beam2_deg", l.tilt_error_beam2_rad, kDegToRad);
    l.velocity_noise_mps = s.Number("velocity_noise_mps", l.velocity_noise_mps, 1.0, Range::kNonNegative);
    l.lever_arm_b_m = s.Vector("lever_arm_b_m", l.lever_arm_b_m, 1.0);
    l.min_trackable_speed_mps =
        s.Number("min_trackable_speed_mps", l.min_trackable_speed_mps, 1.0, Range::kNonNegative);
    l.time_offset_s = s.Number("time_offset_s", l.time_offset_s, 1.0);
    l.velocity_noise_rel = s.Number("velocity_noise_rel", l.velocity_noise_rel, 1.0, Range::kNonNegative);
    if (!(l.velocity_noise_rel < 1.0)) throw s.Error(node["velocity_noise_rel"], "ldv.velocity_noise_rel: must be below 1");
    l.scale_wander_sigma = s.Number("scale_wander_ppm", l.scale_wander_sigma, kPpmFactor, Range::kNonNegative);
    l.scale_wander_tau_s = s.Number("scale_wander_tau_s", l.scale_wander_tau_s, 1.0, Range::kNonNegative);
    if (l.scale_wander_sigma > 0.0 && !(l.scale_wander_tau_s > 0.0)) {
      throw s.Error(s.Has("scale_wander_tau_s") ? node["scale_wander_tau_s"] : node,
                    "ldv.scale_wander_tau_s: must be positive where scale_wander_ppm is given");
    }
    if (const YAML::Node faults = s.Get("dropouts")) {
      Section f(faults, source, "ldv.dropouts");
      LdvDropouts& dr = l.dropouts;
      dr.fraction = f.Number("fraction", dr.fraction, 1.0, Range::kNonNegative);
      dr.mean_burst_s = f.Number("mean_burst_s", dr.mean_burst_s, 1.0, Range::kNonNegative);
      const std::string mode = f.Text("mode", "missing");
      if (mode == "missing") {
        dr.mode = LdvDropoutMode::kMissing;
      } else if (mode == "zero") {
        dr.mode = LdvDropoutMode::kZero;
      } else {
        throw f.Error(faults["mode"], "ldv.dropouts.mode: expected missing or zero, got '" + mode + "'");
      }
      f.Finish();
    }
    s.Finish();
  }

  if (const YAML::Node node = top.Get("gnss")) {
    Section s(node, source, "gnss");
    GnssScenario& g = sc.gnss;
    g.rate_hz = s.Number("rate_hz", g.rate_hz, 1.0, Range::kPositive);
    g.sigma_enu_m = s.Vector("sigma_enu_m", g.sigma_enu_m, 1.0);
    g.lever_arm_b_m = s.Vector("lever_arm_b_m", g.lever_arm_b_m, 1.0);
    g.markov_sigma_enu_m = s.Vector("markov_sigma_enu_m", g.markov_sigma_enu_m, 1.0);
    if (!(g.markov_sigma_enu_m.minCoeff() >= 0.0)) {
      throw s.Error(node["markov_sigma_enu_m"], "gnss.markov_sigma_enu_m: must be >= 0");
    }
    g.markov_tau_s = s.Number("markov_tau_s", g.markov_tau_s, 1.0, Range::kNonNegative);
    if (g.markov_sigma_enu_m.maxCoeff() > 0.0 && !(g.markov_tau_s > 0.0)) {
      throw s.Error(s.Has("markov_tau_s") ? node["markov_tau_s"] : node,
                    "gnss.markov_tau_s: must be positive where markov_sigma_enu_m is given");
    }
    if (const YAML::Node faults = s.Get("outliers")) {
      Section f(faults, source, "gnss.outliers");
      GnssOutliers& o = g.outliers;
      o.fraction = f.Number("fraction", o.fraction, 1.0, Range::kNonNegative);
      o.min_m = f.Number("min_m", o.min_m, 1.0, Range::kNonNegative);
      o.max_m = f.Number("max_m", o.max_m, 1.0, Range::kNonNegative);
      if (o.max_m < o.min_m) throw f.Error(faults, "gnss.outliers: max_m below min_m");
      f.Finish();
    }
    if (const YAML::Node outages = s.Get("outages")) {
      if (!outages.IsSequence()) throw s.Error(outages, "gnss.outages: expected a list of {start_s, duration_s}");
      for (std::size_t i = 0; i < outages.size(); ++i) {
        const std::string name = "gnss.outages[" + std::to_string(i) + "]";
        Section f(outages[i], source, name);
        if (!f.Has("start_s") || !f.Has("duration_s")) {
          throw f.Error(outages[i], name + ": start_s and duration_s are required");
        }
        GnssOutage o;
        o.start_s = f.Number("start_s", 0.0, 1.0, Range::kNonNegative);
        o.duration_s = f.Number("duration_s", 0.0, 1.0, Range::kPositive);
        f.Finish();
        g.outages.push_back(o);
      }
    }
    s.Finish();
  }
  top.Finish();

  // Whole-drive checks, reported at the segment (or grade change) they concern.
  std::string why;
  DriveIssue issue;
  if (!d.IsValid(&why, &issue)) {
    long line = top.Line();
    std::string where;
    if (issue.part == DriveIssue::Part::kSegment) {
      line = segment_lines[issue.index];
      where = "profile[" + std::to_string(issue.index) + "]: ";
    } else if (issue.part == DriveIssue::Part::kGradeChange) {
      line = grade_lines[issue.index];
      where = "road.grade[" + std::to_string(issue.index) + "]: ";
    } else {
      line = road_line;
    }
    throw InputError::At(source, line, where + why);
  }
  if (!sc.IsValid(&why)) throw InputError::In(source, why);
  return sc;
}

// ---- writing ----

std::string Num(double x) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.15g", x == 0.0 ? 0.0 : x);  // no "-0"
  return buffer;
}

std::string Vec(const Eigen::Vector3d& v, double from_si) {
  return "[" + Num(v.x() / from_si) + ", " + Num(v.y() / from_si) + ", " + Num(v.z() / from_si) + "]";
}

std::string Quoted(const std::string& text) {
  std::string out = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out + "\"";
}

std::string SegmentYaml(const DriveSegment& s) {
  switch (s.type) {
    case SegmentType::kStop:
      return "{type: stop, duration_s: " + Num(s.duration_s) + "}";
    case SegmentType::kCruise:
      return s.duration_s > 0.0 ? "{type: cruise, duration_s: " + Num(s.duration_s) + "}"
                                : "{type: cruise, distance_m: " + Num(s.distance_m) + "}";
    case SegmentType::kSpeed:
      return "{type: speed, to_mps: " + Num(s.speed_mps) + ", accel_mps2: " + Num(s.accel_mps2) +
             ", ramp_s: " + Num(s.ramp_s) + "}";
    case SegmentType::kTurn:
      return "{type: turn, angle_deg: " + Num(s.angle_rad / kDegToRad) +
             ", rate_dps: " + Num(s.yaw_rate_radps / kDegToRad) + ", ramp_s: " + Num(s.ramp_s) + "}";
  }
  return "{}";
}

}  // namespace

Scenario ParseScenarioYaml(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw InputError::At(source, e.mark.line + 1, "bad YAML: " + e.msg);
  }
  try {
    return Parse(root, source);
  } catch (const YAML::Exception& e) {  // anything the checks above did not anticipate
    throw InputError::At(source, e.mark.is_null() ? 1 : e.mark.line + 1, e.msg);
  }
}

Scenario LoadScenario(const std::string& name_or_path) {
  if (name_or_path == "paper-sim") return PaperSimScenario();
  if (name_or_path == "paper-drive") return PaperDriveScenario();
  if (name_or_path == "realistic") return RealisticScenario();
  if (name_or_path == "realistic-declared") return RealisticDeclaredScenario();
  std::ifstream file(name_or_path);
  if (!file) {
    throw InputError("unknown scenario '" + name_or_path +
                     "': not a built-in name (paper-sim, paper-drive, realistic, realistic-declared) and no such file");
  }
  std::stringstream text;
  text << file.rdbuf();
  return ParseScenarioYaml(text.str(), name_or_path);
}

std::string ScenarioToYaml(const Scenario& sc) {
  std::ostringstream out;
  const RoadDrive& d = sc.drive;
  out << "name: " << Quoted(sc.name) << "\n";
  out << "description: " << Quoted(sc.description) << "\n";
  out << "perfect_sensors: " << (sc.perfect_sensors ? "true" : "false") << "\n";
  out << "declare_error_processes: " << (sc.declare_error_processes ? "true" : "false") << "\n";
  out << "start:\n"
      << "  lat_deg: " << Num(d.start.lat_rad / kDegToRad) << "\n"
      << "  lon_deg: " << Num(d.start.lon_rad / kDegToRad) << "\n"
      << "  height_m: " << Num(d.start.height_m) << "\n"
      << "  yaw_deg: " << Num(d.start_yaw_rad / kDegToRad) << "\n"
      << "  speed_mps: " << Num(d.start_speed_mps) << "\n";
  out << "profile:\n";
  for (const DriveSegment& s : d.segments) out << "  - " << SegmentYaml(s) << "\n";
  out << "road:\n"
      << "  start_grade_percent: " << Num(100.0 * std::tan(d.start_grade_rad)) << "\n";
  if (d.grade_changes.empty()) {
    out << "  grade: []\n";
  } else {
    out << "  grade:\n";
    for (const GradeChange& g : d.grade_changes) {
      out << "    - {at_m: " << Num(g.at_m) << ", grade_percent: " << Num(100.0 * std::tan(g.grade_rad))
          << ", length_m: " << Num(g.length_m) << "}\n";
    }
  }
  out << "vehicle:\n"
      << "  pitch_gradient_deg_per_g: " << Num(d.body.pitch_per_accel_rad_per_mps2 / kDegPerG) << "\n"
      << "  roll_gradient_deg_per_g: " << Num(d.body.roll_per_lateral_accel_rad_per_mps2 / kDegPerG) << "\n";
  const JoltOptions& j = d.jolts;
  out << "jolts:\n"
      << "  pitch_rms_deg: " << Num(j.pitch_rms_rad / kDegToRad) << "\n"
      << "  roll_rms_deg: " << Num(j.roll_rms_rad / kDegToRad) << "\n"
      << "  heave_rms_m: " << Num(j.heave_rms_m) << "\n"
      << "  band_hz: [" << Num(j.min_frequency_hz) << ", " << Num(j.max_frequency_hz) << "]\n"
      << "  components: " << j.components << "\n"
      << "  full_speed_mps: " << Num(j.full_speed_mps) << "\n"
      << "  seed: " << j.seed << "\n";
  out << "misalignment:\n"
      << "  heading_deg: " << Num(sc.misalignment.heading_rad / kDegToRad) << "\n"
      << "  pitch_deg: " << Num(sc.misalignment.pitch_rad / kDegToRad) << "\n"
      << "  roll_deg: " << Num(sc.misalignment.roll_rad / kDegToRad) << "\n";
  const ImuScenario& m = sc.imu;
  out << "imu:\n"
      << "  rate_hz: " << Num(m.rate_hz) << "\n"
      << "  gyro_bias_dph: " << Num(m.gyro_bias_sigma_radps / kDphFactor) << "\n";
  if (m.gyro_bias_radps) out << "  gyro_bias_true_dph: " << Vec(*m.gyro_bias_radps, kDphFactor) << "\n";
  out << "  gyro_arw_dpsh: " << Num(m.gyro_arw_radpsqrts / kDpshFactor) << "\n"
      << "  accel_bias_ug: " << Num(m.accel_bias_sigma_mps2 / kUgFactor) << "\n";
  if (m.accel_bias_mps2) out << "  accel_bias_true_ug: " << Vec(*m.accel_bias_mps2, kUgFactor) << "\n";
  out << "  accel_vrw_ugpsHz: " << Num(m.accel_vrw_mpspsqrts / kUgpsHzFactor) << "\n"
      << "  gyro_bias_instability_dph: " << Num(m.gyro_bias_instability_radps / kDphFactor) << "\n"
      << "  accel_bias_instability_ug: " << Num(m.accel_bias_instability_mps2 / kUgFactor) << "\n"
      << "  bias_correlation_s: " << Num(m.bias_correlation_s) << "\n"
      << "  gyro_scale_factor_ppm: " << Num(m.gyro_scale_factor_sigma / kPpmFactor) << "\n";
  if (m.gyro_scale_factor) out << "  gyro_scale_factor_true_ppm: " << Vec(*m.gyro_scale_factor, kPpmFactor) << "\n";
  out << "  accel_scale_factor_ppm: " << Num(m.accel_scale_factor_sigma / kPpmFactor) << "\n";
  if (m.accel_scale_factor) out << "  accel_scale_factor_true_ppm: " << Vec(*m.accel_scale_factor, kPpmFactor) << "\n";
  const LdvScenario& l = sc.ldv;
  out << "ldv:\n"
      << "  wavelength_m: " << Num(l.wavelength_m) << "\n"
      << "  design_tilt_deg: " << Num(l.design_tilt_rad / kDegToRad) << "\n"
      << "  tilt_error_beam1_deg: " << Num(l.tilt_error_beam1_rad / kDegToRad) << "\n"
      << "  tilt_error_beam2_deg: " << Num(l.tilt_error_beam2_rad / kDegToRad) << "\n"
      << "  velocity_noise_mps: " << Num(l.velocity_noise_mps) << "\n"
      << "  lever_arm_b_m: " << Vec(l.lever_arm_b_m, 1.0) << "\n"
      << "  min_trackable_speed_mps: " << Num(l.min_trackable_speed_mps) << "\n"
      << "  time_offset_s: " << Num(l.time_offset_s) << "\n"
      << "  velocity_noise_rel: " << Num(l.velocity_noise_rel) << "\n"
      << "  scale_wander_ppm: " << Num(l.scale_wander_sigma / kPpmFactor) << "\n"
      << "  scale_wander_tau_s: " << Num(l.scale_wander_tau_s) << "\n"
      << "  dropouts: {fraction: " << Num(l.dropouts.fraction) << ", mean_burst_s: " << Num(l.dropouts.mean_burst_s)
      << ", mode: " << (l.dropouts.mode == LdvDropoutMode::kZero ? "zero" : "missing") << "}\n";
  out << "gnss:\n"
      << "  rate_hz: " << Num(sc.gnss.rate_hz) << "\n"
      << "  sigma_enu_m: " << Vec(sc.gnss.sigma_enu_m, 1.0) << "\n"
      << "  lever_arm_b_m: " << Vec(sc.gnss.lever_arm_b_m, 1.0) << "\n"
      << "  markov_sigma_enu_m: " << Vec(sc.gnss.markov_sigma_enu_m, 1.0) << "\n"
      << "  markov_tau_s: " << Num(sc.gnss.markov_tau_s) << "\n";
  const GnssOutliers& o = sc.gnss.outliers;
  out << "  outliers: {fraction: " << Num(o.fraction) << ", min_m: " << Num(o.min_m) << ", max_m: " << Num(o.max_m)
      << "}\n";
  if (sc.gnss.outages.empty()) {
    out << "  outages: []\n";
  } else {
    out << "  outages:\n";
    for (const GnssOutage& w : sc.gnss.outages) {
      out << "    - {start_s: " << Num(w.start_s) << ", duration_s: " << Num(w.duration_s) << "}\n";
    }
  }
  return out.str();
}

}  // namespace ldvcal::sim
