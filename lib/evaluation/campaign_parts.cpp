#include "ldvcal/evaluation/campaign_parts.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "ldvcal/core/error.h"
#include "ldvcal/evaluation/crlb.h"

namespace ldvcal::evaluation {
namespace {

using Json = nlohmann::ordered_json;

/// Version of the campaign.json layout; a reader refuses others.
constexpr int kFormatVersion = 1;

Json Number(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return value;
}

// Typed access with "SOURCE: key: problem" errors.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[noreturn]] void Fail(const std::string& where, const std::string& problem) const {
    throw InputError::In(source_, where + ": " + problem);
  }
  const Json& Key(const Json& object, const std::string& key, const std::string& where) const {
    if (!object.is_object()) Fail(where, "not an object");
    const auto it = object.find(key);
    if (it == object.end()) Fail(where, "missing key '" + key + "'");
    return *it;
  }
  double Double(const Json& value, const std::string& where) const {
    if (value.is_number()) return value.get<double>();
    if (value.is_string()) {
      const std::string s = value.get<std::string>();
      if (s == "nan") return std::numeric_limits<double>::quiet_NaN();
      if (s == "inf") return std::numeric_limits<double>::infinity();
      if (s == "-inf") return -std::numeric_limits<double>::infinity();
    }
    Fail(where, "not a number");
  }
  std::string String(const Json& value, const std::string& where) const {
    if (!value.is_string()) Fail(where, "not a string");
    return value.get<std::string>();
  }
  bool Bool(const Json& value, const std::string& where) const {
    if (!value.is_boolean()) Fail(where, "not true/false");
    return value.get<bool>();
  }
  std::int64_t Integer(const Json& value, const std::string& where) const {
    if (!value.is_number_integer()) Fail(where, "not a whole number");
    return value.get<std::int64_t>();
  }
  std::uint64_t Unsigned(const Json& value, const std::string& where) const {
    if (!value.is_number_unsigned()) Fail(where, "not a whole number >= 0");
    return value.get<std::uint64_t>();
  }
  int Int(const Json& value, const std::string& where) const {
    const std::int64_t v = Integer(value, where);
    if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) Fail(where, "out of range");
    return static_cast<int>(v);
  }
  const Json& Array(const Json& value, const std::string& where) const {
    if (!value.is_array()) Fail(where, "not an array");
    return value;
  }
  Method MethodNamed(const Json& value, const std::string& where) const {
    Method m;
    if (!ParseMethod(String(value, where), &m)) Fail(where, "unknown method '" + value.get<std::string>() + "'");
    return m;
  }

 private:
  std::string source_;
};

Json SettingsToJson(const CampaignSettings& c) {
  Json methods = Json::array();
  for (Method m : c.methods) methods.push_back(MethodName(m));
  return {{"scenario", c.scenario},
          {"scenario_name", c.scenario_name},
          {"scenario_fingerprint", c.scenario_fingerprint},
          {"config", c.config},
          {"config_fingerprint", c.config_fingerprint},
          {"runs", c.runs},
          {"first_seed", c.first_seed},
          {"methods", methods},
          {"crlb", c.crlb}};
}

CampaignSettings SettingsFromJson(const Json& j, const Reader& r) {
  const std::string w = "campaign";
  CampaignSettings c;
  c.scenario = r.String(r.Key(j, "scenario", w), w + ".scenario");
  c.scenario_name = r.String(r.Key(j, "scenario_name", w), w + ".scenario_name");
  c.scenario_fingerprint = r.String(r.Key(j, "scenario_fingerprint", w), w + ".scenario_fingerprint");
  c.config = r.String(r.Key(j, "config", w), w + ".config");
  c.config_fingerprint = r.String(r.Key(j, "config_fingerprint", w), w + ".config_fingerprint");
  c.runs = r.Int(r.Key(j, "runs", w), w + ".runs");
  c.first_seed = r.Unsigned(r.Key(j, "first_seed", w), w + ".first_seed");
  for (const Json& m : r.Array(r.Key(j, "methods", w), w + ".methods")) c.methods.push_back(r.MethodNamed(m, w + ".methods"));
  c.crlb = r.Bool(r.Key(j, "crlb", w), w + ".crlb");
  if (c.runs < 1) r.Fail(w + ".runs", "must be >= 1");
  if (c.methods.empty()) r.Fail(w + ".methods", "empty");
  return c;
}

