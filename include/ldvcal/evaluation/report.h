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

/// One row per (seed, method, noise-model value the run used): seed, method, name (with its
/// unit, e.g. gnss_markov_tau_s), value, sigma (of an estimated value; nan where given). From
/// the records' summary keys kNoiseModelPrefix + name (and + kNoiseModelSigmaSuffix).
std::string NoiseModelCsv(const MonteCarloResult& result);

/// Markdown: a heading line, the per-parameter table (CRLB columns where a bound was attached)
/// and the per-method table, then the noise-model values over the runs where there are any. `command` (may be empty) is quoted as the producing command.
std::string SummaryMarkdown(const MonteCarloResult& result, const std::string& command);

}  // namespace ldvcal::evaluation
