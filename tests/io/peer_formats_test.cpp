// Peer text formats (KF-GINS / OB_GINS style): the round trip against the SPEC files, the
// forward-right-down axis mapping, the N, E, D sigma order, the odometer as a forward-speed
// sensor, the choice of files in a dataset directory, and one test per rejected input.

#include "ldvcal/io/peer_formats.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "io_test_util.h"
#include "ldvcal/core/units.h"
#include "ldvcal/io/dataset.h"

namespace ldvcal {
namespace {

using test::Bits;
using test::ExpectInputError;
using test::IoData;
using test::ScratchDir;
using test::Spit;
using ::testing::Contains;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::IsEmpty;

std::string Peer(const std::string& name) { return IoData("peer/" + name); }

// Shortest round-trip text of a double, written here rather than with ldvcal's own formatter so
// that the peer files of the round trip do not depend on the code under test.
std::string Text(double value) {
  char buffer[64];
  return std::string(buffer, std::to_chars(buffer, buffer + sizeof buffer, value).ptr);
}

// A small drive in memory: 100 Hz IMU over 10 s from a GPS time of week, 200 Hz LDV, 1 Hz DGPS.
// Latitudes and longitudes are kept in degrees too, since the peer file holds degrees.
struct SmallDrive {
  Dataset dataset;
  std::vector<double> lat_deg, lon_deg;
};

SmallDrive MakeSmallDrive() {
  std::mt19937_64 engine(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  constexpr double kStart_s = 456300.0;
  SmallDrive drive;
  Dataset& dataset = drive.dataset;
  dataset.config.ldv.lever_arm_b_m = Eigen::Vector3d(0.1, -1.2, -0.6);
  dataset.config.alignment.static_start_s = kStart_s;
  dataset.config.alignment.static_end_s = kStart_s + 2.0;
  for (int i = 1; i <= 1000; ++i) {
    ImuSample sample;
    sample.time_s = kStart_s + 0.01 * i;
    sample.dtheta_b_rad = (1e-5 * Eigen::Vector3d(noise(engine), noise(engine), noise(engine))).cast<SampleScalar>();
    sample.dvel_b_mps = Eigen::Vector3d(1e-3 * noise(engine), 0.02 + 1e-3 * noise(engine), 0.0980665).cast<SampleScalar>();
    if (i == 3) sample.dtheta_b_rad.z() = -0.0F;  // the sign of zero must survive as well
    dataset.imu.push_back(sample);
  }
  for (int i = 0; i < 2000; ++i) {
    LdvSample sample;
    sample.time_s = kStart_s + 0.005 * i;
    sample.f1_hz = 2.0 * 5.0 * std::cos(70.0 * kDegToRad) / 532e-9 + 100.0 * noise(engine);
    sample.f2_hz = 2.0 * 5.0 * std::cos(70.0 * kDegToRad) / 532e-9 + 100.0 * noise(engine);
    dataset.ldv.samples.push_back(sample);
  }
  for (int i = 0; i <= 10; ++i) {
    drive.lat_deg.push_back(30.4447858054 + 1e-6 * i);
    drive.lon_deg.push_back(114.4718661162 + 2e-6 * i);
    GnssSample sample;
    sample.time_s = kStart_s + i;
    sample.lat_rad = drive.lat_deg.back() * kDegToRad;
    sample.lon_rad = drive.lon_deg.back() * kDegToRad;
    sample.height_m = 21.095 + 0.01 * noise(engine);
    sample.sigma_enu_m = Eigen::Vector3d(0.009 + 0.001 * i, 0.010, 0.019);  // E differs from N
    dataset.gnss.push_back(sample);
  }
  return drive;
}

// imu.txt and gnss.txt of the drive, by the peer formats' definition: FRD axes (x forward =
// body y, y right = body x, z down = -body z) and sigmas in N, E, D order.
void WritePeerFiles(const SmallDrive& drive, const std::string& directory, bool with_odometer) {
  std::string imu;
  for (const ImuSample& s : drive.dataset.imu) {
    imu += Text(s.time_s) + "  " + Text(s.dtheta_b_rad.y()) + " " + Text(s.dtheta_b_rad.x()) + " " +
           Text(-s.dtheta_b_rad.z()) + "\t" + Text(s.dvel_b_mps.y()) + " " + Text(s.dvel_b_mps.x()) + " " +
           Text(-s.dvel_b_mps.z()) + (with_odometer ? " " + Text(100.0 * s.dvel_b_mps.y()) : "") + " \n";
  }
  Spit(directory + "/imu.txt", imu);
  std::string gnss = "# t lat lon h sigma_N sigma_E sigma_D\n";
  for (std::size_t i = 0; i < drive.dataset.gnss.size(); ++i) {
    const GnssSample& s = drive.dataset.gnss[i];
    gnss += Text(s.time_s) + "," + Text(drive.lat_deg[i]) + "," + Text(drive.lon_deg[i]) + "," + Text(s.height_m) +
            "," + Text(s.sigma_enu_m.y()) + "," + Text(s.sigma_enu_m.x()) + "," + Text(s.sigma_enu_m.z()) + "\n";
  }
  Spit(directory + "/gnss.txt", gnss);
}

void ExpectSameImu(const std::vector<ImuSample>& a, const std::vector<ImuSample>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(Bits(a[i].time_s), Bits(b[i].time_s)) << i;
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(Bits(a[i].dtheta_b_rad[k]), Bits(b[i].dtheta_b_rad[k])) << i << " " << k;
      ASSERT_EQ(Bits(a[i].dvel_b_mps[k]), Bits(b[i].dvel_b_mps[k])) << i << " " << k;
    }
  }
}

void ExpectSameGnss(const std::vector<GnssSample>& a, const std::vector<GnssSample>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].time_s, b[i].time_s) << i;
    ASSERT_EQ(a[i].lat_rad, b[i].lat_rad) << i;
    ASSERT_EQ(a[i].lon_rad, b[i].lon_rad) << i;
    ASSERT_EQ(a[i].height_m, b[i].height_m) << i;
    ASSERT_EQ(a[i].sigma_enu_m, b[i].sigma_enu_m) << i;
  }
}

