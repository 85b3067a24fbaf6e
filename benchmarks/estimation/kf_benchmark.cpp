// The paper's methods over the whole paper-sim drive (780 s static + 80 min at 100 Hz, simulated
// once): the filter A and C, the fixed-point calibration B, the alignment and the dead reckoning,
// and the filter's inner pieces per call.
//
//   ./build/benchmarks/estimation/kf_benchmark --benchmark_repetitions=3

#include <benchmark/benchmark.h>

#include "ldvcal/core/units.h"
#include "ldvcal/estimation/fixed_point_calibrator.h"
#include "ldvcal/estimation/kalman_calibrator.h"
#include "ldvcal/estimation/kf_error_model.h"
#include "ldvcal/ins/alignment.h"
#include "ldvcal/ins/dead_reckoning.h"
#include "ldvcal/math/rotation.h"
#include "ldvcal/sim/scenario.h"
#include "ldvcal/sim/simulate.h"

namespace {

using namespace ldvcal;

const Dataset& PaperSim() {
  static const Dataset data = sim::Simulate(sim::PaperSimScenario(), 1);
  return data;
}

void BM_KalmanA_PaperSimWholeDrive(benchmark::State& state) {
  const Dataset& data = PaperSim();
  for (auto _ : state) benchmark::DoNotOptimize(RunKalmanCalibration(data));
  state.counters["imu_samples"] = static_cast<double>(data.imu.size());
  // One filter step = one update interval after the alignment (0.1 s: 10 IMU samples
  // mechanized, their LDV samples, one covariance propagation and the updates due), reported as
  // the whole run's time over its steps (the 780-s alignment, ~13 % of the run, included).
  const double steps =
      (data.imu.back().time_s - data.config.alignment.static_end_s) / KalmanOptions{}.update_interval_s;
  state.counters["s_per_filter_step"] =
      benchmark::Counter(steps, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_KalmanA_PaperSimWholeDrive)->Unit(benchmark::kMillisecond);

void BM_KalmanC_PaperSimWholeDrive(benchmark::State& state) {
  const Dataset& data = PaperSim();
  KalmanOptions options;
  options.variant = KalmanVariant::kVelocityDifferenceC;
  for (auto _ : state) benchmark::DoNotOptimize(RunKalmanCalibration(data, options));
}
BENCHMARK(BM_KalmanC_PaperSimWholeDrive)->Unit(benchmark::kMillisecond);

void BM_FixedPointB_PaperSimWholeDrive(benchmark::State& state) {
  const Dataset& data = PaperSim();
  for (auto _ : state) benchmark::DoNotOptimize(CalibrateFixedPoint(data));
}
BENCHMARK(BM_FixedPointB_PaperSimWholeDrive)->Unit(benchmark::kMillisecond);

void BM_Alignment_PaperSim780s(benchmark::State& state) {
  const Dataset& data = PaperSim();
  for (auto _ : state) benchmark::DoNotOptimize(AlignDataset(data));
}
BENCHMARK(BM_Alignment_PaperSim780s)->Unit(benchmark::kMillisecond);

void BM_DeadReckoning_PaperSimWholeDrive(benchmark::State& state) {
  const Dataset& data = PaperSim();
  LdvCalibration calibration;
  calibration.heading_misalignment_rad = 1.0 * kDegToRad;
  for (auto _ : state) benchmark::DoNotOptimize(DeadReckon(data, calibration));
}
BENCHMARK(BM_DeadReckoning_PaperSimWholeDrive)->Unit(benchmark::kMillisecond);

// One covariance step of the filter: F, its discretization and P <- Phi P Phi^T + Q.
void BM_CovariancePropagationStep(benchmark::State& state) {
  kf::LinearizationPoint point;
  point.C_n_b = DcmFromEuler({0.01, 0.02, 0.5});
  point.v_n_mps = {12.0, 16.0, 0.1};
  point.lat_rad = 0.49;
  point.f_n_mps2 = {0.3, 0.5, 9.8};
  const kf::StateMatrix A = kf::StateMatrix::Random();
  kf::StateMatrix P = A * A.transpose();
  for (auto _ : state) {
    kf::StateMatrix Phi, Q;
    kf::Discretize(kf::SystemMatrix(point), kf::NoiseInputMatrix(point.C_n_b), Eigen::Vector3d::Constant(1e-14),
                   Eigen::Vector3d::Constant(4e-8), 0.1, &Phi, &Q);
    kf::PropagateCovariance(Phi, Q, &P);
    P *= 0.999;  // keep it bounded
    benchmark::DoNotOptimize(P);
  }
}
BENCHMARK(BM_CovariancePropagationStep);

// The per-LDV-sample work: IMU velocity from the LDV and its Jacobian.
void BM_LdvObservationPerSample(benchmark::State& state) {
  const Eigen::Matrix3d C_n_b = DcmFromEuler({0.01, 0.02, 0.5});
  const kf::LdvGeometry geometry(kf::LdvEstimate{0.017, 0.017, 70.0 * kDegToRad});
  const Eigen::Vector3d omega(0.01, 0.0, 0.05), arm(0.0, 0.8, -0.3);
  double speed = 20.0;
  for (auto _ : state) {
    Eigen::Vector3d v;
    kf::HorizontalJacobian H;
    kf::LdvImuVelocityAndJacobian(speed, C_n_b, geometry, omega, arm, &v, &H);
    benchmark::DoNotOptimize(v);
    benchmark::DoNotOptimize(H);
    speed += 1e-9;
  }
}
BENCHMARK(BM_LdvObservationPerSample);

}  // namespace

BENCHMARK_MAIN();
