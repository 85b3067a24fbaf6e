// imu.csv, ldv.csv, gnss.csv, truth.csv: exact round trips, the axis permutations, the accepted
// variations (BOM, CRLF, spaces, comments) and one test per kind of rejected input.

#include <gtest/gtest.h>

#include <Eigen/LU>  // determinant()
#include <cmath>
#include <iomanip>
#include <limits>
#include <random>
#include <sstream>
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

// Any finite double, drawn from its bit pattern so that every exponent, denormals and both
// zeros occur: the writer's text must carry all 17 significant digits.
class AnyDouble {
 public:
  explicit AnyDouble(std::uint64_t seed) : engine_(seed) {}
  double operator()() {
    for (;;) {
      const std::uint64_t bits = engine_();
      double value;
      std::memcpy(&value, &bits, sizeof value);
      if (std::isfinite(value)) return value;
    }
  }
  double NonNegative() { return std::abs((*this)()); }
  /// Any finite float, likewise from its bit pattern (the IMU and LDV columns are stored as
  /// float, sensors/measurements.h: their text must carry the float's 9 significant digits).
  float Float() {
    for (;;) {
      const std::uint32_t bits = static_cast<std::uint32_t>(engine_());
      float value;
      std::memcpy(&value, &bits, sizeof value);
      if (std::isfinite(value)) return value;
    }
  }
  float NonNegativeFloat() { return std::abs(Float()); }
  double Positive() {
    double value = 0.0;
    while (!(value > 0.0)) value = NonNegative();
    return value;
  }
  /// A degree value as a file holds it, converted to radians as the reader converts it.
  double RadiansOfDegrees(double max_deg) {
    std::uniform_real_distribution<double> deg(-max_deg, max_deg);
    return deg(engine_) * kDegToRad;
  }
  /// Strictly increasing times with irregular full-precision steps.
  double NextTime(double previous_s) {
    std::uniform_real_distribution<double> step(1e-4, 0.02);
    return previous_s + step(engine_);
  }
  std::mt19937_64& engine() { return engine_; }

 private:
  std::mt19937_64 engine_;
};

constexpr int kRoundTripRows = 2000;

std::vector<ImuSample> RandomImu(std::uint64_t seed) {
  AnyDouble any(seed);
  std::vector<ImuSample> imu(kRoundTripRows);
  double time_s = 345600.0;  // a GPS time of week
  for (ImuSample& sample : imu) {
    time_s = any.NextTime(time_s);
    sample.time_s = time_s;
    sample.dtheta_b_rad = Eigen::Vector3f(any.Float(), any.Float(), any.Float());
    sample.dvel_b_mps = Eigen::Vector3f(any.Float(), any.Float(), any.Float());
  }
  imu[0].dtheta_b_rad = Eigen::Vector3f(-0.0F, 0.0F, std::numeric_limits<float>::denorm_min());
  imu[1].dvel_b_mps = Eigen::Vector3f(std::numeric_limits<float>::max(), -std::numeric_limits<float>::min(), 0.1F);
  return imu;
}

void ExpectSameImu(const std::vector<ImuSample>& expected, const std::vector<ImuSample>& actual) {
  ASSERT_EQ(expected.size(), actual.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    ASSERT_EQ(Bits(expected[i].time_s), Bits(actual[i].time_s)) << "row " << i;
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(Bits(expected[i].dtheta_b_rad[k]), Bits(actual[i].dtheta_b_rad[k])) << "row " << i;
      ASSERT_EQ(Bits(expected[i].dvel_b_mps[k]), Bits(actual[i].dvel_b_mps[k])) << "row " << i;
    }
  }
}

// ------------------------------------------------------------------ imu.csv

TEST(ImuCsv, RoundTripIsBitExact) {
  ScratchDir dir;
  const std::vector<ImuSample> imu = RandomImu(1);
  WriteImuCsv(dir.File("imu.csv"), imu);
  ExpectSameImu(imu, ReadImuCsv(dir.File("imu.csv"), ImuAxes::kRFU));
}

TEST(ImuCsv, RoundTripIsBitExactInEveryAxisConvention) {
  for (ImuAxes axes : {ImuAxes::kRFU, ImuAxes::kFRD, ImuAxes::kFLU}) {
    ScratchDir dir;
    const std::vector<ImuSample> imu = RandomImu(2);
    WriteImuCsv(dir.File("imu.csv"), imu, axes);
    SCOPED_TRACE(ImuAxesName(axes));
    ExpectSameImu(imu, ReadImuCsv(dir.File("imu.csv"), axes));
  }
}

