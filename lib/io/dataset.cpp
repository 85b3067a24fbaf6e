// The dataset directory as a whole: which files, in which order (and which of them at the same
// time), and whether they fit together.

#include "ldvcal/io/dataset.h"

#include <algorithm>
#include <cmath>
#include <atomic>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <functional>
#include <numeric>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "ldvcal/core/error.h"
#include "ldvcal/io/peer_formats.h"
#include "csv_table.h"
#include "text_io.h"

namespace ldvcal {
namespace {

namespace fs = std::filesystem;
using io_internal::FormatDouble;

// Times printed with a few decimals (172800.01) are not exact in binary; a microsecond is far
// below any sensor period and far above that rounding.
constexpr double kTimeSlack_s = 1e-6;

std::string Join(const std::string& directory, const char* name) { return (fs::path(directory) / name).string(); }

bool IsFile(const std::string& path) {
  std::error_code error;
  return fs::is_regular_file(path, error);
}

// A sensor file must share some time with the IMU: otherwise nothing can be fused.
template <typename Sample>
void CheckCoverage(const std::string& path, const std::vector<Sample>& samples, double imu_begin_s, double imu_end_s) {
  const double begin_s = samples.front().time_s;
  const double end_s = samples.back().time_s;
  if (end_s < imu_begin_s || begin_s > imu_end_s) {
    throw InputError::In(path, "covers none of the drive (IMU " + FormatDouble(imu_begin_s) + "-" +
                                   FormatDouble(imu_end_s) + " s, " + fs::path(path).filename().string() + " " +
                                   FormatDouble(begin_s) + "-" + FormatDouble(end_s) + " s)");
  }
}

// The GNSS file: gnss.csv, or else the peer-format gnss.txt, or else the single *.pos in the
// directory.
std::string GnssPath(const std::string& directory, std::vector<std::string>* warnings) {
  std::vector<std::string> pos_files;
  std::error_code error;
  for (const fs::directory_entry& entry : fs::directory_iterator(directory, error)) {
    if (entry.path().extension() == ".pos" && entry.is_regular_file(error)) pos_files.push_back(entry.path().string());
  }
  std::sort(pos_files.begin(), pos_files.end());
  const std::string csv = Join(directory, "gnss.csv");
  // Peer formats (peer_formats.h): gnss.txt comes after gnss.csv and before any *.pos.
  const std::string txt = Join(directory, kPeerGnssFileName);
  const bool have_txt = IsFile(txt);
  if (IsFile(csv)) {
    if (have_txt) warnings->push_back(txt + ": ignored, gnss.csv is used");
    for (const std::string& pos : pos_files) warnings->push_back(pos + ": ignored, gnss.csv is used");
    return csv;
  }
  if (have_txt) {
    for (const std::string& pos : pos_files) warnings->push_back(pos + ": ignored, gnss.txt is used");
    return txt;
  }
  if (pos_files.empty()) {
    throw InputError::In(directory, "no gnss.csv and no RTKLIB *.pos file (nor a peer-format gnss.txt)");
  }
  if (pos_files.size() > 1) {
    std::string names;
    for (const std::string& pos : pos_files) names += (names.empty() ? "" : ", ") + fs::path(pos).filename().string();
    throw InputError::In(directory, "several *.pos files (" + names + "); keep one or provide gnss.csv");
  }
  return pos_files.front();
}

void RequireFile(const std::string& path) {
  if (!IsFile(path)) throw InputError::In(path, "missing (every dataset has it, SPEC §3)");
}

// One file of the dataset to parse. `read` stores its result where no other FileRead writes (its
// own member of the Dataset, or a local), so that reads may run on different threads.
struct FileRead {
  std::string path;              // for the launch order only (largest file first)
  std::function<void()> read;
  std::exception_ptr error;      // what `read` threw, if anything
};

// Runs the reads, at most `num_threads` at a time (the calling thread is one of them), and returns
// when all are done (io_internal::RunTasks). No exception leaves a thread: each is stored in its FileRead, for the caller
// to rethrow in the order of `reads`. A read is skipped once one earlier in `reads` has failed:
// its outcome cannot change which error is thrown (the earliest), so with one thread this is the
// sequential reader exactly (reads in order, stopping at the first error).
void RunReads(std::vector<FileRead>* reads, int num_threads) {
  const std::size_t n = reads->size();
  const std::size_t threads = num_threads <= 1 ? 1 : std::min(n, static_cast<std::size_t>(num_threads));
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  if (threads > 1) {
    // Largest file first (longest-processing-time-first scheduling, Graham 1969): on paper-sim the
    // two big 10- and 7-column files go to the two threads at once, and ldv.csv and gnss.csv fill
    // in behind the shorter one, instead of truth.csv (as large as imu.csv, last in `reads`)
    // running alone at the end. Parse time is close to proportional to file size.
    std::vector<std::uintmax_t> bytes(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
      std::error_code error;
      const std::uintmax_t size = fs::file_size((*reads)[i].path, error);
      if (!error) bytes[i] = size;
    }
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return bytes[a] > bytes[b]; });
  }
  std::atomic<std::size_t> first_failed{n};
  const std::vector<std::exception_ptr> errors = io_internal::RunTasks(n, static_cast<int>(threads), [&](std::size_t k) {
    const std::size_t i = order[k];
    if (i > first_failed.load()) return;
    try {
      (*reads)[i].read();
    } catch (...) {
      std::size_t seen = first_failed.load();
      while (i < seen && !first_failed.compare_exchange_weak(seen, i)) {
      }
      throw;  // stored by RunTasks as errors[k]
    }
  });
  for (std::size_t k = 0; k < n; ++k) (*reads)[order[k]].error = errors[k];
}

