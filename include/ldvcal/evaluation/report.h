#pragma once
/// \file
/// The Monte Carlo results as text: every record (runs.csv), the statistics (summary.csv,
/// summary.json) and Markdown tables (summary.md) — what `ldvcal montecarlo` writes. Columns and
/// keys: docs/evaluation.md. Numbers are written with 10 significant digits in CSV/JSON (NaN as
/// "nan" in CSV, null in JSON) and 3-4 in Markdown.

#include <string>

#include "ldvcal/evaluation/monte_carlo.h"

namespace ldvcal::evaluation {

/// One row per (seed, method, parameter): seed, method, parameter, estimate, sigma, truth,
/// reference, error (= estimate - reference), observable (0/1). Failed method runs have no row
/// (they are listed in the summaries).
std::string RunsCsv(const MonteCarloResult& result);

/// One row per (method, parameter) with every field of ParameterStatistics.
std::string SummaryCsv(const MonteCarloResult& result);

/// The scenario, options, per-method statistics (joint NEES, failures with their messages,
/// mean run time) and per-parameter statistics as JSON. `command` (may be empty) is recorded
/// as the command that produced it.
std::string SummaryJson(const MonteCarloResult& result, const std::string& command);

/// Markdown: a heading line, the per-parameter table (CRLB columns where a bound was attached)
/// and the per-method table. `command` (may be empty) is quoted as the producing command.
std::string SummaryMarkdown(const MonteCarloResult& result, const std::string& command);

}  // namespace ldvcal::evaluation
