// Peer text formats (KF-GINS / OB_GINS style): headerless rows of numbers. The line walking,
// number grammar, value rules and messages are the CSV reader's (text_io.h, csv_table.h), so
// that the same input problem reads the same in every ldvcal file.

#include "ldvcal/io/peer_formats.h"

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "csv_table.h"
#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/io/dataset.h"
#include "text_io.h"

namespace ldvcal {
namespace {

using io_internal::CsvColumn;
using io_internal::NumberStatus;
using io_internal::ValueRule;

// Column names, used in messages only (the files have no header).
constexpr std::size_t kImuFields = 7;
constexpr std::size_t kImuOdometerFields = 8;
constexpr bool kSingle = true;  // stored as float (sensors/measurements.h)
const CsvColumn kImuColumns[kImuOdometerFields] = {
    {"time_s"},
    {"dtheta_x_rad", ValueRule::kAny, kSingle},
    {"dtheta_y_rad", ValueRule::kAny, kSingle},
    {"dtheta_z_rad", ValueRule::kAny, kSingle},
    {"dvel_x_mps", ValueRule::kAny, kSingle},
    {"dvel_y_mps", ValueRule::kAny, kSingle},
    {"dvel_z_mps", ValueRule::kAny, kSingle},
    {"odometer_speed_mps", ValueRule::kAny, kSingle}};
constexpr std::size_t kGnssFields = 7;
const CsvColumn kGnssColumns[kGnssFields] = {{"time_s"},
                                             {"lat_deg", ValueRule::kLatitudeDeg},
                                             {"lon_deg", ValueRule::kLongitudeDeg},
                                             {"height_m"},
                                             {"sigma_n_m", ValueRule::kPositive},
                                             {"sigma_e_m", ValueRule::kPositive},
                                             {"sigma_d_m", ValueRule::kPositive}};

constexpr std::size_t kMaxPeerFields = kImuOdometerFields;

bool IsBlank(char c) { return c == ' ' || c == '\t'; }

// One row split into fields. Separators are runs of blanks or a comma with optional blanks
// around it, so "1 2", "1\t 2", "1,2" and "1 , 2" are two fields; two commas in a row, or a
// comma at either end, make an empty field (rejected: a value is missing).
struct Fields {
  std::array<std::string_view, kMaxPeerFields> text;  // the first kMaxPeerFields fields
  std::size_t count = 0;                              // all fields, also those not kept
  std::size_t first_empty = 0;                        // 1-based; 0 if none is empty
};

Fields Split(std::string_view line) {
  Fields fields;
  const std::size_t n = line.size();
  std::size_t i = 0;
  while (i < n && IsBlank(line[i])) ++i;
  for (;;) {
    const std::size_t start = i;
    while (i < n && !IsBlank(line[i]) && line[i] != ',') ++i;
    if (i == start && fields.first_empty == 0) fields.first_empty = fields.count + 1;
    if (fields.count < kMaxPeerFields) fields.text[fields.count] = line.substr(start, i - start);
    ++fields.count;
    while (i < n && IsBlank(line[i])) ++i;
    if (i == n) break;
    if (line[i] == ',') {
      ++i;  // a field must follow the comma (possibly empty, which is then reported)
      while (i < n && IsBlank(line[i])) ++i;
    }
  }
  return fields;
}

// v_b = C_b_a v_a for C_b_a = RfuFromImuAxes(axes), a signed permutation: only the one non-zero
// entry per row is applied, since the 0 * v terms of a matrix product would turn -0 into +0.
// So the mapping is exact to the bit, as in imu.csv's reader.
Eigen::Vector3d ApplySignedPermutation(const Eigen::Matrix3d& C_b_a, const Eigen::Vector3d& v_a) {
  Eigen::Vector3d v_b;
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) {
      if (C_b_a(row, col) != 0.0) v_b[row] = C_b_a(row, col) > 0.0 ? v_a[col] : -v_a[col];
    }
  }
  return v_b;
}

// Reads the rows of one peer file. `columns` names the fields for messages and holds their value
// rules; `allowed_counts` lists the field counts a row may have (the first row fixes which).
class PeerTable {
 public:
  PeerTable(std::string_view text, const std::string& source, const CsvColumn* columns,
            std::vector<std::size_t> allowed_counts, const char* what)
      : source_(source),
        cursor_(text, '#'),
        columns_(columns),
        allowed_counts_(std::move(allowed_counts)),
        what_(what) {}

  std::size_t RowBound() const { return cursor_.RemainingLineBound(); }
  /// Field count of every row (known after the first Next()).
  std::size_t field_count() const { return field_count_; }

  /// Parses the next row into values[0 .. field_count()-1]; false after the last row. Throws
  /// "no data rows" if there is none.
  bool Next(double* values) {
    std::string_view line;
    long line_number = 0;
    if (!cursor_.Next(&line, &line_number)) {
      if (rows_ == 0) {
        throw InputError::At(source_, cursor_.last_line_number() + 1, "no data rows (expected " + Expected() + ")");
      }
      return false;
    }
    const Fields fields = Split(line);
    CheckCount(fields.count, line_number);
    if (fields.first_empty != 0) {
      throw InputError::At(source_, line_number, "field " + std::to_string(fields.first_empty) + " (" +
                                                     std::string(columns_[fields.first_empty - 1].name) +
                                                     ") is empty");
    }
    for (std::size_t i = 0; i < field_count_; ++i) values[i] = Number(fields.text[i], i, line_number);
    if (rows_ > 0 && !(values[0] > previous_time_s_)) {
      throw InputError::At(source_, line_number, io_internal::TimeOrderProblem(values[0], previous_time_s_));
    }
    previous_time_s_ = values[0];
    ++rows_;
    return true;
  }

