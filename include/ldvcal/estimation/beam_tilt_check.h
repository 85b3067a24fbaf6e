#pragma once
/// \file
/// The equal-beam-tilt check: what the LDV's own frequencies say about the difference of the two
/// beams' tilt errors, read from the direction of travel (docs/smoother.md §8.2).
///
/// Frames and signs as SPEC §2 and sensors/janus_ldv.h: Y_m forward along the direction of
/// travel, beam 1 fore at th1 = th_d + dth1 from Y_m, beam 2 aft at th2 = th_d + dth2; the half
/// difference is h = (dth1 - dth2) / 2 and the mean tilt th = th_d + (dth1 + dth2) / 2.
///
/// Why: with the LDV's velocity v_m = [0, v_y, v_z] in the beams' plane and gamma = atan(v_z / v_y)
/// its angle to Y_m, eqs. 8-9 give exactly
/// \f[ \phi := \arctan\frac{f_2 - f_1}{(f_1 + f_2)\tan\bar\theta} = h + \gamma , \f]
/// eq. 10's pitch change with the true mean tilt and the opposite sign. The vehicle travels over
/// the road along Y_m (SPEC §2): gamma, the jolts' and the heave's brief pitching of m away from
/// the road, averages to zero over a drive, so the mean of phi is h. An estimator that assumes
/// equal tilts (h = 0) cannot see h in its residuals: the beams' directions in the IMU frame
/// depend on the pitch misalignment p and h only through p - h (docs/smoother.md §8.2), and the
/// IMU frame is rigid with m. The mean of phi is the only place the drive shows h.

#include <limits>
#include <string>

#include "ldvcal/core/units.h"
#include "ldvcal/sensors/measurements.h"

namespace ldvcal {

/// Settings of CheckBeamTilts.
struct BeamTiltCheckOptions {
  /// Samples with a combined speed below this (m/s) are left out: near standstill the jolts'
  /// v_z / v_y is large and the LDV loses the ground; the jolts vanish at rest anyway.
  double min_speed_mps = 2.0;
  /// The standard error of the mean of phi is the scatter of this many means of consecutive
  /// blocks of samples (batch means: the jolts correlate neighbouring samples, a block of a
  /// 20th of a drive is minutes long). The test statistic is then Student's t with blocks - 1
  /// degrees of freedom.
  int blocks = 20;
  /// unequal = true when |h| exceeds both threshold_sigmas standard errors and
  /// min_half_difference_rad. 5: P(|t_19| > 5) = 8e-5, one false warning in ~12 000 drives with
  /// equal tilts, if gamma averages to zero.
  double threshold_sigmas = 5.0;
  /// 0.01 deg, SmootherOptions::max_observable_sigma_deg: a half difference below it moves the
  /// pitch by less than ldvcal calls an angle determined at all, and it covers the mean of gamma
  /// a drive leaves (paper-sim's 22-s acceleration pitches the body 0.15 deg for 0.7 % of the
  /// moving time: 0.001 deg).
  double min_half_difference_rad = 0.01 * kDegToRad;

  /// True when min_speed_mps >= 0, blocks >= 2 and both thresholds are finite and >= 0;
  /// otherwise says why in *why (may be null).
  bool IsValid(std::string* why) const;
};

/// The check's result.
struct BeamTiltCheck {
  /// False without per-beam frequencies (ldv.csv with v_mps) or with fewer than
  /// 10 x blocks usable samples: nothing is said about the tilts.
  bool available = false;
  int samples = 0;  ///< samples used (both beams with signal, speed >= min_speed_mps)
  /// Mean of phi: (dth1 - dth2) / 2 if the vehicle travels along Y_m on average, rad.
  double half_difference_rad = std::numeric_limits<double>::quiet_NaN();
  double sigma_rad = std::numeric_limits<double>::quiet_NaN();  ///< its standard error (batch means)
  bool unequal = false;  ///< the half difference passes both thresholds of the options
};

/// The check over the drive's LDV samples. `design_tilt_rad` is th_d; `mean_tilt_error_rad` the
/// estimated mean tilt error (tan th of the definition above; th_d alone scales h by
/// tan th_d / tan th, 4 % at a 0.7 deg tilt error). Throws InputError for invalid options.
BeamTiltCheck CheckBeamTilts(const LdvSeries& ldv, double wavelength_m, double design_tilt_rad,
                             double mean_tilt_error_rad, const BeamTiltCheckOptions& options = {});

/// The first sentence of the warning every method gives for an unequal check: "the beam tilt
/// errors look unequal: the LDV frequencies against the direction of travel give
/// (tilt_error_beam1 - tilt_error_beam2)/2 = H +- S deg (Z sigma; docs/smoother.md 8.2)".
std::string UnequalTiltsMessage(const BeamTiltCheck& check);

}  // namespace ldvcal
