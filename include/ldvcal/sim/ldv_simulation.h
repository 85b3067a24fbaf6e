#pragma once
/// \file
/// The simulated Janus LDV (SPEC §2): the velocity over the ground of the LDV's own origin,
/// resolved in the LDV frame m, projected on each beam at its true tilt, as the two Doppler
/// frequencies f1 (fore) and f2 (aft) with white noise per beam.

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "ldvcal/sensors/janus_ldv.h"
#include "ldvcal/sensors/measurements.h"
#include "ldvcal/sim/random.h"
#include "ldvcal/sim/scenario.h"
#include "ldvcal/sim/trajectory.h"

namespace ldvcal::sim {

/// Ground velocity of the LDV origin at lever arm l_b, resolved in m:
/// v_m = C_n_m^T (v_n + C_n_b (omega_eb_b x l_b)), omega_eb_b = omega_nb_b + C_b_n omega_en_n
/// (Groves 2013 eq. 2.165 for the lever arm; the Earth rate does not move a point relative to
/// the Earth). m/s.
Eigen::Vector3d LdvVelocity_m(const KinematicState& state, const Eigen::Vector3d& lever_arm_b_m);

/// The true beam geometry: theta_d + tilt error per beam.
JanusBeams TrueBeams(const LdvScenario& ldv);

/// The noise-free output at `state`: DopplerFrequencies_hz of LdvVelocity_m with the true
/// beams, or (0, 0) when the speed in the beams' plane, |(v_y, v_z)|, is below
/// ldv.min_trackable_speed_mps (no trackable Doppler signal), Hz.
Eigen::Vector2d IdealLdvFrequencies_hz(const KinematicState& state, const LdvScenario& ldv);

/// The LDV's output, one sample at a time in time order. Each beam gets white noise of
/// FrequencyNoise_hz(velocity_noise, lambda, theta_d) (so the eq. 11 speed has 1-sigma
/// velocity_noise_mps) from the stream RandomStream::kLdvNoise, two draws per sample (also when
/// there is no signal, so the noise does not depend on the dropouts); a frequency is reported
/// as its magnitude, since a Doppler spectrum has no sign. Samples without signal stay exactly
/// (0, 0). Where the scenario has them, two error processes, each on its own stream and drawn
/// for every sample like the white noise:
/// - the scale wander s(t) (ldv.scale_wander_sigma, scale_wander_tau_s): a GaussMarkov,
///   stationary start at the first sample, one exact step per sample (the time since the
///   previous sample) from RandomStream::kLdvScaleWander; both beams f_i *= 1 + s(t);
/// - proportional noise (ldv.velocity_noise_rel): f_i += rel f_i N(0, 1), two draws per sample
///   (beam 1, beam 2) from RandomStream::kLdvRelativeNoise, on top of the white noise.
/// So the output is |f_i (1 + s) + sigma_f n_i + rel f_i (1 + s) m_i|.
class LdvSimulator {
 public:
  LdvSimulator(const LdvScenario& ldv, std::uint64_t seed);
  /// The sample stamped `time_s`, from the state it measures: the trajectory at
  /// time_s - ldv.time_offset_s (the caller evaluates it, so that it can share the state).
  LdvSample Measure(double time_s, const KinematicState& measured) {
    return FromIdeal(time_s, IdealLdvFrequencies_hz(measured, ldv_));
  }
  /// The same from the noise-free frequencies IdealLdvFrequencies_hz of that state.
  LdvSample FromIdeal(double time_s, const Eigen::Vector2d& ideal_hz);

 private:
  LdvScenario ldv_;
  double sigma_hz_;
  RandomSource noise_;
  RandomSource relative_noise_;
  RandomSource scale_noise_;
  GaussMarkov scale_;
  bool scale_started_ = false;
  double previous_time_s_ = 0.0;
};

/// Which of `count` samples at `sample_rate_hz` (Hz) `dropouts` loses: the two-state chain of
/// LdvDropouts from one uniform per sample of the stream RandomStream::kLdvDropouts (the first
/// sample's state drawn from the stationary distribution). With mean_burst_s = 0 each sample
/// is lost independently with probability fraction; otherwise, with L = mean_burst_s *
/// sample_rate_hz samples, a lost sample recovers with probability q = 1/L and a good one is
/// lost with probability r = q fraction / (1 - fraction), whose stationary share r / (r + q)
/// is fraction and whose burst lengths are geometric with mean L.
std::vector<bool> LdvDropoutPattern(const LdvDropouts& dropouts, double sample_rate_hz, std::size_t count,
                                    std::uint64_t seed);

/// Applies LdvDropoutPattern to `series`: a lost sample is removed (kMissing) or set to
/// f1 = f2 = 0 and speed 0 (kZero, SPEC §3's "no Doppler signal"). Returns the number lost.
std::size_t ApplyLdvDropouts(const LdvDropouts& dropouts, double sample_rate_hz, std::uint64_t seed,
                             LdvSeries* series);

/// LDV samples stamped at `times_s` (increasing), each measuring the motion at
/// time - ldv.time_offset_s (LdvSimulator), then ApplyLdvDropouts(ldv.dropouts) at the mean
/// rate of `times_s`.
LdvSeries SimulateLdv(const Trajectory& trajectory, const std::vector<double>& times_s,
                      const LdvScenario& ldv, std::uint64_t seed);

}  // namespace ldvcal::sim
