// Validation on another drive: the 95 % radius of a plane Gaussian (analytic cases), the
// propagation of the calibration covariance (a heading error turns the track about its start;
// the true calibration has no calibration error), and over a small Monte Carlo of a short drive
// the predicted errors describe the actual ones (mean NEES in its chi-square band).
#include "ldvcal/evaluation/validation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "evaluation_test_util.h"
#include "ldvcal/core/units.h"
#include "ldvcal/estimation/smoother.h"
#include "ldvcal/evaluation/consistency.h"
#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/sim/simulate.h"

namespace ldvcal::evaluation {
namespace {

using testing::ShortPaperSim;

TEST(HorizontalRadius, CircularAndOneDimensionalCases) {
  const double s = 2.0;
  // Circular: |e|^2 / s^2 is chi-square with 2 dof, P(|e| <= r) = 1 - exp(-r^2 / 2 s^2).
  EXPECT_NEAR(HorizontalRadius(Eigen::Vector2d(s * s, s * s).asDiagonal(), 0.95), s * std::sqrt(-2.0 * std::log(0.05)),
              1e-9);
  EXPECT_NEAR(HorizontalRadius(Eigen::Vector2d(s * s, s * s).asDiagonal(), 0.5), s * std::sqrt(-2.0 * std::log(0.5)),
              1e-9);
  // One axis: the two-sided normal quantile 1.959964.
  EXPECT_NEAR(HorizontalRadius(Eigen::Vector2d(s * s, 0.0).asDiagonal(), 0.95), 1.959963985 * s, 1e-6);
  // Rotation invariant, between the two for an elongated ellipse.
  Eigen::Matrix2d P = Eigen::Vector2d(9.0, 1.0).asDiagonal();
  const Eigen::Matrix2d R = Eigen::Rotation2Dd(0.7).toRotationMatrix();
  const double r = HorizontalRadius(P, 0.95);
  EXPECT_NEAR(HorizontalRadius(R * P * R.transpose(), 0.95), r, 1e-9);
  EXPECT_GT(r, 1.959963985 * 3.0);
  EXPECT_LT(r, std::sqrt(-2.0 * std::log(0.05)) * 3.0);
  EXPECT_EQ(HorizontalRadius(Eigen::Matrix2d::Zero(), 0.95), 0.0);
}

// The calibration a perfect method would return for `data`, with the given 1-sigma (deg).
CalibrationResult TrueCalibrationWithSigma(const Dataset& data, double heading_sigma_deg, double tilt_sigma_deg) {
  CalibrationResult c;
  c.method = "test";
  const auto& t = data.truth_values;
  c.parameters = {{"heading_misalignment_deg", t.at("heading_misalignment_deg"), heading_sigma_deg, true},
                  {"tilt_error_deg", t.at("tilt_error_deg"), tilt_sigma_deg, true},
                  {"gyro_bias_z_dph", 0.01, 0.001, true}};
  c.covariance_names = {"heading_misalignment_deg", "tilt_error_deg", "gyro_bias_z_dph"};
  c.covariance = Eigen::Vector3d(heading_sigma_deg * heading_sigma_deg, tilt_sigma_deg * tilt_sigma_deg, 1e-6)
                     .asDiagonal();
  c.calibration.heading_misalignment_rad = t.at("heading_misalignment_deg") * kDegToRad;
  c.calibration.pitch_misalignment_rad = t.at("pitch_misalignment_deg") * kDegToRad;
  c.calibration.roll_misalignment_rad = t.at("roll_misalignment_deg") * kDegToRad;
  c.calibration.tilt_error_beam1_rad = t.at("tilt_error_beam1_deg") * kDegToRad;
  c.calibration.tilt_error_beam2_rad = t.at("tilt_error_beam2_deg") * kDegToRad;
  return c;
}

TEST(Validate, HeadingSigmaTurnsTheTrackAboutItsStartAndTruthHasNoCalibrationError) {
  const Dataset data = sim::Simulate(ShortPaperSim(), 7);
  const double heading_sigma_deg = 0.01;
  const ValidationResult v = Validate(data, TrueCalibrationWithSigma(data, heading_sigma_deg, 0.001));
  ASSERT_FALSE(v.rows.empty());
  ASSERT_TRUE(v.has_truth);
  EXPECT_EQ(v.ignored_parameters, std::vector<std::string>{"gyro_bias_z_dph"});  // this drive's own bias
  ASSERT_EQ(v.parameters.size(), 2u);
  EXPECT_EQ(v.dead_reckoning_runs, 1 + 2 * 2 + 2 * 6 + 1);

  // A heading misalignment error d_psi turns the dead-reckoned velocity, hence the track, by
  // d_psi counter-clockwise about the start: d(p) = d_psi [-N, E].
  const NavState& end = v.dead_reckoning.trajectory[v.rows.size() - 1];
  const Eigen::Vector2d d = geodesy::LocalEnu(v.dead_reckoning.alignment.state.position).Forward(end.position).head<2>();
  const Eigen::Vector2d expected = heading_sigma_deg * kDegToRad * Eigen::Vector2d(-d.y(), d.x());
  EXPECT_LT((v.parameters[0].final_sensitivity_en_m - expected).norm(), 0.01 * expected.norm())
      << v.parameters[0].final_sensitivity_en_m.transpose() << " vs " << expected.transpose();

  // Dead reckoning with the true calibration: no calibration error at all.
  for (const ValidationRow& r : v.rows) EXPECT_EQ(r.calibration_error_en_m.norm(), 0.0);
  EXPECT_EQ(v.final_epoch.calibration_nees, 0.0);
  // The parts add up: the total covers calibration, sensors and the DGPS fix.
  const ValidationRow& last = v.rows.back();
  EXPECT_NEAR(last.total.sigma_h_m * last.total.sigma_h_m,
              last.calibration.sigma_h_m * last.calibration.sigma_h_m + last.sigma_h_sensors_m * last.sigma_h_sensors_m +
                  last.sigma_h_dgps_m * last.sigma_h_dgps_m,
              1e-9 * last.total.sigma_h_m * last.total.sigma_h_m);
  EXPECT_NEAR(last.sigma_h_dgps_m, std::sqrt(2.0) * 0.5, 1e-12);  // paper-sim DGPS 0.5 m per axis

  ValidationOptions calibration_only;
  calibration_only.include_sensor_errors = false;
  const ValidationResult c = Validate(data, TrueCalibrationWithSigma(data, heading_sigma_deg, 0.001), calibration_only);
  EXPECT_EQ(c.rows.back().sigma_h_sensors_m, 0.0);
  EXPECT_EQ(c.dead_reckoning_runs, 1 + 2 * 2 + 1);
}

// Calibrate drive k with the smoother, validate on drive k + 1000 of the same vehicle (the
// scenario fixes misalignment and tilts; the turn-on biases are drawn per drive, as a new drive's
// are). The calibration's part (against the dead reckoning with the true calibration) and the
// whole error (against DGPS) must both have a mean NEES in the 95 % band of their 2 dof.
TEST(Validate, PredictedErrorsDescribeTheActualOnesOverAMonteCarlo) {
  // A 5-minute static period: after 1 minute the fine alignment's heading sigma is still far
  // above its error (docs/validation.md §4), which a NEES would show as too small.
  sim::Scenario scenario = ShortPaperSim(300.0);
  scenario.imu.gyro_bias_radps.reset();
  scenario.imu.accel_bias_mps2.reset();
  constexpr int kRuns = 16;
  std::vector<double> total, calibration_part;
  for (int k = 1; k <= kRuns; ++k) {
    const CalibrationResult c = RunSmoother(sim::Simulate(scenario, k), SmootherOptions{}).result;
    const ValidationResult v = Validate(sim::Simulate(scenario, 1000 + k), c);
    total.push_back(v.final_epoch.nees);
    calibration_part.push_back(v.final_epoch.calibration_nees);
  }
  const NeesStatistics t = ComputeNeesStatistics(total, 2);
  const NeesStatistics p = ComputeNeesStatistics(calibration_part, 2);
  EXPECT_TRUE(t.Consistent()) << "total: mean NEES " << t.mean << " [" << t.bounds_95.lower << ", " << t.bounds_95.upper << "]";
  EXPECT_TRUE(p.Consistent()) << "calibration: mean NEES " << p.mean << " [" << p.bounds_95.lower << ", "
                              << p.bounds_95.upper << "]";
}

}  // namespace
}  // namespace ldvcal::evaluation
