// Shards of a Monte Carlo campaign: the partition (disjoint, covering, balanced), the part file
// (campaign.json reads back the same doubles, NaN and infinities included) and the merge (equal
// to the whole campaign's statistics and reports; bad parts rejected).
#include "ldvcal/evaluation/campaign_parts.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "ldvcal/core/error.h"
#include "ldvcal/evaluation/crlb.h"
#include "ldvcal/evaluation/report.h"

namespace ldvcal::evaluation {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

bool SameBits(double a, double b) {
  if (std::isnan(a) && std::isnan(b)) return true;
  return std::memcmp(&a, &b, sizeof a) == 0;
}

CampaignSettings Settings(int runs) {
  CampaignSettings c;
  c.scenario = "paper-sim";
  c.scenario_name = "paper-sim";
  c.scenario_fingerprint = Fingerprint("drive");
  c.runs = runs;
  c.first_seed = 11;
  c.methods = {Method::kSmoother, Method::kKalman};
  c.crlb = true;
  return c;
}

// A whole campaign of hand-made records with awkward numbers (not exactly representable in
// short decimals, tiny, NaN, infinite), seed-major.
MonteCarloResult WholeCampaign(const CampaignSettings& c) {
  MonteCarloResult r;
  r.scenario = c.scenario_name;
  r.options.runs = c.runs;
  r.options.first_seed = c.first_seed;
  r.options.methods = c.methods;
  r.options.threads = 1;
  for (int i = 0; i < c.runs; ++i) {
    for (Method m : c.methods) {
      MethodRunRecord rec;
      rec.seed = c.first_seed + static_cast<std::uint64_t>(i);
      rec.method = m;
      rec.wall_time_s = 0.5;
      rec.ok = !(m == Method::kKalman && i == 2);
      if (!rec.ok) {
        rec.failure = "diverged, \"quoted\"\nsecond line";
        rec.joint_nees = kNaN;
      } else {
        const double e = std::sin(1.0 + i) * 1e-3 / 3.0;
        rec.parameters.push_back({"heading_misalignment_deg", 1.0 + e, 1e-3 / 7.0, 1.0, 1.0, true});
        rec.parameters.push_back({"tilt_error_deg", 1.0 - e / 11.0, i == 3 ? kNaN : 4e-310, 1.0, 1.0, i != 4});
        rec.joint_nees = i == 1 ? kInf : e * e * 1e6 / 0.7;
        rec.joint_dimension = 2;
        rec.summary = {{"iterations", 7.0 + i}, {"final_cost", 0.1 + 0.2}, {"odd", -kInf}};
      }
      r.runs.push_back(rec);
    }
  }
  Summarize(&r);
  return r;
}

CampaignPart PartOf(const CampaignSettings& c, const MonteCarloResult& whole, const Shard& shard) {
  const RunRange range = ShardRuns(c.runs, shard);
  CampaignPart p;
  p.campaign = c;
  p.shard = shard;
  p.result.scenario = whole.scenario;
  p.result.options = whole.options;
  p.result.options.runs = range.runs;
  p.result.options.first_seed = c.first_seed + static_cast<std::uint64_t>(range.first);
  const std::size_t m = c.methods.size();
  p.result.runs.assign(whole.runs.begin() + static_cast<std::ptrdiff_t>(range.first * m),
                       whole.runs.begin() + static_cast<std::ptrdiff_t>((range.first + range.runs) * m));
  p.result.wall_time_s = 0.5 * range.runs * static_cast<double>(m);
  Summarize(&p.result);
  if (shard.index == 1 && c.crlb) {  // as `ldvcal montecarlo` does: shard 1 computes and attaches the bound
    p.crlb = std::vector<CalibrationParameter>{{"heading_misalignment_deg", 1.0, 1.3e-3 / 9.0, true}};
    CrlbResult bound;
    bound.parameters = *p.crlb;
    AttachCrlb(bound, &p.result);
  }
  return p;
}

// Through the file: what merge really reads.
CampaignPart RoundTrip(const CampaignPart& p) { return CampaignPartFromJson(CampaignPartToJson(p), "part.json"); }

TEST(Shard, PartsAreDisjointContiguousBalancedAndCoverTheCampaign) {
  for (int runs = 1; runs <= 40; ++runs) {
    for (int count = 1; count <= runs; ++count) {
      int next = 0, smallest = runs, largest = 0;
      for (int k = 1; k <= count; ++k) {
        const RunRange r = ShardRuns(runs, {k, count});
        EXPECT_EQ(r.first, next) << runs << " runs, shard " << k << "/" << count;
        EXPECT_GE(r.runs, 1);
        next = r.first + r.runs;
        smallest = std::min(smallest, r.runs);
        largest = std::max(largest, r.runs);
      }
      EXPECT_EQ(next, runs);
      EXPECT_LE(largest - smallest, 1);
    }
  }
  EXPECT_THROW(ShardRuns(3, {1, 4}), InputError);  // a part would be empty
  EXPECT_THROW(ShardRuns(3, {0, 2}), InputError);
}

TEST(Shard, ParsesKOverNAndRejectsAnythingElse) {
  const Shard s = ParseShard("3/8");
  EXPECT_EQ(s.index, 3);
  EXPECT_EQ(s.count, 8);
  for (const char* bad : {"", "3", "3/", "/8", "0/8", "9/8", "3/0", "-1/8", "a/8", "3/8/1", " 3/8", "3.0/8",
                          "99999999999/99999999999"}) {
    EXPECT_THROW(ParseShard(bad), InputError) << "'" << bad << "'";
  }
}

TEST(CampaignPart, FileGivesBackTheSameDoublesAndReports) {
  const CampaignSettings c = Settings(5);
  const MonteCarloResult whole = WholeCampaign(c);
  const CampaignPart part = PartOf(c, whole, {1, 1});
  const CampaignPart back = RoundTrip(part);
  ASSERT_EQ(back.result.runs.size(), part.result.runs.size());
  for (std::size_t i = 0; i < part.result.runs.size(); ++i) {
    const MethodRunRecord& a = part.result.runs[i];
    const MethodRunRecord& b = back.result.runs[i];
    EXPECT_EQ(a.seed, b.seed);
    EXPECT_EQ(a.method, b.method);
    EXPECT_EQ(a.ok, b.ok);
    EXPECT_EQ(a.failure, b.failure);
    EXPECT_TRUE(SameBits(a.joint_nees, b.joint_nees)) << i;
    EXPECT_EQ(a.joint_dimension, b.joint_dimension);
    ASSERT_EQ(a.parameters.size(), b.parameters.size());
    for (std::size_t j = 0; j < a.parameters.size(); ++j) {
      EXPECT_TRUE(SameBits(a.parameters[j].estimate, b.parameters[j].estimate));
      EXPECT_TRUE(SameBits(a.parameters[j].sigma, b.parameters[j].sigma));
      EXPECT_EQ(a.parameters[j].observable, b.parameters[j].observable);
    }
    ASSERT_EQ(a.summary.size(), b.summary.size());
    for (const auto& [name, value] : a.summary) EXPECT_TRUE(SameBits(value, b.summary.at(name))) << name;
  }
  EXPECT_EQ(RunsCsv(back.result), RunsCsv(whole));
  EXPECT_EQ(SummaryCsv(back.result), SummaryCsv(part.result));
  EXPECT_EQ(CampaignPartToJson(back), CampaignPartToJson(part));
}

TEST(CampaignPart, MergeOfShardsInAnyOrderIsTheWholeCampaign) {
  const CampaignSettings c = Settings(7);
  MonteCarloResult whole = WholeCampaign(c);
  std::vector<CampaignPart> parts;
  for (int k : {3, 1, 4, 2}) parts.push_back(RoundTrip(PartOf(c, whole, {k, 4})));
  const CampaignPart merged = MergeCampaignParts(parts, {"p3", "p1", "p4", "p2"});
  CrlbResult bound;
  bound.parameters = *parts[1].crlb;
  AttachCrlb(bound, &whole);
  whole.wall_time_s = 0.5 * 7 * 2;  // the parts' sum
  EXPECT_EQ(merged.shard.index, 1);
  EXPECT_EQ(merged.shard.count, 1);
  EXPECT_EQ(RunsCsv(merged.result), RunsCsv(whole));
  EXPECT_EQ(SummaryCsv(merged.result), SummaryCsv(whole));
  EXPECT_EQ(SummaryJson(merged.result, "cmd"), SummaryJson(whole, "cmd"));
  EXPECT_EQ(SummaryMarkdown(merged.result, "cmd"), SummaryMarkdown(whole, "cmd"));
  EXPECT_TRUE(std::isfinite(merged.result.parameters.front().crlb_sigma));
  // A merged campaign is a part of one: merging it alone gives it back.
  const CampaignPart again = MergeCampaignParts({RoundTrip(merged)}, {"merged"});
  EXPECT_EQ(CampaignPartToJson(again), CampaignPartToJson(merged));
}

TEST(CampaignPart, MergeRejectsMissingRepeatedAndForeignParts) {
  const CampaignSettings c = Settings(6);
  const MonteCarloResult whole = WholeCampaign(c);
  auto part = [&](int k, int n) { return RoundTrip(PartOf(c, whole, {k, n})); };
  EXPECT_THROW(MergeCampaignParts({part(1, 3), part(3, 3)}, {"a", "b"}), InputError);             // missing
  EXPECT_THROW(MergeCampaignParts({part(1, 3), part(2, 3), part(2, 3), part(3, 3)}, {"a", "b", "c", "d"}),
               InputError);                                                                        // repeated
  EXPECT_THROW(MergeCampaignParts({part(1, 3), part(2, 3), part(2, 2)}, {"a", "b", "c"}), InputError);  // count
  CampaignPart foreign = part(3, 3);
  foreign.campaign.scenario_fingerprint = Fingerprint("another drive");
  EXPECT_THROW(MergeCampaignParts({part(1, 3), part(2, 3), foreign}, {"a", "b", "c"}), InputError);
  CampaignPart no_bound = part(1, 3);
  no_bound.crlb.reset();
  EXPECT_THROW(MergeCampaignParts({no_bound, part(2, 3), part(3, 3)}, {"a", "b", "c"}), InputError);
  EXPECT_THROW(MergeCampaignParts({}, {}), InputError);

  // A part file whose records are not its shard's runs.
  CampaignPart wrong = PartOf(c, whole, {2, 3});
  wrong.result.runs.front().seed += 1;
  EXPECT_THROW(RoundTrip(wrong), InputError);
  EXPECT_THROW(CampaignPartFromJson("{\"format\": 1}", "x"), InputError);
  EXPECT_THROW(CampaignPartFromJson("{", "x"), InputError);
}

TEST(CampaignSettings, DifferenceNamesTheFirstMismatch) {
  CampaignSettings a = Settings(8), b = Settings(8);
  EXPECT_EQ(a.Difference(b), "");
  b.scenario = "/elsewhere/paper-sim.yaml";  // a path is not compared, the fingerprint is
  EXPECT_EQ(a.Difference(b), "");
  b.runs = 4;
  EXPECT_EQ(a.Difference(b), "--runs 8 vs 4");
  EXPECT_NE(Fingerprint("a"), Fingerprint("b"));
  EXPECT_EQ(Fingerprint(""), "cbf29ce484222325");  // the FNV-1a offset basis
  EXPECT_EQ(Fingerprint("a"), "af63dc4c8601ec8c");  // FNV-1a 64 test vector
}

}  // namespace
}  // namespace ldvcal::evaluation