Json RecordToJson(const MethodRunRecord& rec) {
  Json params = Json::array();
  for (const ParameterRecord& p : rec.parameters) {
    params.push_back({{"name", p.name},
                      {"estimate", Number(p.estimate)},
                      {"sigma", Number(p.sigma)},
                      {"truth", Number(p.truth)},
                      {"reference", Number(p.reference)},
                      {"observable", p.observable}});
  }
  Json summary = Json::object();
  for (const auto& [name, value] : rec.summary) summary[name] = Number(value);
  return {{"seed", rec.seed},
          {"method", MethodName(rec.method)},
          {"ok", rec.ok},
          {"failure", rec.failure},
          {"wall_time_s", Number(rec.wall_time_s)},
          {"joint_nees", Number(rec.joint_nees)},
          {"joint_dimension", rec.joint_dimension},
          {"parameters", params},
          {"summary", summary}};
}

MethodRunRecord RecordFromJson(const Json& j, const Reader& r, const std::string& w) {
  MethodRunRecord rec;
  rec.seed = r.Unsigned(r.Key(j, "seed", w), w + ".seed");
  rec.method = r.MethodNamed(r.Key(j, "method", w), w + ".method");
  rec.ok = r.Bool(r.Key(j, "ok", w), w + ".ok");
  rec.failure = r.String(r.Key(j, "failure", w), w + ".failure");
  rec.wall_time_s = r.Double(r.Key(j, "wall_time_s", w), w + ".wall_time_s");
  rec.joint_nees = r.Double(r.Key(j, "joint_nees", w), w + ".joint_nees");
  rec.joint_dimension = r.Int(r.Key(j, "joint_dimension", w), w + ".joint_dimension");
  const Json& params = r.Array(r.Key(j, "parameters", w), w + ".parameters");
  for (std::size_t i = 0; i < params.size(); ++i) {
    const std::string pw = w + ".parameters[" + std::to_string(i) + "]";
    const Json& pj = params[i];
    ParameterRecord p;
    p.name = r.String(r.Key(pj, "name", pw), pw + ".name");
    p.estimate = r.Double(r.Key(pj, "estimate", pw), pw + ".estimate");
    p.sigma = r.Double(r.Key(pj, "sigma", pw), pw + ".sigma");
    p.truth = r.Double(r.Key(pj, "truth", pw), pw + ".truth");
    p.reference = r.Double(r.Key(pj, "reference", pw), pw + ".reference");
    p.observable = r.Bool(r.Key(pj, "observable", pw), pw + ".observable");
    rec.parameters.push_back(p);
  }
  const Json& summary = r.Key(j, "summary", w);
  if (!summary.is_object()) r.Fail(w + ".summary", "not an object");
  for (auto it = summary.begin(); it != summary.end(); ++it) {
    rec.summary[it.key()] = r.Double(it.value(), w + ".summary." + it.key());
  }
  return rec;
}

// The records a part must hold: its runs' seeds, seed-major, methods in campaign order.
void CheckRecords(const CampaignPart& part, const Reader& r) {
  const RunRange range = ShardRuns(part.campaign.runs, part.shard);
  const std::size_t methods = part.campaign.methods.size();
  if (part.result.runs.size() != static_cast<std::size_t>(range.runs) * methods) {
    r.Fail("records", "holds " + std::to_string(part.result.runs.size()) + " records, shard " +
                          std::to_string(part.shard.index) + "/" + std::to_string(part.shard.count) + " has " +
                          std::to_string(range.runs) + " runs x " + std::to_string(methods) + " methods");
  }
  for (std::size_t k = 0; k < part.result.runs.size(); ++k) {
    const MethodRunRecord& rec = part.result.runs[k];
    const std::uint64_t seed = part.campaign.first_seed + static_cast<std::uint64_t>(range.first) + k / methods;
    if (rec.seed != seed || rec.method != part.campaign.methods[k % methods]) {
      r.Fail("records[" + std::to_string(k) + "]", "is seed " + std::to_string(rec.seed) + " " +
                                                        MethodName(rec.method) + ", expected seed " +
                                                        std::to_string(seed) + " " +
                                                        MethodName(part.campaign.methods[k % methods]));
    }
  }
}