// ---------------------------------------------------------------- round trip

TEST(PeerFormats, PeerDirectoryReadsLikeTheSpecDirectoryBitForBit) {
  const SmallDrive drive = MakeSmallDrive();
  ScratchDir spec;
  WriteDataset(spec.path().string(), drive.dataset);
  ScratchDir peer;
  WriteDatasetYaml(peer.File("dataset.yaml"), drive.dataset.config);
  WriteLdvCsv(peer.File("ldv.csv"), drive.dataset.ldv);
  WritePeerFiles(drive, peer.path().string(), /*with_odometer=*/false);

  const Dataset from_spec = ReadDataset(spec.path().string());
  const Dataset from_peer = ReadDataset(peer.path().string());
  EXPECT_THAT(from_peer.warnings, IsEmpty());
  ExpectSameImu(from_peer.imu, from_spec.imu);
  ExpectSameImu(from_peer.imu, drive.dataset.imu);
  ExpectSameGnss(from_peer.gnss, from_spec.gnss);
  ExpectSameGnss(from_peer.gnss, drive.dataset.gnss);
  EXPECT_EQ(from_peer.ldv.mode, LdvMode::kFrequencies);
  ASSERT_EQ(from_peer.ldv.samples.size(), from_spec.ldv.samples.size());
  EXPECT_EQ(from_peer.ldv.samples.back().f2_hz, from_spec.ldv.samples.back().f2_hz);
  EXPECT_EQ(from_peer.config.ldv.lever_arm_b_m, from_spec.config.ldv.lever_arm_b_m);
  EXPECT_EQ(from_peer.config.imu.axes, ImuAxes::kRFU);  // imu.axes describes imu.csv only
}

// ---------------------------------------------------------------- axes and units

