#include "ldvcal/evaluation/consistency.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ldvcal::evaluation {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Relative accuracy of the series and continued fraction (Press et al. 2007 §6.2 use ~eps).
constexpr double kGammaEps = 1e-15;
constexpr int kGammaMaxIterations = 10000;

// P(a, x) by the series gamma(a, x) = e^-x x^a sum_n x^n / (a (a+1) ... (a+n)), for x < a + 1.
double GammaSeries(double a, double x) {
  double term = 1.0 / a, sum = term;
  for (int n = 1; n < kGammaMaxIterations; ++n) {
    term *= x / (a + n);
    sum += term;
    if (std::abs(term) < std::abs(sum) * kGammaEps) break;
  }
  return sum * std::exp(-x + a * std::log(x) - std::lgamma(a));
}

// Q(a, x) = 1 - P(a, x) by its continued fraction (modified Lentz), for x >= a + 1.
double GammaContinuedFraction(double a, double x) {
  constexpr double kTiny = std::numeric_limits<double>::min() / kGammaEps;
  double b = x + 1.0 - a, c = 1.0 / kTiny, d = 1.0 / b, h = d;
  for (int i = 1; i < kGammaMaxIterations; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < kTiny) d = kTiny;
    c = b + an / c;
    if (std::abs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < kGammaEps) break;
  }
  return std::exp(-x + a * std::log(x) - std::lgamma(a)) * h;
}

}  // namespace

double RegularizedLowerGamma(double a, double x) {
  if (!(a > 0.0) || !(x >= 0.0)) return kNaN;
  if (x == 0.0) return 0.0;
  if (std::isinf(x)) return 1.0;
  return x < a + 1.0 ? GammaSeries(a, x) : 1.0 - GammaContinuedFraction(a, x);
}

double ChiSquareCdf(double x, double dof) { return RegularizedLowerGamma(0.5 * dof, 0.5 * x); }

double ChiSquareQuantile(double p, double dof) {
  if (!(p > 0.0 && p < 1.0) || !(dof > 0.0)) return kNaN;
  // Bracket: the CDF is increasing; grow the upper end from the mean until it passes p.
  double lo = 0.0, hi = std::max(1.0, dof);
  while (ChiSquareCdf(hi, dof) < p) {
    lo = hi;
    hi *= 2.0;
  }
  // Bisection to a relative 1e-12 (at most ~100 halvings of a bracket within [0, 2^k dof]).
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (ChiSquareCdf(mid, dof) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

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
