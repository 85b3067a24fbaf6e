// ldvcal simulate: writes a simulated dataset directory (SPEC §3, §4).

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "ldvcal/core/error.h"
#include "ldvcal/io/atomic_file.h"
#include "ldvcal/io/dataset.h"
#include "ldvcal/sim/scenario.h"
#include "ldvcal/sim/simulate.h"
#include "progress_bar.h"

namespace ldvcal::cli {
namespace {

struct SimulateOptions {
  std::string scenario;
  std::uint64_t seed = 0;
  std::string out;
  bool perfect_sensors = false;
  bool quiet = false;
};

void RunSimulate(const SimulateOptions& options) {
  sim::Scenario scenario = sim::LoadScenario(options.scenario);
  if (options.perfect_sensors) scenario = sim::WithPerfectSensors(scenario);

  sim::SimulationReport report;
  Dataset data;
  {
    ProgressBar bar("simulate " + (scenario.name.empty() ? options.scenario : scenario.name),
                    options.quiet);
    data = sim::Simulate(scenario, options.seed, bar.Callback(), &report);
  }
  WriteDataset(options.out, data);
  // The exact scenario used, so that the directory documents how it was made.
  WriteFileAtomically(options.out + "/scenario.yaml",
                      "# ldvcal simulate --scenario " + options.scenario + " --seed " +
                          std::to_string(options.seed) +
                          (options.perfect_sensors ? " --perfect-sensors" : "") + "\n" +
                          sim::ScenarioToYaml(scenario));

  if (!options.quiet) {
    std::printf("%s: %.1f s (%.2f h), %.2f km, static 0-%.0f s; %zu IMU, %zu LDV, %zu DGPS samples "
                "-> %s\n",
                scenario.name.c_str(), report.duration_s, report.duration_s / 3600.0,
                report.distance_m / 1000.0, report.static_end_s, report.imu_samples,
                report.ldv_samples, report.gnss_samples, options.out.c_str());
  }
}

}  // namespace

void AddSimulateCommand(CLI::App& app, int* exit_code) {
  auto options = std::make_shared<SimulateOptions>();
  CLI::App* sub = app.add_subcommand(
      "simulate", "Simulate a drive and write a dataset directory (imu.csv, ldv.csv, gnss.csv, "
                  "truth.csv, dataset.yaml, truth.yaml, scenario.yaml)");
  sub->add_option("--scenario", options->scenario,
                  "built-in scenario (paper-sim, paper-drive, realistic, realistic-declared) or a "
                  "scenario YAML file")
      ->required();
  sub->add_option("--seed", options->seed, "seed of the sensor errors and noise (the drive "
                                           "itself depends on the scenario only)")
      ->required();
  sub->add_option("--out", options->out, "output directory (created if missing)")->required();
  sub->add_flag("--perfect-sensors", options->perfect_sensors,
                "no IMU, LDV or DGPS errors, noise or error processes, no misalignment or tilt "
                "error: the data are exactly consistent with truth.csv");
  sub->add_flag("--quiet", options->quiet, "no progress bar and no summary line");
  sub->callback([options, exit_code] {
    RunSimulate(*options);
    *exit_code = 0;
  });
}

}  // namespace ldvcal::cli
