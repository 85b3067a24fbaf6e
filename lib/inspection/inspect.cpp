// Runs the checks in order (checks.h): the most basic first, so that the first error is the
// likeliest root cause (a unit error at rest explains a failed motion check, not the reverse).

#include "ldvcal/inspection/inspect.h"

#include <chrono>

#include "checks.h"

namespace ldvcal {

InspectionReport InspectDataset(const Dataset& dataset, const InspectionOptions& options,
                                const ProgressCallback& progress) {
  const auto start = std::chrono::steady_clock::now();
  auto report_progress = [&progress](double f) {
    if (progress) progress(f);
  };
  InspectionReport report;
  std::vector<CheckResult>* out = &report.checks;
  report_progress(0.0);
  if (dataset.imu.size() < 2) {  // ReadDataset guarantees rows; a Dataset built in code may not
    report.checks.push_back(inspection::Make("imu_coverage", CheckStatus::kError, options.files.imu,
                                             "fewer than two IMU rows: nothing to check"));
    report_progress(1.0);
    return report;
  }
  const inspection::Context context = inspection::BuildContext(dataset, options.files);
  report_progress(0.3);
  inspection::CheckCoverage(context, out);
  inspection::CheckStaticWindowMotion(context, out);
  inspection::CheckAtRest(context, out);
  report_progress(0.4);
  inspection::CheckImuInMotion(context, out);
  inspection::CheckLdv(context, out);
  report_progress(0.5);
  inspection::CheckTimeOffsets(context, out);
  report_progress(0.6);
  inspection::CheckGnss(context, out);
  report_progress(0.7);
  if (options.detect_stops) inspection::CheckStopsAgainstWindow(context, out);
  report_progress(1.0);
  report.runtime_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace ldvcal
