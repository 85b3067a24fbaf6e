// The CSV files of the dataset directory (SPEC §3): imu.csv, ldv.csv, gnss.csv, truth.csv.

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "csv_table.h"
#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/io/dataset.h"

namespace ldvcal {
namespace {

using io_internal::CsvReader;
using io_internal::CsvSchema;
using io_internal::CsvWriter;
using io_internal::ReadRows;
using io_internal::ToFileUnit;
using io_internal::ValueRule;

// The sample columns are stored in single precision (sensors/measurements.h), the times in double.
constexpr bool kSingle = true;
const CsvSchema kImuSchema{{{"time_s"},
                            {"dtheta_x_rad", ValueRule::kAny, kSingle},
                            {"dtheta_y_rad", ValueRule::kAny, kSingle},
                            {"dtheta_z_rad", ValueRule::kAny, kSingle},
                            {"dvel_x_mps", ValueRule::kAny, kSingle},
                            {"dvel_y_mps", ValueRule::kAny, kSingle},
                            {"dvel_z_mps", ValueRule::kAny, kSingle}}};
const CsvSchema kLdvFrequencySchema{{{"time_s"},
                                     {"f1_hz", ValueRule::kNonNegative, kSingle},
                                     {"f2_hz", ValueRule::kNonNegative, kSingle}}};
const CsvSchema kLdvSpeedSchema{{{"time_s"}, {"v_mps", ValueRule::kAny, kSingle}}};
const CsvSchema kGnssSchema{{{"time_s"},
                             {"lat_deg", ValueRule::kLatitudeDeg},
                             {"lon_deg", ValueRule::kLongitudeDeg},
                             {"height_m"},
                             {"sigma_e_m", ValueRule::kPositive},
                             {"sigma_n_m", ValueRule::kPositive},
                             {"sigma_u_m", ValueRule::kPositive}}};
const CsvSchema kGnssNoSigmaSchema{{{"time_s"},
                                    {"lat_deg", ValueRule::kLatitudeDeg},
                                    {"lon_deg", ValueRule::kLongitudeDeg},
                                    {"height_m"}}};
const CsvSchema kTruthSchema{{{"time_s"},
                              {"lat_deg", ValueRule::kLatitudeDeg},
                              {"lon_deg", ValueRule::kLongitudeDeg},
                              {"height_m"},
                              {"vel_e_mps"},
                              {"vel_n_mps"},
                              {"vel_u_mps"},
                              {"roll_deg"},
                              {"pitch_deg"},
                              {"yaw_deg"}}};

// v_b = C_b_a v_a and its inverse, written out component by component: a product with the
// matrix would add +0 terms and so turn a -0 into +0; this way the mapping is exact, bit for bit.
Eigen::Vector3d RfuFromAxes(ImuAxes axes, double x_a, double y_a, double z_a) {
  switch (axes) {
    case ImuAxes::kRFU:
      return {x_a, y_a, z_a};
    case ImuAxes::kFRD:
      return {y_a, x_a, -z_a};
    case ImuAxes::kFLU:
      return {-y_a, x_a, z_a};
  }
  return {x_a, y_a, z_a};
}
Eigen::Vector3d AxesFromRfu(ImuAxes axes, const Eigen::Vector3d& v_b) {
  switch (axes) {
    case ImuAxes::kRFU:
      return v_b;
    case ImuAxes::kFRD:
      return {v_b.y(), v_b.x(), -v_b.z()};
    case ImuAxes::kFLU:
      return {v_b.y(), -v_b.x(), v_b.z()};
  }
  return v_b;
}

// Degrees in a file -> radians, and back such that the round trip is exact (text_io.h).
double Rad(double deg) { return deg * kDegToRad; }
double Deg(double rad) { return ToFileUnit(rad, kDegToRad); }

}  // namespace

const char* ImuAxesName(ImuAxes axes) {
  switch (axes) {
    case ImuAxes::kRFU:
      return "RFU";
    case ImuAxes::kFRD:
      return "FRD";
    case ImuAxes::kFLU:
      return "FLU";
  }
  return "RFU";
}

Eigen::Matrix3d RfuFromImuAxes(ImuAxes axes) {
  Eigen::Matrix3d C_b_a;
  switch (axes) {
    case ImuAxes::kRFU:
      C_b_a.setIdentity();
      break;
    case ImuAxes::kFRD:  // right = y_a, forward = x_a, up = -z_a
      C_b_a << 0, 1, 0,
               1, 0, 0,
               0, 0, -1;
      break;
    case ImuAxes::kFLU:  // right = -y_a, forward = x_a, up = z_a
      C_b_a << 0, -1, 0,
               1, 0, 0,
               0, 0, 1;
      break;
  }
  return C_b_a;
}

std::vector<ImuSample> ReadImuCsv(const std::string& path, ImuAxes axes, const CsvReadOptions& options) {
  return ParseImuCsv(io_internal::ReadWholeFile(path), path, axes, options);
}

std::vector<ImuSample> ParseImuCsv(std::string_view text, const std::string& source, ImuAxes axes,
                                   const CsvReadOptions& options) {
  CsvReader reader(source, text, {&kImuSchema});
  return ReadRows<ImuSample>(reader, options.num_threads, options.min_piece_bytes,
                             [axes](const double* v, ImuSample* sample) {
                               sample->time_s = v[0];
                               sample->dtheta_b_rad = RfuFromAxes(axes, v[1], v[2], v[3]).cast<SampleScalar>();
                               sample->dvel_b_mps = RfuFromAxes(axes, v[4], v[5], v[6]).cast<SampleScalar>();
                             });
}

void WriteImuCsv(const std::string& path, const std::vector<ImuSample>& imu, ImuAxes axes) {
  CsvWriter writer(path, kImuSchema);
  for (const ImuSample& sample : imu) {
    const Eigen::Vector3d dtheta_a = AxesFromRfu(axes, sample.dtheta_b_rad.cast<double>());  // C_a_b = C_b_a^T
    const Eigen::Vector3d dvel_a = AxesFromRfu(axes, sample.dvel_b_mps.cast<double>());
    const double row[] = {sample.time_s, dtheta_a.x(), dtheta_a.y(), dtheta_a.z(),
                          dvel_a.x(),    dvel_a.y(),   dvel_a.z()};
    writer.Row(row);
  }
  writer.Commit();
}

LdvSeries ReadLdvCsv(const std::string& path, const CsvReadOptions& options) {
  return ParseLdvCsv(io_internal::ReadWholeFile(path), path, options);
}

LdvSeries ParseLdvCsv(std::string_view text, const std::string& source, const CsvReadOptions& options) {
  CsvReader reader(source, text, {&kLdvFrequencySchema, &kLdvSpeedSchema});
  LdvSeries ldv;
  ldv.mode = reader.schema_index() == 0 ? LdvMode::kFrequencies : LdvMode::kCombinedSpeed;
  const LdvMode mode = ldv.mode;
  ldv.samples = ReadRows<LdvSample>(reader, options.num_threads, options.min_piece_bytes,
                                    [mode](const double* v, LdvSample* sample) {
                                      sample->time_s = v[0];
                                      if (mode == LdvMode::kFrequencies) {
                                        sample->f1_hz = static_cast<SampleScalar>(v[1]);
                                        sample->f2_hz = static_cast<SampleScalar>(v[2]);
                                      } else {
                                        sample->speed_mps = static_cast<SampleScalar>(v[1]);
                                      }
                                    });
  return ldv;
}

void WriteLdvCsv(const std::string& path, const LdvSeries& ldv) {
  const bool frequencies = ldv.mode == LdvMode::kFrequencies;
  CsvWriter writer(path, frequencies ? kLdvFrequencySchema : kLdvSpeedSchema);
  for (const LdvSample& sample : ldv.samples) {
    // Only the fields of the series' mode (measurements.h): time_s,f1_hz,f2_hz or time_s,v_mps.
    if (frequencies) {
      const double row[] = {sample.time_s, static_cast<double>(sample.f1_hz), static_cast<double>(sample.f2_hz)};
      writer.Row(row);
    } else {
      const double row[] = {sample.time_s, static_cast<double>(sample.speed_mps)};
      writer.Row(row);
    }
  }
  writer.Commit();
}

std::vector<GnssSample> ReadGnssCsv(const std::string& path, const Eigen::Vector3d& default_sigma_enu_m,
                                    const CsvReadOptions& options) {
  return ParseGnssCsv(io_internal::ReadWholeFile(path), path, default_sigma_enu_m, options);
}

std::vector<GnssSample> ParseGnssCsv(std::string_view text, const std::string& source,
                                     const Eigen::Vector3d& default_sigma_enu_m, const CsvReadOptions& options) {
  CsvReader reader(source, text, {&kGnssSchema, &kGnssNoSigmaSchema});
  const bool has_sigmas = reader.schema_index() == 0;
  return ReadRows<GnssSample>(reader, options.num_threads, options.min_piece_bytes,
                              [has_sigmas, &default_sigma_enu_m](const double* v, GnssSample* sample) {
                                sample->time_s = v[0];
                                sample->lat_rad = Rad(v[1]);
                                sample->lon_rad = Rad(v[2]);
                                sample->height_m = v[3];
                                sample->sigma_enu_m =
                                    has_sigmas ? Eigen::Vector3d(v[4], v[5], v[6]) : default_sigma_enu_m;
                              });
}

void WriteGnssCsv(const std::string& path, const std::vector<GnssSample>& gnss) {
  CsvWriter writer(path, kGnssSchema);
  for (const GnssSample& sample : gnss) {
    const double row[] = {sample.time_s,        Deg(sample.lat_rad),   Deg(sample.lon_rad),
                          sample.height_m,      sample.sigma_enu_m.x(), sample.sigma_enu_m.y(),
                          sample.sigma_enu_m.z()};
    writer.Row(row);
  }
  writer.Commit();
}

std::vector<TruthSample> ReadTruthCsv(const std::string& path, const CsvReadOptions& options) {
  return ParseTruthCsv(io_internal::ReadWholeFile(path), path, options);
}

std::vector<TruthSample> ParseTruthCsv(std::string_view text, const std::string& source,
                                       const CsvReadOptions& options) {
  CsvReader reader(source, text, {&kTruthSchema});
  return ReadRows<TruthSample>(reader, options.num_threads, options.min_piece_bytes,
                               [](const double* v, TruthSample* sample) {
                                 sample->time_s = v[0];
                                 sample->lat_rad = Rad(v[1]);
                                 sample->lon_rad = Rad(v[2]);
                                 sample->height_m = v[3];
                                 sample->v_n_mps = Eigen::Vector3d(v[4], v[5], v[6]);
                                 sample->roll_rad = Rad(v[7]);
                                 sample->pitch_rad = Rad(v[8]);
                                 sample->yaw_rad = Rad(v[9]);
                               });
}

void WriteTruthCsv(const std::string& path, const std::vector<TruthSample>& truth) {
  CsvWriter writer(path, kTruthSchema);
  for (const TruthSample& sample : truth) {
    const double row[] = {sample.time_s,      Deg(sample.lat_rad),  Deg(sample.lon_rad),
                          sample.height_m,    sample.v_n_mps.x(),   sample.v_n_mps.y(),
                          sample.v_n_mps.z(), Deg(sample.roll_rad), Deg(sample.pitch_rad),
                          Deg(sample.yaw_rad)};
    writer.Row(row);
  }
  writer.Commit();
}

}  // namespace ldvcal
