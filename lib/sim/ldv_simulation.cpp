#include "ldvcal/sim/ldv_simulation.h"

#include <algorithm>
#include <cmath>

#include "ldvcal/geodesy/earth.h"
#include "ldvcal/sim/random.h"

namespace ldvcal::sim {

Eigen::Vector3d LdvVelocity_m(const KinematicState& state, const Eigen::Vector3d& lever_arm_b_m) {
  const Eigen::Vector3d omega_en_n = geodesy::TransportRate_n(
      state.position.lat_rad, state.position.height_m, state.v_n_mps);
  const Eigen::Vector3d omega_eb_b =
      state.omega_nb_b_radps + state.C_n_b.transpose() * omega_en_n;
  const Eigen::Vector3d v_ldv_n = state.v_n_mps + state.C_n_b * omega_eb_b.cross(lever_arm_b_m);
  return state.C_n_m.transpose() * v_ldv_n;
}

JanusBeams TrueBeams(const LdvScenario& ldv) {
  JanusBeams beams;
  beams.wavelength_m = ldv.wavelength_m;
  beams.tilt1_rad = ldv.design_tilt_rad + ldv.tilt_error_beam1_rad;
  beams.tilt2_rad = ldv.design_tilt_rad + ldv.tilt_error_beam2_rad;
  return beams;
}

Eigen::Vector2d IdealLdvFrequencies_hz(const KinematicState& state, const LdvScenario& ldv) {
  const Eigen::Vector3d v_m = LdvVelocity_m(state, ldv.lever_arm_b_m);
  if (std::hypot(v_m.y(), v_m.z()) < ldv.min_trackable_speed_mps) return Eigen::Vector2d::Zero();
  return DopplerFrequencies_hz(v_m, TrueBeams(ldv));
}

LdvSimulator::LdvSimulator(const LdvScenario& ldv, std::uint64_t seed)
    : ldv_(ldv),
      sigma_hz_(FrequencyNoise_hz(ldv.velocity_noise_mps, ldv.wavelength_m, ldv.design_tilt_rad)),
      noise_(seed, RandomStream::kLdvNoise),
      relative_noise_(seed, RandomStream::kLdvRelativeNoise),
      scale_noise_(seed, RandomStream::kLdvScaleWander),
      scale_(ldv.scale_wander_sigma, ldv.scale_wander_tau_s) {}

LdvSample LdvSimulator::FromIdeal(double time_s, const Eigen::Vector2d& ideal_hz) {
  const double n1 = noise_.Normal(), n2 = noise_.Normal();
  // Each process is drawn only where it is, so that without it the output is bit for bit the
  // white-noise-only one.
  Eigen::Vector2d f = ideal_hz;
  if (ldv_.scale_wander_sigma > 0.0) {
    const double s = scale_started_ ? scale_.Step(time_s - previous_time_s_, scale_noise_) : scale_.Start(scale_noise_);
    scale_started_ = true;
    previous_time_s_ = time_s;
    f *= 1.0 + s;
  }
  double m1 = 0.0, m2 = 0.0;
  const bool relative = ldv_.velocity_noise_rel > 0.0;
  if (relative) {
    m1 = relative_noise_.Normal();
    m2 = relative_noise_.Normal();
  }
  LdvSample sample;
  sample.time_s = time_s;
  if (ideal_hz[0] != 0.0 || ideal_hz[1] != 0.0) {
    double f1 = f[0] + sigma_hz_ * n1;
    double f2 = f[1] + sigma_hz_ * n2;
    if (relative) {
      f1 += ldv_.velocity_noise_rel * f[0] * m1;
      f2 += ldv_.velocity_noise_rel * f[1] * m2;
    }
    // Computed in double, rounded to storage precision once here (measurements.h).
    sample.f1_hz = static_cast<SampleScalar>(std::abs(f1));
    sample.f2_hz = static_cast<SampleScalar>(std::abs(f2));
  }
  return sample;
}

std::vector<bool> LdvDropoutPattern(const LdvDropouts& dropouts, double sample_rate_hz, std::size_t count,
                                    std::uint64_t seed) {
  std::vector<bool> lost(count, false);
  if (!(dropouts.fraction > 0.0)) return lost;
  RandomSource random(seed, RandomStream::kLdvDropouts);
  const double p = dropouts.fraction;
  const double burst_samples = dropouts.mean_burst_s * sample_rate_hz;
  if (!(burst_samples > 0.0)) {
    for (std::size_t i = 0; i < count; ++i) lost[i] = random.Uniform() < p;
    return lost;
  }
  const double recover = 1.0 / std::max(1.0, burst_samples);
  const double lose = std::min(1.0, recover * p / (1.0 - p));
  bool state = random.Uniform() < p;  // stationary start
  for (std::size_t i = 0; i < count; ++i) {
    if (i > 0) {
      const double u = random.Uniform();
      state = state ? !(u < recover) : u < lose;
    }
    lost[i] = state;
  }
  return lost;
}

std::size_t ApplyLdvDropouts(const LdvDropouts& dropouts, double sample_rate_hz, std::uint64_t seed,
                             LdvSeries* series) {
  const std::vector<bool> lost = LdvDropoutPattern(dropouts, sample_rate_hz, series->samples.size(), seed);
  std::size_t count = 0;
  std::vector<LdvSample> kept;
  kept.reserve(series->samples.size());
  for (std::size_t i = 0; i < lost.size(); ++i) {
    LdvSample sample = series->samples[i];
    if (lost[i]) {
      ++count;
      if (dropouts.mode == LdvDropoutMode::kMissing) continue;
      // SPEC §3's "no signal" in the series' own form (measurements.h: one mode's fields only).
      if (series->mode == LdvMode::kFrequencies) {
        sample.f1_hz = sample.f2_hz = 0.0F;
      } else {
        sample.speed_mps = 0.0F;
      }
    }
    kept.push_back(sample);
  }
  series->samples = std::move(kept);
  return count;
}

LdvSeries SimulateLdv(const Trajectory& trajectory, const std::vector<double>& times_s,
                      const LdvScenario& ldv, std::uint64_t seed) {
  LdvSimulator simulator(ldv, seed);
  LdvSeries series;
  series.mode = LdvMode::kFrequencies;
  series.samples.reserve(times_s.size());
  for (const double t : times_s) {
    series.samples.push_back(simulator.Measure(t, trajectory.At(t - ldv.time_offset_s)));
  }
  if (times_s.size() >= 2) {
    const double rate_hz = static_cast<double>(times_s.size() - 1) / (times_s.back() - times_s.front());
    ApplyLdvDropouts(ldv.dropouts, rate_hz, seed, &series);
  }
  return series;
}

}  // namespace ldvcal::sim
