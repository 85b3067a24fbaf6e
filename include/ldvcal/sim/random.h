#pragma once
/// \file
/// Reproducible random numbers for the simulators: one std::mt19937_64 stream per sensor (and
/// one for the drive's jolts), each seeded from the user's seed and the stream's identity, so
/// that a seed fixes the data, and changing one sensor's settings leaves the other sensors'
/// noise untouched. Uniform and normal variates are computed here from the engine's raw 64-bit
/// output (whose sequence the C++ standard fixes) rather than by std::*_distribution (whose
/// algorithms are implementation-defined), so the data are the same with every standard
/// library.

#include <cstdint>
#include <random>

namespace ldvcal::sim {

/// The independent random streams of a simulation.
enum class RandomStream : std::uint64_t {
  kImuBias = 1,     ///< turn-on bias draws
  kGyroNoise = 2,   ///< angle random walk
  kAccelNoise = 3,  ///< velocity random walk
  kLdvNoise = 4,    ///< Doppler frequency noise
  kGnssNoise = 5,   ///< DGPS position noise
  kJolts = 6,       ///< jolt frequencies and phases (seeded by the drive's own jolt seed)
  kGnssOutliers = 7,  ///< which DGPS epochs are outliers, and their displacements
  kLdvDropouts = 8,   ///< which LDV samples are lost
};

/// The seed of one stream: SplitMix64 (Steele, Lea & Flood 2014) of seed and stream, which
/// decorrelates nearby seeds before they reach the Mersenne Twister.
std::uint64_t StreamSeed(std::uint64_t seed, RandomStream stream);

/// Uniform and standard normal variates from one stream.
class RandomSource {
 public:
  RandomSource(std::uint64_t seed, RandomStream stream);
  /// Uniform on [0, 1) with 53 random bits.
  double Uniform();
  /// Standard normal N(0, 1), Box-Muller transform (Box & Muller 1958) of two uniforms.
  double Normal();

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace ldvcal::sim
