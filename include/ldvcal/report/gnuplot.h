#pragma once
/// \file
/// Running gnuplot on a script the report wrote (Debian gnuplot-nox, pngcairo terminal). The
/// report draws nothing by hand: every figure is a .gp script beside its CSV data, so that a
/// reader can re-plot it with `cd DIR && gnuplot NAME.gp`. A missing or failing gnuplot is
/// reported in the result, never thrown and never fatal.

#include <string>

namespace ldvcal::report {

/// Outcome of one gnuplot run.
struct GnuplotStatus {
  bool ok = false;
  /// Empty when ok; otherwise one line: "gnuplot not found (...)", or the exit status and the
  /// first error line gnuplot wrote (its whole output is in `log_path`).
  std::string message;
  /// NAME.gp.log in the directory, gnuplot's stdout and stderr; removed (and empty here) on success.
  std::string log_path;
};

/// Runs `gnuplot_command script_name` with `directory` as the working directory (the scripts
/// name their data and outputs relative to it), output to `script_name + ".log"` (kept only on failure). The command
/// is a program name looked up on PATH or a path; it is passed to /bin/sh quoted as one word.
GnuplotStatus RunGnuplot(const std::string& gnuplot_command, const std::string& directory,
                         const std::string& script_name);

/// `text` quoted for /bin/sh as one word ('...' with embedded quotes escaped).
std::string ShellQuote(const std::string& text);

}  // namespace ldvcal::report