TEST(ImuCsv, WritesTheFloatsShortestText) {
  // The shortest text that reads back as the stored float: 0.1F is "0.1", not the 17 digits
  // of its double value 0.10000000149011612 (so a simulated imu.csv is shorter, too).
  ScratchDir dir;
  std::vector<ImuSample> imu(1);
  imu[0].time_s = 0.01;
  imu[0].dtheta_b_rad = Eigen::Vector3f(0.1F, -3e-3F, 7.292115e-7F);
  imu[0].dvel_b_mps = Eigen::Vector3f(0.0F, 1e-5F, 0.0980665F);
  WriteImuCsv(dir.File("imu.csv"), imu);
  const std::string text = test::Slurp(dir.File("imu.csv"));
  EXPECT_EQ(text.substr(text.find('\n') + 1), "0.01,0.1,-0.003,7.292115e-07,0,1e-05,0.0980665\n");
  ExpectSameImu(imu, ReadImuCsv(dir.File("imu.csv"), ImuAxes::kRFU));
}

TEST(ImuCsv, ReadsTheFloatNearestToTheText) {
  // A file with more digits than a float keeps (an older ldvcal wrote the double's 17) is read
  // as the float nearest to its number: the rounding is at most half a float ulp, 2^-24 of it.
  const std::vector<ImuSample> imu =
      ParseImuCsv("time_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dvel_x_mps,dvel_y_mps,dvel_z_mps\n"
                  "0.01,0.0030000000000000001,-2.209342193162882e-08,0,0.09789213107204870,0,0\n",
                  "test", ImuAxes::kRFU);
  ASSERT_EQ(imu.size(), 1u);
  EXPECT_EQ(imu[0].time_s, 0.01);  // times stay double
  EXPECT_EQ(imu[0].dtheta_b_rad.x(), 3e-3F);
  EXPECT_EQ(imu[0].dtheta_b_rad.y(), static_cast<float>(-2.209342193162882e-08));
  EXPECT_EQ(imu[0].dvel_b_mps.x(), static_cast<float>(0.09789213107204870));
  EXPECT_LE(std::abs(static_cast<double>(imu[0].dvel_b_mps.x()) - 0.09789213107204870),
            kSampleRelativeRounding * 0.09789213107204870);
}

TEST(ImuCsv, RejectsANumberBeyondSinglePrecision) {
  // Finite as a double but infinite as the float it is stored in.
  ExpectInputError(
      [] {
        ParseImuCsv("time_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dvel_x_mps,dvel_y_mps,dvel_z_mps\n"
                    "0.01,0,0,0,1e39,0,0\n",
                    "imu.csv", ImuAxes::kRFU);
      },
      {"imu.csv:2: ", "dvel_x_mps 1e+39 is beyond single precision"});
}

TEST(ImuCsv, WritesTheSpecHeaderLine) {
  ScratchDir dir;
  WriteImuCsv(dir.File("imu.csv"), RandomImu(3));
  const std::string text = test::Slurp(dir.File("imu.csv"));
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "time_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dvel_x_mps,dvel_y_mps,dvel_z_mps");
}

TEST(ImuCsv, AcceptsBomCrlfSpacesCommentsAndBlankLines) {
  const std::vector<ImuSample> imu = ReadImuCsv(IoData("imu_crlf_bom.csv"), ImuAxes::kRFU);
  ASSERT_EQ(imu.size(), 2u);
  EXPECT_EQ(imu[0].time_s, 0.01);
  // The increments are stored as the float the text's number rounds to (measurements.h).
  EXPECT_EQ(imu[0].dtheta_b_rad, Eigen::Vector3d(1.5e-07, -2.5e-07, 3.5e-07).cast<float>());
  EXPECT_EQ(imu[0].dvel_b_mps, Eigen::Vector3d(0.001, 0.002, 0.0980665).cast<float>());
  EXPECT_EQ(imu[1].time_s, 0.02);
  EXPECT_EQ(imu[1].dtheta_b_rad, Eigen::Vector3d(4.5e-07, -5.5e-07, 6.5e-07).cast<float>());  // "+4.5e-07" accepted
  EXPECT_EQ(imu[1].dvel_b_mps, Eigen::Vector3d(-0.001, -0.002, 0.0980666).cast<float>());
}

