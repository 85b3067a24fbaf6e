#include "ldvcal/evaluation/consistency.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ldvcal::evaluation {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

Interval MeanNeesInterval(int runs, int dimension, double probability) {
  if (runs < 1 || dimension < 1 || !(probability > 0.0 && probability < 1.0)) return {kNaN, kNaN};
  const double dof = static_cast<double>(runs) * dimension;
  const double tail = 0.5 * (1.0 - probability);
  return {ChiSquareQuantile(tail, dof) / runs, ChiSquareQuantile(1.0 - tail, dof) / runs};
}

Interval SigmaRatioInterval(int runs, double probability) {
  if (runs < 2 || !(probability > 0.0 && probability < 1.0)) return {kNaN, kNaN};
  const double dof = runs - 1.0;
  const double tail = 0.5 * (1.0 - probability);
  return {std::sqrt(dof / ChiSquareQuantile(1.0 - tail, dof)), std::sqrt(dof / ChiSquareQuantile(tail, dof))};
}

ErrorStatistics ComputeErrorStatistics(const std::vector<double>& errors, const std::vector<double>& sigmas) {
  std::vector<double> e, s;
  for (std::size_t i = 0; i < errors.size() && i < sigmas.size(); ++i) {
    if (std::isfinite(errors[i]) && std::isfinite(sigmas[i]) && sigmas[i] > 0.0) {
      e.push_back(errors[i]);
      s.push_back(sigmas[i]);
    }
  }
  ErrorStatistics r;
  r.runs = static_cast<int>(e.size());
  if (e.empty()) {
    r.mean_error = r.rms_error = r.spread = r.mean_sigma = r.rms_sigma = r.sigma_ratio = kNaN;
    r.within_1sigma = r.within_2sigma = r.nees = kNaN;
    r.nees_95 = r.sigma_ratio_95 = {kNaN, kNaN};
    return r;
  }
  const double n = static_cast<double>(e.size());
  double sum = 0.0, sum_sq = 0.0, sum_sigma = 0.0, sum_var = 0.0, sum_nees = 0.0;
  int in1 = 0, in2 = 0;
  for (std::size_t i = 0; i < e.size(); ++i) {
    sum += e[i];
    sum_sq += e[i] * e[i];
    sum_sigma += s[i];
    sum_var += s[i] * s[i];
    const double z = e[i] / s[i];
    sum_nees += z * z;
    in1 += std::abs(z) <= 1.0;
    in2 += std::abs(z) <= 2.0;
  }
  r.mean_error = sum / n;
  r.rms_error = std::sqrt(sum_sq / n);
  double dev = 0.0;  // two-pass sample variance (no cancellation for a large bias)
  for (double x : e) dev += (x - r.mean_error) * (x - r.mean_error);
  r.spread = e.size() > 1 ? std::sqrt(dev / (n - 1.0)) : kNaN;
  r.mean_sigma = sum_sigma / n;
  r.rms_sigma = std::sqrt(sum_var / n);
  r.sigma_ratio = e.size() > 1 ? r.rms_sigma / r.spread : kNaN;
  r.sigma_ratio_95 = SigmaRatioInterval(r.runs);
  r.within_1sigma = in1 / n;
  r.within_2sigma = in2 / n;
  r.nees = sum_nees / n;
  r.nees_95 = MeanNeesInterval(r.runs, 1);
  return r;
}

NeesStatistics ComputeNeesStatistics(const std::vector<double>& values, int dimension) {
  NeesStatistics r;
  r.dimension = dimension;
  double sum = 0.0;
  for (double v : values) {
    if (!std::isfinite(v)) continue;
    sum += v;
    ++r.runs;
  }
  r.mean = r.runs > 0 ? sum / r.runs : kNaN;
  r.bounds_95 = r.runs > 0 && dimension > 0 ? MeanNeesInterval(r.runs, dimension) : Interval{kNaN, kNaN};
  return r;
}

}  // namespace ldvcal::evaluation
