// Correlations, units, sign conventions and the poor-observability warnings of a result.

#include "ldvcal/report/parameter_statistics.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace ldvcal::report {
namespace {

using ::testing::HasSubstr;

CalibrationResult TwoParameters() {
  CalibrationResult r;
  r.method = "smoother";
  r.parameters = {{"heading_misalignment_deg", 1.002, 0.002, true}, {"tilt_error_deg", 0.9998, 3e-5, true},
                  {"gyro_bias_z_dph", 0.01, 0.001, true}};
  r.covariance_names = {"heading_misalignment_deg", "tilt_error_deg", "gyro_bias_z_dph"};
  r.covariance.resize(3, 3);
  // Variances 4, 9, 1 and covariances 2, -1.5, 0: correlations 2/(2*3), -1.5/(2*1), 0.
  r.covariance << 4.0, 2.0, -1.5, 2.0, 9.0, 0.0, -1.5, 0.0, 1.0;
  return r;
}

TEST(CorrelationMatrix, IsCovarianceOverSigmas) {
  const Eigen::MatrixXd rho = CorrelationMatrix(TwoParameters());
  ASSERT_EQ(rho.rows(), 3);
  EXPECT_DOUBLE_EQ(rho(0, 0), 1.0);
  EXPECT_DOUBLE_EQ(rho(1, 1), 1.0);
  EXPECT_DOUBLE_EQ(rho(0, 1), 2.0 / 6.0);
  EXPECT_DOUBLE_EQ(rho(1, 0), 2.0 / 6.0);
  EXPECT_DOUBLE_EQ(rho(0, 2), -0.75);
  EXPECT_DOUBLE_EQ(rho(2, 0), -0.75);
  EXPECT_DOUBLE_EQ(rho(1, 2), 0.0);
}

TEST(CorrelationMatrix, IsNanWhereAVarianceIsUnusableAndEmptyWithoutCovariance) {
  CalibrationResult r = TwoParameters();
  r.covariance(1, 1) = 0.0;
  r.covariance(2, 2) = std::numeric_limits<double>::quiet_NaN();
  const Eigen::MatrixXd rho = CorrelationMatrix(r);
  EXPECT_DOUBLE_EQ(rho(0, 0), 1.0);
  EXPECT_TRUE(std::isnan(rho(0, 1)));
  EXPECT_TRUE(std::isnan(rho(2, 0)));
  r.covariance.resize(0, 0);
  EXPECT_EQ(CorrelationMatrix(r).rows(), 0);
}

TEST(ParameterUnit, FollowsTheNameSuffix) {
  EXPECT_EQ(ParameterUnit("heading_misalignment_deg"), "deg");
  EXPECT_EQ(ParameterUnit("gyro_bias_x_dph"), "deg/h");
  EXPECT_EQ(ParameterUnit("accel_bias_y_ug"), "micro-g");
  EXPECT_EQ(ParameterUnit("ldv_lever_arm_z_m"), "m");
  EXPECT_EQ(ParameterUnit("ldv_time_offset_s"), "s");
  EXPECT_EQ(ParameterUnit("nodes"), "");
}

TEST(SignConvention, StatesTheSpecSigns) {
  EXPECT_THAT(SignConvention("heading_misalignment_deg"), HasSubstr("counter-clockwise"));
  EXPECT_THAT(SignConvention("tilt_error_deg"), HasSubstr("read low"));
  EXPECT_THAT(SignConvention("pitch_misalignment_deg"), HasSubstr("above"));
  EXPECT_THAT(SignConvention("ldv_lever_arm_x_m"), HasSubstr("X right, Y forward, Z up"));
  EXPECT_EQ(SignConvention("nodes"), "");
}

TEST(PoorlyObservableWarnings, NameEachUnobservableLdvParameterWithItsSigma) {
  CalibrationResult r = TwoParameters();
  EXPECT_TRUE(PoorlyObservableWarnings(r).empty());
  r.parameters[0].observable = false;
  r.parameters[0].sigma = 0.41;
  r.parameters[2].observable = false;  // an IMU bias: the calibration does not hinge on it
  const std::vector<std::string> w = PoorlyObservableWarnings(r);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_THAT(w[0], HasSubstr("heading_misalignment_deg is poorly observable"));
  EXPECT_THAT(w[0], HasSubstr("± 0.41 deg (1σ)"));
  EXPECT_THAT(w[0], HasSubstr("turns"));
  r.parameters[1].observable = false;
  r.parameters[1].sigma = std::numeric_limits<double>::quiet_NaN();
  const std::vector<std::string> both = PoorlyObservableWarnings(r);
  ASSERT_EQ(both.size(), 2u);
  EXPECT_THAT(both[1], HasSubstr("no σ"));
}

ResidualWhiteness Series(const std::string& name, double factor, bool white) {
  ResidualWhiteness w;
  w.series = name;
  w.count = 1000;
  w.sample_interval_s = 1.0;
  w.lags_s = {1.0, 10.0};
  w.autocorrelation = {white ? 0.01 : 0.9, white ? 0.0 : 0.5};
  w.effective_sample_size = w.count / (factor * factor);
  w.sigma_optimism_factor = factor;
  w.white = white;
  return w;
}

TEST(WhitenessQualification, IsEmptyWhenEverySeriesIsWhiteOrNoneWasTested) {
  CalibrationResult r = TwoParameters();
  EXPECT_EQ(WhitenessQualification(r), "");  // the filters test none
  r.whiteness = {Series("gnss_east", 1.0, true), Series("ldv_beam1", 1.1, true)};
  EXPECT_EQ(WhitenessQualification(r), "");
  EXPECT_TRUE(CorrelatedResiduals(r).empty());
}

TEST(WhitenessQualification, NamesEachCorrelatedSeriesWithItsOptimismFactor) {
  CalibrationResult r = TwoParameters();
  r.whiteness = {Series("gnss_east", 1.0, true), Series("gnss_up", 2.3, false)};
  EXPECT_EQ(WhitenessQualification(r), "the gnss_up residuals are correlated: σ likely optimistic by ~2.3×");
  r.whiteness.push_back(Series("ldv_beam1", 1.46, false));
  ASSERT_EQ(CorrelatedResiduals(r).size(), 2u);
  EXPECT_EQ(WhitenessQualification(r),
            "the gnss_up and ldv_beam1 residuals are correlated: σ likely optimistic by ~2.3× (gnss_up), ~1.5× "
            "(ldv_beam1)");
  r.whiteness[0].white = false;
  EXPECT_THAT(WhitenessQualification(r), HasSubstr("the gnss_east, gnss_up and ldv_beam1 residuals"));
}

}  // namespace
}  // namespace ldvcal::report