 private:
  // "rows of 7 or 8 numbers: time_s dtheta_x_rad ... [odometer_speed_mps]"
  std::string Expected() const {
    std::string counts;
    for (std::size_t k = 0; k < allowed_counts_.size(); ++k) {
      counts += (k == 0 ? "" : " or ") + std::to_string(allowed_counts_[k]);
    }
    std::string names;
    const std::size_t most = allowed_counts_.back();
    for (std::size_t i = 0; i < most; ++i) {
      const bool optional = i >= allowed_counts_.front();
      names += (i == 0 ? "" : " ") + std::string(optional ? "[" : "") + std::string(columns_[i].name) +
               (optional ? "]" : "");
    }
    return std::string(what_) + " rows of " + counts + " numbers without a header: " + names;
  }

  void CheckCount(std::size_t count, long line_number) {
    if (rows_ == 0) {
      for (std::size_t allowed : allowed_counts_) {
        if (count == allowed) {
          field_count_ = count;
          first_row_line_ = line_number;
          return;
        }
      }
      throw InputError::At(source_, line_number,
                           "found " + std::to_string(count) + " fields, expected " + Expected());
    }
    if (count != field_count_) {
      throw InputError::At(source_, line_number,
                           "expected " + std::to_string(field_count_) + " fields (as on line " +
                               std::to_string(first_row_line_) + "), found " + std::to_string(count));
    }
  }

  double Number(std::string_view field, std::size_t index, long line_number) const {
    const CsvColumn& column = columns_[index];
    double value = 0.0;
    const NumberStatus status = io_internal::ParseDouble(field, &value);
    if (status != NumberStatus::kOk) {
      std::string problem = "field " + std::to_string(index + 1) + " (" + std::string(column.name) + ") ";
      if (status == NumberStatus::kEmpty) {  // Split reports empty fields first; kept for completeness
        problem += "is empty";
      } else if (status == NumberStatus::kNotFinite) {
        problem += "'" + io_internal::Printable(field) + "' is not finite";
      } else {
        problem += "'" + io_internal::Printable(field) + "' is not a number";
        // A header line (which these formats do not have) is the usual cause of a first field
        // that is not a number on the first row.
        if (rows_ == 0 && index == 0) problem += " (" + std::string(what_) + " files have no header line)";
      }
      throw InputError::At(source_, line_number, problem);
    }
    if (column.Checked()) {
      const std::string problem = io_internal::ValueProblem(column, value);
      if (!problem.empty()) throw InputError::At(source_, line_number, problem);
    }
    return value;
  }

  const std::string& source_;
  io_internal::LineCursor cursor_;
  const CsvColumn* columns_;
  std::vector<std::size_t> allowed_counts_;
  const char* what_;
  std::size_t field_count_ = 0;
  long first_row_line_ = 0;
  long rows_ = 0;
  double previous_time_s_ = 0.0;
};

}  // namespace

PeerImu ReadPeerImuText(const std::string& path) { return ParsePeerImuText(io_internal::ReadWholeFile(path), path); }

PeerImu ParsePeerImuText(std::string_view text, const std::string& source) {
  PeerTable table(text, source, kImuColumns, {kImuFields, kImuOdometerFields}, "peer IMU");
  const Eigen::Matrix3d C_b_a = RfuFromImuAxes(ImuAxes::kFRD);
  PeerImu peer;
  peer.imu.reserve(table.RowBound());
  double v[kMaxPeerFields];
  while (table.Next(v)) {
    ImuSample& sample = peer.imu.emplace_back();
    sample.time_s = v[0];
    sample.dtheta_b_rad = ApplySignedPermutation(C_b_a, Eigen::Vector3d(v[1], v[2], v[3])).cast<SampleScalar>();
    sample.dvel_b_mps = ApplySignedPermutation(C_b_a, Eigen::Vector3d(v[4], v[5], v[6])).cast<SampleScalar>();
    if (table.field_count() == kImuOdometerFields) {
      // The odometer reads the speed along the vehicle's forward axis: the LDV's combined-speed
      // form (SPEC §3, v_mps), at the IMU's instants.
      LdvSample& speed = peer.odometer.samples.emplace_back();
      speed.time_s = v[0];
      speed.speed_mps = static_cast<SampleScalar>(v[7]);
    }
  }
  return peer;
}

std::vector<GnssSample> ReadPeerGnssText(const std::string& path) {
  return ParsePeerGnssText(io_internal::ReadWholeFile(path), path);
}

std::vector<GnssSample> ParsePeerGnssText(std::string_view text, const std::string& source) {
  PeerTable table(text, source, kGnssColumns, {kGnssFields}, "peer GNSS");
  std::vector<GnssSample> gnss;
  gnss.reserve(table.RowBound());
  double v[kMaxPeerFields];
  while (table.Next(v)) {
    GnssSample& sample = gnss.emplace_back();
    sample.time_s = v[0];
    sample.lat_rad = v[1] * kDegToRad;
    sample.lon_rad = v[2] * kDegToRad;
    sample.height_m = v[3];
    // File order N, E, D; ldvcal's ENU order E, N, U. A standard deviation has no sign, so the
    // Down sigma is the Up sigma.
    sample.sigma_enu_m = Eigen::Vector3d(v[5], v[4], v[6]);
  }
  return gnss;
}

}  // namespace ldvcal