TEST(PeerFormats, ImuAxesAreForwardRightDownMappedToRightForwardUp) {
  const PeerImu peer = ReadPeerImuText(Peer("imu_kfgins.txt"));
  ASSERT_EQ(peer.imu.size(), 3u);
  EXPECT_FALSE(peer.has_odometer());
  // Row 1: dθ = (-1.234e-6, 2.345e-6, -3.456e-6), dv = (1.23e-4, -2.34e-4, -0.049033) in FRD.
  EXPECT_EQ(peer.imu[0].time_s, 456300.0);
  // Stored as the float the text's number rounds to (sensors/measurements.h).
  EXPECT_EQ(peer.imu[0].dtheta_b_rad, Eigen::Vector3d(0.000002345, -0.000001234, 0.000003456).cast<float>());
  EXPECT_EQ(peer.imu[0].dvel_b_mps, Eigen::Vector3d(-0.000234, 0.000123, 0.049033).cast<float>());
  EXPECT_EQ(peer.imu[2].time_s, 456300.010);
}

TEST(PeerFormats, ImuMappingIsRfuFromImuAxesFrdAndMatchesTheImuCsvReader) {
  std::mt19937_64 engine(3);
  std::normal_distribution<double> noise(0.0, 1.0);
  const Eigen::Matrix3d C_b_a = RfuFromImuAxes(ImuAxes::kFRD);
  std::string peer_text;
  std::string csv_text = "time_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dvel_x_mps,dvel_y_mps,dvel_z_mps\n";
  std::vector<Eigen::Vector3d> dtheta_a, dvel_a;
  for (int i = 1; i <= 50; ++i) {
    dtheta_a.emplace_back(noise(engine), noise(engine), i == 7 ? 0.0 : noise(engine));
    dvel_a.emplace_back(noise(engine), noise(engine), noise(engine));
    std::string row = Text(0.005 * i);
    for (const Eigen::Vector3d* v : {&dtheta_a.back(), &dvel_a.back()}) {
      for (int k = 0; k < 3; ++k) row += "," + Text((*v)[k]);
    }
    peer_text += row + "\n";
    csv_text += row + "\n";
  }
  const PeerImu peer = ParsePeerImuText(peer_text, "imu.txt");
  ASSERT_EQ(peer.imu.size(), 50u);
  for (std::size_t i = 0; i < peer.imu.size(); ++i) {
    EXPECT_EQ(peer.imu[i].dtheta_b_rad, (C_b_a * dtheta_a[i]).cast<float>());
    EXPECT_EQ(peer.imu[i].dvel_b_mps, (C_b_a * dvel_a[i]).cast<float>());
  }
  // The same numbers as imu.csv with imu.axes FRD give the same bits, the sign of zero included
  // (row 7 has dθz = +0 in FRD, so up is -0).
  ExpectSameImu(peer.imu, ParseImuCsv(csv_text, "imu.csv", ImuAxes::kFRD));
  EXPECT_TRUE(std::signbit(peer.imu[6].dtheta_b_rad.z()));
}

TEST(PeerFormats, StandingLevelImuFeelsGravityUpAndARightTurnIsNegativeYawRate) {
  // A level FRD IMU standing still: the accelerometers feel the reaction to gravity, -g along
  // down; turning right (clockwise seen from above) is a positive rate about down.
  constexpr double kDt_s = 0.005;
  constexpr double kG_mps2 = 9.80665;
  const std::string text = "100.000 0 0 1e-4 0 0 " + Text(-kG_mps2 * kDt_s) + "\n100.005 0 0 1e-4 0.01 0 " +
                           Text(-kG_mps2 * kDt_s) + "\n";
  const PeerImu peer = ParsePeerImuText(text, "imu.txt");
  EXPECT_EQ(peer.imu[0].dvel_b_mps.z(), static_cast<float>(kG_mps2 * kDt_s));  // up in b (float storage)
  EXPECT_LT(peer.imu[0].dtheta_b_rad.z(), 0.0);           // yaw decreases: heading increases
  EXPECT_EQ(peer.imu[1].dvel_b_mps.y(), 0.01F);           // accelerating forward is +Y in b
}

