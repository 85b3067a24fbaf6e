// Cost per IMU sample of the strapdown mechanization (StrapdownMechanization::Update) and of
// the inverse mechanization (sim::IdealImuIncrement), and of the attitude update alone that
// gyro-only dead reckoning uses. Reported as ns per sample (items_per_second = samples/s).
//
//   ./build/benchmarks/ins/ldvcal_bench_ins_mechanization --benchmark_repetitions=3

#include <benchmark/benchmark.h>

#include <vector>

#include "ldvcal/core/units.h"
#include "ldvcal/ins/mechanization.h"
#include "ldvcal/math/rotation.h"
#include "ldvcal/sim/ideal_imu.h"
#include "sim/analytic_trajectories.h"

namespace {

using ldvcal::kDegToRad;

constexpr double kRate_hz = 100.0;
constexpr double kDuration_s = 600.0;  // 60,000 samples, replayed as often as needed

const ldvcal::geodesy::Geodetic kSite{30.5 * kDegToRad, 114.3 * kDegToRad, 50.0};

// A 10 m/s turn at 0.2 rad/s climbing 0.5 m/s (every term of the mechanization at work, the
// gravity expansion refreshed every 100 m of climb), as exact increments.
const ldvcal::sim::analytic::TurnTrajectory& Helix() {
  static const ldvcal::sim::analytic::TurnTrajectory helix([] {
    ldvcal::sim::analytic::TurnTrajectory::Params p;
    p.start = kSite;
    p.speed_mps = 10.0;
    p.yaw_rate_radps = 0.2;
    p.climb_rate_mps = 0.5;
    p.C_tilt = ldvcal::DcmFromEuler({1.5 * kDegToRad, -2.0 * kDegToRad, 0.0});
    p.duration_s = kDuration_s;
    return p;
  }());
  return helix;
}

const std::vector<ldvcal::ImuSampleDouble>& Samples() {
  static const std::vector<ldvcal::ImuSampleDouble> samples =
      ldvcal::sim::IdealImuIncrements(Helix(), kRate_hz);
  return samples;
}

ldvcal::NavState InitialState() {
  const ldvcal::sim::KinematicState k = Helix().At(0.0);
  ldvcal::NavState s;
  s.q_n_b = Eigen::Quaterniond(k.C_n_b);
  s.v_n_mps = k.v_n_mps;
  s.position = k.position;
  return s;
}

// Replays the samples; when they run out, the mechanization restarts (outside the timing).
void RunUpdates(benchmark::State& state, const ldvcal::MechanizationOptions& options, bool held) {
  const std::vector<ldvcal::ImuSampleDouble>& samples = Samples();
  ldvcal::StrapdownMechanization mech(InitialState(), options);
  size_t k = 0;
  for (auto _ : state) {
    if (k == samples.size()) {
      state.PauseTiming();
      mech = ldvcal::StrapdownMechanization(InitialState(), options);
      k = 0;
      state.ResumeTiming();
    }
    if (held) {
      mech.Update(samples[k], kSite.height_m, 0.0);
    } else {
      mech.Update(samples[k]);
    }
    ++k;
    benchmark::DoNotOptimize(mech.state());
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_StrapdownUpdate(benchmark::State& state) { RunUpdates(state, {}, false); }
BENCHMARK(BM_StrapdownUpdate);

void BM_StrapdownUpdateHeldHeight(benchmark::State& state) { RunUpdates(state, {}, true); }
BENCHMARK(BM_StrapdownUpdateHeldHeight);

// The same with GeographicLib's normal gravity evaluated twice every step instead of the
// quadratic expansion: what the gravity cache saves.
void BM_StrapdownUpdateGravityEveryStep(benchmark::State& state) {
  ldvcal::MechanizationOptions options;
  options.gravity_refresh_distance_m = 0.0;
  RunUpdates(state, options, false);
}
BENCHMARK(BM_StrapdownUpdateGravityEveryStep);

void BM_UpdateAttitude(benchmark::State& state) {
  const std::vector<ldvcal::ImuSampleDouble>& samples = Samples();
  const Eigen::Vector3d omega_in(0.0, 6.3e-5, 3.7e-5);
  Eigen::Quaterniond q = InitialState().q_n_b;
  size_t k = 1;
  for (auto _ : state) {
    if (k == samples.size()) k = 1;
    q = ldvcal::UpdateAttitude(q, samples[k].dtheta_b_rad, samples[k - 1].dtheta_b_rad, omega_in,
                               1.0 / kRate_hz, true);
    ++k;
    benchmark::DoNotOptimize(q);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_UpdateAttitude);

// One ideal increment with the default quadrature (2 sub-intervals x 3 Gauss points = 6
// trajectory states, each with Earth rate, transport rate and GeographicLib normal gravity).
// The pitch-and-heave trajectory is closed-form, so this is the inverse mechanization's own
// cost; the turn's At() adds an RK4 step per state.
void BM_IdealImuIncrementClosedForm(benchmark::State& state) {
  ldvcal::sim::analytic::PitchHeaveTrajectory::Params p;
  p.position = kSite;
  p.duration_s = kDuration_s;
  const ldvcal::sim::analytic::PitchHeaveTrajectory body(p);
  long k = 0;
  for (auto _ : state) {
    const double t0 = static_cast<double>(k % 60000) / kRate_hz;
    benchmark::DoNotOptimize(ldvcal::sim::IdealImuIncrement(body, t0, t0 + 1.0 / kRate_hz));
    ++k;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_IdealImuIncrementClosedForm);

void BM_IdealImuIncrementTurn(benchmark::State& state) {
  const ldvcal::sim::analytic::TurnTrajectory& helix = Helix();
  long k = 0;
  for (auto _ : state) {
    const double t0 = static_cast<double>(k % 59999) / kRate_hz;
    benchmark::DoNotOptimize(ldvcal::sim::IdealImuIncrement(helix, t0, t0 + 1.0 / kRate_hz));
    ++k;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_IdealImuIncrementTurn);

}  // namespace

BENCHMARK_MAIN();
