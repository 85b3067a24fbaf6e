#pragma once
/// \file
/// Sensor samples as the rest of ldvcal sees them, in SI units and radians, with times on the
/// dataset's common time base (seconds). IMU increments are in the IMU body frame b (X right,
/// Y forward, Z up; SPEC §2), after any axis permutation applied at load time.

#include <Eigen/Core>
#include <vector>

namespace ldvcal {

/// Storage precision of the samples (docs/file-formats.md §"Precision"). The IMU increments and
/// the LDV values are stored in single precision, the times in double; every computation converts
/// at the point of use (`.cast<double>()`, `static_cast<double>`) and runs in double. Why float
/// is enough: its relative rounding is <= 2^-24 ~ 6e-8 of the value, far finer than a real
/// sensor's output quantum (ring-laser gyro ~1 urad a pulse, accelerometer ~1e-5 m/s a pulse):
/// a 10-ms angle increment of 3e-3 rad keeps ~2e-10 rad, a velocity increment of 0.1 m/s keeps
/// ~6e-9 m/s. Rounded the same way every sample (a constant signal) it is a scale error
/// <= 0.06 ppm, far below the 5-60 ppm scale factors and 10 ug bias instability ldvcal models;
/// as a random error, in a 0.3 rad/s turn, an angle random walk of ~2.3e-6 deg/sqrt(h), 200x
/// below the paper's gyro (5e-4 deg/sqrt(h); on a straight far less; tests/sensors).
/// A Doppler frequency of ~25 MHz keeps ~2 Hz, a relative 6e-8 of the speed (beam tilt effect
/// <= 1e-8 rad). Times stay double: 10 h in float would keep only ~2 ms.
/// Single precision shrinks the largest item of a long drive's memory (56 -> 32 bytes per
/// ImuSample, 32 -> 24 per LdvSample, and 16 with LdvSample's union below; docs/smoother.md §9).
using SampleScalar = float;
using SampleVector3 = Eigen::Matrix<SampleScalar, 3, 1>;

/// The bound of the storage rounding relative to the value: half a unit in the last place of a
/// float, 2^-24 (round to nearest).
inline constexpr double kSampleRelativeRounding = 1.0 / 16777216.0;

/// One IMU output: angle and velocity increments over (previous time, time_s].
struct ImuSample {
  double time_s = 0.0;
  SampleVector3 dtheta_b_rad = SampleVector3::Zero();  ///< integral of omega_ib_b (float storage)
  SampleVector3 dvel_b_mps = SampleVector3::Zero();    ///< integral of f_ib_b (float storage)
};

/// An ImuSample in double precision, the form computations work on: a bias-corrected sample
/// (alignment, the filter) stays in double instead of being rounded to storage precision again.
struct ImuSampleDouble {
  double time_s = 0.0;
  Eigen::Vector3d dtheta_b_rad = Eigen::Vector3d::Zero();  ///< integral of omega_ib_b
  Eigen::Vector3d dvel_b_mps = Eigen::Vector3d::Zero();    ///< integral of f_ib_b
};

/// The stored sample widened to double (exact: every float is a double).
inline ImuSampleDouble ToDouble(const ImuSample& sample) {
  return {sample.time_s, sample.dtheta_b_rad.cast<double>(), sample.dvel_b_mps.cast<double>()};
}

/// The sample rounded to storage precision (round to nearest, once): what the simulator stores.
inline ImuSample ToStorage(const ImuSampleDouble& sample) {
  return {sample.time_s, sample.dtheta_b_rad.cast<SampleScalar>(), sample.dvel_b_mps.cast<SampleScalar>()};
}
inline std::vector<ImuSample> ToStorage(const std::vector<ImuSampleDouble>& samples) {
  std::vector<ImuSample> stored;
  stored.reserve(samples.size());
  for (const ImuSampleDouble& s : samples) stored.push_back(ToStorage(s));
  return stored;
}

/// How the LDV file gives its measurement.
enum class LdvMode {
  kFrequencies,    ///< raw Janus Doppler frequencies f1 (fore), f2 (aft)
  kCombinedSpeed,  ///< already combined forward speed (`v_mps` column)
};

/// One LDV output at an instant. In kFrequencies mode f1_hz/f2_hz hold the data and 0 means
/// "no Doppler signal" (standing still or the beam lost the ground); in kCombinedSpeed mode
/// speed_mps holds it.
/// The values are stored as float (see SampleScalar above); the time as double.
/// speed_mps shares f1_hz's storage: a sample holds the field(s) of LdvSeries::mode only, and
/// code reads only those (the other mode's member is undefined behaviour, and a wrong value).
/// 16 bytes instead of 24: 29 MB less on a 10-h drive at 100 Hz (3.6 M samples).
struct LdvSample {
  double time_s = 0.0;
  union {
    SampleScalar f1_hz = 0.0F;  ///< kFrequencies: fore beam's Doppler frequency (Hz)
    SampleScalar speed_mps;     ///< kCombinedSpeed: combined forward speed (m/s)
  };
  SampleScalar f2_hz = 0.0F;  ///< kFrequencies: aft beam's Doppler frequency (Hz)
};
static_assert(sizeof(LdvSample) == 16, "LdvSample: a double and two floats, the memory of a long drive");

struct LdvSeries {
  LdvMode mode = LdvMode::kFrequencies;
  std::vector<LdvSample> samples;
};

/// DGPS antenna position with its 1-sigma per ENU axis.
struct GnssSample {
  double time_s = 0.0;
  double lat_rad = 0.0;
  double lon_rad = 0.0;
  double height_m = 0.0;
  Eigen::Vector3d sigma_enu_m = Eigen::Vector3d::Constant(0.5);
};

/// The IMU's true state (simulation only; truth.csv).
struct TruthSample {
  double time_s = 0.0;
  double lat_rad = 0.0;
  double lon_rad = 0.0;
  double height_m = 0.0;
  Eigen::Vector3d v_n_mps = Eigen::Vector3d::Zero();  ///< ENU ground velocity of the IMU
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rad = 0.0;
};

}  // namespace ldvcal