std::string ShardText(const Shard& s) { return std::to_string(s.index) + "/" + std::to_string(s.count); }

}  // namespace

bool Shard::IsValid(std::string* why) const {
  std::string w;
  if (count < 1) w = "the number of shards must be >= 1";
  else if (index < 1 || index > count) w = "the shard must lie in 1.." + std::to_string(count);
  if (w.empty()) return true;
  if (why != nullptr) *why = w;
  return false;
}

Shard ParseShard(const std::string& text) {
  const std::size_t slash = text.find('/');
  auto whole = [](const std::string& s) {
    return !s.empty() && s.size() <= 9 && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
  };
  if (slash == std::string::npos || !whole(text.substr(0, slash)) || !whole(text.substr(slash + 1))) {
    throw InputError("--shard '" + text + "': expected K/N with whole numbers, 1 <= K <= N (e.g. 3/8)");
  }
  Shard s;
  s.index = std::stoi(text.substr(0, slash));
  s.count = std::stoi(text.substr(slash + 1));
  std::string why;
  if (!s.IsValid(&why)) throw InputError("--shard '" + text + "': " + why);
  return s;
}

RunRange ShardRuns(int campaign_runs, const Shard& shard) {
  std::string why;
  if (!shard.IsValid(&why)) throw InputError("shard " + ShardText(shard) + ": " + why);
  if (campaign_runs < 1) throw InputError("a campaign needs runs >= 1");
  if (shard.count > campaign_runs) {
    throw InputError("shard " + ShardText(shard) + ": " + std::to_string(shard.count) + " shards of " +
                     std::to_string(campaign_runs) + " runs would leave shards empty (use at most " +
                     std::to_string(campaign_runs) + ")");
  }
  // floor((K-1) R / N) .. floor(K R / N): sizes differ by at most one; 64-bit products.
  const auto bound = [&](int k) {
    return static_cast<int>(static_cast<std::int64_t>(k) * campaign_runs / shard.count);
  };
  RunRange range;
  range.first = bound(shard.index - 1);
  range.runs = bound(shard.index) - range.first;
  return range;
}

std::string CampaignSettings::Difference(const CampaignSettings& o) const {
  auto quoted = [](const std::string& s) { return "'" + s + "'"; };
  auto methods_text = [](const std::vector<Method>& ms) {
    std::string t;
    for (Method m : ms) t += (t.empty() ? "" : ",") + std::string(MethodName(m));
    return t;
  };
  if (scenario_name != o.scenario_name) return "scenario " + quoted(scenario_name) + " vs " + quoted(o.scenario_name);
  if (scenario_fingerprint != o.scenario_fingerprint) {
    return "scenario " + quoted(scenario_name) + " has different contents (fingerprint " + scenario_fingerprint +
           " vs " + o.scenario_fingerprint + ")";
  }
  if (config_fingerprint != o.config_fingerprint) {
    return "--config " + quoted(config) + " vs " + quoted(o.config) + " (fingerprint " +
           quoted(config_fingerprint) + " vs " + quoted(o.config_fingerprint) + ")";
  }
  if (runs != o.runs) return "--runs " + std::to_string(runs) + " vs " + std::to_string(o.runs);
  if (first_seed != o.first_seed) {
    return "--first-seed " + std::to_string(first_seed) + " vs " + std::to_string(o.first_seed);
  }
  if (methods != o.methods) return "--methods " + methods_text(methods) + " vs " + methods_text(o.methods);
  if (crlb != o.crlb) return std::string("Cramér-Rao bound ") + (crlb ? "on" : "off (--no-crlb)") + " vs " + (o.crlb ? "on" : "off (--no-crlb)");
  return "";
}

