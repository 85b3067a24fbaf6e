#include "ldvcal/sim/random.h"

#include <cmath>

#include "ldvcal/core/units.h"

namespace ldvcal::sim {

std::uint64_t StreamSeed(std::uint64_t seed, RandomStream stream) {
  // SplitMix64 finaliser applied to seed + stream * golden gamma (Steele et al. 2014).
  std::uint64_t z = seed + static_cast<std::uint64_t>(stream) * 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

RandomSource::RandomSource(std::uint64_t seed, RandomStream stream)
    : engine_(StreamSeed(seed, stream)) {}

double RandomSource::Uniform() {
  // The top 53 bits as a fraction: every double in [0, 1) on a 2^-53 grid, equally likely.
  return static_cast<double>(engine_() >> 11) * 0x1.0p-53;
}

double RandomSource::Normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double u1 = 1.0 - Uniform();  // (0, 1]: log(u1) is finite
  const double u2 = Uniform();
  const double radius = std::sqrt(-2.0 * std::log(u1));
  const double angle = 2.0 * kPi * u2;
  spare_ = radius * std::sin(angle);
  has_spare_ = true;
  return radius * std::cos(angle);
}

double GaussMarkov::Start(RandomSource& random) {
  value_ = sigma_ * random.Normal();
  return value_;
}

double GaussMarkov::Step(double dt_s, RandomSource& random) {
  if (dt_s != last_dt_s_) {
    last_dt_s_ = dt_s;
    phi_ = std::exp(-dt_s / tau_s_);
    gain_ = sigma_ * std::sqrt(-std::expm1(-2.0 * dt_s / tau_s_));  // 1 - phi^2 without cancellation
  }
  value_ = phi_ * value_ + gain_ * random.Normal();
  return value_;
}

}  // namespace ldvcal::sim
