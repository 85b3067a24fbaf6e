// The joint calibration of several drives (joint_smoother.h): perfect drives give the truth and
// one problem; alike noisy drives give the information-weighted mean with sigmas ~1/sqrt(N);
// a remounted LDV fails the agreement test and passes once its misalignment is per drive; the
// joint sigma describes the joint error over seeds.
#include "ldvcal/estimation/joint_smoother.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/sim/simulate.h"
#include "smoother_test_util.h"

namespace ldvcal {
namespace {

using smoother::testing::PerfectWithCalibration;
using smoother::testing::ShortPaperSim;
using smoother::testing::WanderingShortDrive;

const CalibrationParameter& Param(const CalibrationResult& r, const std::string& name) {
  const CalibrationParameter* p = r.Find(name);
  if (p == nullptr) throw std::runtime_error("no parameter " + name);
  return *p;
}

std::vector<const Dataset*> Pointers(const std::vector<Dataset>& drives) {
  std::vector<const Dataset*> out;
  for (const Dataset& d : drives) out.push_back(&d);
  return out;
}

const std::vector<std::string> kLabels2 = {"drive-a", "drive-b"};

TEST(JointSmoother, RefusesFewerThanTwoDrivesAndBadOptions) {
  const Dataset d = sim::Simulate(ShortPaperSim(60.0, 30.0), 1);
  EXPECT_THROW(RunJointSmoother({&d}, {"one"}, SmootherOptions{}), InputError);
  EXPECT_THROW(RunJointSmoother({&d, &d}, {"one"}, SmootherOptions{}), InputError);
  JointCalibrationOptions j;
  j.agreement_alpha = 0.0;
  EXPECT_THROW(RunJointSmoother({&d, &d}, kLabels2, SmootherOptions{}, j), InputError);
  JointBlock b;
  EXPECT_TRUE(JointBlockFromName("misalignment", &b));
  EXPECT_EQ(b, JointBlock::kMisalignment);
  EXPECT_FALSE(JointBlockFromName("heading", &b));
}

// Two drives with perfect sensors and the same calibration: every factor of the one problem is
// satisfied at the truth, so the joint solution is the truth, and each drive's biases its own.
TEST(JointSmoother, PerfectDrivesGiveTheTruthInOneProblem) {
  sim::Scenario s = PerfectWithCalibration(ShortPaperSim(120.0, 150.0), 1.0 * kDegToRad, 0.5 * kDegToRad,
                                           1.0 * kDegToRad);
  std::vector<Dataset> drives = {sim::Simulate(s, 1), sim::Simulate(s, 2)};
  const JointSmootherRun run = RunJointSmoother(Pointers(drives), kLabels2, SmootherOptions{});
  EXPECT_TRUE(run.converged);
  EXPECT_NEAR(Param(run.result, "heading_misalignment_deg").value, 1.0, 1e-4);
  EXPECT_NEAR(Param(run.result, "pitch_misalignment_deg").value, 0.5, 1e-4);
  EXPECT_NEAR(Param(run.result, "tilt_error_deg").value, 1.0, 1e-5);
  ASSERT_EQ(run.drives.size(), 2u);
  ASSERT_TRUE(run.result.joint.has_value());
  EXPECT_EQ(run.result.joint->drives.size(), 2u);
  EXPECT_EQ(run.result.joint->drives[1].label, "drive-b");
  for (const JointDriveRun& d : run.drives) {
    // The shared parameters are the same number on every drive.
    EXPECT_EQ(Param(d.joint.result, "heading_misalignment_deg").value,
              Param(run.result, "heading_misalignment_deg").value);
    EXPECT_FALSE(d.joint.trajectory.empty());
  }
  EXPECT_TRUE(run.result.joint->agreement.consistent) << run.result.joint->agreement.verdict;
  // IMU biases are per drive and not in the joint result.
  for (const CalibrationParameter& p : run.result.parameters) EXPECT_NE(p.name.rfind("gyro_", 0), 0u) << p.name;
}

// Two alike noisy drives: the joint problem is, to first order, the information-weighted mean of
// the drives alone, and its sigmas are the alone ones over sqrt(2) where the drives are alike.
TEST(JointSmoother, AlikeDrivesGiveTheWeightedMeanAndSigmaOverRootTwo) {
  const sim::Scenario s = ShortPaperSim(300.0, 200.0);
  std::vector<Dataset> drives = {sim::Simulate(s, 11), sim::Simulate(s, 12)};
  const JointSmootherRun run = RunJointSmoother(Pointers(drives), kLabels2, SmootherOptions{});
  ASSERT_TRUE(run.converged);
  for (const char* name : {"heading_misalignment_deg", "tilt_error_deg", "pitch_misalignment_deg"}) {
    const CalibrationParameter& a = Param(run.drives[0].alone.result, name);
    const CalibrationParameter& b = Param(run.drives[1].alone.result, name);
    const CalibrationParameter& j = Param(run.result, name);
    const double wa = 1.0 / (a.sigma * a.sigma), wb = 1.0 / (b.sigma * b.sigma);
    const double mean = (wa * a.value + wb * b.value) / (wa + wb);
    const double sigma_mean = 1.0 / std::sqrt(wa + wb);
    std::printf("%s: alone %.6f +- %.3g, %.6f +- %.3g; joint %.6f +- %.3g; weighted mean %.6f +- %.3g\n", name,
                a.value, a.sigma, b.value, b.sigma, j.value, j.sigma, mean, sigma_mean);
    // The scalar weighted mean ignores the correlations between parameters: 0.2 sigma of slack.
    EXPECT_NEAR(j.value, mean, 0.2 * sigma_mean) << name;
    EXPECT_NEAR(j.sigma / sigma_mean, 1.0, 0.05) << name;
    EXPECT_NEAR(j.sigma * std::sqrt(2.0) / a.sigma, 1.0, 0.1) << name;
    const double truth = drives[0].truth_values.at(name);
    EXPECT_LT(std::abs(j.value - truth), 3.0 * j.sigma) << name;
  }
  EXPECT_TRUE(run.result.joint->agreement.consistent) << run.result.joint->agreement.verdict;
  EXPECT_EQ(run.result.joint->agreement.dof, 3);  // (2 - 1) x heading, tilt, pitch
}

// The LDV remounted between the drives: drive b's heading misalignment 0.1 deg more than drive
// a's. Shared, the drives disagree (the test names the heading); declared per drive, each drive
// gets its own heading within its sigma of its truth, and the tilt is still shared.
TEST(JointSmoother, ARemountIsDetectedAndAcceptedWhenDeclaredPerDrive) {
  sim::Scenario s = ShortPaperSim(300.0, 200.0);
  const double heading_a_deg = s.misalignment.heading_rad * kRadToDeg;
  sim::Scenario remounted = s;
  remounted.misalignment.heading_rad += 0.1 * kDegToRad;
  std::vector<Dataset> drives = {sim::Simulate(s, 21), sim::Simulate(remounted, 22)};
  const JointSmootherRun shared = RunJointSmoother(Pointers(drives), kLabels2, SmootherOptions{});
  const JointAgreement& a = shared.result.joint->agreement;
  std::printf("shared: %s\n", a.verdict.c_str());
  EXPECT_FALSE(a.consistent);
  EXPECT_LT(a.p_value, 1e-6);
  ASSERT_EQ(a.parameters.front(), "heading_misalignment_deg");
  EXPECT_GT(a.chi2_per_parameter.front(), 0.9 * a.chi2);  // the heading carries the disagreement
  EXPECT_NE(a.verdict.find("joint.per_drive: [misalignment]"), std::string::npos);

  JointCalibrationOptions j;
  j.per_drive = {JointBlock::kMisalignment};
  const JointSmootherRun own = RunJointSmoother(Pointers(drives), kLabels2, SmootherOptions{}, j);
  const JointAgreement& b = own.result.joint->agreement;
  std::printf("per drive: %s\n", b.verdict.c_str());
  EXPECT_TRUE(b.consistent);
  EXPECT_EQ(b.parameters, std::vector<std::string>{"tilt_error_deg"});
  const double truth_deg[2] = {heading_a_deg, heading_a_deg + 0.1};
  for (int i = 0; i < 2; ++i) {
    const CalibrationParameter& h = Param(own.drives[i].joint.result, "heading_misalignment_deg");
    EXPECT_LT(std::abs(h.value - truth_deg[i]), 3.0 * h.sigma) << i << ": " << h.value << " +- " << h.sigma;
  }
  // The reported (top-level) heading is the last drive's mounting.
  EXPECT_EQ(Param(own.result, "heading_misalignment_deg").value,
            Param(own.drives[1].joint.result, "heading_misalignment_deg").value);
  // The tilt stays shared: its sigma is below either drive's alone.
  EXPECT_LT(Param(own.result, "tilt_error_deg").sigma, Param(own.drives[0].alone.result, "tilt_error_deg").sigma);
}

// Over seeds, the joint sigma describes the joint error: pairs of short drives, the normalised
// errors of heading, tilt and pitch, RMS within the 99 % band of 3 x 8 = 24 values.
TEST(JointSmoother, JointSigmaMatchesTheSpreadOverSeeds) {
  const sim::Scenario s = ShortPaperSim(300.0, 200.0);
  double sum_z2 = 0.0;
  int count = 0;
  for (std::uint64_t k = 0; k < 8; ++k) {
    std::vector<Dataset> drives = {sim::Simulate(s, 100 + 2 * k), sim::Simulate(s, 101 + 2 * k)};
    SmootherOptions o;
    const JointSmootherRun run = RunJointSmoother(Pointers(drives), kLabels2, o);
    for (const char* name : {"heading_misalignment_deg", "tilt_error_deg", "pitch_misalignment_deg"}) {
      const CalibrationParameter& p = Param(run.result, name);
      const double z = (p.value - drives[0].truth_values.at(name)) / p.sigma;
      sum_z2 += z * z;
      ++count;
    }
  }
  const double rms = std::sqrt(sum_z2 / count);
  std::printf("joint RMS(error / sigma) over %d values: %.3f\n", count, rms);
  // chi-square(24): 99 % two-sided band of its mean, sqrt([9.89, 45.56] / 24) = [0.64, 1.38].
  EXPECT_GT(rms, 0.64);
  EXPECT_LT(rms, 1.38);
}

// Two drives whose undeclared gyro wander (realistic's 0.002 deg/h) the 19 min barely show: the
// joint covariance takes each drive's estimated wander at the sigma its own covariance is taken
// at (the posterior mean of the variance, SmootherOptions::wander_sigma_uncertainty), as a drive
// alone does (SmootherBiasWander.TheCovarianceAveragesOverTheWanderSigmaNotTheEstimates). The
// joint estimates are the joint solve's, bit for bit; only the wander's prior weights change in
// the covariance's problem, so no sigma may shrink, and each drive's gyro biases' grow as much
// as they do alone (where the joint took the wander at its estimate, they did not move).
TEST(JointSmoother, TheJointCovarianceAveragesOverEachDrivesWanderSigma) {
  std::vector<Dataset> drives = {sim::Simulate(WanderingShortDrive(0.002), 3),
                                 sim::Simulate(WanderingShortDrive(0.002), 4)};
  const JointSmootherRun run = RunJointSmoother(Pointers(drives), kLabels2, SmootherOptions{});
  SmootherOptions at_estimate;
  at_estimate.wander_sigma_uncertainty = false;
  const JointSmootherRun plain = RunJointSmoother(Pointers(drives), kLabels2, at_estimate);
  ASSERT_EQ(run.drives.size(), 2u);
  std::vector<std::pair<const CalibrationResult*, const CalibrationResult*>> results = {{&run.result, &plain.result}};
  for (size_t i = 0; i < 2; ++i) results.emplace_back(&run.drives[i].joint.result, &plain.drives[i].joint.result);
  for (const auto& [r, q] : results) {
    ASSERT_EQ(r->parameters.size(), q->parameters.size());
    for (size_t k = 0; k < r->parameters.size(); ++k) {
      const CalibrationParameter& a = r->parameters[k];
      const CalibrationParameter& b = q->parameters[k];
      ASSERT_EQ(a.name, b.name);
      EXPECT_EQ(a.value, b.value) << a.name;
      EXPECT_GE(a.sigma, b.sigma * (1.0 - 1e-9)) << a.name;
    }
  }
  const auto ratio = [](const SmootherRun& a, const SmootherRun& b, const char* name) {
    return Param(a.result, name).sigma / Param(b.result, name).sigma;
  };
  for (size_t i = 0; i < 2; ++i) {
    for (const char* name : {"gyro_bias_x_dph", "gyro_bias_y_dph", "gyro_bias_z_dph"}) {
      const double joint = ratio(run.drives[i].joint, plain.drives[i].joint, name);
      const double alone = ratio(run.drives[i].alone, plain.drives[i].alone, name);
      std::printf("drive %zu %s: sigma ratio %.4f joint, %.4f alone\n", i, name, joint, alone);
      // A drive's gyro biases are its own data's: the joint problem changes their sigma little
      // (measured: the ratios agree within 1.5 %, and are 1.01-1.31 over the six).
      EXPECT_NEAR(joint / alone, 1.0, 0.02) << i << " " << name;
    }
    EXPECT_GT(ratio(run.drives[i].joint, plain.drives[i].joint, "gyro_bias_z_dph"), 1.03) << i;
  }
  std::printf("pitch sigma ratio %.4f\n", Param(run.result, "pitch_misalignment_deg").sigma / Param(plain.result, "pitch_misalignment_deg").sigma);
}

}  // namespace
}  // namespace ldvcal