TEST(ImuCsv, RejectsMissingColumn) {
  ExpectInputError([] { ReadImuCsv(IoData("imu_missing_column.csv"), ImuAxes::kRFU); },
                   {"imu_missing_column.csv:1: ", "missing column 'dvel_z_mps'"});
}

TEST(ImuCsv, RejectsMisnamedColumn) {
  ExpectInputError([] { ReadImuCsv(IoData("imu_misnamed_column.csv"), ImuAxes::kRFU); },
                   {"imu_misnamed_column.csv:2: ", "column 4 is 'dtheta_z_deg', expected 'dtheta_z_rad'"});
}

TEST(ImuCsv, RejectsExtraColumn) {
  ExpectInputError([] { ReadImuCsv(IoData("imu_extra_column.csv"), ImuAxes::kRFU); },
                   {"imu_extra_column.csv:1: ", "unexpected extra column 'temperature_c'"});
}

TEST(ImuCsv, RejectsWrongNumberOfFields) {
  ExpectInputError([] { ReadImuCsv(IoData("imu_wrong_field_count.csv"), ImuAxes::kRFU); },
                   {"imu_wrong_field_count.csv:3: ", "expected 7 fields", "found 6"});
}

TEST(ImuCsv, RejectsUnparsableNumber) {
  ExpectInputError([] { ReadImuCsv(IoData("imu_unparsable_number.csv"), ImuAxes::kRFU); },
                   {"imu_unparsable_number.csv:3: ", "field 6 (dvel_y_mps) '-0.00x34' is not a number"});
}

TEST(ImuCsv, RejectsEmptyField) {
  ExpectInputError([] { ReadImuCsv(IoData("imu_empty_field.csv"), ImuAxes::kRFU); },
                   {"imu_empty_field.csv:2: ", "field 3 (dtheta_y_rad) is empty"});
}

TEST(ImuCsv, RejectsNonFiniteNumber) {
  ExpectInputError([] { ReadImuCsv(IoData("imu_nonfinite_number.csv"), ImuAxes::kRFU); },
                   {"imu_nonfinite_number.csv:3: ", "field 4 (dtheta_z_rad) 'nan' is not finite"});
}

TEST(ImuCsv, RejectsOutOfRangeNumber) {
  ExpectInputError([] { ReadImuCsv(IoData("imu_out_of_range_number.csv"), ImuAxes::kRFU); },
                   {"imu_out_of_range_number.csv:3: ", "field 5 (dvel_x_mps) '1e400' is not finite"});
}

TEST(ImuCsv, RejectsRepeatedTime) {
  ExpectInputError([] { ReadImuCsv(IoData("imu_time_not_increasing.csv"), ImuAxes::kRFU); },
                   {"imu_time_not_increasing.csv:4: ", "time 12.3 s is not after previous 12.3 s"});
}

TEST(ImuCsv, RejectsDecreasingTime) {
  ExpectInputError([] { ReadImuCsv(IoData("imu_time_decreasing.csv"), ImuAxes::kRFU); },
                   {"imu_time_decreasing.csv:4: ", "time 12.2 s is not after previous 12.3 s"});
}

TEST(ImuCsv, RejectsHeaderOnly) {
  ExpectInputError([] { ReadImuCsv(IoData("imu_header_only.csv"), ImuAxes::kRFU); },
                   {"imu_header_only.csv:3: ", "no data rows"});
}

TEST(ImuCsv, RejectsEmptyFile) {
  ExpectInputError([] { ReadImuCsv(IoData("imu_empty.csv"), ImuAxes::kRFU); },
                   {"imu_empty.csv:1: ", "no data rows", "time_s,dtheta_x_rad"});
}

TEST(ImuCsv, RejectsMissingFile) {
  ExpectInputError([] { ReadImuCsv(IoData("no_such_imu.csv"), ImuAxes::kRFU); },
                   {"no_such_imu.csv: cannot open"});
}

// ------------------------------------------------------------------ axes

