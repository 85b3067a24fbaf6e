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
  kGnssMarkov = 9,        ///< time-correlated (Gauss-Markov) DGPS error, E, N, U per epoch
  kGyroBiasWander = 10,   ///< gyro bias instability, x, y, z per IMU sample
  kAccelBiasWander = 11,  ///< accelerometer bias instability, x, y, z per IMU sample
  kImuScaleFactor = 12,   ///< scale-factor draws, gyro x, y, z then accelerometer x, y, z
  kLdvRelativeNoise = 13, ///< per-beam noise proportional to the frequency, two per sample
  kLdvScaleWander = 14,   ///< the LDV scale's wander (wavelength with temperature), one per sample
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

/// A first-order Gauss-Markov process x' = -x / tau + w, sampled exactly (Brown & Hwang,
/// Introduction to Random Signals and Applied Kalman Filtering): over a step dt,
/// \f$x_{k+1} = \phi x_k + \sigma \sqrt{1 - \phi^2}\, w_k,\ \phi = e^{-dt/\tau}\f$, with
/// \f$w_k \sim N(0, 1)\f$; the first value is drawn from the stationary N(0, sigma^2), so the
/// process is stationary from its first sample: variance sigma^2, correlation phi^k at lag k.
/// The normals come from the caller's RandomSource (one per value).
class GaussMarkov {
 public:
  /// sigma: stationary 1-sigma (any unit); tau_s > 0: correlation time, s.
  GaussMarkov(double sigma, double tau_s) : sigma_(sigma), tau_s_(tau_s) {}
  /// The first value, from N(0, sigma^2).
  double Start(RandomSource& random);
  /// The value dt_s (>= 0) after the previous one.
  double Step(double dt_s, RandomSource& random);
  double value() const { return value_; }

 private:
  double sigma_;
  double tau_s_;
  double value_ = 0.0;
  double last_dt_s_ = -1.0;  // the step whose phi and gain are cached
  double phi_ = 0.0;
  double gain_ = 0.0;        // sigma sqrt(1 - phi^2)
};

}  // namespace ldvcal::sim