std::string Fingerprint(std::string_view bytes) {
  constexpr std::uint64_t kOffsetBasis = 0xcbf29ce484222325ULL;
  constexpr std::uint64_t kPrime = 0x100000001b3ULL;
  std::uint64_t hash = kOffsetBasis;
  for (unsigned char c : bytes) {
    hash ^= c;
    hash *= kPrime;
  }
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(hash));
  return text;
}

std::string CampaignPartToJson(const CampaignPart& part) {
  Json j;
  j["format"] = "ldvcal montecarlo campaign part";
  j["version"] = kFormatVersion;
  j["campaign"] = SettingsToJson(part.campaign);
  j["shard"] = {{"index", part.shard.index}, {"count", part.shard.count}};
  j["part_runs"] = part.result.options.runs;
  j["part_first_seed"] = part.result.options.first_seed;
  j["threads"] = part.result.options.threads;
  j["wall_time_s"] = Number(part.result.wall_time_s);
  if (part.crlb) {
    Json crlb = Json::array();
    for (const CalibrationParameter& p : *part.crlb) {
      crlb.push_back({{"name", p.name}, {"value", Number(p.value)}, {"sigma", Number(p.sigma)}});
    }
    j["crlb"] = crlb;
  } else {
    j["crlb"] = nullptr;
  }
  Json records = Json::array();
  for (const MethodRunRecord& rec : part.result.runs) records.push_back(RecordToJson(rec));
  j["records"] = records;
  return j.dump(1) + "\n";
}

CampaignPart CampaignPartFromJson(std::string_view text, const std::string& source) {
  Json j;
  try {
    j = Json::parse(text.begin(), text.end());
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError::In(source, std::string("invalid JSON: ") + e.what());
  }
  const Reader r(source);
  const auto format = j.is_object() ? j.find("format") : j.end();
  if (!j.is_object() || format == j.end() || !format->is_string() ||
      format->get<std::string>() != "ldvcal montecarlo campaign part") {
    throw InputError::In(source, "not a campaign part (campaign.json of ldvcal montecarlo)");
  }
  const int version = r.Int(r.Key(j, "version", "top level"), "version");
  if (version != kFormatVersion) {
    r.Fail("version", std::to_string(version) + " (this ldvcal reads " + std::to_string(kFormatVersion) + ")");
  }
  CampaignPart part;
  part.campaign = SettingsFromJson(r.Key(j, "campaign", "top level"), r);
  const Json& shard = r.Key(j, "shard", "top level");
  part.shard.index = r.Int(r.Key(shard, "index", "shard"), "shard.index");
  part.shard.count = r.Int(r.Key(shard, "count", "shard"), "shard.count");
  std::string why;
  if (!part.shard.IsValid(&why)) r.Fail("shard", why);
  if (part.shard.count > part.campaign.runs) r.Fail("shard", "more shards than runs");

  MonteCarloResult& result = part.result;
  result.scenario = part.campaign.scenario_name;
  result.options.methods = part.campaign.methods;
  result.options.runs = r.Int(r.Key(j, "part_runs", "top level"), "part_runs");
  result.options.first_seed = r.Unsigned(r.Key(j, "part_first_seed", "top level"), "part_first_seed");
  result.options.threads = r.Int(r.Key(j, "threads", "top level"), "threads");
  result.wall_time_s = r.Double(r.Key(j, "wall_time_s", "top level"), "wall_time_s");
  const RunRange range = ShardRuns(part.campaign.runs, part.shard);
  if (result.options.runs != range.runs ||
      result.options.first_seed != part.campaign.first_seed + static_cast<std::uint64_t>(range.first)) {
    r.Fail("part_runs", "runs " + std::to_string(result.options.runs) + " from seed " +
                            std::to_string(result.options.first_seed) + " are not shard " + ShardText(part.shard));
  }
  const Json& crlb = r.Key(j, "crlb", "top level");
  if (!crlb.is_null()) {
    std::vector<CalibrationParameter> bound;
    for (const Json& p : r.Array(crlb, "crlb")) {
      CalibrationParameter c;
      c.name = r.String(r.Key(p, "name", "crlb"), "crlb.name");
      c.value = r.Double(r.Key(p, "value", "crlb"), "crlb.value");
      c.sigma = r.Double(r.Key(p, "sigma", "crlb"), "crlb.sigma");
      bound.push_back(c);
    }
    part.crlb = bound;
  }
  const Json& records = r.Array(r.Key(j, "records", "top level"), "records");
  for (std::size_t i = 0; i < records.size(); ++i) {
    result.runs.push_back(RecordFromJson(records[i], r, "records[" + std::to_string(i) + "]"));
  }
  CheckRecords(part, r);
  Summarize(&result);
  if (part.crlb) {
    CrlbResult bound;
    bound.parameters = *part.crlb;
    AttachCrlb(bound, &result);
  }
  return part;
}