TEST(ImuAxes, PermutationsAreProperRotationsWithTheDocumentedEntries) {
  Eigen::Matrix3d frd;
  frd << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  Eigen::Matrix3d flu;
  flu << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  EXPECT_EQ(RfuFromImuAxes(ImuAxes::kRFU), Eigen::Matrix3d::Identity());
  EXPECT_EQ(RfuFromImuAxes(ImuAxes::kFRD), frd);
  EXPECT_EQ(RfuFromImuAxes(ImuAxes::kFLU), flu);
  for (ImuAxes axes : {ImuAxes::kRFU, ImuAxes::kFRD, ImuAxes::kFLU}) {
    const Eigen::Matrix3d C_b_a = RfuFromImuAxes(axes);
    EXPECT_EQ(C_b_a * C_b_a.transpose(), Eigen::Matrix3d::Identity()) << ImuAxesName(axes);
    EXPECT_EQ(C_b_a.determinant(), 1.0) << ImuAxesName(axes) << " must not mirror (right-handed both)";
  }
}

TEST(ImuAxes, ReaderAppliesTheDocumentedMatrix) {
  AnyDouble any(4);
  for (ImuAxes axes : {ImuAxes::kFRD, ImuAxes::kFLU}) {
    ScratchDir dir;
    // The file is written in RFU; read as `axes`, its columns are taken as that convention's.
    std::vector<ImuSample> raw(50);
    double time_s = 0.0;
    for (ImuSample& sample : raw) {
      time_s = any.NextTime(time_s);
      sample.time_s = time_s;
      sample.dtheta_b_rad = Eigen::Vector3f::Random();
      sample.dvel_b_mps = Eigen::Vector3f::Random();
    }
    WriteImuCsv(dir.File("imu.csv"), raw, ImuAxes::kRFU);
    const std::vector<ImuSample> read = ReadImuCsv(dir.File("imu.csv"), axes);
    const Eigen::Matrix3d C_b_a = RfuFromImuAxes(axes);
    for (std::size_t i = 0; i < raw.size(); ++i) {
      EXPECT_EQ(read[i].dtheta_b_rad, (C_b_a * raw[i].dtheta_b_rad.cast<double>()).cast<float>()) << ImuAxesName(axes);
      EXPECT_EQ(read[i].dvel_b_mps, (C_b_a * raw[i].dvel_b_mps.cast<double>()).cast<float>()) << ImuAxesName(axes);
    }
  }
}

TEST(ImuAxes, LevelCarTurningLeftReadsTheSameInEveryConvention) {
  // A level car turning left (counter-clockwise seen from above) at 10 deg/s while speeding up
  // forward at 1 m/s^2 and skidding right at 0.2 m/s^2, 0.01 s increments. The accelerometer
  // feels the road's reaction to gravity, upwards. Each convention states that in its own axes.
  constexpr double kDt = 0.01;
  const double yaw_rate = 10.0 * kDegToRad;
  const double g = kStandardGravity_mps2;
  struct Row {
    ImuAxes axes;
    double gyro[3];
    double accel[3];
  };
  const Row rows[] = {
      {ImuAxes::kRFU, {0, 0, yaw_rate}, {0.2, 1.0, g}},    // x right, y forward, z up
      {ImuAxes::kFRD, {0, 0, -yaw_rate}, {1.0, 0.2, -g}},  // x forward, y right, z down
      {ImuAxes::kFLU, {0, 0, yaw_rate}, {1.0, -0.2, g}},   // x forward, y left, z up
  };
  for (const Row& row : rows) {
    ScratchDir dir;
    std::ostringstream text;
    text << std::setprecision(17)
         << "time_s,dtheta_x_rad,dtheta_y_rad,dtheta_z_rad,dvel_x_mps,dvel_y_mps,dvel_z_mps\n0.01";
    for (double rate : row.gyro) text << "," << rate * kDt;
    for (double accel : row.accel) text << "," << accel * kDt;
    text << "\n";
    test::Spit(dir.File("imu.csv"), text.str());
    const ImuSample sample = ReadImuCsv(dir.File("imu.csv"), row.axes).at(0);
    SCOPED_TRACE(ImuAxesName(row.axes));
    // Stored as the floats the written doubles round to (measurements.h); the mapping is exact.
    EXPECT_EQ(sample.dtheta_b_rad.z(), static_cast<float>(yaw_rate * kDt));  // left turn: +z (up) in RFU
    EXPECT_NEAR(sample.dtheta_b_rad.head<2>().norm(), 0.0, 1e-12);
    EXPECT_EQ(sample.dvel_b_mps.x(), static_cast<float>(0.2 * kDt));  // skid to the right: +x
    EXPECT_EQ(sample.dvel_b_mps.y(), static_cast<float>(1.0 * kDt));  // speeding up: +y
    EXPECT_EQ(sample.dvel_b_mps.z(), static_cast<float>(g * kDt));    // gravity reaction: +z
  }
}

