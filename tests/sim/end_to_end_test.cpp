// The whole chain with perfect sensors: the simulator's IMU data, integrated by the strapdown
// mechanization, must reproduce the simulator's truth. This checks the trajectory (analytic
// attitude, rates, velocity, acceleration; integrated position), the ideal IMU and the
// mechanization against each other; any inconsistency in frames, signs, Earth model or the
// position integration shows as a drift. Twice: with the increments in double, as the simulator
// computes them (the mechanization's own error), and as the dataset stores them, in single
// precision (measurements.h): their rounding, ~6e-8 of each increment, is a specific-force error
// of ~0.06 µg that the Schuler loop keeps to centimetres over the paper's drives.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "ldvcal/core/units.h"
#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/ins/mechanization.h"
#include "ldvcal/math/rotation.h"
#include "ldvcal/sim/ideal_imu.h"
#include "ldvcal/sim/road_trajectory.h"
#include "ldvcal/sim/scenario.h"
#include "ldvcal/sim/simulate.h"
#include "sim_test_support.h"

namespace ldvcal::sim {
namespace {

struct Reproduction {
  double max_horizontal_m = 0.0;
  double max_attitude_arcsec = 0.0;
  double max_horizontal_velocity_mps = 0.0;
};

Eigen::Matrix3d TruthAttitude(const TruthSample& row) {
  return DcmFromEuler({row.roll_rad, row.pitch_rad, row.yaw_rad});
}

// Runs the mechanization from the first truth row over all later IMU samples (ImuSample as
// stored, or ImuSampleDouble), the vertical channel fed from truth (SPEC: kExternalHeight), and
// returns the largest errors.
template <typename Sample>
Reproduction Reproduce(const std::vector<Sample>& imu, const std::vector<TruthSample>& truth_rows) {
  const TruthSample& first = truth_rows.front();
  NavState initial;
  initial.time_s = first.time_s;
  initial.q_n_b = Eigen::Quaterniond(TruthAttitude(first));
  initial.v_n_mps = first.v_n_mps;
  initial.position = {first.lat_rad, first.lon_rad, first.height_m};
  MechanizationOptions options;
  options.vertical = VerticalChannel::kExternalHeight;
  StrapdownMechanization mechanization(initial, options);
  Reproduction r;
  EXPECT_EQ(imu.size(), truth_rows.size());
  for (std::size_t k = 1; k < std::min(imu.size(), truth_rows.size()); ++k) {
    const TruthSample& truth = truth_rows[k];
    EXPECT_EQ(imu[k].time_s, truth.time_s);
    mechanization.Update(imu[k], truth.height_m, truth.v_n_mps.z());
    const NavState& state = mechanization.state();
    const Eigen::Vector3d d_enu = geodesy::EnuFromGeodeticDelta(
        truth.lat_rad, truth.height_m,
        {state.position.lat_rad - truth.lat_rad, state.position.lon_rad - truth.lon_rad, 0.0});
    r.max_horizontal_m = std::max(r.max_horizontal_m, d_enu.head<2>().norm());
    r.max_horizontal_velocity_mps =
        std::max(r.max_horizontal_velocity_mps, (state.v_n_mps - truth.v_n_mps).head<2>().norm());
    const Eigen::Matrix3d error = TruthAttitude(truth).transpose() * state.q_n_b.toRotationMatrix();
    r.max_attitude_arcsec = std::max(r.max_attitude_arcsec, LogSO3(error).norm() / kArcsecToRad);
  }
  return r;
}

void Print(const char* what, const Scenario& scenario, std::size_t samples, const Reproduction& r) {
  // The figures for docs/results.md ("Simulator").
  std::printf("[ reproduce ] %s, %s: %zu samples, max horizontal %.3g m, max attitude %.3g arcsec, "
              "max horizontal velocity %.3g m/s\n",
              scenario.name.c_str(), what, samples, r.max_horizontal_m, r.max_attitude_arcsec,
              r.max_horizontal_velocity_mps);
}

// The increments in double (limits `horizontal_m`, `attitude_arcsec`) and as the dataset stores
// them (limits `stored_horizontal_m`, `attitude_arcsec`).
void ExpectReproduces(const Scenario& scenario, double horizontal_m, double attitude_arcsec,
                      double stored_horizontal_m) {
  const Dataset data = Simulate(scenario, 1);
  const RoadTrajectory trajectory(scenario.drive, scenario.misalignment.C_b_m());
  const std::vector<ImuSampleDouble> exact = IdealImuIncrements(trajectory, scenario.imu.rate_hz);
  const Reproduction r = Reproduce(exact, data.truth);
  Print("double", scenario, exact.size(), r);
  EXPECT_LT(r.max_horizontal_m, horizontal_m);
  EXPECT_LT(r.max_attitude_arcsec, attitude_arcsec);
  const Reproduction stored = Reproduce(data.imu, data.truth);
  Print("stored", scenario, data.imu.size(), stored);
  EXPECT_LT(stored.max_horizontal_m, stored_horizontal_m);
  EXPECT_LT(stored.max_attitude_arcsec, attitude_arcsec);
}

// Limits: double, a few times what session 10 measured (0.21 / 0.64 mm); stored, 0.1 m as before
// single precision (session 11: 40 / 69 mm).
TEST(EndToEnd, MechanizationReproducesPerfectPaperSim) {
  ExpectReproduces(WithPerfectSensors(PaperSimScenario()), 2e-3, 0.05, 0.1);
}

TEST(EndToEnd, MechanizationReproducesPerfectPaperDrive) {
  ExpectReproduces(WithPerfectSensors(PaperDriveScenario()), 2e-3, 0.05, 0.1);
}

TEST(EndToEnd, MechanizationReproducesAShortJoltingDriveWithMisalignedMount) {
  // Perfect sensors with a misaligned IMU, strong jolts, body roll in the turns and a grade:
  // the IMU's own trajectory is then far from the road's, and must still be reproduced.
  Scenario s = WithPerfectSensors(testing::WithJolts(testing::ShortScenario(), 0.8, 0.5, 0.03));
  s.misalignment = {3.0 * kDegToRad, -2.0 * kDegToRad, 1.5 * kDegToRad};
  ExpectReproduces(s, 1e-3, 0.05, 1e-3);
}

}  // namespace
}  // namespace ldvcal::sim
