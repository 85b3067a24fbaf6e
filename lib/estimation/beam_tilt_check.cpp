#include "ldvcal/estimation/beam_tilt_check.h"

#include <cmath>
#include <cstdio>
#include <vector>

#include "ldvcal/core/error.h"

namespace ldvcal {

bool BeamTiltCheckOptions::IsValid(std::string* why) const {
  const auto fail = [why](const std::string& reason) {
    if (why != nullptr) *why = reason;
    return false;
  };
  if (!(std::isfinite(min_speed_mps) && min_speed_mps >= 0.0)) return fail("min_speed_mps must be finite and >= 0");
  if (blocks < 2) return fail("blocks must be >= 2");
  if (!(std::isfinite(threshold_sigmas) && threshold_sigmas >= 0.0)) {
    return fail("threshold_sigmas must be finite and >= 0");
  }
  if (!(std::isfinite(min_half_difference_rad) && min_half_difference_rad >= 0.0)) {
    return fail("min_half_difference_rad must be finite and >= 0");
  }
  return true;
}

BeamTiltCheck CheckBeamTilts(const LdvSeries& ldv, double wavelength_m, double design_tilt_rad,
                             double mean_tilt_error_rad, const BeamTiltCheckOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("CheckBeamTilts: " + why);
  BeamTiltCheck check;
  if (ldv.mode != LdvMode::kFrequencies) return check;
  const double tan_mean_tilt = std::tan(design_tilt_rad + mean_tilt_error_rad);
  // Combined speed lambda (f1 + f2) / (4 cos th_d) (eq. 11 without its cos Delta theta'), only
  // to leave out the slow samples: f1 + f2 >= min_speed 4 cos th_d / lambda.
  const double min_sum_hz = options.min_speed_mps * 4.0 * std::cos(design_tilt_rad) / wavelength_m;
  std::vector<double> phi;
  phi.reserve(ldv.samples.size());
  for (const LdvSample& s : ldv.samples) {
    // f = 0: no Doppler signal on that beam (SPEC §3), not a measurement.
    if (!(s.f1_hz > 0.0 && s.f2_hz > 0.0)) continue;
    const double f1_hz = static_cast<double>(s.f1_hz), f2_hz = static_cast<double>(s.f2_hz);
    const double sum = f1_hz + f2_hz;
    if (!(sum >= min_sum_hz) || !std::isfinite(sum)) continue;
    phi.push_back(std::atan((f2_hz - f1_hz) / (sum * tan_mean_tilt)));
  }
  const int n = static_cast<int>(phi.size());
  check.samples = n;
  // Each block should hold enough samples for its mean to be near-Gaussian.
  constexpr int kMinSamplesPerBlock = 10;
  if (n < kMinSamplesPerBlock * options.blocks) return check;
  // Batch means: blocks of consecutive samples (the first n % blocks blocks one sample longer).
  std::vector<double> block_mean(options.blocks, 0.0);
  double total = 0.0;
  int begin = 0;
  for (int b = 0; b < options.blocks; ++b) {
    const int size = n / options.blocks + (b < n % options.blocks ? 1 : 0);
    double sum = 0.0;
    for (int i = begin; i < begin + size; ++i) sum += phi[i];
    total += sum;
    block_mean[b] = sum / size;
    begin += size;
  }
  const double mean = total / n;
  double ss = 0.0;
  for (double m : block_mean) ss += (m - mean) * (m - mean);
  // The blocks differ in size by at most one sample: their means weigh alike to 1/(n/blocks).
  check.available = true;
  check.half_difference_rad = mean;
  check.sigma_rad = std::sqrt(ss / (options.blocks - 1) / options.blocks);
  check.unequal = std::abs(mean) > options.threshold_sigmas * check.sigma_rad &&
                  std::abs(mean) > options.min_half_difference_rad;
  return check;
}

std::string UnequalTiltsMessage(const BeamTiltCheck& check) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "the beam tilt errors look unequal: the LDV frequencies against the direction of travel give "
                "(tilt_error_beam1 - tilt_error_beam2)/2 = %.4g +- %.2g deg (%.0f sigma; docs/smoother.md 8.2)",
                check.half_difference_rad * kRadToDeg, check.sigma_rad * kRadToDeg,
                std::abs(check.half_difference_rad) / check.sigma_rad);
  return buf;
}

}  // namespace ldvcal
