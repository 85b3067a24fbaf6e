#include "ldvcal/evaluation/calibration_table.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "ldvcal/core/error.h"

namespace ldvcal::evaluation {
namespace {

std::string Number(double value) {
  if (!std::isfinite(value)) return "nan";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.10g", value);
  return buffer;
}

}  // namespace

std::string CalibrationTableCsv(const std::vector<std::string>& labels, const std::vector<CalibrationResult>& results) {
  if (labels.size() != results.size()) throw InputError("calibration table: one label per result expected");
  std::vector<std::string> names;
  for (const CalibrationResult& r : results) {
    for (const CalibrationParameter& p : r.parameters) {
      if (std::find(names.begin(), names.end(), p.name) == names.end()) names.push_back(p.name);
    }
  }
  std::string csv = "# ldvcal tabulate: one calibration.json per row; value, 1-sigma and observability of every "
                    "parameter (units in the names, SPEC section 5); empty: not estimated\nsource,method,runtime_s";
  for (const std::string& n : names) csv += "," + n + "," + n + "_sigma," + n + "_observable";
  csv += "\n";
  for (std::size_t i = 0; i < results.size(); ++i) {
    if (labels[i].find_first_of(",\"\n\r") != std::string::npos) {
      throw InputError("calibration table: '" + labels[i] + "' holds a comma, quote or line break");
    }
    const CalibrationResult& r = results[i];
    csv += labels[i] + "," + r.method + "," + Number(r.runtime_s);
    for (const std::string& n : names) {
      const CalibrationParameter* p = r.Find(n);
      csv += p ? "," + Number(p->value) + "," + Number(p->sigma) + "," + (p->observable ? "1" : "0") : ",,,";
    }
    csv += "\n";
  }
  return csv;
}

}  // namespace ldvcal::evaluation
