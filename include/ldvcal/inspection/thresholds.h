#pragma once
/// \file
/// Every threshold of the dataset checks (inspect.h), with its reason. docs/inspect.md lists
/// them by check. Rates and angles in SI (rad, rad/s), times in s, ratios dimensionless.
/// Where a threshold scales with a declared noise figure of dataset.yaml, the constant is the
/// multiple of that figure.

#include "ldvcal/core/units.h"

namespace ldvcal::inspection {

// --- Common ----------------------------------------------------------------------------------
/// Multiple of a declared 1-sigma figure (bias, noise) beyond which a measured value is not
/// explained by it: a Gaussian exceeds 5 sigma with probability 6e-7.
inline constexpr double kSigmaMultiple = 5.0;
/// A ratio is read as a unit confusion (degrees for radians, g for m/s^2, kHz for Hz ...) when
/// it lies within this fraction of the confusion's factor: the largest sensor errors of a
/// navigation-grade system (a 5 deg tilt error is 24 % on the LDV) stay far from every such
/// factor, which are all >= 2 or <= 1/2 apart from each other.
inline constexpr double kUnitFactorTolerance = 0.25;
/// Length of the grid bins the IMU, LDV and DGPS are averaged into for the motion checks, s.
/// 0.05 s resolves a 0.1 s time offset and is five IMU samples at 100 Hz.
inline constexpr double kGridStep_s = 0.05;
/// Most grid bins (about 180 bytes each while the grid is built): a drive longer than 13.9 h
/// (or time_s not in seconds) gets coarser bins instead of gigabytes.
inline constexpr int kMaxGridBins = 1000000;
/// The vehicle is taken to move where the DGPS horizontal speed over +-2.5 s exceeds this, m/s,
/// and kSigmaMultiple times that speed's noise (sqrt(2) sigma / 5 s: 0.14 m/s for a 0.5 m
/// DGPS), so that a standing vehicle never reaches it and a slow start is seen within seconds.
inline constexpr double kMovingSpeed_mps = 1.0;
/// Speed above which LDV ratios and the DGPS course are used, m/s: below it the DGPS course
/// noise (sigma_v / v) and the LDV's relative noise grow without bound.
inline constexpr double kMinRatioSpeed_mps = 3.0;

// --- Coverage --------------------------------------------------------------------------------
/// An interval longer than this multiple of a sensor's median interval is a gap (a logger
/// jitters by far less than half a period).
inline constexpr double kGapFactor = 1.5;
/// A DGPS gap longer than this is reported (an outage): the INS alone drifts by metres in a
/// minute, and 10 s is 100 fixes of a 10 Hz receiver, s.
inline constexpr double kMaxGnssGap_s = 10.0;
/// An IMU gap longer than this is reported: increments lost, or an interval the mechanization
/// integrates as one step, s.
inline constexpr double kMaxImuGap_s = 0.1;
/// An LDV or DGPS file should span at least this share of the IMU's time span; less leaves
/// part of the drive without the reference.
inline constexpr double kMinCoverageFraction = 0.9;
/// Sensor rates outside these bounds cannot be a strapdown IMU's (Hz): time_s not in seconds?
inline constexpr double kMinImuRate_hz = 10.0;
inline constexpr double kMaxImuRate_hz = 10000.0;

// --- At rest ---------------------------------------------------------------------------------
/// The static window must hold at least this long a rest for the at-rest checks, s: 5 s of a
/// navigation-grade gyro resolves the Earth's rate to a few per cent.
inline constexpr double kMinRestDuration_s = 5.0;
/// The mean rotation rate at rest is an error when it is this many times the Earth's rate (or
/// below its inverse) and the declared gyro bias cannot explain it: a gyro that cannot sense
/// the Earth's rate has no business calibrating a heading to 0.01 deg, and a 10x excess is no
/// bias of a navigation-grade gyro.
inline constexpr double kMaxRateRatio = 10.0;
/// The specific force at rest is an error when its magnitude differs from normal gravity by
/// more than this fraction: 5 % is 50 mg, no accelerometer worth using here has such a bias.
inline constexpr double kMaxGravityError = 0.05;
/// Allowance for the local gravity anomaly and deflection (real gravity minus the WGS-84 normal
/// gravity stays below about 0.03 %; taken with a margin), as a fraction of g.
inline constexpr double kGravityAnomalyFraction = 1.0e-3;
/// Tilt of the IMU's Z axis from the vertical at rest: a vehicle parked on a 20 % grade with
/// its IMU mounted a few degrees off level stays below 15 deg (warning above); beyond 45 deg
/// the vertical is another axis, so the declared axes are wrong (error).
inline constexpr double kMaxRestTiltWarning_rad = 15.0 * kDegToRad;
inline constexpr double kMaxRestTiltError_rad = 45.0 * kDegToRad;
/// Allowance on the Earth-rate elevation against the latitude beyond the declared bias, rad.
inline constexpr double kLatitudeSlack_rad = 2.0 * kDegToRad;

// --- Motion (IMU against the LDV / DGPS) -----------------------------------------------------
/// The direction in the body X-Y plane along which the IMU senses the vehicle's speed changes
/// must be +Y (RFU forward) within these angles: a mount heading within 15 deg of the vehicle's
/// is expected (warning beyond), 45 deg means another axis (error).
inline constexpr double kMaxForwardAxisWarning_rad = 15.0 * kDegToRad;
inline constexpr double kMaxForwardAxisError_rad = 45.0 * kDegToRad;
/// Least along-track acceleration "energy" integral(a^2 dt) for the axis and time-offset checks,
/// m^2/s^3: 1 m/s^2 held for 5 s, a single start from rest.
inline constexpr double kMinAccelEnergy_m2ps3 = 5.0;
/// Least heading change turned while moving, rad, for the yaw-rate and lever-arm checks: a
/// 30 deg turn.
inline constexpr double kMinTurn_rad = 30.0 * kDegToRad;
/// The gyro's yaw against the DGPS course: gain within 1 +- this (ok; a scale error of 20 % is
/// no gyro's), an error when its sign is wrong (gain < 0).
inline constexpr double kYawGainTolerance = 0.2;

// --- LDV -------------------------------------------------------------------------------------
/// The LDV speed over the DGPS speed, read as a beam tilt error of the declared geometry: up to
/// 4 deg is a tilt error the calibration estimates (the paper's is 1 deg, the stress scenario's
/// 3 deg); beyond it a warning; beyond 6 deg (or an impossible ratio) the wavelength, design
/// tilt or frequency unit is wrong (error).
inline constexpr double kMaxTiltErrorWarning_rad = 4.0 * kDegToRad;
inline constexpr double kMaxTiltErrorError_rad = 6.0 * kDegToRad;
/// Share of the moving time without a usable LDV sample (row missing, or either beam 0) above
/// which a warning is given: the calibration loses that share of its LDV information.
inline constexpr double kMaxDropoutFraction = 0.05;
/// Beam order: the pitch term of the Janus pair (paper eq. 10) against the IMU's pitch, both
/// high-passed. Decided only where their correlation exceeds this in magnitude (below it the
/// drive has too little pitch motion, e.g. no jolts).
inline constexpr double kMinBeamCorrelation = 0.3;
/// Width of the moving average removed to high-pass the pitch signals, s: longer than the
/// body's 1-1.5 Hz pitch modes, shorter than grade changes.
inline constexpr double kPitchHighPass_s = 2.0;
/// Time offsets: searched within +- this lag, s.
inline constexpr double kMaxSearchLag_s = 3.0;
/// A time offset is decided only where the normalised cross-correlation peak exceeds this.
inline constexpr double kMinLagCorrelation = 0.5;
/// A time offset beyond this is a warning (the smoother's estimate.ldv_time_offset handles it),
/// beyond the second an error (the time bases are not aligned), s.
inline constexpr double kTimeOffsetWarning_s = 0.1;
inline constexpr double kTimeOffsetError_s = 0.5;
/// Smoothing (moving average, applied twice) of the accelerations compared, s: 2 s takes the
/// body's 1-1.5 Hz pitch and heave modes out (to 2 %), which otherwise reach the LDV through
/// its lever arm and the IMU through gravity with opposite signs and dominate the correlation.
inline constexpr double kAccelSmoothing_s = 2.0;

// --- DGPS ------------------------------------------------------------------------------------
/// DGPS scatter at rest, and the track noise, against the declared sigma: a ratio above this is
/// a warning (sigma optimistic), below its inverse too (sigma pessimistic). A first-order
/// Gauss-Markov part with a correlation time of a few minutes lowers the scatter in a 13-min
/// window by less than half.
inline constexpr double kMaxSigmaRatio = 3.0;
/// Least fixes at rest for the scatter check.
inline constexpr int kMinRestFixes = 20;
/// A fix off the track by more than this (normalised by its sigma) is an outlier ...
inline constexpr double kOutlierSigma = 8.0;
/// ... and a warning is given above this share of such fixes (white Gaussian noise gives
/// 1e-15; a few are the smoother's robust loss's job).
inline constexpr double kMaxOutlierFraction = 1.0e-3;
/// International feet per metre: heights in feet are 3.28 times their metres.
inline constexpr double kFeetPerMetre = 1.0 / 0.3048;
/// The heights' gain against the vertical speed the IMU pitch gives is decided where its
/// 1-sigma is below this.
inline constexpr double kMaxHeightGainSigma = 0.2;
/// ... and where the vertical speed the IMU's pitch gives varies by at least this RMS, m/s (a
/// 1 % grade change at 15 m/s): below it the body's squat and jolts, which move the IMU's pitch
/// but not the antenna's height, dominate and pull the gain towards 0.
inline constexpr double kMinPitchSpeedRms_mps = 0.15;
/// Heights outside this range are implausible for a road vehicle, m.
inline constexpr double kMinHeight_m = -500.0;
inline constexpr double kMaxHeight_m = 6000.0;
/// A declared lever arm longer than this is not a car's, m (mm entered as m?).
inline constexpr double kMaxLeverArm_m = 10.0;
/// The DGPS lever arm's forward component seen in turns is decided where its 1-sigma is below
/// this, m, and reported where it differs from the declared one by more than kSigmaMultiple
/// sigma and this, m (side slip of a real car in a turn biases it by centimetres).
inline constexpr double kMaxLeverArmSigma_m = 0.2;
inline constexpr double kMinLeverArmDifference_m = 0.5;

// --- Static window ---------------------------------------------------------------------------
/// Share of dataset.yaml's alignment window that the stops found in the data must cover; less
/// is a warning (the window holds motion, or the IMU data are not those of a standing vehicle).
inline constexpr double kMinStaticCoverage = 0.9;
/// Share of the LDV samples in the alignment window with a Doppler signal (a moving vehicle)
/// above which the window is an error: the alignment would run on a moving vehicle.
inline constexpr double kMaxStaticLdvSignalFraction = 0.05;

}  // namespace ldvcal::inspection
