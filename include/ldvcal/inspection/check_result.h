#pragma once
/// \file
/// The outcome of one plausibility check of a dataset (`ldvcal inspect`, docs/inspect.md): a
/// status, the numbers it was decided on, and one line that names the file and the likely
/// cause. Numbers carry their unit in `unit`; they are in the unit a user reads (deg/s, m, Hz
/// ratios), since they exist to be printed.

#include <string>
#include <vector>

namespace ldvcal {

/// ok: consistent with physics and the declaration (or not determinable from this drive, which
/// the message says); warning: suspicious, the calibration runs but may be wrong; error: the
/// data cannot be what dataset.yaml says they are, and a calibration would be meaningless.
enum class CheckStatus { kOk, kWarning, kError };

/// "ok", "warning", "error".
const char* CheckStatusName(CheckStatus status);

/// One number a check was decided on.
struct CheckValue {
  std::string name;  ///< e.g. "ratio_to_earth_rate"
  double value = 0.0;
  std::string unit;  ///< e.g. "deg/s", "-" for ratios and counts
};

struct CheckResult {
  std::string name;  ///< stable identifier, e.g. "imu_rotation_rate_at_rest" (docs/inspect.md)
  CheckStatus status = CheckStatus::kOk;
  /// The file the finding belongs to (its likely culprit), as the caller named it, e.g.
  /// "drive/imu.csv".
  std::string file;
  /// One line, "FILE: finding: likely cause?" for warnings and errors, "FILE: finding" for ok.
  std::string message;
  std::vector<CheckValue> values;
};

/// Every check of a dataset, in the order they ran (the most basic first, so that the first
/// error is the likeliest root cause).
struct InspectionReport {
  std::vector<CheckResult> checks;
  double runtime_s = 0.0;  ///< wall time of the checks (the files already read)

  /// The most severe status of any check (kOk when there are none).
  CheckStatus Worst() const;
  /// The checks of exactly this status, in order.
  std::vector<const CheckResult*> WithStatus(CheckStatus status) const;
  /// The check of this name, or nullptr.
  const CheckResult* Find(const std::string& name) const;
};

}  // namespace ldvcal
