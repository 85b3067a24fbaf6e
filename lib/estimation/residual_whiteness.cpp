// The whiteness test of a residual series (residual_whiteness.h, docs/smoother.md §9).
//
// Binning: sample k goes to bin b_k = b_{k-1} + round((t_k - t_{k-1}) / dt), dt the median
// spacing (anchored at the previous sample, so that a small error of dt from jittered times does
// not add up over the drive); two samples in one bin are averaged, a non-finite value leaves its
// bin empty. A gap longer than the longest lag used is shortened to that lag plus one bin: no
// pair at a used lag spans it either way. The lagged sums run over a dense grid (zeros where
// empty: a dot product per lag) while it is at most 8 n long, else sample by sample with two
// pointers; either way O(n) per lag.
//
// Autocorrelation with gaps: with y the binned values less their mean, K the grid length, n the
// number of occupied bins and N_m the number of pairs of occupied bins m apart,
//   rho_m = [ (1/N_m) sum_pairs y_k y_{k+m} ] (1 - m/K) / [ (1/n) sum_k y_k^2 ],
// the mean lagged product over the pairs present, with the usual biased estimator's taper
// (K - m)/K. Without gaps (N_m = K - m, n = K) this is exactly sum y_k y_{k+m} / sum y_k^2; with
// gaps the missing pairs neither shrink rho_m (as dividing by n would) nor inflate it.
//
// Effective sample size: tau = 1 + 2 sum_{m>=1} rho_m = -1 + 2 sum_k Gamma_k with
// Gamma_k = rho_{2k} + rho_{2k+1}, summed while Gamma_k > 0 (Geyer 1992, "initial positive
// sequence"; the Gamma_k of a stationary series are positive, the first non-positive one is
// noise) and while 2k+1 <= max_lag. n_eff = n / tau.

#include "ldvcal/estimation/residual_whiteness.h"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "ldvcal/core/error.h"

namespace ldvcal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// A grid longer than this many times the samples is walked sample by sample instead of densely.
constexpr std::int64_t kMaxDenseGridPerSample = 8;

double Median(std::vector<double> v) {
  const auto middle = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), middle, v.end());
  if (v.size() % 2 == 1) return *middle;
  return 0.5 * (*middle + *std::max_element(v.begin(), middle));
}

// Lagged sums over the occupied bins `bins` (strictly increasing) with values `y`.
class LaggedProducts {
 public:
  LaggedProducts(const std::vector<std::int64_t>& bins, const std::vector<double>& y)
      : bins_(bins), y_(y), grid_length_(bins.back() + 1) {
    const auto n = static_cast<std::int64_t>(bins.size());
    dense_ = grid_length_ <= kMaxDenseGridPerSample * n;
    gaps_ = grid_length_ != n;
    if (dense_) {
      dense_y_ = Eigen::VectorXd::Zero(grid_length_);
      if (gaps_) mask_ = Eigen::VectorXd::Zero(grid_length_);
      for (std::size_t i = 0; i < bins.size(); ++i) {
        dense_y_[bins[i]] = y[i];
        if (gaps_) mask_[bins[i]] = 1.0;
      }
    }
  }

  std::int64_t grid_length() const { return grid_length_; }

  // sum over pairs m bins apart of y_k y_{k+m}, and the number of pairs.
  void Sum(std::int64_t m, double* sum, std::int64_t* pairs) const {
    const std::int64_t length = grid_length_ - m;
    if (length <= 0) {
      *sum = 0.0;
      *pairs = 0;
      return;
    }
    if (dense_) {
      *sum = dense_y_.head(length).dot(dense_y_.tail(length));
      *pairs = gaps_ ? std::llround(mask_.head(length).dot(mask_.tail(length))) : length;
      return;
    }
    double s = 0.0;
    std::int64_t count = 0;
    std::size_t j = 0;
    for (std::size_t i = 0; i < bins_.size(); ++i) {
      const std::int64_t target = bins_[i] + m;
      while (j < bins_.size() && bins_[j] < target) ++j;
      if (j == bins_.size()) break;
      if (bins_[j] == target) {
        s += y_[i] * y_[j];
        ++count;
      }
    }
    *sum = s;
    *pairs = count;
  }