TEST(PeerFormats, GnssSigmasInNorthEastDownOrderBecomeEastNorthUp) {
  const std::vector<GnssSample> gnss = ParsePeerGnssText("456250 30.5 114.5 21.0 0.1 0.2 0.3\n", "gnss.txt");
  ASSERT_EQ(gnss.size(), 1u);
  EXPECT_EQ(gnss[0].sigma_enu_m, Eigen::Vector3d(0.2, 0.1, 0.3));  // (σE, σN, σD as σU)
  EXPECT_EQ(gnss[0].lat_rad, 30.5 * kDegToRad);
  EXPECT_EQ(gnss[0].lon_rad, 114.5 * kDegToRad);
  EXPECT_EQ(gnss[0].height_m, 21.0);
  // The same fix as an RTKLIB row (sdn, sde, sdu) gives the same ENU sigmas.
  const std::vector<GnssSample> pos = ParseRtklibPos(
      "%  GPST  latitude(deg) longitude(deg) height(m) Q ns sdn(m) sde(m) sdu(m)\n"
      "2034 456250.000 30.5 114.5 21.0 1 9 0.1 0.2 0.3\n",
      "rover.pos");
  EXPECT_EQ(pos[0].sigma_enu_m, gnss[0].sigma_enu_m);
  EXPECT_EQ(pos[0].time_s, gnss[0].time_s);
}

TEST(PeerFormats, ReadsTheKfGinsGnssFile) {
  const std::vector<GnssSample> gnss = ReadPeerGnssText(Peer("gnss_kfgins.txt"));
  ASSERT_EQ(gnss.size(), 2u);
  EXPECT_EQ(gnss[1].time_s, 456251.0);
  EXPECT_EQ(gnss[1].lat_rad, 30.4447857891 * kDegToRad);
  EXPECT_EQ(gnss[1].sigma_enu_m, Eigen::Vector3d(0.008, 0.011, 0.021));
}

// ---------------------------------------------------------------- odometer

