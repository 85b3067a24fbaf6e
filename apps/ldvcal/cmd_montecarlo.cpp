// ldvcal montecarlo: simulates N seeds of a scenario, runs the requested calibration methods on
// each and writes the error statistics (docs/evaluation.md): runs.csv, summary.csv,
// summary.json and summary.md in --out, with the Cramér-Rao bound unless --no-crlb, and
// campaign.json (every record at full precision, what `merge` reads). --config FILE.yaml runs
// the methods with the options `ldvcal calibrate --config FILE.yaml` would use
// (docs/configuration.md), its sensor overrides applied to each simulated dataset.
// --shard K/N runs the K-th of N disjoint parts of the campaign; `ldvcal montecarlo merge --out
// DIR PART_DIR...` joins the parts into the files of the unsharded campaign
// (ldvcal/evaluation/campaign_parts.h, docs/evaluation.md §7).

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "commands.h"
#include "ldvcal/config/calibrate_config.h"
#include "ldvcal/core/error.h"
#include "ldvcal/evaluation/campaign_parts.h"
#include "ldvcal/evaluation/crlb.h"
#include "ldvcal/evaluation/monte_carlo.h"
#include "ldvcal/evaluation/report.h"
#include "ldvcal/io/atomic_file.h"
#include "ldvcal/sim/scenario.h"
#include "progress_bar.h"

