// ldvcal montecarlo: simulates N seeds of a scenario, runs the requested calibration methods on
// each and writes the error statistics (docs/evaluation.md): runs.csv, summary.csv,
// summary.json and summary.md in --out, with the Cramér-Rao bound unless --no-crlb. --config
// FILE.yaml runs the methods with the options `ldvcal calibrate --config FILE.yaml` would use
// (docs/configuration.md), its sensor overrides applied to each simulated dataset.

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "commands.h"
#include "ldvcal/config/calibrate_config.h"
#include "ldvcal/core/error.h"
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
  bool no_crlb = false;
  bool quiet = false;
};

// The command as typed, for the reports (reproducibility).
std::string CommandLine(const MonteCarloCliOptions& o) {
  return "ldvcal montecarlo --scenario " + o.scenario + " --runs " + std::to_string(o.runs) + " --first-seed " +
         std::to_string(o.first_seed) + " --methods " + o.methods + " --threads " + std::to_string(o.threads) +
         (o.config.empty() ? "" : " --config " + o.config) + (o.no_crlb ? " --no-crlb" : "") + " --out " + o.out;
}

int RunMonteCarloCommand(const MonteCarloCliOptions& o) {
  evaluation::MonteCarloOptions options;
  options.runs = o.runs;
  options.first_seed = o.first_seed;
  options.methods = evaluation::ParseMethodList(o.methods);
  options.threads = o.threads;
  if (!o.config.empty()) {
    // What calibrate would run: its smoother and filter options (the smoother then starts from
    // the filter unless the file says smoother.initialization: dgps) and its sensor overrides.
    const CalibrateConfig config = ReadCalibrateConfig(o.config);
    options.smoother = config.smoother;
    options.kalman = config.kalman;
    const SensorOverrides overrides = config.overrides;
    options.modify_dataset = [overrides](std::uint64_t, Dataset* d) {
      d->config = ApplySensorOverrides(overrides, d->config);
      ApplyDataOverrides(overrides, &d->gnss);
    };
  }
  std::string why;
  if (!options.IsValid(&why)) throw InputError("montecarlo: " + why);
  const sim::Scenario scenario = sim::LoadScenario(o.scenario);
  std::filesystem::create_directories(o.out);

  evaluation::MonteCarloResult result;
  {
    ProgressBar bar("montecarlo " + (scenario.name.empty() ? o.scenario : scenario.name), o.quiet);
    result = evaluation::RunMonteCarlo(scenario, options, bar.Callback());
  }
  if (!o.no_crlb) {
    ProgressBar bar("crlb", o.quiet);
    SmootherOptions smoother = options.smoother;
    smoother.num_threads = o.threads;
    evaluation::AttachCrlb(evaluation::ComputeCrlb(scenario, smoother, bar.Callback()), &result);
  }

  // Everything is computed: write the four files, committing only when all are complete.
  const std::string command = CommandLine(o);
  const std::filesystem::path dir(o.out);
  AtomicFile runs((dir / "runs.csv").string());
  runs.Write(evaluation::RunsCsv(result));
  AtomicFile summary_csv((dir / "summary.csv").string());
  summary_csv.Write(evaluation::SummaryCsv(result));
  AtomicFile summary_json((dir / "summary.json").string());
  summary_json.Write(evaluation::SummaryJson(result, command));
  const std::string markdown = evaluation::SummaryMarkdown(result, command);
  AtomicFile summary_md((dir / "summary.md").string());
  summary_md.Write(markdown);
  runs.Commit();
  summary_csv.Commit();
  summary_json.Commit();
  summary_md.Commit();

  if (!o.quiet) {
    std::printf("%s\nwrote runs.csv, summary.csv, summary.json, summary.md in %s (%.1f s)\n", markdown.c_str(),
                o.out.c_str(), result.wall_time_s);
  }
  for (const evaluation::MethodStatistics& m : result.methods) {
    if (m.runs_failed > 0) {
      std::fprintf(stderr, "ldvcal montecarlo: warning: %s failed on %d of %d runs (summary.json lists why)\n",
                   evaluation::MethodName(m.method), m.runs_failed, m.runs_failed + m.runs_ok);
    }
  }
  return 0;
}

}  // namespace

void AddMonteCarloCommand(CLI::App& app, int* exit_code) {
  auto options = std::make_shared<MonteCarloCliOptions>();
  CLI::App* sub = app.add_subcommand(
      "montecarlo", "Simulate a scenario with N seeds, run the calibration methods on each and write error, "
                    "consistency (sigma ratio, NEES) and Cramér-Rao statistics (runs.csv, summary.csv, "
                    "summary.json, summary.md)");
  sub->add_option("--scenario", options->scenario, "built-in scenario (paper-sim, paper-drive) or a scenario YAML file")
      ->required();
  // Values are checked by MonteCarloOptions::IsValid (one-line InputError), not by CLI11.
  sub->add_option("--runs", options->runs, "number of seeds (default 20)");
  sub->add_option("--first-seed", options->first_seed, "first seed; runs use first-seed .. first-seed + runs - 1 "
                                                       "(default 1)");
  sub->add_option("--methods", options->methods,
                  "comma-separated: smoother, kf, kf-veldiff, fixed-point (default smoother,kf)");
  sub->add_option("--threads", options->threads,
                  "runs in parallel (default 1); results do not depend on it");
  sub->add_option("--out", options->out, "output directory (created if missing)")->required();
  sub->add_option("--config", options->config,
                  "YAML file with the options of `calibrate --config` (what to estimate, smoother and filter "
                  "options, noise and lever-arm overrides; docs/configuration.md)");
  sub->add_flag("--no-crlb", options->no_crlb, "skip the Cramér-Rao bound (one noise-free smoother evaluation)");
  sub->add_flag("--quiet", options->quiet, "no progress bar and no table on stdout");
  sub->callback([options, exit_code] { *exit_code = RunMonteCarloCommand(*options); });
}

}  // namespace ldvcal::cli
