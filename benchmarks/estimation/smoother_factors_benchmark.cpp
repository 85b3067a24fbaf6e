// Micro-benchmarks of the smoother's hot paths: preintegration per IMU sample (with and without
// Jacobians and covariance; "with" includes the bias and scale-factor Jacobians), and each
// factor's evaluation with all Jacobians (with and without the IMU scale-factor blocks).
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <memory>
#include <vector>

#include "ldvcal/core/units.h"
#include "ldvcal/estimation/ecef_earth.h"
#include "ldvcal/estimation/gnss_factor.h"
#include "ldvcal/estimation/imu_factor.h"
#include "ldvcal/estimation/ldv_factor.h"
#include "ldvcal/estimation/preintegration.h"
#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/math/rotation.h"

namespace ldvcal::smoother {
namespace {

const ImuNoiseDensities kNoise{0.0005 * kDpshToRadpss, 20.0 * kUgpsHzToMpsps};
const Eigen::Vector3d kOrigin = geodesy::EcefFromGeodetic({28.2 * kDegToRad, 113.0 * kDegToRad, 50.0});

ImuIncrement Sample(int i) {
  ImuIncrement inc;
  inc.dt_s = 0.01;
  inc.dtheta_rad = Eigen::Vector3d(0.01 * std::sin(0.1 * i), 0.02, 0.05) * inc.dt_s;
  inc.dvel_mps = Eigen::Vector3d(0.3, 1.0, 9.8) * inc.dt_s;
  return inc;
}

PreintegratedImu OneSecond() {
  ImuPreintegrator integ(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), kNoise);
  ImuIncrement prev = Sample(0);
  for (int i = 1; i <= 100; ++i) {
    const ImuIncrement inc = Sample(i);
    integ.Integrate(inc, &prev);
    prev = inc;
  }
  return integ.Result();
}

void BM_PreintegrationPerSample(benchmark::State& state) {
  const bool full = state.range(0) != 0;
  ImuPreintegrator integ(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), kNoise, true, full);
  const ImuIncrement a = Sample(1), b = Sample(2);
  for (auto _ : state) {
    integ.Integrate(b, &a);
    benchmark::DoNotOptimize(integ.delta_v_mps());
  }
}
BENCHMARK(BM_PreintegrationPerSample)->Arg(1)->Arg(0);

void RunImuFactor(benchmark::State& state, bool with_scale_factors) {
  const PreintegratedImu pre = OneSecond();
  const GravitationLinearization g = GravitationLinearization::At(kOrigin, Eigen::Vector3d::Zero());
  ImuFactor factor(pre, kOrigin, g, g, with_scale_factors);
  Eigen::Quaterniond q0 = Eigen::Quaterniond::Identity(), q1 = q0;
  Eigen::Vector3d v0(1, 2, 3), p0 = Eigen::Vector3d::Zero(), v1 = v0, p1(1, 2, 3), bg = Eigen::Vector3d::Zero(), ba = bg;
  Eigen::Vector3d sg(1e-5, -2e-5, 3e-5), sa(2e-5, 1e-5, -1e-5);
  const double* x[] = {q0.coeffs().data(), v0.data(), p0.data(), q1.coeffs().data(), v1.data(),
                       p1.data(),          bg.data(), ba.data(), sg.data(),          sa.data()};
  double r[9];
  std::vector<double> storage(9 * 4 * 2 + 9 * 3 * 8);
  double* J[10];
  double* next = storage.data();
  for (int b = 0; b < 10; ++b) {
    J[b] = next;
    next += 9 * ((b == 0 || b == 3) ? 4 : 3);
  }
  for (auto _ : state) {
    factor.Evaluate(x, r, J);
    benchmark::DoNotOptimize(r[0]);
  }
}

void BM_ImuFactorWithJacobians(benchmark::State& state) { RunImuFactor(state, false); }
BENCHMARK(BM_ImuFactorWithJacobians);

// The same with the scale-factor blocks s_g, s_a (10 blocks).
void BM_ImuFactorWithScaleFactors(benchmark::State& state) { RunImuFactor(state, true); }
BENCHMARK(BM_ImuFactorWithScaleFactors);

// One LDV interval of 100 epochs per beam (the smoother's 1-s nodes at 100 Hz); with
// `scale_factors` the epochs carry the preintegration's scale-factor Jacobians (as the smoother's
// do where it estimates them; without, the sums keep no scale-factor part).
LdvFrequencyResidual OneLdvInterval(bool use_time_offset, bool scale_factors = false) {
  const PreintegratedImu pre = OneSecond();
  LdvFrequencyResidual res;
  res.use_time_offset = use_time_offset;
  LdvBeamSums beam(use_time_offset);  // the rate sum only where the offset is applied, as the smoother
  for (int j = 0; j < 100; ++j) {
    LdvEpoch e;
    e.tau_s = 0.01 * (j + 1);
    e.delta_R = pre.delta_R;
    e.delta_v_mps = pre.delta_v_mps;
    e.delta_p_m = pre.delta_p_m;
    e.d_R_d_bg = pre.d_R_d_bg;
    e.d_v_d_bg = pre.d_v_d_bg;
    e.d_v_d_ba = pre.d_v_d_ba;
    e.omega_ib_radps = Eigen::Vector3d(0, 0, 0.05);
    if (scale_factors) {
      e.d_R_d_sg = pre.d_R_d_sg;
      e.d_v_d_sg = pre.d_v_d_sg;
      e.d_v_d_sa = pre.d_v_d_sa;
    }
    beam.Add(2.5e7, LdvEpochTerms(e), j > 0);
  }
  beam.Finish();
  // Both beams the same sums (shared, as the smoother shares an interval's with its factor).
  res.beam[0] = res.beam[1] = std::make_shared<const LdvBeamSums>(beam);
  return res;
}

