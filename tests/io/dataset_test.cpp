// The dataset directory as a whole: WriteDataset/ReadDataset round trip, the choice of GNSS
// file, missing files and the cross-file time-coverage check.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <random>

#include "io_test_util.h"
#include "ldvcal/core/units.h"
#include "ldvcal/io/dataset.h"

namespace ldvcal {
namespace {

using test::Bits;
using test::ExpectInputError;
using test::IoData;
using test::ScratchDir;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

// A small drive: 100 Hz IMU over 20 s starting at a GPS time of week, 200 Hz LDV, 1 Hz DGPS.
Dataset SmallDrive(ImuAxes axes) {
  std::mt19937_64 engine(21);
  std::normal_distribution<double> noise(0.0, 1.0);
  constexpr double kStart_s = 172800.0;
  Dataset dataset;
  dataset.config.imu.axes = axes;
  dataset.config.imu.gyro_bias_radps = 0.05 * kDphToRadps;
  dataset.config.ldv.lever_arm_b_m = Eigen::Vector3d(0.1, -1.2, -0.6);
  dataset.config.alignment.static_start_s = kStart_s;
  dataset.config.alignment.static_end_s = kStart_s + 5.0;
  for (int i = 1; i <= 2000; ++i) {
    ImuSample sample;
    sample.time_s = kStart_s + 0.01 * i;
    sample.dtheta_b_rad = (1e-6 * Eigen::Vector3d(noise(engine), noise(engine), noise(engine))).cast<SampleScalar>();
    sample.dvel_b_mps = Eigen::Vector3d(1e-4 * noise(engine), 1e-3 * noise(engine), 0.0980665 + 1e-4 * noise(engine))
                            .cast<SampleScalar>();
    dataset.imu.push_back(sample);
  }
  for (int i = 0; i < 4000; ++i) {
    LdvSample sample;
    sample.time_s = kStart_s + 0.005 * i;
    sample.f1_hz = i < 1000 ? 0.0 : 2.0 * 10.0 * std::cos(70.0 * kDegToRad) / 532e-9 + 100.0 * noise(engine);
    sample.f2_hz = i < 1000 ? 0.0 : 2.0 * 10.0 * std::cos(70.0 * kDegToRad) / 532e-9 + 100.0 * noise(engine);
    dataset.ldv.samples.push_back(sample);
  }
  for (int i = 0; i <= 20; ++i) {
    GnssSample sample;
    sample.time_s = kStart_s + i;
    sample.lat_rad = (28.2236 + 1e-6 * i) * kDegToRad;
    sample.lon_rad = (112.9936 + 2e-6 * i) * kDegToRad;
    sample.height_m = 60.5 + 0.01 * noise(engine);
    sample.sigma_enu_m = Eigen::Vector3d(0.02, 0.02, 0.05);
    dataset.gnss.push_back(sample);
  }
  for (int i = 1; i <= 2000; i += 100) {
    TruthSample sample;
    sample.time_s = kStart_s + 0.01 * i;
    sample.lat_rad = (28.2236 + 1e-8 * i) * kDegToRad;
    sample.lon_rad = (112.9936 + 2e-8 * i) * kDegToRad;
    sample.height_m = 60.5;
    sample.v_n_mps = Eigen::Vector3d(8.0, 6.0, 0.0);
    sample.roll_rad = 0.1 * kDegToRad;
    sample.pitch_rad = -0.2 * kDegToRad;
    sample.yaw_rad = -36.87 * kDegToRad;
    dataset.truth.push_back(sample);
  }
  dataset.truth_values = {{"heading_misalignment_deg", 1.0}, {"tilt_error_deg", 0.5}};
  return dataset;
}

TEST(Dataset, WriteThenReadGivesBackEveryValueExactly) {
  for (ImuAxes axes : {ImuAxes::kRFU, ImuAxes::kFRD}) {
    ScratchDir dir;
    const Dataset written = SmallDrive(axes);
    WriteDataset(dir.File("drive"), written);  // creates the directory
    std::vector<std::string> names;
    for (const auto& entry : std::filesystem::directory_iterator(dir.File("drive"))) {
      names.push_back(entry.path().filename().string());
    }
    std::sort(names.begin(), names.end());
    EXPECT_THAT(names, ElementsAre("dataset.yaml", "gnss.csv", "imu.csv", "ldv.csv", "truth.csv", "truth.yaml"));
    const Dataset read = ReadDataset(dir.File("drive"));
    SCOPED_TRACE(ImuAxesName(axes));
    EXPECT_TRUE(read.warnings.empty()) << read.warnings.front();
    EXPECT_EQ(read.config.imu.axes, axes);
    EXPECT_EQ(Bits(read.config.imu.gyro_bias_radps), Bits(written.config.imu.gyro_bias_radps));
    EXPECT_EQ(read.config.ldv.lever_arm_b_m, written.config.ldv.lever_arm_b_m);
    ASSERT_EQ(read.imu.size(), written.imu.size());
    for (std::size_t i = 0; i < read.imu.size(); ++i) {
      ASSERT_EQ(read.imu[i].time_s, written.imu[i].time_s);
      ASSERT_EQ(read.imu[i].dtheta_b_rad, written.imu[i].dtheta_b_rad);
      ASSERT_EQ(read.imu[i].dvel_b_mps, written.imu[i].dvel_b_mps);
    }
    ASSERT_EQ(read.ldv.samples.size(), written.ldv.samples.size());
    for (std::size_t i = 0; i < read.ldv.samples.size(); ++i) {
      ASSERT_EQ(read.ldv.samples[i].f1_hz, written.ldv.samples[i].f1_hz);
      ASSERT_EQ(read.ldv.samples[i].f2_hz, written.ldv.samples[i].f2_hz);
    }
    ASSERT_EQ(read.gnss.size(), written.gnss.size());
    for (std::size_t i = 0; i < read.gnss.size(); ++i) {
      ASSERT_EQ(read.gnss[i].lat_rad, written.gnss[i].lat_rad);
      ASSERT_EQ(read.gnss[i].height_m, written.gnss[i].height_m);
    }
    ASSERT_EQ(read.truth.size(), written.truth.size());
    EXPECT_EQ(read.truth.back().yaw_rad, written.truth.back().yaw_rad);
    EXPECT_EQ(read.truth_values, written.truth_values);
  }
}

TEST(Dataset, FrdDatasetStoresTheFileInFrdAxes) {
  ScratchDir dir;
  const Dataset written = SmallDrive(ImuAxes::kFRD);
  WriteDataset(dir.path().string(), written);
  // The file holds FRD values: its down axis carries minus the RFU up component.
  const std::vector<ImuSample> as_rfu = ReadImuCsv(dir.File("imu.csv"), ImuAxes::kRFU);
  EXPECT_EQ(as_rfu[0].dvel_b_mps.z(), -written.imu[0].dvel_b_mps.z());
  EXPECT_EQ(as_rfu[0].dvel_b_mps.x(), written.imu[0].dvel_b_mps.y());
}

TEST(Dataset, TruthFilesAreWrittenOnlyWhenThereIsTruth) {
  ScratchDir dir;
  Dataset dataset = SmallDrive(ImuAxes::kRFU);
  dataset.truth.clear();
  dataset.truth_values.clear();
  WriteDataset(dir.path().string(), dataset);
  EXPECT_EQ(dir.Listing(), "dataset.yaml gnss.csv imu.csv ldv.csv");
  const Dataset read = ReadDataset(dir.path().string());
  EXPECT_TRUE(read.truth.empty());
  EXPECT_TRUE(read.truth_values.empty());
}

TEST(Dataset, MissingDatasetYamlMeansSpecDefaultsWithAWarning) {
  ScratchDir dir;
  WriteDataset(dir.path().string(), SmallDrive(ImuAxes::kRFU));
  std::filesystem::remove(dir.File("dataset.yaml"));
  const Dataset read = ReadDataset(dir.path().string());
  EXPECT_EQ(read.config.alignment.static_end_s, 780.0);
  EXPECT_THAT(read.warnings, ::testing::Contains(HasSubstr("dataset.yaml: missing, SPEC defaults used")));
}

TEST(Dataset, UsesTheRtklibPosFileWhenThereIsNoGnssCsv) {
  ScratchDir dir;
  WriteDataset(dir.path().string(), SmallDrive(ImuAxes::kRFU));  // IMU from 172800 s of week 2034
  std::filesystem::remove(dir.File("gnss.csv"));
  std::filesystem::copy_file(IoData("rtklib_gpst.pos"), dir.File("rover.pos"));
  const Dataset read = ReadDataset(dir.path().string());
  ASSERT_EQ(read.gnss.size(), 5u);
  EXPECT_EQ(read.gnss[1].time_s, 172801.0);
  EXPECT_EQ(read.gnss[0].sigma_enu_m, Eigen::Vector3d(0.0062, 0.0081, 0.0154));
}

TEST(Dataset, PrefersGnssCsvOverAPosFileAndSaysSo) {
  ScratchDir dir;
  WriteDataset(dir.path().string(), SmallDrive(ImuAxes::kRFU));
  std::filesystem::copy_file(IoData("rtklib_gpst.pos"), dir.File("rover.pos"));
  const Dataset read = ReadDataset(dir.path().string());
  EXPECT_EQ(read.gnss.size(), 21u);
  EXPECT_THAT(read.warnings, ElementsAre(HasSubstr("rover.pos: ignored, gnss.csv is used")));
}

TEST(Dataset, GnssCsvWithoutSigmasTakesThemFromDatasetYaml) {
  ScratchDir dir;
  Dataset dataset = SmallDrive(ImuAxes::kRFU);
  dataset.config.gnss.sigma_enu_m = Eigen::Vector3d(0.3, 0.4, 0.9);
  WriteDataset(dir.path().string(), dataset);
  test::Spit(dir.File("gnss.csv"), "time_s,lat_deg,lon_deg,height_m\n172800,28.2236,112.9936,60.5\n172801,28.2236,112.9936,60.5\n");
  const Dataset read = ReadDataset(dir.path().string());
  EXPECT_EQ(read.gnss[1].sigma_enu_m, Eigen::Vector3d(0.3, 0.4, 0.9));
}

TEST(Dataset, RejectsSeveralPosFiles) {
  ScratchDir dir;
  WriteDataset(dir.path().string(), SmallDrive(ImuAxes::kRFU));
  std::filesystem::remove(dir.File("gnss.csv"));
  std::filesystem::copy_file(IoData("rtklib_gpst.pos"), dir.File("a.pos"));
  std::filesystem::copy_file(IoData("rtklib_gpst.pos"), dir.File("b.pos"));
  ExpectInputError([&] { ReadDataset(dir.path().string()); }, {"several *.pos files (a.pos, b.pos)"});
}

TEST(Dataset, RejectsMissingGnss) {
  ScratchDir dir;
  WriteDataset(dir.path().string(), SmallDrive(ImuAxes::kRFU));
  std::filesystem::remove(dir.File("gnss.csv"));
  ExpectInputError([&] { ReadDataset(dir.path().string()); }, {"no gnss.csv and no RTKLIB *.pos file"});
}

TEST(Dataset, RejectsMissingImu) {
  ScratchDir dir;
  WriteDataset(dir.path().string(), SmallDrive(ImuAxes::kRFU));
  std::filesystem::remove(dir.File("imu.csv"));
  ExpectInputError([&] { ReadDataset(dir.path().string()); }, {"imu.csv: missing"});
}

TEST(Dataset, RejectsASensorFileThatCoversNoneOfTheDrive) {
  ExpectInputError([] { ReadDataset(IoData("dataset_ldv_outside")); },
                   {"dataset_ldv_outside/ldv.csv: covers none of the drive (IMU 0-4800 s, ldv.csv 9000-9100 s)"});
}

TEST(Dataset, RejectsGnssFromAnotherWeek) {
  ScratchDir dir;
  WriteDataset(dir.path().string(), SmallDrive(ImuAxes::kRFU));
  std::filesystem::remove(dir.File("gnss.csv"));
  std::filesystem::copy_file(IoData("rtklib_week_rollover.pos"), dir.File("rover.pos"));  // 604798 s on
  ExpectInputError([&] { ReadDataset(dir.path().string()); },
                   {"rover.pos: covers none of the drive (IMU 172800.01-172820 s, rover.pos 604798-604802 s)"});
}

TEST(Dataset, WarnsWhenTheStaticAlignmentIsOutsideTheImuData) {
  ScratchDir dir;
  Dataset dataset = SmallDrive(ImuAxes::kRFU);
  dataset.config.alignment.static_start_s = 0.0;
  dataset.config.alignment.static_end_s = 780.0;
  WriteDataset(dir.path().string(), dataset);
  const Dataset read = ReadDataset(dir.path().string());
  EXPECT_THAT(read.warnings, ElementsAre(HasSubstr("static alignment 0-780 s is not inside the IMU data")));
}

}  // namespace
}  // namespace ldvcal