void RethrowIfFailed(const FileRead& file) {
  if (file.error) std::rethrow_exception(file.error);
}

}  // namespace

Dataset ReadDataset(const std::string& directory) { return ReadDataset(directory, DatasetReadOptions{}); }

Dataset ReadDataset(const std::string& directory, const DatasetReadOptions& options) {
  std::error_code error;
  if (!fs::is_directory(directory, error)) throw InputError::In(directory, "not a dataset directory");
  Dataset dataset;

  const std::string yaml = Join(directory, "dataset.yaml");
  if (IsFile(yaml)) {
    dataset.config = ReadDatasetYaml(yaml, &dataset.warnings);
  } else {
    dataset.warnings.push_back(yaml + ": missing, SPEC defaults used");
  }

  const std::string imu_csv = Join(directory, "imu.csv");
  const std::string ldv_csv = Join(directory, "ldv.csv");
  // Peer formats (peer_formats.h, docs/file-formats.md "Peer formats"): imu.txt stands in for
  // imu.csv (always forward-right-down, whatever imu.axes says) and, without an ldv.csv, its
  // odometer column stands in for the LDV (combined-speed form). The SPEC files win if both exist.
  const std::string imu_txt = Join(directory, kPeerImuFileName);
  const bool peer_imu = !IsFile(imu_csv) && IsFile(imu_txt);
  if (!peer_imu && IsFile(imu_txt)) dataset.warnings.push_back(imu_txt + ": ignored, imu.csv is used");
  const std::string imu = peer_imu ? imu_txt : imu_csv;
  RequireFile(imu);
  if (!peer_imu) RequireFile(ldv_csv);
  const std::string gnss = GnssPath(directory, &dataset.warnings);
  dataset.gnss_path = gnss;
  if (peer_imu && dataset.config.imu.axes != ImuAxes::kRFU) {
    dataset.warnings.push_back(yaml + ": imu.axes " + ImuAxesName(dataset.config.imu.axes) +
                               " applies to imu.csv only; imu.txt is forward-right-down by definition");
  }

  // The big files, parsed concurrently (RunReads). `reads` is in the order the files were read
  // one after the other before, and the first failed read in that order is the error thrown, so
  // which error a directory with several bad files gives never depends on thread timing.
  std::vector<FileRead> reads;
  // And each big CSV file is itself parsed in pieces on up to as many threads (CsvReadOptions).
  CsvReadOptions csv;
  csv.num_threads = options.num_threads;
  const std::size_t imu_read = reads.size();
  PeerImu peer;
  if (peer_imu) {
    reads.push_back({imu_txt, [&] { peer = ReadPeerImuText(imu_txt); }, nullptr});
  } else {
    const ImuAxes axes = dataset.config.imu.axes;
    reads.push_back({imu_csv, [&dataset, &imu_csv, axes, csv] { dataset.imu = ReadImuCsv(imu_csv, axes, csv); }, nullptr});
  }
  const bool have_ldv_csv = !peer_imu || IsFile(ldv_csv);
  const std::size_t ldv_read = reads.size();
  if (have_ldv_csv) reads.push_back({ldv_csv, [&] { dataset.ldv = ReadLdvCsv(ldv_csv, csv); }, nullptr});
  const auto ends_with = [&](const char* suffix) {
    const std::size_t n = std::char_traits<char>::length(suffix);
    return gnss.size() >= n && gnss.compare(gnss.size() - n, n, suffix) == 0;
  };
  const std::size_t gnss_read = reads.size();
  if (ends_with(".pos")) {
    reads.push_back({gnss, [&] { dataset.gnss = ReadRtklibPos(gnss); }, nullptr});
  } else if (ends_with(".txt")) {
    reads.push_back({gnss, [&] { dataset.gnss = ReadPeerGnssText(gnss); }, nullptr});
  } else {
    const Eigen::Vector3d sigma_enu_m = dataset.config.gnss.sigma_enu_m;
    reads.push_back({gnss, [&dataset, &gnss, sigma_enu_m, csv] {
                       // A NaN default marks the rows without sigma columns (the columns must be
                       // > 0, so a NaN never comes from the file); then they take dataset.yaml's.
                       dataset.gnss = ReadGnssCsv(gnss, Eigen::Vector3d::Constant(std::nan("")), csv);
                       dataset.gnss_sigma_per_fix = !std::isnan(dataset.gnss.front().sigma_enu_m.x());
                       if (!dataset.gnss_sigma_per_fix) {
                         for (GnssSample& g : dataset.gnss) g.sigma_enu_m = sigma_enu_m;
                       }
                     },
                     nullptr});
  }
  // truth.csv only if asked for: calibration never uses it (DatasetReadOptions).
  const std::string truth_csv = Join(directory, "truth.csv");
  const std::size_t truth_read = reads.size();
  const bool read_truth = options.read_truth_trajectory && IsFile(truth_csv);
  if (read_truth) reads.push_back({truth_csv, [&] { dataset.truth = ReadTruthCsv(truth_csv, csv); }, nullptr});

  RunReads(&reads, options.num_threads);

  // The outcomes in reading order: the first error wins, as in the sequential reader.
  RethrowIfFailed(reads[imu_read]);
  std::string ldv = ldv_csv;
  if (peer_imu) {
    dataset.imu = std::move(peer.imu);
    if (have_ldv_csv) {
      RethrowIfFailed(reads[ldv_read]);
      if (peer.has_odometer()) dataset.warnings.push_back(imu_txt + ": odometer column ignored, ldv.csv is used");
    } else if (peer.has_odometer()) {
      dataset.ldv = std::move(peer.odometer);
      ldv = imu_txt;
    } else {
      throw InputError::In(ldv_csv, "missing, and imu.txt has no odometer column (8th) to use instead");
    }
  } else {
    RethrowIfFailed(reads[ldv_read]);
  }
  RethrowIfFailed(reads[gnss_read]);
  if (read_truth) RethrowIfFailed(reads[truth_read]);
  const std::string truth_yaml = Join(directory, "truth.yaml");
  if (IsFile(truth_yaml)) dataset.truth_values = ReadTruthYaml(truth_yaml);

  // Readers guarantee at least one row each.
  const double imu_begin_s = dataset.imu.front().time_s;
  const double imu_end_s = dataset.imu.back().time_s;
  CheckCoverage(ldv, dataset.ldv.samples, imu_begin_s, imu_end_s);
  CheckCoverage(gnss, dataset.gnss, imu_begin_s, imu_end_s);
  if (!dataset.truth.empty()) CheckCoverage(truth_csv, dataset.truth, imu_begin_s, imu_end_s);

  // The IMU data start one period before the first sample: its increment covers that interval
  // (SPEC §3), with the second sample's spacing as the period.
  const double imu_data_begin_s =
      dataset.imu.size() > 1 ? imu_begin_s - (dataset.imu[1].time_s - imu_begin_s) : imu_begin_s;
  const AlignmentConfig& alignment = dataset.config.alignment;
  if (alignment.static_start_s < imu_data_begin_s - kTimeSlack_s || alignment.static_end_s > imu_end_s + kTimeSlack_s) {
    dataset.warnings.push_back(yaml + ": static alignment " + FormatDouble(alignment.static_start_s) + "-" +
                               FormatDouble(alignment.static_end_s) + " s is not inside the IMU data " +
                               FormatDouble(imu_begin_s) + "-" + FormatDouble(imu_end_s) + " s");
  }
  return dataset;
}

void WriteDataset(const std::string& directory, const Dataset& dataset) {
  std::error_code error;
  fs::create_directories(directory, error);
  if (error) throw InputError::In(directory, "cannot create directory: " + error.message());
  WriteDatasetYaml(Join(directory, "dataset.yaml"), dataset.config);
  WriteImuCsv(Join(directory, "imu.csv"), dataset.imu, dataset.config.imu.axes);
  WriteLdvCsv(Join(directory, "ldv.csv"), dataset.ldv);
  WriteGnssCsv(Join(directory, "gnss.csv"), dataset.gnss);
  if (!dataset.truth.empty()) WriteTruthCsv(Join(directory, "truth.csv"), dataset.truth);
  if (!dataset.truth_values.empty()) WriteTruthYaml(Join(directory, "truth.yaml"), dataset.truth_values);
}

}  // namespace ldvcal