TEST(PeerFormats, EighthColumnIsAnOdometerForwardSpeedAtTheImuTimes) {
  // CRLF, comments, blank lines, commas with and without blanks around them.
  const PeerImu peer = ReadPeerImuText(Peer("imu_odometer.txt"));
  ASSERT_EQ(peer.imu.size(), 3u);
  ASSERT_TRUE(peer.has_odometer());
  EXPECT_EQ(peer.odometer.mode, LdvMode::kCombinedSpeed);
  ASSERT_EQ(peer.odometer.samples.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(peer.odometer.samples[i].time_s, peer.imu[i].time_s);
  EXPECT_EQ(peer.odometer.samples[0].speed_mps, 2.50);
  EXPECT_EQ(peer.odometer.samples[2].speed_mps, static_cast<float>(2.60));  // stored as float
  EXPECT_EQ(peer.imu[0].dvel_b_mps, Eigen::Vector3d(0.0001, 0.0125, 0.0490).cast<float>());
}

TEST(PeerFormats, WithoutLdvCsvTheOdometerIsTheCombinedSpeedSeries) {
  const SmallDrive drive = MakeSmallDrive();
  ScratchDir dir;
  WriteDatasetYaml(dir.File("dataset.yaml"), drive.dataset.config);
  WritePeerFiles(drive, dir.path().string(), /*with_odometer=*/true);
  const Dataset read = ReadDataset(dir.path().string());
  EXPECT_THAT(read.warnings, IsEmpty());
  EXPECT_EQ(read.ldv.mode, LdvMode::kCombinedSpeed);
  ASSERT_EQ(read.ldv.samples.size(), drive.dataset.imu.size());
  for (std::size_t i = 0; i < read.ldv.samples.size(); ++i) {
    ASSERT_EQ(read.ldv.samples[i].time_s, drive.dataset.imu[i].time_s);
    // The odometer text is the double 100 dv_y, stored as the float nearest to it.
    ASSERT_EQ(read.ldv.samples[i].speed_mps,
              static_cast<float>(100.0 * static_cast<double>(drive.dataset.imu[i].dvel_b_mps.y())));
  }
  ExpectSameImu(read.imu, drive.dataset.imu);
}

TEST(PeerFormats, LdvCsvWinsOverTheOdometerAndSaysSo) {
  const SmallDrive drive = MakeSmallDrive();
  ScratchDir dir;
  WriteDatasetYaml(dir.File("dataset.yaml"), drive.dataset.config);
  WriteLdvCsv(dir.File("ldv.csv"), drive.dataset.ldv);
  WritePeerFiles(drive, dir.path().string(), /*with_odometer=*/true);
  const Dataset read = ReadDataset(dir.path().string());
  EXPECT_EQ(read.ldv.mode, LdvMode::kFrequencies);
  EXPECT_EQ(read.ldv.samples.size(), drive.dataset.ldv.samples.size());
  EXPECT_THAT(read.warnings, ElementsAre(HasSubstr("imu.txt: odometer column ignored, ldv.csv is used")));
}

TEST(PeerFormats, NoLdvCsvAndNoOdometerIsAnError) {
  const SmallDrive drive = MakeSmallDrive();
  ScratchDir dir;
  WritePeerFiles(drive, dir.path().string(), /*with_odometer=*/false);
  ExpectInputError([&] { ReadDataset(dir.path().string()); },
                   {"ldv.csv: missing, and imu.txt has no odometer column (8th) to use instead"});
}

// ---------------------------------------------------------------- choice of files

TEST(PeerFormats, SpecFilesWinOverPeerFilesAndTheOthersAreNamedInWarnings) {
  const SmallDrive drive = MakeSmallDrive();
  ScratchDir dir;
  WriteDataset(dir.path().string(), drive.dataset);
  Spit(dir.File("imu.txt"), "1 0 0 0 0 0 0\n");        // would cover none of the drive
  Spit(dir.File("gnss.txt"), "1 0 0 0 1 1 1\n");
  const Dataset read = ReadDataset(dir.path().string());
  ExpectSameImu(read.imu, drive.dataset.imu);
  EXPECT_EQ(read.gnss.size(), drive.dataset.gnss.size());
  EXPECT_THAT(read.warnings, Contains(HasSubstr("imu.txt: ignored, imu.csv is used")));
  EXPECT_THAT(read.warnings, Contains(HasSubstr("gnss.txt: ignored, gnss.csv is used")));
}

TEST(PeerFormats, GnssTxtWinsOverAPosFile) {
  const SmallDrive drive = MakeSmallDrive();
  ScratchDir dir;
  WriteDatasetYaml(dir.File("dataset.yaml"), drive.dataset.config);
  WriteLdvCsv(dir.File("ldv.csv"), drive.dataset.ldv);
  WritePeerFiles(drive, dir.path().string(), /*with_odometer=*/false);
  std::filesystem::copy_file(IoData("rtklib_gpst.pos"), dir.File("rover.pos"));
  const Dataset read = ReadDataset(dir.path().string());
  ExpectSameGnss(read.gnss, drive.dataset.gnss);
  EXPECT_THAT(read.warnings, ElementsAre(HasSubstr("rover.pos: ignored, gnss.txt is used")));
}

TEST(PeerFormats, PeerImuWithSpecGnssAndAnImuAxesKeyThatDoesNotApply) {
  SmallDrive drive = MakeSmallDrive();
  drive.dataset.config.imu.axes = ImuAxes::kFLU;
  ScratchDir dir;
  WriteDatasetYaml(dir.File("dataset.yaml"), drive.dataset.config);
  WriteLdvCsv(dir.File("ldv.csv"), drive.dataset.ldv);
  WriteGnssCsv(dir.File("gnss.csv"), drive.dataset.gnss);
  WritePeerFiles(drive, dir.path().string(), /*with_odometer=*/false);
  std::filesystem::remove(dir.File("gnss.txt"));
  const Dataset read = ReadDataset(dir.path().string());
  ExpectSameImu(read.imu, drive.dataset.imu);  // FRD, not FLU
  EXPECT_THAT(read.warnings,
              ElementsAre(HasSubstr("imu.axes FLU applies to imu.csv only; imu.txt is forward-right-down")));
}

TEST(PeerFormats, ErrorsInDatasetFilesNameThePeerFile) {
  const SmallDrive drive = MakeSmallDrive();
  ScratchDir dir;
  WriteLdvCsv(dir.File("ldv.csv"), drive.dataset.ldv);
  WritePeerFiles(drive, dir.path().string(), /*with_odometer=*/false);
  std::filesystem::copy_file(Peer("gnss_zero_sigma.txt"), dir.File("gnss.txt"),
                             std::filesystem::copy_options::overwrite_existing);
  ExpectInputError([&] { ReadDataset(dir.path().string()); }, {"gnss.txt:2: sigma_e_m 0 is not > 0"});
  Spit(dir.File("gnss.txt"), "1 30 114 20 1 1 1\n2 30 114 20 1 1 1\n");
  ExpectInputError([&] { ReadDataset(dir.path().string()); },
                   {"gnss.txt: covers none of the drive (IMU 456300.01-456310 s, gnss.txt 1-2 s)"});
}

// ---------------------------------------------------------------- separators

TEST(PeerFormats, BlanksTabsAndCommasSeparateFieldsAlike) {
  const std::vector<std::string> rows = {
      "1 2 3 4 5 6 7",       "1\t2\t3\t4\t5\t6\t7",      "1,2,3,4,5,6,7",     "  1 ,2 , 3,\t4 ,5,6 ,7  ",
      "1   2\t \t3 4,5 6 7", "\xEF\xBB\xBF" "1 2 3 4 5 6 7\r", "+1 2e0 .3e1 4 5 6 7",
  };
  for (const std::string& row : rows) {
    SCOPED_TRACE(row);
    const PeerImu peer = ParsePeerImuText(row + "\n", "imu.txt");
    ASSERT_EQ(peer.imu.size(), 1u);
    EXPECT_EQ(peer.imu[0].time_s, 1.0);
    EXPECT_EQ(peer.imu[0].dtheta_b_rad, Eigen::Vector3f(3, 2, -4));
    EXPECT_EQ(peer.imu[0].dvel_b_mps, Eigen::Vector3f(6, 5, -7));
  }
}

TEST(PeerFormats, AMissingValueBetweenOrAroundCommasIsAnEmptyField) {
  ExpectInputError([] { ParsePeerImuText("1,2,3,4,5,6,\n", "imu.txt"); }, {"imu.txt:1: field 7 (dvel_z_mps) is empty"});
  ExpectInputError([] { ParsePeerImuText(",2,3,4,5,6,7\n", "imu.txt"); }, {"imu.txt:1: field 1 (time_s) is empty"});
  ExpectInputError([] { ParsePeerImuText("1, ,3,4,5,6,7\n", "imu.txt"); }, {"imu.txt:1: field 2 (dtheta_x_rad) is empty"});
}

// ---------------------------------------------------------------- rejected input, one per kind

struct BadFile {
  const char* name;
  const char* message;
};

TEST(PeerFormats, RejectsBadImuFilesWithFileLineAndProblem) {
  const BadFile cases[] = {
      {"imu_wrong_field_count.txt",
       "imu_wrong_field_count.txt:1: found 6 fields, expected peer IMU rows of 7 or 8 numbers without a header: "
       "time_s dtheta_x_rad dtheta_y_rad dtheta_z_rad dvel_x_mps dvel_y_mps dvel_z_mps [odometer_speed_mps]"},
      {"imu_mixed_field_count.txt", "imu_mixed_field_count.txt:2: expected 7 fields (as on line 1), found 8"},
      {"imu_header_line.txt",
       "imu_header_line.txt:1: field 1 (time_s) 'time' is not a number (peer IMU files have no header line)"},
      {"imu_unparsable_number.txt", "imu_unparsable_number.txt:2: field 6 (dvel_y_mps) '0.0x2' is not a number"},
      {"imu_nonfinite_number.txt", "imu_nonfinite_number.txt:2: field 3 (dtheta_y_rad) 'nan' is not finite"},
      {"imu_empty_field.txt", "imu_empty_field.txt:1: field 4 (dtheta_z_rad) is empty"},
      {"imu_time_not_increasing.txt",
       "imu_time_not_increasing.txt:3: time 456300.005 s is not after previous 456300.005 s (times must be strictly "
       "increasing)"},
      {"imu_empty.txt", "imu_empty.txt:3: no data rows (expected peer IMU rows of 7 or 8 numbers"},
  };
  for (const BadFile& bad : cases) {
    SCOPED_TRACE(bad.name);
    ExpectInputError([&] { ReadPeerImuText(Peer(bad.name)); }, {bad.message});
  }
  ExpectInputError([] { ParsePeerImuText("1 2 3 4 5 6 1e400\n", "imu.txt"); },
                   {"imu.txt:1: field 7 (dvel_z_mps) '1e400' is not finite"});
  ExpectInputError([] { ParsePeerImuText("1 2 3 4 5 6 7 8 9\n", "imu.txt"); }, {"imu.txt:1: found 9 fields"});
  ExpectInputError([] { ReadPeerImuText("/nonexistent/imu.txt"); }, {"/nonexistent/imu.txt: cannot open"});
}

TEST(PeerFormats, RejectsBadGnssFilesWithFileLineAndProblem) {
  const BadFile cases[] = {
      {"gnss_velocity_columns.txt",
       "gnss_velocity_columns.txt:1: found 13 fields, expected peer GNSS rows of 7 numbers without a header: "
       "time_s lat_deg lon_deg height_m sigma_n_m sigma_e_m sigma_d_m"},
      {"gnss_zero_sigma.txt", "gnss_zero_sigma.txt:2: sigma_e_m 0 is not > 0"},
      {"gnss_latitude_out_of_range.txt", "gnss_latitude_out_of_range.txt:1: lat_deg 95.4447858054 is outside [-90, 90]"},
      {"gnss_time_decreasing.txt", "gnss_time_decreasing.txt:2: time 456250 s is not after previous 456251 s"},
  };
  for (const BadFile& bad : cases) {
    SCOPED_TRACE(bad.name);
    ExpectInputError([&] { ReadPeerGnssText(Peer(bad.name)); }, {bad.message});
  }
  ExpectInputError([] { ParsePeerGnssText("1 30 400 20 1 1 1\n", "gnss.txt"); },
                   {"gnss.txt:1: lon_deg 400 is outside [-360, 360]"});
  ExpectInputError([] { ParsePeerGnssText("1 30 114 20 1 -1 1\n", "gnss.txt"); },
                   {"gnss.txt:1: sigma_e_m -1 is not > 0"});
  ExpectInputError([] { ParsePeerGnssText("", "gnss.txt"); }, {"gnss.txt:1: no data rows"});
}

std::string MessageOfPeerImu(const std::string& text) {
  try {
    ParsePeerImuText(text, "imu.txt");
  } catch (const InputError& error) {
    return error.what();
  }
  return "";
}

TEST(PeerFormats, QuotedFileContentStaysOnOneLine) {
  // A control character inside a field is written as \xHH, not passed into the message.
  ExpectInputError([] { ParsePeerImuText("1 2 3\x1b[2J 4 5 6 7\n", "imu.txt"); },
                   {"imu.txt:1: field 3 (dtheta_y_rad) '3\\x1B[2J' is not a number"});
  // The header hint is for the first field of the first row only.
  EXPECT_THAT(MessageOfPeerImu("1 2 3\x1b[2J 4 5 6 7\n"), ::testing::Not(HasSubstr("header")));
}

}  // namespace
}  // namespace ldvcal
