// ldvcal inspect: the plausibility checks of a dataset before any calibration (SPEC §4,
// docs/inspect.md). Prints a table of checks (ok, warning, error with their numbers and one
// line naming the file and the likely cause) and with --json writes them as JSON, atomically.
// Exit status 0 unless a check is an error (then 2); unreadable input is 1 as everywhere.

#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "commands.h"
#include "ldvcal/inspection/inspect.h"
#include "ldvcal/io/atomic_file.h"
#include "ldvcal/io/dataset.h"
#include "progress_bar.h"

namespace ldvcal::cli {
namespace {

/// Exit status of `inspect` when a check is an error (1 is unreadable input).
constexpr int kInspectionError = 2;

struct InspectOptions {
  std::string directory;
  std::string json;
  bool quiet = false;
};

nlohmann::json ToJson(const std::string& directory, const InspectionReport& report) {
  nlohmann::json checks = nlohmann::json::array();
  for (const CheckResult& c : report.checks) {
    nlohmann::json values = nlohmann::json::object();
    for (const CheckValue& v : c.values) {
      values[v.name] = {{"value", std::isfinite(v.value) ? nlohmann::json(v.value) : nlohmann::json(nullptr)},
                        {"unit", v.unit}};
    }
    checks.push_back({{"name", c.name}, {"status", CheckStatusName(c.status)}, {"file", c.file},
                      {"message", c.message}, {"values", values}});
  }
  return {{"dataset", directory}, {"status", CheckStatusName(report.Worst())}, {"runtime_s", report.runtime_s},
          {"checks", checks}};
}

int RunInspect(const InspectOptions& options) {
  DatasetReadOptions read_options;
  read_options.read_truth_trajectory = false;  // the checks never look at the truth
  ProgressBar bar("inspect", options.quiet);
  bar.Update(0.0);
  const Dataset dataset = ReadDataset(options.directory, read_options);
  InspectionOptions inspection;
  inspection.files = FilesOf(options.directory);
  const InspectionReport report =
      InspectDataset(dataset, inspection, [&bar](double f) { bar.Update(0.5 + 0.5 * f); });
  bar.Finish();
  if (!options.json.empty()) WriteFileAtomically(options.json, ToJson(options.directory, report).dump(2) + "\n");
  if (!options.quiet) {
    for (const std::string& w : dataset.warnings) std::fprintf(stderr, "ldvcal inspect: warning: %s\n", w.c_str());
    std::printf("%-8s %-30s %s\n", "status", "check", "finding");
    for (const CheckResult& c : report.checks) {
      std::printf("%-8s %-30s %s\n", CheckStatusName(c.status), c.name.c_str(), c.message.c_str());
    }
    const size_t warnings = report.WithStatus(CheckStatus::kWarning).size();
    const size_t errors = report.WithStatus(CheckStatus::kError).size();
    std::printf("%zu checks: %zu ok, %zu warnings, %zu errors (%.2f s)%s\n", report.checks.size(),
                report.checks.size() - warnings - errors, warnings, errors, report.runtime_s,
                options.json.empty() ? "" : (", wrote " + options.json).c_str());
  }
  return report.Worst() == CheckStatus::kError ? kInspectionError : 0;
}

}  // namespace

void AddInspectCommand(CLI::App& app, int* exit_code) {
  auto options = std::make_shared<InspectOptions>();
  CLI::App* sub = app.add_subcommand(
      "inspect", "Check a dataset before any calibration: coverage and gaps, the static window against the stops "
                 "in the data, rotation rate and specific force at rest against the Earth's rate and gravity "
                 "(units, axes, latitude), LDV against DGPS speed (wavelength, tilt, units, beam order), dropouts, "
                 "DGPS sigma against its scatter, heights, time offsets, lever arm (docs/inspect.md). Exit 0 "
                 "unless a check is an error (2)");
  sub->add_option("DIR", options->directory, "dataset directory (imu.csv, ldv.csv, gnss.csv or *.pos, dataset.yaml)")
      ->required()
      ->check(CLI::ExistingDirectory);
  sub->add_option("--json", options->json, "also write the checks as JSON to this file");
  sub->add_flag("--quiet", options->quiet, "no progress bar and no table (the exit status and --json only)");
  sub->callback([options, exit_code] { *exit_code = RunInspect(*options); });
}

}  // namespace ldvcal::cli
