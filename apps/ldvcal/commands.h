#pragma once
// Each subcommand registers itself on the top-level CLI11 app. Its callback stores the exit
// status in *exit_code; bad input is thrown as ldvcal::InputError and reported by main().

#include <CLI/CLI.hpp>

namespace ldvcal::cli {

void AddSimulateCommand(CLI::App& app, int* exit_code);
void AddCalibrateCommand(CLI::App& app, int* exit_code);
void AddDeadreckonCommand(CLI::App& app, int* exit_code);
void AddDemoCommand(CLI::App& app, int* exit_code);
void AddMonteCarloCommand(CLI::App& app, int* exit_code);
void AddValidateCommand(CLI::App& app, int* exit_code);
void AddTabulateCommand(CLI::App& app, int* exit_code);
void AddInspectCommand(CLI::App& app, int* exit_code);

/// Exit status for a subcommand that is not built yet.
inline constexpr int kNotImplemented = 3;

}  // namespace ldvcal::cli
