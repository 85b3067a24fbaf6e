// ldvcal tabulate: several calibration.json files as one CSV table (an extension beyond SPEC §4,
// docs/evaluation.md §8), e.g. after calibrating a list of drives in parallel with xargs or
// Slurm (examples/calibrate_drives/).

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "ldvcal/evaluation/calibration_table.h"
#include "ldvcal/io/atomic_file.h"
#include "ldvcal/io/calibration_json.h"

namespace ldvcal::cli {
namespace {

struct TabulateOptions {
  std::vector<std::string> files;
  std::string out;
  bool quiet = false;
};

int RunTabulate(const TabulateOptions& o) {
  std::vector<CalibrationResult> results;
  for (const std::string& f : o.files) results.push_back(ReadCalibrationJson(f));
  const std::string csv = evaluation::CalibrationTableCsv(o.files, results);
  AtomicFile out(o.out);
  out.Write(csv);
  out.Commit();
  if (!o.quiet) std::printf("wrote %zu calibrations to %s\n", results.size(), o.out.c_str());
  return 0;
}

}  // namespace

void AddTabulateCommand(CLI::App& app, int* exit_code) {
  auto options = std::make_shared<TabulateOptions>();
  CLI::App* sub = app.add_subcommand(
      "tabulate", "Put several calibration.json files into one CSV table (one row per file: method, every "
                  "parameter's value, sigma and observability)");
  sub->add_option("FILE", options->files, "calibration.json files (ldvcal calibrate --out)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--out", options->out, "CSV file to write")->required();
  sub->add_flag("--quiet", options->quiet, "print nothing");
  sub->callback([options, exit_code] { *exit_code = RunTabulate(*options); });
}

}  // namespace ldvcal::cli