 private:
  const std::vector<std::int64_t>& bins_;
  const std::vector<double>& y_;
  std::int64_t grid_length_;
  bool dense_ = false;
  bool gaps_ = false;
  Eigen::VectorXd dense_y_;
  Eigen::VectorXd mask_;
};

}  // namespace

bool WhitenessOptions::IsValid(std::string* why) const {
  const auto fail = [why](const std::string& reason) {
    if (why != nullptr) *why = reason;
    return false;
  };
  for (double lag : lags_s) {
    if (!(std::isfinite(lag) && lag > 0.0)) return fail("lags_s must be finite and > 0");
  }
  if (!(std::isfinite(max_lag_s) && max_lag_s > 0.0)) return fail("max_lag_s must be finite and > 0");
  if (!(std::isfinite(optimism_threshold) && optimism_threshold >= 1.0)) {
    return fail("optimism_threshold must be finite and >= 1");
  }
  return true;
}

ResidualWhiteness TestWhiteness(const std::string& series, const std::vector<double>& time_s,
                                const std::vector<double>& values, const WhitenessOptions& options) {
  const std::string where = "TestWhiteness(" + series + "): ";
  std::string why;
  if (!options.IsValid(&why)) throw InputError(where + why);
  if (time_s.size() != values.size()) {
    throw InputError(where + std::to_string(time_s.size()) + " times for " + std::to_string(values.size()) +
                     " values");
  }
  for (std::size_t i = 0; i < time_s.size(); ++i) {
    if (!std::isfinite(time_s[i])) throw InputError(where + "time " + std::to_string(i) + " is not finite");
    if (i > 0 && !(time_s[i] > time_s[i - 1])) {
      throw InputError(where + "times not strictly increasing at sample " + std::to_string(i));
    }
  }

  ResidualWhiteness result;
  result.series = series;
  std::vector<double> spacing;
  spacing.reserve(time_s.size());
  for (std::size_t i = 1; i < time_s.size(); ++i) spacing.push_back(time_s[i] - time_s[i - 1]);
  const double dt = spacing.empty() ? 0.0 : Median(std::move(spacing));
  result.sample_interval_s = dt;

  // Bins span at most this many sample intervals (keeps every bin index exact in 64 bits).
  constexpr double kMaxSpanBins = 1e15;
  const double bins_per_s = dt > 0.0 ? 1.0 / dt : 0.0;
  const double span_bins = time_s.empty() ? 0.0 : (time_s.back() - time_s.front()) * bins_per_s;
  if (!(span_bins <= kMaxSpanBins)) {
    throw InputError(where + "the times span more than 1e15 median sample intervals");
  }
  // The reported lags in bins, at least one.
  std::vector<double> reported_bins;
  for (double lag : options.lags_s) {
    const double m = std::max(1.0, std::round(lag * bins_per_s));
    reported_bins.push_back(m);
    result.lags_s.push_back(dt > 0.0 ? m * dt : lag);
  }

  // Present samples, binned (averaged within a bin).
  std::vector<std::int64_t> bins;
  std::vector<double> y;
  std::vector<int> per_bin;
  // Each sample round(spacing / dt) bins after the one before it, so that a small error of the
  // median spacing (jittered times) does not add up over the drive.
  std::int64_t bin = 0;
  for (std::size_t i = 0; i < time_s.size(); ++i) {
    if (i > 0) bin += std::llround((time_s[i] - time_s[i - 1]) * bins_per_s);
    if (!std::isfinite(values[i])) continue;
    if (!bins.empty() && bins.back() == bin) {
      y.back() += values[i];
      ++per_bin.back();
    } else {
      bins.push_back(bin);
      y.push_back(values[i]);
      per_bin.push_back(1);
    }
  }
  for (std::size_t i = 0; i < y.size(); ++i) y[i] /= per_bin[i];
  const auto n = static_cast<std::int64_t>(bins.size());
  // From the first present sample on; no lag beyond the last one has a pair (and none of the
  // lags used need exceed it, which keeps each in 64 bits).
  if (!bins.empty()) {
    const std::int64_t first = bins.front();
    for (std::int64_t& b : bins) b -= first;
  }
  const double last_bin = bins.empty() ? 0.0 : static_cast<double>(bins.back());
  const auto sum_bins = static_cast<std::int64_t>(std::min(std::floor(options.max_lag_s * bins_per_s), last_bin));
  result.count = static_cast<int>(n);

  const auto trivially_white = [&result, n]() {
    result.autocorrelation.assign(result.lags_s.size(), kNaN);
    result.effective_sample_size = static_cast<double>(n);
    result.sigma_optimism_factor = 1.0;
    result.white = true;
    return result;
  };
  if (n < kMinWhitenessSamples) return trivially_white();

  // Mean removed; a constant series has no autocorrelation to speak of.
  double mean = 0.0;
  for (double v : y) mean += v;
  mean /= static_cast<double>(n);
  double lag0 = 0.0;
  for (double& v : y) {
    v -= mean;
    lag0 += v * v;
  }
  if (!(lag0 > 0.0)) return trivially_white();
  lag0 /= static_cast<double>(n);

  // Shorten the gaps that no used lag spans (keeps the grid O(n) for the dense walk).
  std::int64_t longest_lag = sum_bins;
  for (double m : reported_bins) {
    if (m <= last_bin) longest_lag = std::max(longest_lag, static_cast<std::int64_t>(m));
  }
  const std::int64_t longest_gap = longest_lag + 1;
  std::int64_t shift = 0;
  for (std::int64_t i = 1; i < n; ++i) {
    const std::int64_t gap = bins[i] + shift - bins[i - 1];  // bins[i - 1] already shifted
    if (gap > longest_gap) shift -= gap - longest_gap;
    bins[i] += shift;
  }
  const LaggedProducts products(bins, y);
  const double grid_length = static_cast<double>(products.grid_length());

  const auto rho = [&](std::int64_t m) {
    double sum = 0.0;
    std::int64_t pairs = 0;
    products.Sum(m, &sum, &pairs);
    if (pairs == 0) return kNaN;
    const double taper = 1.0 - static_cast<double>(m) / grid_length;
    return sum / static_cast<double>(pairs) * taper / lag0;
  };
  for (double m : reported_bins) {
    result.autocorrelation.push_back(m <= last_bin ? rho(static_cast<std::int64_t>(m)) : kNaN);
  }

  // Geyer's initial positive sequence; a lag without pairs counts as 0.
  double tau = -1.0;
  bool summed = false;
  for (std::int64_t k = 0; 2 * k + 1 <= sum_bins; ++k) {
    const double even = k == 0 ? 1.0 : rho(2 * k);
    const double odd = rho(2 * k + 1);
    const double gamma = (std::isnan(even) ? 0.0 : even) + (std::isnan(odd) ? 0.0 : odd);
    if (!(gamma > 0.0)) break;
    tau += 2.0 * gamma;
    summed = true;
  }
  if (!summed) tau = 1.0;  // max_lag_s shorter than one bin: nothing to sum, white by assumption
  const double n_double = static_cast<double>(n);
  result.effective_sample_size = tau > 1.0 ? n_double / tau : n_double;
  result.sigma_optimism_factor = std::max(1.0, std::sqrt(n_double / result.effective_sample_size));
  result.white = result.sigma_optimism_factor <= options.optimism_threshold;
  return result;
}

}  // namespace ldvcal