// ------------------------------------------------------------------ ldv.csv

TEST(LdvCsv, ReadsTheFrequencyForm) {
  const LdvSeries ldv = ReadLdvCsv(IoData("ldv_frequencies.csv"));
  EXPECT_EQ(ldv.mode, LdvMode::kFrequencies);
  ASSERT_EQ(ldv.samples.size(), 2u);
  EXPECT_EQ(ldv.samples[0].time_s, 100.0);
  EXPECT_EQ(ldv.samples[0].f1_hz, 5123456.5);
  // 5119876.25 needs 25 significant bits: stored as the float nearest to it (a tie: to even).
  EXPECT_EQ(ldv.samples[0].f2_hz, static_cast<float>(5119876.25));
  EXPECT_EQ(ldv.samples[0].f2_hz, 5119876.0F);
  EXPECT_EQ(ldv.samples[1].f1_hz, 0.0);  // no Doppler signal
}

TEST(LdvCsv, ReadsTheCombinedSpeedForm) {
  const LdvSeries ldv = ReadLdvCsv(IoData("ldv_speed.csv"));
  EXPECT_EQ(ldv.mode, LdvMode::kCombinedSpeed);
  ASSERT_EQ(ldv.samples.size(), 3u);
  EXPECT_EQ(ldv.samples[0].speed_mps, 10.25);
  EXPECT_EQ(ldv.samples[1].speed_mps, -0.5);  // a signed speed (reversing) is allowed
  EXPECT_EQ(ldv.samples[2].time_s, 100.01);
}

TEST(LdvCsv, RoundTripIsBitExactInBothForms) {
  for (LdvMode mode : {LdvMode::kFrequencies, LdvMode::kCombinedSpeed}) {
    ScratchDir dir;
    AnyDouble any(5);
    LdvSeries ldv;
    ldv.mode = mode;
    double time_s = 0.0;
    for (int i = 0; i < kRoundTripRows; ++i) {
      LdvSample sample;
      time_s = any.NextTime(time_s);
      sample.time_s = time_s;
      if (mode == LdvMode::kFrequencies) {
        sample.f1_hz = any.NonNegativeFloat();
        sample.f2_hz = any.NonNegativeFloat();
      } else {
        sample.speed_mps = any.Float();
      }
      ldv.samples.push_back(sample);
    }
    WriteLdvCsv(dir.File("ldv.csv"), ldv);
    const LdvSeries read = ReadLdvCsv(dir.File("ldv.csv"));
    ASSERT_EQ(read.mode, mode);
    ASSERT_EQ(read.samples.size(), ldv.samples.size());
    for (std::size_t i = 0; i < ldv.samples.size(); ++i) {
      ASSERT_EQ(Bits(read.samples[i].time_s), Bits(ldv.samples[i].time_s));
      if (mode == LdvMode::kFrequencies) {  // only the mode's fields are held (measurements.h)
        ASSERT_EQ(Bits(read.samples[i].f1_hz), Bits(ldv.samples[i].f1_hz));
        ASSERT_EQ(Bits(read.samples[i].f2_hz), Bits(ldv.samples[i].f2_hz));
      } else {
        ASSERT_EQ(Bits(read.samples[i].speed_mps), Bits(ldv.samples[i].speed_mps));
      }
    }
  }
}

TEST(LdvCsv, RejectsNegativeFrequency) {
  ExpectInputError([] { ReadLdvCsv(IoData("ldv_negative_frequency.csv")); },
                   {"ldv_negative_frequency.csv:3: ", "f2_hz -12.5 is negative"});
}

TEST(LdvCsv, RejectsMissingColumnNamingBothForms) {
  ExpectInputError([] { ReadLdvCsv(IoData("ldv_missing_column.csv")); },
                   {"ldv_missing_column.csv:1: ", "missing column 'f2_hz'", "'time_s,f1_hz,f2_hz' or 'time_s,v_mps'"});
}

// ------------------------------------------------------------------ gnss.csv

