// The residual whiteness test on one axis of a long drive's DGPS residuals: 50 000 fixes at 1 Hz,
// white (the sum stops after a few lags) and strongly correlated (phi 0.99: the sum runs to
// max_lag_s, the worst case, O(n L)), each with 10 % of the fixes missing.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "ldvcal/estimation/residual_whiteness.h"

namespace ldvcal {
namespace {

void BM_TestWhiteness(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const double phi = static_cast<double>(state.range(1)) / 100.0;
  std::mt19937_64 engine(1);
  std::normal_distribution<double> normal;
  std::bernoulli_distribution drop(0.1);
  std::vector<double> times, values;
  double x = normal(engine);
  for (int k = 0; k < n; ++k) {
    x = phi * x + std::sqrt(1.0 - phi * phi) * normal(engine);
    if (drop(engine)) continue;
    times.push_back(k);
    values.push_back(x);
  }
  for (auto _ : state) {
    const ResidualWhiteness w = TestWhiteness("gnss_east", times, values);
    benchmark::DoNotOptimize(w.effective_sample_size);
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_TestWhiteness)->Args({50000, 0})->Args({50000, 90})->Args({50000, 99})->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace ldvcal

BENCHMARK_MAIN();
