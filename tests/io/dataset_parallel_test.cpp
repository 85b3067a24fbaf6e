// ReadDataset with DatasetReadOptions: the concurrent read gives the sequential result bit for
// bit, throws the sequential error when several files are bad (whatever the thread timing), and
// read_truth_trajectory = false neither opens nor checks truth.csv.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "io_test_util.h"
#include "ldvcal/core/units.h"
#include "ldvcal/io/dataset.h"
#include "ldvcal/io/peer_formats.h"

namespace ldvcal {
namespace {

using test::Bits;
using test::ExpectInputError;
using test::IoData;
using test::ScratchDir;
using test::Slurp;
using test::Spit;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::StartsWith;

// Thread counts exercised: the sequential path, the default, and more threads than files.
constexpr int kThreadCounts[] = {1, 2, 8};
// Parallel reads repeated, so that different interleavings get a chance to differ.
constexpr int kRepeats = 3;

// A drive large enough that the four files are parsed at the same time (each takes a few ms):
// 100 Hz IMU over 60 s in FRD axes (so the axis mapping runs), 200 Hz LDV, 1 Hz DGPS, truth at
// every IMU epoch. Random values: every bit of every field is exercised. `imu_rows` sets the
// length (the other files follow).
constexpr int kDriveImuRows = 6000;
Dataset Drive(int imu_rows = kDriveImuRows) {
  std::mt19937_64 engine(5);
  std::normal_distribution<double> noise(0.0, 1.0);
  constexpr double kStart_s = 345600.0;
  Dataset dataset;
  dataset.config.imu.axes = ImuAxes::kFRD;
  dataset.config.alignment.static_start_s = kStart_s;
  dataset.config.alignment.static_end_s = kStart_s + 10.0;
  for (int i = 1; i <= imu_rows; ++i) {
    ImuSample& s = dataset.imu.emplace_back();
    s.time_s = kStart_s + 0.01 * i;
    s.dtheta_b_rad = (1e-5 * Eigen::Vector3d(noise(engine), noise(engine), noise(engine))).cast<SampleScalar>();
    s.dvel_b_mps = Eigen::Vector3d(1e-3 * noise(engine), 1e-3 * noise(engine), 0.0980665 + 1e-4 * noise(engine))
                       .cast<SampleScalar>();
  }
  for (int i = 0; i < 2 * imu_rows; ++i) {
    LdvSample& s = dataset.ldv.samples.emplace_back();
    s.time_s = kStart_s + 0.005 * i;
    s.f1_hz = 2.0e7 + 1e3 * std::abs(noise(engine));
    s.f2_hz = 2.0e7 + 1e3 * std::abs(noise(engine));
  }
  for (int i = 0; i <= imu_rows / 100; ++i) {
    GnssSample& s = dataset.gnss.emplace_back();
    s.time_s = kStart_s + i;
    s.lat_rad = (30.5 + 1e-5 * noise(engine)) * kDegToRad;
    s.lon_rad = (114.3 + 1e-5 * noise(engine)) * kDegToRad;
    s.height_m = 20.0 + noise(engine);
    s.sigma_enu_m = Eigen::Vector3d(0.02, 0.03, 0.05);
  }
  for (const ImuSample& imu : dataset.imu) {
    TruthSample& s = dataset.truth.emplace_back();
    s.time_s = imu.time_s;
    s.lat_rad = (30.5 + 1e-4 * noise(engine)) * kDegToRad;
    s.lon_rad = (114.3 + 1e-4 * noise(engine)) * kDegToRad;
    s.height_m = 20.0 + noise(engine);
    s.v_n_mps = Eigen::Vector3d(noise(engine), 10.0 * noise(engine), 0.1 * noise(engine));
    s.roll_rad = noise(engine) * kDegToRad;
    s.pitch_rad = noise(engine) * kDegToRad;
    s.yaw_rad = 100.0 * noise(engine) * kDegToRad;
  }
  dataset.truth_values = {{"heading_misalignment_deg", 0.3}, {"tilt_error_deg", -0.2}};
  return dataset;
}

DatasetReadOptions Threads(int num_threads, bool read_truth_trajectory = true) {
  DatasetReadOptions options;
  options.num_threads = num_threads;
  options.read_truth_trajectory = read_truth_trajectory;
  return options;
}

template <typename Scalar>
void ExpectSameBits(const Eigen::Matrix<Scalar, 3, 1>& a, const Eigen::Matrix<Scalar, 3, 1>& b, const char* what,
                    std::size_t i) {
  for (int k = 0; k < 3; ++k) EXPECT_EQ(Bits(a[k]), Bits(b[k])) << what << "[" << k << "] of row " << i;
}

// Every number of the sensor and truth series bit for bit, the truth values, the warnings and the
// IMU axes. Stops at the first differing row of a series (a shifted series would flood the log).
void ExpectIdentical(const Dataset& a, const Dataset& b) {
  EXPECT_EQ(a.config.imu.axes, b.config.imu.axes);
  EXPECT_EQ(a.warnings, b.warnings);
  EXPECT_EQ(a.truth_values, b.truth_values);
  ASSERT_EQ(a.imu.size(), b.imu.size());
  for (std::size_t i = 0; i < a.imu.size() && !::testing::Test::HasFailure(); ++i) {
    EXPECT_EQ(Bits(a.imu[i].time_s), Bits(b.imu[i].time_s)) << "imu time of row " << i;
    ExpectSameBits(a.imu[i].dtheta_b_rad, b.imu[i].dtheta_b_rad, "imu dtheta", i);
    ExpectSameBits(a.imu[i].dvel_b_mps, b.imu[i].dvel_b_mps, "imu dvel", i);
  }
  EXPECT_EQ(a.ldv.mode, b.ldv.mode);
  ASSERT_EQ(a.ldv.samples.size(), b.ldv.samples.size());
  for (std::size_t i = 0; i < a.ldv.samples.size() && !::testing::Test::HasFailure(); ++i) {
    const LdvSample& x = a.ldv.samples[i];
    const LdvSample& y = b.ldv.samples[i];
    EXPECT_EQ(Bits(x.time_s), Bits(y.time_s)) << "ldv row " << i;
    if (a.ldv.mode == LdvMode::kFrequencies) {  // only the mode's fields are held (measurements.h)
      EXPECT_EQ(Bits(x.f1_hz), Bits(y.f1_hz)) << "ldv row " << i;
      EXPECT_EQ(Bits(x.f2_hz), Bits(y.f2_hz)) << "ldv row " << i;
    } else {
      EXPECT_EQ(Bits(x.speed_mps), Bits(y.speed_mps)) << "ldv row " << i;
    }
  }
  ASSERT_EQ(a.gnss.size(), b.gnss.size());
  for (std::size_t i = 0; i < a.gnss.size() && !::testing::Test::HasFailure(); ++i) {
    const GnssSample& x = a.gnss[i];
    const GnssSample& y = b.gnss[i];
    EXPECT_EQ(Bits(x.time_s), Bits(y.time_s)) << "gnss row " << i;
    EXPECT_EQ(Bits(x.lat_rad), Bits(y.lat_rad)) << "gnss row " << i;
    EXPECT_EQ(Bits(x.lon_rad), Bits(y.lon_rad)) << "gnss row " << i;
    EXPECT_EQ(Bits(x.height_m), Bits(y.height_m)) << "gnss row " << i;
    ExpectSameBits(x.sigma_enu_m, y.sigma_enu_m, "gnss sigma", i);
  }
  ASSERT_EQ(a.truth.size(), b.truth.size());
  for (std::size_t i = 0; i < a.truth.size() && !::testing::Test::HasFailure(); ++i) {
    const TruthSample& x = a.truth[i];
    const TruthSample& y = b.truth[i];
    EXPECT_EQ(Bits(x.time_s), Bits(y.time_s)) << "truth row " << i;
    EXPECT_EQ(Bits(x.lat_rad), Bits(y.lat_rad)) << "truth row " << i;
    EXPECT_EQ(Bits(x.lon_rad), Bits(y.lon_rad)) << "truth row " << i;
    EXPECT_EQ(Bits(x.height_m), Bits(y.height_m)) << "truth row " << i;
    ExpectSameBits(x.v_n_mps, y.v_n_mps, "truth velocity", i);
    EXPECT_EQ(Bits(x.roll_rad), Bits(y.roll_rad)) << "truth row " << i;
    EXPECT_EQ(Bits(x.pitch_rad), Bits(y.pitch_rad)) << "truth row " << i;
    EXPECT_EQ(Bits(x.yaw_rad), Bits(y.yaw_rad)) << "truth row " << i;
  }
}

// The message of the InputError that `read` throws; fails the test if it throws none.
template <typename Read>
std::string ErrorOf(Read read) {
  try {
    read();
  } catch (const InputError& error) {
    return error.what();
  }
  ADD_FAILURE() << "no InputError thrown";
  return "";
}

// A row that no reader accepts, appended at the end: the error comes only after the whole file
// is parsed, so that a bad file takes as long as a good one.
void SpoilFile(const std::string& path) {
  std::FILE* file = std::fopen(path.c_str(), "a");
  ASSERT_NE(file, nullptr) << path;
  std::fputs("not,a,row\n", file);
  std::fclose(file);
}

TEST(DatasetParallelRead, EveryThreadCountGivesTheWrittenDatasetBitForBit) {
  ScratchDir dir;
  const Dataset written = Drive();
  WriteDataset(dir.path().string(), written);
  // Warnings from every stage, to check their order: dataset.yaml (an unknown section), the GNSS
  // choice (a *.pos beside gnss.csv), the IMU choice (an imu.txt beside imu.csv), and the static
  // alignment check after the reads (alignment from 0 s, before the IMU's 345600 s).
  Spit(dir.File("dataset.yaml"), Slurp(dir.File("dataset.yaml")) + "vehicle:\n  mass_kg: 1500\n");
  Spit(dir.File("rover.pos"), "");
  Spit(dir.File("imu.txt"), "");
  std::string yaml = Slurp(dir.File("dataset.yaml"));
  const std::string from = "static_start_s: 345600";
  ASSERT_NE(yaml.find(from), std::string::npos) << yaml;
  yaml.replace(yaml.find(from), from.size(), "static_start_s: 0");
  Spit(dir.File("dataset.yaml"), yaml);

  const Dataset sequential = ReadDataset(dir.path().string(), Threads(1));
  EXPECT_THAT(sequential.warnings,
              ElementsAre(HasSubstr("dataset.yaml: unknown key 'vehicle"), HasSubstr("imu.txt: ignored, imu.csv is used"),
                          HasSubstr("rover.pos: ignored, gnss.csv is used"),
                          HasSubstr("static alignment 0-345610 s is not inside the IMU data")));
  {
    // The sequential read is the written dataset (the exact round trip of the writers), so the
    // comparisons below are against the right numbers and not merely self-consistent.
    Dataset expected = written;
    expected.warnings = sequential.warnings;
    ExpectIdentical(sequential, expected);
  }
  for (const int threads : kThreadCounts) {
    for (int repeat = 0; repeat < kRepeats; ++repeat) {
      SCOPED_TRACE("num_threads " + std::to_string(threads) + ", repeat " + std::to_string(repeat));
      ExpectIdentical(ReadDataset(dir.path().string(), Threads(threads)), sequential);
    }
  }
  // The one-argument form reads everything, truth.csv included.
  const Dataset default_read = ReadDataset(dir.path().string());
  EXPECT_EQ(default_read.truth.size(), written.truth.size());
  ExpectIdentical(default_read, sequential);
}

TEST(DatasetParallelRead, ThreadCountsBelowOneReadSequentially) {
  ScratchDir dir;
  WriteDataset(dir.path().string(), Drive());
  const Dataset sequential = ReadDataset(dir.path().string(), Threads(1));
  ExpectIdentical(ReadDataset(dir.path().string(), Threads(0)), sequential);
  ExpectIdentical(ReadDataset(dir.path().string(), Threads(-3)), sequential);
}

// Every non-empty subset of the four big files spoiled: the error is the one of the first bad
// file in reading order (imu, ldv, gnss, truth), as the file's own reader reports it, for every
// thread count. An implementation that rethrew whichever error came first in time would fail
// here: gnss.csv, the smallest file, fails long before imu.csv when both are bad.
TEST(DatasetParallelRead, SeveralBadFilesGiveTheErrorOfTheFirstInReadingOrder) {
  const char* const kFiles[] = {"imu.csv", "ldv.csv", "gnss.csv", "truth.csv"};
  const Dataset drive = Drive();
  ScratchDir good;  // written once (the atomic writes fsync), copied for each subset
  WriteDataset(good.path().string(), drive);
  for (unsigned mask = 1; mask < 16; ++mask) {
    ScratchDir dir;
    std::filesystem::copy(good.path(), dir.path(), std::filesystem::copy_options::recursive);
    int first = -1;
    for (int f = 0; f < 4; ++f) {
      if ((mask & (1u << f)) == 0) continue;
      SpoilFile(dir.File(kFiles[f]));
      if (first < 0) first = f;
    }
    const std::string path = dir.File(kFiles[first]);
    // The error of the first bad file read on its own.
    std::string expected;
    switch (first) {
      case 0:
        expected = ErrorOf([&] { ReadImuCsv(path, drive.config.imu.axes); });
        break;
      case 1:
        expected = ErrorOf([&] { ReadLdvCsv(path); });
        break;
      case 2:
        expected = ErrorOf([&] { ReadGnssCsv(path, drive.config.gnss.sigma_enu_m); });
        break;
      default:
        expected = ErrorOf([&] { ReadTruthCsv(path); });
        break;
    }
    ASSERT_THAT(expected, StartsWith(path + ":")) << "mask " << mask;
    for (const int threads : kThreadCounts) {
      for (int repeat = 0; repeat < kRepeats; ++repeat) {
        EXPECT_EQ(ErrorOf([&] { ReadDataset(dir.path().string(), Threads(threads)); }), expected)
            << "bad files mask " << mask << ", num_threads " << threads;
      }
    }
  }
}

// A bad dataset.yaml is read before any sensor file: its error wins over bad sensor files.
TEST(DatasetParallelRead, BadDatasetYamlWinsOverBadSensorFiles) {
  ScratchDir dir;
  WriteDataset(dir.path().string(), Drive());
  SpoilFile(dir.File("imu.csv"));
  SpoilFile(dir.File("truth.csv"));
  Spit(dir.File("dataset.yaml"), "imu:\n  axes: XYZ\n");
  for (const int threads : kThreadCounts) {
    ExpectInputError([&] { ReadDataset(dir.path().string(), Threads(threads)); },
                     {"dataset.yaml:2: imu.axes must be one of RFU, FRD, FLU, found 'XYZ'"});
  }
}

// Peer formats: imu.txt without an odometer column and no ldv.csv. The missing LDV is found only
// after imu.txt is read, yet it must still win over a bad gnss.csv and truth.csv that the
// concurrent read has parsed by then.
TEST(DatasetParallelRead, MissingLdvBehindAPeerImuWinsOverLaterBadFiles) {
  ScratchDir dir;
  Dataset drive = Drive();
  drive.config.imu.axes = ImuAxes::kRFU;  // imu.txt is FRD by definition; anything else warns
  WriteDataset(dir.path().string(), drive);
  std::filesystem::remove(dir.File("imu.csv"));
  std::filesystem::remove(dir.File("ldv.csv"));
  std::string imu_txt;
  char line[256];
  for (const ImuSample& s : drive.imu) {
    std::snprintf(line, sizeof line, "%.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", s.time_s, s.dtheta_b_rad.y(),
                  s.dtheta_b_rad.x(), -s.dtheta_b_rad.z(), s.dvel_b_mps.y(), s.dvel_b_mps.x(), -s.dvel_b_mps.z());
    imu_txt += line;
  }
  Spit(dir.File(kPeerImuFileName), imu_txt);
  SpoilFile(dir.File("gnss.csv"));
  SpoilFile(dir.File("truth.csv"));
  for (const int threads : kThreadCounts) {
    for (int repeat = 0; repeat < kRepeats; ++repeat) {
      ExpectInputError([&] { ReadDataset(dir.path().string(), Threads(threads)); },
                       {"ldv.csv: missing, and imu.txt has no odometer column (8th) to use instead"});
    }
  }
  // With the odometer column the peer IMU is read as the LDV, and the bad gnss.csv is next.
  std::string with_odometer;
  for (const ImuSample& s : drive.imu) {
    std::snprintf(line, sizeof line, "%.17g %.17g %.17g %.17g %.17g %.17g %.17g 10.5\n", s.time_s,
                  s.dtheta_b_rad.y(), s.dtheta_b_rad.x(), -s.dtheta_b_rad.z(), s.dvel_b_mps.y(), s.dvel_b_mps.x(),
                  -s.dvel_b_mps.z());
    with_odometer += line;
  }
  Spit(dir.File(kPeerImuFileName), with_odometer);
  const std::string gnss_error = ErrorOf([&] { ReadGnssCsv(dir.File("gnss.csv"), drive.config.gnss.sigma_enu_m); });
  ASSERT_THAT(gnss_error, StartsWith(dir.File("gnss.csv") + ":"));
  for (const int threads : kThreadCounts) {
    EXPECT_EQ(ErrorOf([&] { ReadDataset(dir.path().string(), Threads(threads)); }), gnss_error)
        << "num_threads " << threads;
  }
  // And once gnss.csv is good again, the peer dataset reads the same with every thread count
  // (truth off, since truth.csv is still bad).
  WriteGnssCsv(dir.File("gnss.csv"), drive.gnss);
  const Dataset sequential = ReadDataset(dir.path().string(), Threads(1, false));
  EXPECT_EQ(sequential.ldv.mode, LdvMode::kCombinedSpeed);
  EXPECT_EQ(sequential.ldv.samples.size(), drive.imu.size());
  for (const int threads : kThreadCounts) ExpectIdentical(ReadDataset(dir.path().string(), Threads(threads, false)), sequential);
}

TEST(DatasetParallelRead, WithoutTheTruthTrajectoryTruthCsvIsNotRead) {
  ScratchDir dir;
  const Dataset written = Drive();
  WriteDataset(dir.path().string(), written);
  const Dataset full = ReadDataset(dir.path().string(), Threads(1));
  ASSERT_EQ(full.truth.size(), written.truth.size());
  for (const int threads : kThreadCounts) {
    SCOPED_TRACE("num_threads " + std::to_string(threads));
    const Dataset without = ReadDataset(dir.path().string(), Threads(threads, false));
    EXPECT_TRUE(without.truth.empty());
    // Everything else as in the full read, truth.yaml included.
    Dataset expected = full;
    expected.truth.clear();
    ExpectIdentical(without, expected);
    EXPECT_EQ(without.truth_values, written.truth_values);
  }

  // A corrupt truth.csv: an error for the full read, none without the truth trajectory.
  SpoilFile(dir.File("truth.csv"));
  const std::string truth_error = ErrorOf([&] { ReadTruthCsv(dir.File("truth.csv")); });
  ASSERT_THAT(truth_error, StartsWith(dir.File("truth.csv") + ":"));
  EXPECT_EQ(ErrorOf([&] { ReadDataset(dir.path().string()); }), truth_error);
  for (const int threads : kThreadCounts) {
    EXPECT_NO_THROW(ReadDataset(dir.path().string(), Threads(threads, false))) << "num_threads " << threads;
  }

  // A truth.csv that covers none of the drive: the coverage check is skipped with the file.
  std::vector<TruthSample> elsewhere = written.truth;
  for (TruthSample& s : elsewhere) s.time_s += 1e5;
  WriteTruthCsv(dir.File("truth.csv"), elsewhere);
  ExpectInputError([&] { ReadDataset(dir.path().string()); }, {"truth.csv: covers none of the drive"});
  EXPECT_NO_THROW(ReadDataset(dir.path().string(), Threads(2, false)));

}

// Files big enough to be cut into pieces at the default piece size (CsvReadOptions): imu.csv of
// about 14 MB (single-precision text, 92 bytes a row) and truth.csv of 28 MB in 3 pieces with 3 threads, ldv.csv of 8 MB in 2. Good, they
// read as with one thread; a bad row in the last piece of truth.csv, and then a row going back in
// time where the two halves of imu.csv meet, give the error of the one-thread read.
TEST(DatasetParallelRead, BigFilesReadInPiecesGiveTheSequentialResult) {
  constexpr int kBigImuRows = 150000;
  ScratchDir dir;
  const Dataset drive = Drive(kBigImuRows);
  WriteDataset(dir.path().string(), drive);
  ASSERT_GT(std::filesystem::file_size(dir.File("imu.csv")), 3 * CsvReadOptions().min_piece_bytes);
  const Dataset sequential = ReadDataset(dir.path().string(), Threads(1));
  for (const int threads : {2, 3}) {
    SCOPED_TRACE("num_threads " + std::to_string(threads));
    ExpectIdentical(ReadDataset(dir.path().string(), Threads(threads)), sequential);
  }

  SpoilFile(dir.File("truth.csv"));
  const std::string truth_error = ErrorOf([&] { ReadTruthCsv(dir.File("truth.csv")); });
  ASSERT_THAT(truth_error, StartsWith(dir.File("truth.csv") + ":"));
  for (const int threads : {1, 2, 3}) {
    EXPECT_EQ(ErrorOf([&] { ReadDataset(dir.path().string(), Threads(threads)); }), truth_error)
        << "num_threads " << threads;
  }

  // The first row starting in the second half of the rows of imu.csv goes back to the start time.
  std::string imu = Slurp(dir.File("imu.csv"));
  const std::size_t rows_begin = imu.find('\n') + 1;
  const std::size_t middle = imu.find('\n', rows_begin + (imu.size() - rows_begin) / 2) + 1;
  imu.replace(middle, imu.find(',', middle) - middle, "345600");
  Spit(dir.File("imu.csv"), imu);
  const std::string imu_error = ErrorOf([&] { ReadImuCsv(dir.File("imu.csv"), drive.config.imu.axes); });
  ASSERT_THAT(imu_error, HasSubstr(": time 345600 s is not after previous"));
  for (const int threads : {1, 2, 3}) {
    EXPECT_EQ(ErrorOf([&] { ReadDataset(dir.path().string(), Threads(threads)); }), imu_error)
        << "num_threads " << threads;
  }
}

// The cross-file coverage checks still run after a concurrent read.
TEST(DatasetParallelRead, CoverageIsStillChecked) {
  for (const int threads : kThreadCounts) {
    ExpectInputError([&] { ReadDataset(IoData("dataset_ldv_outside"), Threads(threads)); },
                     {"dataset_ldv_outside/ldv.csv: covers none of the drive (IMU 0-4800 s, ldv.csv 9000-9100 s)"});
  }
}

}  // namespace
}  // namespace ldvcal