std::vector<GnssSample> RandomGnss(std::uint64_t seed) {
  AnyDouble any(seed);
  std::vector<GnssSample> gnss(kRoundTripRows);
  double time_s = 0.0;
  for (GnssSample& sample : gnss) {
    time_s = any.NextTime(time_s);
    sample.time_s = time_s;
    sample.lat_rad = any.RadiansOfDegrees(90.0);
    sample.lon_rad = any.RadiansOfDegrees(180.0);
    sample.height_m = any();
    sample.sigma_enu_m = Eigen::Vector3d(any.Positive(), any.Positive(), any.Positive());
  }
  return gnss;
}

TEST(GnssCsv, RoundTripIsBitExactForPositionsThatCameFromDegrees) {
  ScratchDir dir;
  const std::vector<GnssSample> gnss = RandomGnss(6);
  WriteGnssCsv(dir.File("gnss.csv"), gnss);
  const std::vector<GnssSample> read = ReadGnssCsv(dir.File("gnss.csv"), Eigen::Vector3d::Constant(9.0));
  ASSERT_EQ(read.size(), gnss.size());
  for (std::size_t i = 0; i < gnss.size(); ++i) {
    ASSERT_EQ(Bits(read[i].time_s), Bits(gnss[i].time_s));
    ASSERT_EQ(Bits(read[i].lat_rad), Bits(gnss[i].lat_rad)) << "row " << i;
    ASSERT_EQ(Bits(read[i].lon_rad), Bits(gnss[i].lon_rad)) << "row " << i;
    ASSERT_EQ(Bits(read[i].height_m), Bits(gnss[i].height_m));
    for (int k = 0; k < 3; ++k) ASSERT_EQ(Bits(read[i].sigma_enu_m[k]), Bits(gnss[i].sigma_enu_m[k]));
  }
}

TEST(GnssCsv, AnyRadianValueComesBackWithinOneUlp) {
  // Not every double in radians is a double in degrees times pi/180; those come back one ulp
  // off at most (1e-16 rad, a nanometre on the Earth).
  ScratchDir dir;
  std::mt19937_64 engine(7);
  std::uniform_real_distribution<double> lat(-kPi / 2, kPi / 2);
  std::vector<GnssSample> gnss(kRoundTripRows);
  for (std::size_t i = 0; i < gnss.size(); ++i) {
    gnss[i].time_s = static_cast<double>(i);
    gnss[i].lat_rad = lat(engine);
    gnss[i].lon_rad = 2.0 * lat(engine);
  }
  WriteGnssCsv(dir.File("gnss.csv"), gnss);
  const std::vector<GnssSample> read = ReadGnssCsv(dir.File("gnss.csv"), Eigen::Vector3d::Constant(1.0));
  int exact = 0;
  for (std::size_t i = 0; i < gnss.size(); ++i) {
    for (const auto& [got, want] : {std::pair{read[i].lat_rad, gnss[i].lat_rad}, std::pair{read[i].lon_rad, gnss[i].lon_rad}}) {
      const double ulp = std::nextafter(std::abs(want), 1e9) - std::abs(want);
      ASSERT_LE(std::abs(got - want), ulp);
      exact += got == want ? 1 : 0;
    }
  }
  EXPECT_GT(exact, static_cast<int>(1.8 * kRoundTripRows)) << "most values must be exact";
}

TEST(GnssCsv, WithoutSigmaColumnsTakesTheGivenDefault) {
  const Eigen::Vector3d sigma(0.3, 0.4, 0.9);
  const std::vector<GnssSample> gnss = ReadGnssCsv(IoData("gnss_no_sigma.csv"), sigma);
  ASSERT_EQ(gnss.size(), 2u);
  EXPECT_EQ(gnss[1].sigma_enu_m, sigma);
  EXPECT_EQ(gnss[0].lat_rad, 28.2236 * kDegToRad);
  EXPECT_NEAR(gnss[0].lat_rad, 28.2236 * kPi / 180.0, 1e-15);
  EXPECT_EQ(gnss[0].height_m, 60.5);
}

TEST(GnssCsv, RejectsZeroSigma) {
  ExpectInputError([] { ReadGnssCsv(IoData("gnss_zero_sigma.csv"), Eigen::Vector3d::Ones()); },
                   {"gnss_zero_sigma.csv:3: ", "sigma_n_m 0 is not > 0"});
}