CampaignPart ReadCampaignPart(const std::string& directory) {
  const std::string path = (std::filesystem::path(directory) / "campaign.json").string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError::In(path, "cannot read (not the output directory of ldvcal montecarlo?)");
  std::ostringstream text;
  text << in.rdbuf();
  return CampaignPartFromJson(text.str(), path);
}

CampaignPart MergeCampaignParts(const std::vector<CampaignPart>& parts, const std::vector<std::string>& sources) {
  if (parts.empty()) throw InputError("merge: no parts given");
  if (sources.size() != parts.size()) throw InputError("merge: one source name per part expected");
  const CampaignPart& first = parts.front();
  const int count = first.shard.count;
  std::vector<int> owner(static_cast<std::size_t>(count), -1);
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const CampaignPart& p = parts[i];
    const std::string difference = first.campaign.Difference(p.campaign);
    if (!difference.empty()) {
      throw InputError::In(sources[i], "another campaign than " + sources[0] + ": " + difference);
    }
    if (p.shard.count != count) {
      throw InputError::In(sources[i], "shard " + ShardText(p.shard) + " of a campaign cut into " +
                                           std::to_string(p.shard.count) + " parts, " + sources[0] + " into " +
                                           std::to_string(count));
    }
    int& o = owner[static_cast<std::size_t>(p.shard.index - 1)];
    if (o >= 0) throw InputError::In(sources[i], "shard " + ShardText(p.shard) + " given twice (also " + sources[o] + ")");
    o = static_cast<int>(i);
  }
  std::string missing;
  for (int k = 0; k < count; ++k) {
    if (owner[static_cast<std::size_t>(k)] < 0) missing += (missing.empty() ? "" : ", ") + std::to_string(k + 1);
  }
  if (!missing.empty()) {
    throw InputError("merge: shard(s) " + missing + " of " + std::to_string(count) + " missing");
  }

  CampaignPart merged;
  merged.campaign = first.campaign;
  merged.shard = Shard{};
  MonteCarloResult& result = merged.result;
  result.scenario = first.result.scenario;
  result.options.methods = first.campaign.methods;
  result.options.runs = first.campaign.runs;
  result.options.first_seed = first.campaign.first_seed;
  result.options.threads = 0;
  result.wall_time_s = 0.0;
  for (int k = 0; k < count; ++k) {  // shard order = seed-major order of the whole campaign
    const CampaignPart& p = parts[static_cast<std::size_t>(owner[static_cast<std::size_t>(k)])];
    result.runs.insert(result.runs.end(), p.result.runs.begin(), p.result.runs.end());
    result.options.threads = std::max(result.options.threads, p.result.options.threads);
    result.wall_time_s += p.result.wall_time_s;
  }
  Summarize(&result);
  if (first.campaign.crlb) {
    const CampaignPart& shard1 = parts[static_cast<std::size_t>(owner[0])];
    if (!shard1.crlb) {
      throw InputError::In(sources[static_cast<std::size_t>(owner[0])],
                           "shard 1 holds no Cramér-Rao bound, but the campaign asks for one");
    }
    merged.crlb = shard1.crlb;
    CrlbResult bound;
    bound.parameters = *merged.crlb;
    AttachCrlb(bound, &result);
  }
  return merged;
}

}  // namespace ldvcal::evaluation
