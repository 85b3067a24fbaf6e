#pragma once
/// \file
/// The dataset directory of SPEC §3: imu.csv, ldv.csv, gnss.csv (or an RTKLIB .pos), truth.csv,
/// dataset.yaml, truth.yaml. Readers are strict: any bad input throws ldvcal::InputError with
/// "FILE:LINE: problem". Values are converted to SI and radians on load; IMU axes are mapped
/// to RFU per dataset.yaml's imu.axes. Writers write full precision (shortest round-trip text),
/// atomically (see atomic_file.h), and refuse what their reader would reject.
/// The formats, the RTKLIB time mapping and the rejected inputs: docs/file-formats.md.

#include <Eigen/Core>
#include <cstddef>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "ldvcal/sensors/measurements.h"
#include "ldvcal/sensors/sensor_config.h"

namespace ldvcal {

struct Dataset {
  SensorConfig config;                         ///< dataset.yaml, SI (SPEC defaults if absent)
  std::vector<ImuSample> imu;                  ///< imu.csv, mapped to RFU
  LdvSeries ldv;                               ///< ldv.csv, either form
  std::vector<GnssSample> gnss;                ///< gnss.csv or the *.pos file
  std::vector<TruthSample> truth;              ///< empty unless truth.csv exists
  std::map<std::string, double> truth_values;  ///< truth.yaml; empty unless it exists
  std::vector<std::string> warnings;           ///< e.g. unknown dataset.yaml keys
  /// The GNSS file read (gnss.csv, gnss.txt or the *.pos), as a path; empty if not read from a
  /// directory. For messages that name the file.
  std::string gnss_path;
  /// False where gnss.csv has no sigma columns, so that every fix took dataset.yaml's
  /// gnss.sigma_enu_m; true where the file gives each fix its own sigma (gnss.csv with the
  /// columns, gnss.txt, RTKLIB .pos). A configuration's noise.gnss_sigma_enu_m applies only
  /// where this is false (config/calibrate_config.h).
  bool gnss_sigma_per_fix = true;
};

/// How ReadDataset reads a directory: which optional files, and how many files at the same time.
/// The result never depends on num_threads (bit for bit, warnings and errors included).
struct DatasetReadOptions {
  /// Read truth.csv, the simulator's true trajectory (Dataset::truth). Default true, as the
  /// one-argument ReadDataset. false: truth.csv is neither opened nor checked (a corrupt or
  /// non-overlapping truth.csv is no error) and Dataset::truth stays empty. Calibration does not
  /// need it, and it is the largest file of a simulated drive (about half the reading time of
  /// paper-sim, issue #5). truth.yaml (Dataset::truth_values) is read either way: it is tiny.
  bool read_truth_trajectory = true;
  /// Most files parsed at the same time, the calling thread included; and a big CSV file (imu.csv,
  /// ldv.csv, gnss.csv, truth.csv) is itself cut into up to this many pieces parsed at the same
  /// time (CsvReadOptions::num_threads). Default 2: the 2-core target machine of issue #5. 1 (or
  /// less): one file after the other on the calling thread, no thread started.
  int num_threads = 2;
};

/// Reads a whole dataset directory. gnss.csv is used if present, otherwise the single `*.pos`
/// file in the directory. truth.csv/truth.yaml are optional. dataset.yaml is optional too (SPEC
/// defaults, with a warning). Each of ldv.csv, gnss.csv/.pos and truth.csv must overlap the time
/// span of imu.csv, else InputError "FILE: covers none of the drive (IMU a-b s, FILE c-d s)".
/// Peer formats (peer_formats.h): without imu.csv a KF-GINS-style imu.txt is read instead (and,
/// without ldv.csv, its odometer column is the LDV series, combined-speed form); without
/// gnss.csv a gnss.txt is read before any *.pos.
/// Every file, truth.csv included, with DatasetReadOptions' default thread count.
Dataset ReadDataset(const std::string& directory);
/// As above, with `options`. Files are parsed concurrently when options.num_threads > 1, yet
/// if several files are bad the InputError thrown is always the one of the first bad file in the
/// order dataset.yaml, the IMU file, the LDV file, the GNSS file, truth.csv, truth.yaml (the
/// order of the one-thread read), and warnings come in the same order as with one thread.
Dataset ReadDataset(const std::string& directory, const DatasetReadOptions& options);
/// Writes the whole directory, creating it if needed (files written atomically: temporary file,
/// then rename). imu.csv is written in the axes of dataset.config.imu.axes, so that reading the
/// directory back gives the same RFU samples; truth files only if non-empty.
void WriteDataset(const std::string& directory, const Dataset& dataset);

/// Name of an axis convention as in dataset.yaml: "RFU", "FRD" or "FLU".
const char* ImuAxesName(ImuAxes axes);
/// C_b_a: takes vectors resolved in the axes `axes` of imu.csv to the IMU body frame b (RFU,
/// SPEC §2), v_b = C_b_a v_a. A proper rotation (det +1) with entries 0 and ±1, so the mapping is
/// exact in floating point. FRD: [[0,1,0],[1,0,0],[0,0,-1]]; FLU: [[0,-1,0],[1,0,0],[0,0,1]].
Eigen::Matrix3d RfuFromImuAxes(ImuAxes axes);

/// How one CSV file of the dataset is parsed (the Read*Csv / Parse*Csv overloads taking it). A big
/// text is cut at line ends into pieces parsed on separate threads and joined in file order. The
/// result never depends on these options, bit for bit, errors included: a bad file throws the
/// InputError of its first problem in file order, with the message of the one-thread read (a time
/// not after the last row of the previous piece included). docs/file-formats.md "Reading in pieces".
struct CsvReadOptions {
  /// Most threads parsing the file, the calling thread included. 1 (or less): on the calling
  /// thread only, no thread started.
  int num_threads = 1;
  /// Smallest piece, bytes: a text is cut into min(num_threads, size / min_piece_bytes) pieces.
  /// 4 MiB parses in about 8 ms (imu.csv on one core: 0.12 s CPU for 68 MB), a hundred times
  /// what starting and joining a thread costs; smaller files gain a few ms at most, less than the
  /// noise of a shared machine, and would only take a core from the other files read at the same
  /// time (ReadDataset). Tests set it small to put piece boundaries at every line.
  std::size_t min_piece_bytes = std::size_t{4} << 20;
};

// Individual files.

/// dataset.yaml (SPEC §3). Missing keys take the SPEC defaults; unknown keys are appended to
/// `*warnings` (may be null) as "PATH: unknown key 'imu.rate_hz' ignored"; bad values (unknown
/// axes, non-numeric, non-finite, sigma or noise <= 0, design tilt outside (0, 90) deg, static
/// end before static start, duplicate keys) throw InputError "PATH:LINE: problem".
/// The optional error-process keys (imu.gyro_bias_instability_dph, imu.accel_bias_instability_ug,
/// imu.bias_correlation_s, imu.gyro_scale_factor_ppm, imu.accel_scale_factor_ppm,
/// ldv.velocity_noise_rel, gnss.markov_sigma_enu_m, gnss.markov_tau_s) fill the std::optional
/// fields of SensorConfig, which stay empty (unknown, not zero) where a key is absent; each must
/// be >= 0 (the correlation times > 0), and gnss.markov_sigma_enu_m may not exceed, axis by axis,
/// the total gnss.sigma_enu_m (or gnss.sigma_m) where the file gives that too.
SensorConfig ReadDatasetYaml(const std::string& path, std::vector<std::string>* warnings);
/// imu.csv; increments are mapped from `axes` to RFU. Default `options`: on the calling thread.
std::vector<ImuSample> ReadImuCsv(const std::string& path, ImuAxes axes, const CsvReadOptions& options = {});
/// ldv.csv in either form: `time_s,f1_hz,f2_hz` (frequencies >= 0) or `time_s,v_mps`.
LdvSeries ReadLdvCsv(const std::string& path, const CsvReadOptions& options = {});
/// gnss.csv; rows without sigma columns take `default_sigma_enu_m` (ENU 1-sigma, m).
std::vector<GnssSample> ReadGnssCsv(const std::string& path, const Eigen::Vector3d& default_sigma_enu_m,
                                    const CsvReadOptions& options = {});
/// RTKLIB .pos (lat/lon/height form, GPST, UTC or JST time, calendar or week/time-of-week;
/// sdn/sde/sdu columns as sigmas). Times become GPS time in seconds since the start of the GPS
/// week of the first epoch (the GPS time of week while the drive stays in one week); UTC and JST
/// are converted to GPST with the leap-second table. See docs/file-formats.md.
std::vector<GnssSample> ReadRtklibPos(const std::string& path);
/// truth.csv (degrees in the file, radians in memory).
std::vector<TruthSample> ReadTruthCsv(const std::string& path, const CsvReadOptions& options = {});
/// truth.yaml: flat `name: value` pairs of finite numbers.
std::map<std::string, double> ReadTruthYaml(const std::string& path);

/// \name Parsing text already in memory
/// The same readers on a buffer (tests, fuzzing, data that is not a file): each path reader
/// above reads the whole file and calls its Parse function. `source` stands for the path in
/// error messages ("SOURCE:LINE: problem"); `text` need not be NUL-terminated and is only read
/// during the call.
///@{
std::vector<ImuSample> ParseImuCsv(std::string_view text, const std::string& source, ImuAxes axes,
                                   const CsvReadOptions& options = {});
LdvSeries ParseLdvCsv(std::string_view text, const std::string& source, const CsvReadOptions& options = {});
std::vector<GnssSample> ParseGnssCsv(std::string_view text, const std::string& source,
                                     const Eigen::Vector3d& default_sigma_enu_m, const CsvReadOptions& options = {});
std::vector<TruthSample> ParseTruthCsv(std::string_view text, const std::string& source,
                                       const CsvReadOptions& options = {});
std::vector<GnssSample> ParseRtklibPos(std::string_view text, const std::string& source);
SensorConfig ParseDatasetYaml(std::string_view text, const std::string& source, std::vector<std::string>* warnings);
std::map<std::string, double> ParseTruthYaml(std::string_view text, const std::string& source);
///@}

/// dataset.yaml with every SPEC key (values in the file units of the key names); the optional
/// error-process keys only where SensorConfig holds a value.
void WriteDatasetYaml(const std::string& path, const SensorConfig& config);
/// imu.csv; increments (given in RFU) are written in the axes `axes` (C_b_a transposed).
void WriteImuCsv(const std::string& path, const std::vector<ImuSample>& imu,
                 ImuAxes axes = ImuAxes::kRFU);
void WriteLdvCsv(const std::string& path, const LdvSeries& ldv);
/// gnss.csv with the sigma columns.
void WriteGnssCsv(const std::string& path, const std::vector<GnssSample>& gnss);
void WriteTruthCsv(const std::string& path, const std::vector<TruthSample>& truth);
void WriteTruthYaml(const std::string& path, const std::map<std::string, double>& values);

}  // namespace ldvcal