TEST(GnssCsv, RejectsNegativeSigma) {
  ExpectInputError([] { ReadGnssCsv(IoData("gnss_negative_sigma.csv"), Eigen::Vector3d::Ones()); },
                   {"gnss_negative_sigma.csv:2: ", "sigma_u_m -0.5 is not > 0"});
}

TEST(GnssCsv, RejectsLatitudeOutOfRange) {
  ExpectInputError([] { ReadGnssCsv(IoData("gnss_latitude_out_of_range.csv"), Eigen::Vector3d::Ones()); },
                   {"gnss_latitude_out_of_range.csv:2: ", "lat_deg 95.1 is outside [-90, 90]"});
}

// ------------------------------------------------------------------ truth.csv

TEST(TruthCsv, RoundTripIsBitExactForAnglesThatCameFromDegrees) {
  ScratchDir dir;
  AnyDouble any(8);
  std::vector<TruthSample> truth(kRoundTripRows);
  double time_s = 0.0;
  for (TruthSample& sample : truth) {
    time_s = any.NextTime(time_s);
    sample.time_s = time_s;
    sample.lat_rad = any.RadiansOfDegrees(90.0);
    sample.lon_rad = any.RadiansOfDegrees(180.0);
    sample.height_m = any();
    sample.v_n_mps = Eigen::Vector3d(any(), any(), any());
    sample.roll_rad = any.RadiansOfDegrees(180.0);
    sample.pitch_rad = any.RadiansOfDegrees(90.0);
    sample.yaw_rad = any.RadiansOfDegrees(360.0);
  }
  WriteTruthCsv(dir.File("truth.csv"), truth);
  const std::vector<TruthSample> read = ReadTruthCsv(dir.File("truth.csv"));
  ASSERT_EQ(read.size(), truth.size());
  for (std::size_t i = 0; i < truth.size(); ++i) {
    ASSERT_EQ(Bits(read[i].time_s), Bits(truth[i].time_s));
    ASSERT_EQ(Bits(read[i].lat_rad), Bits(truth[i].lat_rad));
    ASSERT_EQ(Bits(read[i].lon_rad), Bits(truth[i].lon_rad));
    ASSERT_EQ(Bits(read[i].height_m), Bits(truth[i].height_m));
    for (int k = 0; k < 3; ++k) ASSERT_EQ(Bits(read[i].v_n_mps[k]), Bits(truth[i].v_n_mps[k]));
    ASSERT_EQ(Bits(read[i].roll_rad), Bits(truth[i].roll_rad));
    ASSERT_EQ(Bits(read[i].pitch_rad), Bits(truth[i].pitch_rad));
    ASSERT_EQ(Bits(read[i].yaw_rad), Bits(truth[i].yaw_rad));
  }
  const std::string text = test::Slurp(dir.File("truth.csv"));
  EXPECT_EQ(text.substr(0, text.find('\n')),
            "time_s,lat_deg,lon_deg,height_m,vel_e_mps,vel_n_mps,vel_u_mps,roll_deg,pitch_deg,yaw_deg");
}

// ------------------------------------------------------------------ writers refuse bad data

TEST(CsvWriter, RefusesWhatTheReaderWouldRejectAndLeavesNoFile) {
  ScratchDir dir;
  LdvSeries ldv;
  ldv.samples = {{0.0, 1.0F, 2.0F}, {0.1, 1.0F, -2.0F}};  // (time_s, f1_hz, f2_hz)
  ExpectInputError([&] { WriteLdvCsv(dir.File("ldv.csv"), ldv); },
                   {"ldv.csv: refusing to write row 2: f2_hz -2 is negative"});

  std::vector<ImuSample> imu(3);
  imu[0].time_s = 1.0;
  imu[1].time_s = 2.0;
  imu[2].time_s = 2.0;
  ExpectInputError([&] { WriteImuCsv(dir.File("imu.csv"), imu); },
                   {"imu.csv: refusing to write row 3: time 2 s is not after previous 2 s"});

  imu[2].time_s = 3.0;
  imu[1].dvel_b_mps.y() = std::numeric_limits<double>::quiet_NaN();
  ExpectInputError([&] { WriteImuCsv(dir.File("imu.csv"), imu); },
                   {"imu.csv: refusing to write row 2: dvel_y_mps is not finite"});

  EXPECT_EQ(dir.Listing(), "") << "failed writes must leave neither file nor temporary";
}

}  // namespace
}  // namespace ldvcal