namespace ldvcal::cli {
namespace {

struct MonteCarloCliOptions {
  std::string scenario;
  int runs = 20;
  std::uint64_t first_seed = 1;
  std::string methods = "smoother,kf";
  int threads = 1;
  std::string out;
  std::string config;  // empty: the library's default options
  std::string shard;   // "K/N"; empty: the whole campaign (1/1)
  bool no_crlb = false;
  bool quiet = false;
};

struct MergeCliOptions {
  std::string out;
  std::vector<std::string> parts;
  bool quiet = false;
};

// The command as typed, for the reports (reproducibility).
std::string CommandLine(const MonteCarloCliOptions& o) {
  return "ldvcal montecarlo --scenario " + o.scenario + " --runs " + std::to_string(o.runs) + " --first-seed " +
         std::to_string(o.first_seed) + " --methods " + o.methods + " --threads " + std::to_string(o.threads) +
         (o.config.empty() ? "" : " --config " + o.config) + (o.no_crlb ? " --no-crlb" : "") +
         (o.shard.empty() ? "" : " --shard " + o.shard) + " --out " + o.out;
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError::In(path, "cannot read");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

void CreateDirectory(const std::string& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw InputError::In(dir, "cannot create directory: " + error.message());
}

// Everything is computed: write the six files, committing only when all are complete.
void WriteCampaign(const evaluation::CampaignPart& part, const std::string& command, const std::string& out,
                   bool quiet) {
  const evaluation::MonteCarloResult& result = part.result;
  const std::filesystem::path dir(out);
  AtomicFile runs((dir / "runs.csv").string());
  runs.Write(evaluation::RunsCsv(result));
  AtomicFile summary_csv((dir / "summary.csv").string());
  summary_csv.Write(evaluation::SummaryCsv(result));
  AtomicFile summary_json((dir / "summary.json").string());
  summary_json.Write(evaluation::SummaryJson(result, command));
  const std::string markdown = evaluation::SummaryMarkdown(result, command);
  AtomicFile summary_md((dir / "summary.md").string());
  summary_md.Write(markdown);
  AtomicFile noise_model((dir / "noise_model.csv").string());
  noise_model.Write(evaluation::NoiseModelCsv(result));
  AtomicFile campaign((dir / "campaign.json").string());
  campaign.Write(evaluation::CampaignPartToJson(part));
  runs.Commit();
  noise_model.Commit();
  summary_csv.Commit();
  summary_json.Commit();
  summary_md.Commit();
  campaign.Commit();

  if (!quiet) {
    std::printf("%s\nwrote runs.csv, summary.csv, summary.json, summary.md, noise_model.csv, campaign.json in %s (%.1f s)\n",
                markdown.c_str(), out.c_str(), result.wall_time_s);
  }
  for (const evaluation::MethodStatistics& m : result.methods) {
    if (m.runs_failed > 0) {
      std::fprintf(stderr, "ldvcal montecarlo: warning: %s failed on %d of %d runs (summary.json lists why)\n",
                   evaluation::MethodName(m.method), m.runs_failed, m.runs_failed + m.runs_ok);
    }
  }
}

int RunMonteCarloCommand(const MonteCarloCliOptions& o) {
  if (o.scenario.empty()) throw InputError("montecarlo: --scenario is required");
  if (o.out.empty()) throw InputError("montecarlo: --out is required");
  evaluation::MonteCarloOptions options;
  options.runs = o.runs;
  options.first_seed = o.first_seed;
  options.methods = evaluation::ParseMethodList(o.methods);
  options.threads = o.threads;
  evaluation::CampaignPart part;
  part.campaign.config = o.config;
  std::optional<SensorOverrides> overrides_read;  // --config's, for the bound's dataset.yaml
  if (!o.config.empty()) {
    // What calibrate would run: its smoother and filter options (the smoother then starts from
    // the filter unless the file says smoother.initialization: dgps) and its sensor overrides.
    const CalibrateConfig config = ReadCalibrateConfig(o.config);
    part.campaign.config_fingerprint = evaluation::Fingerprint(ReadBytes(o.config));
    options.smoother = config.smoother;
    options.kalman = config.kalman;
    const SensorOverrides overrides = config.overrides;
    options.modify_dataset = [overrides](std::uint64_t, Dataset* d) {
      d->config = ApplySensorOverrides(overrides, d->config);
      ApplyDataOverrides(overrides, &d->gnss);
    };
    overrides_read = overrides;
  }
  std::string why;
  if (!options.IsValid(&why)) throw InputError("montecarlo: " + why);
  const sim::Scenario scenario = sim::LoadScenario(o.scenario);
  std::optional<SensorConfig> declared;  // the dataset.yaml the methods read, where not the scenario's
  if (overrides_read) declared = ApplySensorOverrides(*overrides_read, scenario.DeclaredSensors());

  // The campaign, and the part of it this process runs (the whole campaign is shard 1/1).
  part.campaign.scenario = o.scenario;
  part.campaign.scenario_name = scenario.name;
  part.campaign.scenario_fingerprint = evaluation::Fingerprint(sim::ScenarioToYaml(scenario));
  part.campaign.runs = o.runs;
  part.campaign.first_seed = o.first_seed;
  part.campaign.methods = options.methods;
  part.campaign.crlb = !o.no_crlb;
  if (!o.shard.empty()) part.shard = evaluation::ParseShard(o.shard);
  const evaluation::RunRange range = evaluation::ShardRuns(o.runs, part.shard);
  options.runs = range.runs;
  options.first_seed = o.first_seed + static_cast<std::uint64_t>(range.first);
  CreateDirectory(o.out);

  const std::string label = scenario.name.empty() ? o.scenario : scenario.name;
  {
    ProgressBar bar("montecarlo " + label + (o.shard.empty() ? "" : " shard " + o.shard), o.quiet);
    part.result = evaluation::RunMonteCarlo(scenario, options, bar.Callback());
  }
  // The bound is the campaign's: computed once, by shard 1.
  if (part.campaign.crlb && part.shard.index == 1) {
    ProgressBar bar("crlb", o.quiet);
    SmootherOptions smoother = options.smoother;
    smoother.num_threads = o.threads;
    const evaluation::CrlbResult crlb =
        evaluation::ComputeCrlb(scenario, smoother, bar.Callback(), declared ? &*declared : nullptr);
    evaluation::AttachCrlb(crlb, &part.result);
    part.crlb = crlb.parameters;
  }
  WriteCampaign(part, CommandLine(o), o.out, o.quiet);
  return 0;
}

int RunMergeCommand(const MergeCliOptions& o) {
  std::vector<evaluation::CampaignPart> parts;
  std::error_code error;
  const std::filesystem::path out = std::filesystem::weakly_canonical(o.out, error);
  for (const std::string& dir : o.parts) {
    if (!error && std::filesystem::weakly_canonical(dir, error) == out) {
      throw InputError("montecarlo merge: --out " + o.out + " is one of the parts (it would overwrite it)");
    }
    parts.push_back(evaluation::ReadCampaignPart(dir));
  }
  const evaluation::CampaignPart merged = evaluation::MergeCampaignParts(parts, o.parts);
  CreateDirectory(o.out);
  std::string command = "ldvcal montecarlo merge --out " + o.out;
  for (const std::string& dir : o.parts) command += " " + dir;
  WriteCampaign(merged, command, o.out, o.quiet);
  return 0;
}

}  // namespace

void AddMonteCarloCommand(CLI::App& app, int* exit_code) {
  auto options = std::make_shared<MonteCarloCliOptions>();
  CLI::App* sub = app.add_subcommand(
      "montecarlo", "Simulate a scenario with N seeds, run the calibration methods on each and write error, "
                    "consistency (sigma ratio, NEES) and Cramér-Rao statistics (runs.csv, summary.csv, "
                    "summary.json, summary.md, campaign.json); `montecarlo merge` joins the parts of a sharded "
                    "campaign");
  // --scenario and --out are required unless `merge` is given; checked in RunMonteCarloCommand.
  sub->add_option("--scenario", options->scenario,
                  "built-in scenario (paper-sim, paper-drive) or a scenario YAML file (required)");
  // Values are checked by MonteCarloOptions::IsValid (one-line InputError), not by CLI11.
  sub->add_option("--runs", options->runs, "number of seeds (default 20)");
  sub->add_option("--first-seed", options->first_seed, "first seed; runs use first-seed .. first-seed + runs - 1 "
                                                       "(default 1)");
  sub->add_option("--methods", options->methods,
                  "comma-separated: smoother, kf, kf-veldiff, fixed-point (default smoother,kf)");
  sub->add_option("--threads", options->threads,
                  "runs in parallel (default 1); results do not depend on it");
  sub->add_option("--out", options->out, "output directory (created if missing; required)");
  sub->add_option("--config", options->config,
                  "YAML file with the options of `calibrate --config` (what to estimate, smoother and filter "
                  "options, noise and lever-arm overrides; docs/configuration.md)");
  sub->add_option("--shard", options->shard,
                  "K/N: run only the K-th (from 1) of N disjoint parts of the campaign (runs "
                  "floor((K-1) runs/N) .. floor(K runs/N) - 1); join the parts with `montecarlo merge`");
  sub->add_flag("--no-crlb", options->no_crlb, "skip the Cramér-Rao bound (one noise-free smoother evaluation)");
  sub->add_flag("--quiet", options->quiet, "no progress bar and no table on stdout");

  auto merge = std::make_shared<MergeCliOptions>();
  CLI::App* merge_sub = sub->add_subcommand(
      "merge", "Join the output directories of `montecarlo --shard K/N` (all N of one campaign) into the files "
               "the unsharded campaign writes");
  merge_sub->add_option("--out", merge->out, "output directory (created if missing)")->required();
  merge_sub->add_option("PART_DIR", merge->parts, "output directories of the shards, in any order")->required();
  merge_sub->add_flag("--quiet", merge->quiet, "no table on stdout");
  merge_sub->callback([merge, exit_code] { *exit_code = RunMergeCommand(*merge); });

  sub->callback([options, merge_sub, exit_code] {
    if (merge_sub->parsed()) return;  // `montecarlo merge`: its own callback did the work
    *exit_code = RunMonteCarloCommand(*options);
  });
}

}  // namespace ldvcal::cli
