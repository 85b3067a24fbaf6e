#pragma once
/// \file
/// The calibration report (`ldvcal calibrate --report DIR`, `ldvcal demo --report DIR`;
/// docs/report.md): DIR/report.md with every estimate ± 1σ, its unit and sign convention, the
/// observability verdict, the correlation matrix, residual statistics per sensor, dead-reckoning
/// errors before and after calibration, and four figures drawn by gnuplot from CSV files and .gp
/// scripts written beside it:
///  - track.png: the DGPS track with the dead-reckoned tracks before and after calibration;
///  - convergence.png: the filter's heading misalignment and tilt error with ±1σ over time (the
///    paper's Figs. 4 and 9), with the smoother's estimate and σ beside them;
///  - ldv_speed.png: the LDV speed from the Janus pair (eq. 11) and from the fore beam alone
///    (eq. 3) (the paper's Fig. 7);
///  - dead_reckoning_error.png: the dead-reckoning position error over time before calibration,
///    after, and with a single beam (the paper's Figs. 8, 10, 11).
/// The report computes what it plots that the caller did not pass: the three dead reckonings
/// (ldvcal/ins/dead_reckoning.h) and, when no filter history is given, a run of the paper's
/// filter (method A) for the convergence curves. The library prints nothing.

#include <string>
#include <vector>

#include "ldvcal/core/progress.h"
#include "ldvcal/estimation/calibration_result.h"
#include "ldvcal/estimation/kalman_calibrator.h"
#include "ldvcal/estimation/smoother.h"
#include "ldvcal/ins/dead_reckoning.h"
#include "ldvcal/ins/nav_state.h"
#include "ldvcal/io/dataset.h"

namespace ldvcal::report {

/// What the report is about. `dataset` is not owned and must outlive the call.
struct CalibrationReportInputs {
  const Dataset* dataset = nullptr;
  std::string dataset_label;  ///< e.g. the dataset directory, or "paper-sim, seed 1"
  std::string command_line;   ///< how the calibration was run, shown at the top
  /// The calibration reported (parameters in their output units, SPEC §5).
  CalibrationResult result;
  /// The smoother's residual statistics per sensor (empty for the other methods).
  std::vector<SensorResidualStatistics> residuals;
  /// The smoother's trajectory at its nodes (empty: not drawn).
  std::vector<NavState> estimated_track;
  /// The filter's history for convergence.png (kf or kf-veldiff: the run's own). Empty: the
  /// report runs method A (RunKalmanCalibration with `ReportOptions::filter`) for it.
  std::vector<KalmanHistoryRow> filter_history;
  std::string filter_method;  ///< "kf" or "kf-veldiff": the method of filter_history
  /// Other methods' results on the same data (the demo's): a comparison table. The smoother's
  /// estimate drawn in convergence.png is `result` if it is the smoother's, else the first
  /// "smoother" result here.
  std::vector<CalibrationResult> other_results;
  /// The effective configuration (e.g. FormatConfigEcho), shown verbatim; empty: not shown.
  std::string configuration_text;
};

/// Figure pixel size (pngcairo). The tests compare each PNG with an empty plot of this size.
inline constexpr int kFigureWidthPx = 1200;
inline constexpr int kFigureHeightPx = 900;

struct ReportOptions {
  /// gnuplot program (PATH name or path); it needs the pngcairo terminal.
  std::string gnuplot_command = "gnuplot";
  /// False: write report.md, the data and the scripts but do not run gnuplot.
  bool draw_figures = true;
  /// The dead reckonings' settings; velocity_model and lever_arm_source are set per curve
  /// (Janus before/after, single beam after; the calibration's lever arm if it estimated one).
  DeadReckoningOptions dead_reckoning;
  /// The filter run for convergence.png when CalibrationReportInputs::filter_history is empty.
  KalmanOptions filter;
  /// Length of the LDV close-up in ldv_speed.png (s), at full rate, in the middle of the drive.
  double ldv_closeup_s = 60.0;
  /// Whole-drive curves are thinned to at most this many points (every k-th sample).
  int max_plot_points = 20000;

  bool IsValid(std::string* why) const;
};

/// One figure of the report.
struct ReportFigure {
  std::string png;      ///< file name in the report directory, e.g. "track.png"
  std::string script;   ///< its gnuplot script, e.g. "track.gp"
  std::vector<std::string> data_files;  ///< the CSV files it plots
  std::string caption;  ///< as in report.md
  bool drawn = false;   ///< gnuplot ran and the PNG exists
};

/// What was written.
struct ReportOutcome {
  std::string report_path;            ///< DIR/report.md
  std::vector<ReportFigure> figures;  ///< in report order
  /// Empty when every figure was drawn (or drawing was off); else why not, one line (gnuplot
  /// missing or failing). report.md then says so in place of the missing figures.
  std::string figure_error;
  /// The dead reckonings the report made (before: no calibration; after: the result's; single:
  /// the result's, fore beam alone).
  DeadReckoningSummary dead_reckoning_before, dead_reckoning_after, dead_reckoning_single_beam;
};

/// Writes the report into `directory` (created if missing; files replaced atomically). Throws
/// InputError for missing inputs (no dataset), invalid options, a directory or file that cannot
/// be written, or a dataset the dead reckoning or the filter cannot use. A missing or failing
/// gnuplot is not thrown: see ReportOutcome::figure_error. `progress` gets the fraction done.
ReportOutcome WriteCalibrationReport(const std::string& directory, const CalibrationReportInputs& inputs,
                                     const ReportOptions& options = {}, ProgressCallback progress = {});

}  // namespace ldvcal::report