// Evaluates `cost` with Jacobians of all blocks, or (constant_lever_and_offset) with nullptr for
// the lever arm and time offset, as Ceres passes them when those blocks are held constant.
// The cost function's blocks (8, or 10 with the scale factors) come from parameter_block_sizes().
void RunLdvFactor(benchmark::State& state, const ceres::CostFunction& cost, bool constant_lever_and_offset) {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v(1, 20, 0), bg = Eigen::Vector3d::Zero(), ba = bg, mis(0.01, 0.005, 0.0), lever(0, 0.8, -0.3);
  Eigen::Vector3d sg(1e-5, -2e-5, 3e-5), sa(2e-5, 1e-5, -1e-5);
  Eigen::Vector2d tilt(0.01, 0.0);
  double offset = 0.02;
  const double* x[] = {q.coeffs().data(),   v.data(),     bg.data(), ba.data(), mis.data(),
                       tilt.data(),         lever.data(), &offset,   sg.data(), sa.data()};
  double r[3];
  std::vector<double> storage(3 * 28);
  const int sizes[] = {4, 3, 3, 3, 3, 2, 3, 1, 3, 3};
  const int blocks = static_cast<int>(cost.parameter_block_sizes().size());
  double* J[10];
  double* next = storage.data();
  for (int b = 0; b < blocks; ++b) {
    J[b] = next;
    next += 3 * sizes[b];
  }
  if (constant_lever_and_offset) J[6] = J[7] = nullptr;
  for (auto _ : state) {
    cost.Evaluate(x, r, J);
    benchmark::DoNotOptimize(r[0]);
    benchmark::DoNotOptimize(storage.data());
  }
}

// state.range(0): 1 = with the LDV time-offset term (estimate_ldv_time_offset), 0 = without.
// Create(): the analytic Jacobians the smoother uses.
void BM_LdvFactorWithJacobians(benchmark::State& state) {
  std::unique_ptr<ceres::CostFunction> cost(LdvFrequencyResidual::Create(OneLdvInterval(state.range(0) != 0)));
  RunLdvFactor(state, *cost, false);
}
BENCHMARK(BM_LdvFactorWithJacobians)->Arg(0)->Arg(1);

// The same with automatic differentiation (Jet<double, 22>), the pre-analytic reference.
void BM_LdvFactorAutoDiffWithJacobians(benchmark::State& state) {
  std::unique_ptr<ceres::CostFunction> cost(LdvFrequencyResidual::CreateAutoDiff(OneLdvInterval(state.range(0) != 0)));
  RunLdvFactor(state, *cost, false);
}
BENCHMARK(BM_LdvFactorAutoDiffWithJacobians)->Arg(0)->Arg(1);

// With the IMU scale-factor blocks s_g, s_a (sums carrying their Jacobians), analytic; the
// smoother's usual case of lever arm and time offset constant, no offset term.
void BM_LdvFactorWithScaleFactors(benchmark::State& state) {
  LdvFrequencyResidual res = OneLdvInterval(false, true);
  res.with_scale_factors = true;
  std::unique_ptr<ceres::CostFunction> cost(LdvFrequencyResidual::Create(res));
  RunLdvFactor(state, *cost, true);
}
BENCHMARK(BM_LdvFactorWithScaleFactors);

// The smoother's usual case: lever arm and time offset constant (their Jacobians nullptr), no
// offset term. state.range(0): 0 = analytic, 1 = autodiff.
void BM_LdvFactorConstantLeverAndOffset(benchmark::State& state) {
  const LdvFrequencyResidual res = OneLdvInterval(false);
  std::unique_ptr<ceres::CostFunction> cost(state.range(0) == 0 ? LdvFrequencyResidual::Create(res)
                                                                : LdvFrequencyResidual::CreateAutoDiff(res));
  RunLdvFactor(state, *cost, true);
}
BENCHMARK(BM_LdvFactorConstantLeverAndOffset)->Arg(0)->Arg(1);

void BM_GnssFactorWithJacobians(benchmark::State& state) {
  const PreintegratedImu pre = OneSecond();
  const GnssResidual r = GnssResidual::Make(pre, Eigen::Vector3d(0, 0.5, 1.2), kOrigin, kOrigin,
                                            Eigen::Vector3d::Constant(0.5), GravitationEcef(kOrigin),
                                            Eigen::Vector3d::Zero(), 1.0);
  std::unique_ptr<ceres::CostFunction> cost(GnssResidual::Create(r));
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v(1, 20, 0), p(1, 2, 3), bg = Eigen::Vector3d::Zero(), ba = bg;
  const double* x[] = {q.coeffs().data(), v.data(), p.data(), bg.data(), ba.data()};
  double res[3];
  std::vector<double> storage(3 * 16);
  const int sizes[] = {4, 3, 3, 3, 3};
  double* J[5];
  double* next = storage.data();
  for (int b = 0; b < 5; ++b) {
    J[b] = next;
    next += 3 * sizes[b];
  }
  for (auto _ : state) {
    cost->Evaluate(x, res, J);
    benchmark::DoNotOptimize(res[0]);
  }
}
BENCHMARK(BM_GnssFactorWithJacobians);

}  // namespace
}  // namespace ldvcal::smoother

BENCHMARK_MAIN();
