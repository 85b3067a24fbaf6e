#pragma once
/// \file
/// A Monte Carlo campaign (monte_carlo.h) cut into N disjoint parts ("shards") that run on
/// different machines or jobs, and the parts joined again: `ldvcal montecarlo --shard K/N` and
/// `ldvcal montecarlo merge` (docs/evaluation.md §7). The parallel engine is the user's (Slurm
/// job arrays, xargs -P; examples/montecarlo_shards/); this file only partitions, records and
/// joins.
///
/// Shard K of N (K from 1) runs the contiguous block of run indices
/// [floor((K-1) R / N), floor(K R / N)) of the campaign's R runs, that is the seeds
/// first_seed + those indices. Each run depends on its seed alone (RunMonteCarlo runs every
/// simulation and method single-threaded), so a shard's records are bit-identical to the same
/// runs of the whole campaign, and MergeCampaignParts, which puts the records back in the
/// campaign's seed-major order and calls Summarize on them, gives the same statistics to the
/// last bit. What cannot be equal is run time: wall times, and the threads a part used.
///
/// Every campaign, sharded or not, writes its part file (campaign.json, CampaignPartToJson):
/// the campaign's settings with a fingerprint of the scenario and configuration, the shard, and
/// every run record with shortest round-trip numbers, so that reading it back gives the same
/// doubles. The Cramér-Rao bound belongs to the campaign, not to a run: shard 1 computes it
/// (when the campaign asks for it) and the merge takes it from there.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ldvcal/estimation/calibration_result.h"
#include "ldvcal/evaluation/monte_carlo.h"

namespace ldvcal::evaluation {

/// Part `index` of `count` (1 <= index <= count).
struct Shard {
  int index = 1;
  int count = 1;

  bool IsValid(std::string* why) const;
};

/// "K/N" (e.g. "3/8"); throws InputError "--shard 'TEXT': problem" for anything else or an
/// invalid shard.
Shard ParseShard(const std::string& text);

/// Run indices [first, first + runs) of the campaign (0-based: seed = first_seed + index).
struct RunRange {
  int first = 0;
  int runs = 0;
};

/// The block of a campaign of `campaign_runs` runs that `shard` runs (see the file comment).
/// Throws InputError when the shard is invalid or count > campaign_runs (a part would be empty).
RunRange ShardRuns(int campaign_runs, const Shard& shard);

/// What must be equal for parts of one campaign. Paths are not compared (a part may run where
/// the files lie elsewhere); the fingerprints are.
struct CampaignSettings {
  std::string scenario;              ///< as given (--scenario: a name or a file)
  std::string scenario_name;         ///< Scenario::name
  std::string scenario_fingerprint;  ///< Fingerprint(ScenarioToYaml(scenario)): every field of the drive
  std::string config;                ///< --config as given; empty: none
  std::string config_fingerprint;    ///< Fingerprint of the config file's bytes; empty: none
  int runs = 0;                      ///< of the whole campaign
  std::uint64_t first_seed = 1;      ///< of the whole campaign
  std::vector<Method> methods;
  bool crlb = true;                  ///< the campaign computes the Cramér-Rao bound

  /// "" if `other` describes the same campaign, else the first difference ("runs 8 vs 4").
  std::string Difference(const CampaignSettings& other) const;
};

/// 64-bit FNV-1a hash of `bytes` as 16 hex digits (Fowler, Noll, Vo; IETF
/// draft-eastlake-fnv: offset basis 0xcbf29ce484222325, prime 0x100000001b3). A fingerprint
/// against mixing campaigns by mistake, not a cryptographic check.
std::string Fingerprint(std::string_view bytes);

/// One part of a campaign as written to campaign.json.
struct CampaignPart {
  CampaignSettings campaign;
  Shard shard;
  /// The part's runs: result.options holds the part's runs, first_seed and threads and the
  /// campaign's methods (the method options are not recorded; the fingerprints stand for them).
  MonteCarloResult result;
  /// The bound's parameters (CrlbResult::parameters: name, truth as value, bound as sigma); set
  /// in shard 1 of a campaign with crlb.
  std::optional<std::vector<CalibrationParameter>> crlb;
};

/// campaign.json text (docs/evaluation.md §7 lists the keys). Non-finite numbers are written
/// as the strings "nan", "inf", "-inf".
std::string CampaignPartToJson(const CampaignPart& part);

/// Parses campaign.json; `source` names it in errors. Throws InputError "SOURCE: problem" for
/// invalid JSON, a missing or mistyped key, an unknown method, or records that are not the
/// shard's runs in the campaign's order.
CampaignPart CampaignPartFromJson(std::string_view text, const std::string& source);

/// Reads DIR/campaign.json (CampaignPartFromJson).
CampaignPart ReadCampaignPart(const std::string& directory);

/// The campaign the parts make up, as RunMonteCarlo + AttachCrlb would have produced it
/// unsharded: records in seed-major order, Summarize, the bound from shard 1. Runtime fields:
/// wall_time_s is the sum of the parts' (the compute time spent, not the elapsed time), threads
/// the largest part's; each record keeps its own wall time. `sources` names the parts in errors
/// (same length as `parts`). Throws InputError "SOURCE: problem" when the parts are of
/// different campaigns (settings or shard count), a shard is given twice or missing, or the
/// bound is missing where the campaign asks for it.
CampaignPart MergeCampaignParts(const std::vector<CampaignPart>& parts, const std::vector<std::string>& sources);

}  // namespace ldvcal::evaluation
