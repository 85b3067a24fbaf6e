#include "ldvcal/sim/scenario.h"

#include <array>
#include <cmath>

namespace ldvcal::sim {
namespace {

// The authors' laboratory, NUDT, Changsha (paper affiliation): about 28.2 N, 113.0 E; the city
// lies some 50 m above sea level, taken here as the ellipsoidal height (docs/scenarios.md).
constexpr double kNudtLatitude_deg = 28.2;
constexpr double kNudtLongitude_deg = 113.0;
constexpr double kNudtHeight_m = 50.0;

// Quasi-static body attitude of a passenger car: squat/dive of 1.5 deg per g of acceleration,
// roll of 4 deg per g of lateral acceleration (soft passenger-car suspensions; docs/scenarios.md).
constexpr double kPitchGradient_deg_per_g = 1.5;
constexpr double kRollGradient_deg_per_g = 4.0;

DriveSegment Stop(double duration_s) {
  DriveSegment s;
  s.type = SegmentType::kStop;
  s.duration_s = duration_s;
  return s;
}

DriveSegment CruiseFor(double duration_s) {
  DriveSegment s;
  s.type = SegmentType::kCruise;
  s.duration_s = duration_s;
  return s;
}

DriveSegment CruiseDistance(double distance_m) {
  DriveSegment s;
  s.type = SegmentType::kCruise;
  s.distance_m = distance_m;
  return s;
}

DriveSegment Speed(double to_mps, double accel_mps2, double ramp_s) {
  DriveSegment s;
  s.type = SegmentType::kSpeed;
  s.speed_mps = to_mps;
  s.accel_mps2 = accel_mps2;
  s.ramp_s = ramp_s;
  return s;
}

DriveSegment Turn(double angle_deg, double rate_dps, double ramp_s) {
  DriveSegment s;
  s.type = SegmentType::kTurn;
  s.angle_rad = angle_deg * kDegToRad;
  s.yaw_rate_radps = rate_dps * kDegToRad;
  s.ramp_s = ramp_s;
  return s;
}

BodyResponse PassengerCar() {
  BodyResponse body;
  body.pitch_per_accel_rad_per_mps2 = kPitchGradient_deg_per_g * kDegToRad / kStandardGravity_mps2;
  body.roll_per_lateral_accel_rad_per_mps2 = kRollGradient_deg_per_g * kDegToRad / kStandardGravity_mps2;
  return body;
}

// paper-drive: one leg out from the campus to the far end of the route, and one back over the
// same roads; `waits` are the stops at gates and traffic lights, in order.
void LegOut(std::vector<DriveSegment>& d, const double* waits) {
  // Campus roads, then the gate.
  d.push_back(Speed(5, 0.8, 2));
  d.push_back(CruiseDistance(1460));
  d.push_back(Speed(0, 1.2, 2));
  d.push_back(Stop(waits[0]));
  // Right onto the avenue east, traffic light.
  d.push_back(Speed(8, 1, 2));
  d.push_back(CruiseDistance(400));
  d.push_back(Speed(5, 1.5, 1.5));
  d.push_back(Turn(-90, 15, 2));
  d.push_back(Speed(11, 1, 2));
  d.push_back(CruiseDistance(1700));
  d.push_back(Speed(0, 1.5, 2));
  d.push_back(Stop(waits[1]));
  // Arterial road with a gentle S-bend, stop at a junction.
  d.push_back(Speed(13, 1, 2));
  d.push_back(CruiseDistance(2600));
  d.push_back(Turn(40, 4, 3));
  d.push_back(CruiseDistance(1500));
  d.push_back(Turn(-40, 4, 3));
  d.push_back(CruiseDistance(1200));
  d.push_back(Speed(0, 1.5, 2));
  d.push_back(Stop(waits[2]));
  // Left onto a suburban road north, one more light.
  d.push_back(Speed(6, 1.2, 2));
  d.push_back(Turn(90, 12, 2));
  d.push_back(Speed(10, 1, 2));
  d.push_back(CruiseDistance(2400));
  d.push_back(Speed(0, 1.5, 2));
  d.push_back(Stop(waits[3]));
  // To the far end and a U-turn.
  d.push_back(Speed(8, 1, 2));
  d.push_back(CruiseDistance(1560));
  d.push_back(Speed(3, 1.2, 2));
  d.push_back(Turn(180, 18, 2));
}

void LegBack(std::vector<DriveSegment>& d, const double* waits) {
  d.push_back(Speed(8, 1, 2));
  d.push_back(CruiseDistance(1560));
  d.push_back(Speed(0, 1.5, 2));
  d.push_back(Stop(waits[0]));
  d.push_back(Speed(10, 1, 2));
  d.push_back(CruiseDistance(2400));
  d.push_back(Speed(6, 1.5, 2));
  d.push_back(Turn(-90, 12, 2));
  d.push_back(Speed(0, 1.2, 2));
  d.push_back(Stop(waits[1]));
  d.push_back(Speed(13, 1, 2));
  d.push_back(CruiseDistance(1200));
  d.push_back(Turn(40, 4, 3));
  d.push_back(CruiseDistance(1500));
  d.push_back(Turn(-40, 4, 3));
  d.push_back(CruiseDistance(2600));
  d.push_back(Speed(0, 1.5, 2));
  d.push_back(Stop(waits[2]));
  d.push_back(Speed(11, 1, 2));
  d.push_back(CruiseDistance(1700));
  d.push_back(Speed(5, 1.5, 1.5));
  d.push_back(Turn(90, 15, 2));
  d.push_back(Speed(8, 1, 2));
  d.push_back(CruiseDistance(400));
  d.push_back(Speed(0, 1.2, 2));
  d.push_back(Stop(waits[3]));
  d.push_back(Speed(5, 0.8, 2));
  d.push_back(CruiseDistance(1460));
}

// paper-drive road grade: at_m, grade (%), transition length (m). A few gentle hills on each
// outward leg, mirrored (reversed, negated) on the way back, so that each round closes in height.
constexpr std::array<std::array<double, 3>, 24> kPaperDriveGrades = {{
    {3000, 1.5, 200},    {4400, -1, 200},     {6000, 0, 150},      {8500, 0.8, 150},
    {10000, -0.5, 150},  {11500, 0, 150},     {16030.4, 0.5, 150}, {17530.4, -0.8, 150},
    {19030.4, 0, 150},   {21530.4, 1, 150},   {23080.4, -1.5, 200}, {24480.4, 0, 200},
    {30721.5, 1.5, 200}, {32121.5, -1, 200},  {33721.5, 0, 150},   {36221.5, 0.8, 150},
    {37721.5, -0.5, 150}, {39221.5, 0, 150},  {43746.7, 0.5, 150}, {45246.7, -0.8, 150},
    {46746.7, 0, 150},   {49246.7, 1, 150},   {50796.7, -1.5, 200}, {52196.7, 0, 200},
}};

bool Fail(std::string* why, const std::string& text) {
  if (why) *why = text;
  return false;
}

bool NonNegativeFinite(double x) { return x >= 0.0 && std::isfinite(x); }

// One part per million.
constexpr double kPpm = 1e-6;
// Largest scale-factor error or scale wander accepted: 10 % (a sensor that far off is broken).
constexpr double kMaxScaleError = 0.1;

bool SmallScale(const std::optional<Eigen::Vector3d>& s) {
  return !s || (s->allFinite() && s->cwiseAbs().maxCoeff() <= kMaxScaleError);
}

}  // namespace

Eigen::Vector3d GnssScenario::TotalSigma_enu_m() const {
  // Without a Gauss-Markov part the white figure itself, bit for bit.
  if (!(markov_sigma_enu_m.maxCoeff() > 0.0)) return sigma_enu_m;
  return (sigma_enu_m.cwiseAbs2() + markov_sigma_enu_m.cwiseAbs2()).cwiseSqrt();
}

Scenario::Scenario() {
  drive.start.lat_rad = kNudtLatitude_deg * kDegToRad;
  drive.start.lon_rad = kNudtLongitude_deg * kDegToRad;
  drive.start.height_m = kNudtHeight_m;
}

bool Scenario::IsValid(std::string* why) const {
  std::string drive_why;
  if (!drive.IsValid(&drive_why)) return Fail(why, "drive: " + drive_why);
  const double limit = 10.0 * kDegToRad;  // mounting and tilt errors are small angles
  if (!(std::abs(misalignment.heading_rad) <= limit && std::abs(misalignment.pitch_rad) <= limit &&
        std::abs(misalignment.roll_rad) <= limit)) {
    return Fail(why, "misalignment angles must be within +-10 deg");
  }
  if (!(imu.rate_hz > 0.0 && imu.rate_hz <= 10000.0)) return Fail(why, "imu.rate_hz must be in (0, 10000]");
  if (!NonNegativeFinite(imu.gyro_bias_sigma_radps) || !NonNegativeFinite(imu.gyro_arw_radpsqrts) ||
      !NonNegativeFinite(imu.accel_bias_sigma_mps2) || !NonNegativeFinite(imu.accel_vrw_mpspsqrts)) {
    return Fail(why, "imu error figures must be finite and >= 0");
  }
  if ((imu.gyro_bias_radps && !imu.gyro_bias_radps->allFinite()) ||
      (imu.accel_bias_mps2 && !imu.accel_bias_mps2->allFinite())) {
    return Fail(why, "imu true biases must be finite");
  }
  if (!NonNegativeFinite(imu.gyro_bias_instability_radps) || !NonNegativeFinite(imu.accel_bias_instability_mps2) ||
      !NonNegativeFinite(imu.bias_correlation_s)) {
    return Fail(why, "imu bias instabilities and bias_correlation_s must be finite and >= 0");
  }
  if ((imu.gyro_bias_instability_radps > 0.0 || imu.accel_bias_instability_mps2 > 0.0) &&
      !(imu.bias_correlation_s > 0.0)) {
    return Fail(why, "imu.bias_correlation_s must be positive where a bias instability is");
  }
  if (!(NonNegativeFinite(imu.gyro_scale_factor_sigma) && imu.gyro_scale_factor_sigma <= kMaxScaleError &&
        NonNegativeFinite(imu.accel_scale_factor_sigma) && imu.accel_scale_factor_sigma <= kMaxScaleError &&
        SmallScale(imu.gyro_scale_factor) && SmallScale(imu.accel_scale_factor))) {
    return Fail(why, "imu scale factors must be finite and within 100000 ppm");
  }
  if (!(ldv.wavelength_m > 0.0 && ldv.wavelength_m < 1e-4)) return Fail(why, "ldv.wavelength_m must be in (0, 1e-4)");
  if (!(ldv.design_tilt_rad > 0.0 && ldv.design_tilt_rad < 0.5 * kPi)) {
    return Fail(why, "ldv.design_tilt must be between 0 and 90 deg");
  }
  if (!(std::abs(ldv.tilt_error_beam1_rad) <= limit && std::abs(ldv.tilt_error_beam2_rad) <= limit)) {
    return Fail(why, "ldv tilt errors must be within +-10 deg");
  }
  if (!NonNegativeFinite(ldv.velocity_noise_mps) || !NonNegativeFinite(ldv.min_trackable_speed_mps)) {
    return Fail(why, "ldv.velocity_noise_mps and min_trackable_speed_mps must be finite and >= 0");
  }
  if (!(NonNegativeFinite(ldv.velocity_noise_rel) && ldv.velocity_noise_rel < 1.0)) {
    return Fail(why, "ldv.velocity_noise_rel must be in [0, 1)");
  }
  if (!(NonNegativeFinite(ldv.scale_wander_sigma) && ldv.scale_wander_sigma <= kMaxScaleError &&
        NonNegativeFinite(ldv.scale_wander_tau_s))) {
    return Fail(why, "ldv.scale_wander must be within 100000 ppm and its tau finite and >= 0");
  }
  if (ldv.scale_wander_sigma > 0.0 && !(ldv.scale_wander_tau_s > 0.0)) {
    return Fail(why, "ldv.scale_wander_tau_s must be positive where a scale wander is");
  }
  if (!(gnss.markov_sigma_enu_m.allFinite() && gnss.markov_sigma_enu_m.minCoeff() >= 0.0 &&
        NonNegativeFinite(gnss.markov_tau_s))) {
    return Fail(why, "gnss.markov_sigma_enu_m and markov_tau_s must be finite and >= 0");
  }
  if (gnss.markov_sigma_enu_m.maxCoeff() > 0.0 && !(gnss.markov_tau_s > 0.0)) {
    return Fail(why, "gnss.markov_tau_s must be positive where a Gauss-Markov error is");
  }
  if (!ldv.lever_arm_b_m.allFinite() || !gnss.lever_arm_b_m.allFinite()) {
    return Fail(why, "lever arms must be finite");
  }
  if (!(std::abs(ldv.time_offset_s) <= 1.0)) return Fail(why, "ldv.time_offset_s must be within +-1 s");
  if (!(gnss.rate_hz > 0.0 && gnss.rate_hz <= imu.rate_hz)) {
    return Fail(why, "gnss.rate_hz must be positive and at most imu.rate_hz");
  }
  if (!(gnss.sigma_enu_m.minCoeff() > 0.0 && gnss.sigma_enu_m.allFinite())) {
    return Fail(why, "gnss.sigma_enu_m must be positive (it weights the DGPS even when perfect)");
  }
  const LdvDropouts& dropouts = ldv.dropouts;
  if (!(dropouts.fraction >= 0.0 && dropouts.fraction < 1.0)) {
    return Fail(why, "ldv.dropouts.fraction must be in [0, 1)");
  }
  if (!NonNegativeFinite(dropouts.mean_burst_s)) return Fail(why, "ldv.dropouts.mean_burst_s must be finite and >= 0");
  // A burst shorter than a sample is a single sample; the chain needs mean length >= 1 sample
  // and a recovery probability that keeps the stationary share at `fraction` (random.h).
  if (dropouts.mean_burst_s > 0.0 && dropouts.mean_burst_s * imu.rate_hz < 1.0) {
    return Fail(why, "ldv.dropouts.mean_burst_s must be 0 or at least one LDV sample period");
  }
  if (dropouts.mean_burst_s > 0.0 &&
      dropouts.fraction / (1.0 - dropouts.fraction) > dropouts.mean_burst_s * imu.rate_hz) {
    return Fail(why, "ldv.dropouts: so large a fraction needs longer bursts (fraction / (1 - fraction) "
                     "must not exceed mean_burst_s in samples)");
  }
  const GnssOutliers& outliers = gnss.outliers;
  if (!(outliers.fraction >= 0.0 && outliers.fraction <= 1.0)) {
    return Fail(why, "gnss.outliers.fraction must be in [0, 1]");
  }
  if (!(NonNegativeFinite(outliers.min_m) && std::isfinite(outliers.max_m) && outliers.max_m >= outliers.min_m)) {
    return Fail(why, "gnss.outliers: need 0 <= min_m <= max_m, finite");
  }
  for (std::size_t i = 0; i < gnss.outages.size(); ++i) {
    const GnssOutage& o = gnss.outages[i];
    if (!(NonNegativeFinite(o.start_s) && o.duration_s > 0.0 && std::isfinite(o.duration_s))) {
      return Fail(why, "gnss.outages[" + std::to_string(i) + "]: need start_s >= 0 and duration_s > 0, finite");
    }
  }
  return true;
}

SensorConfig Scenario::DeclaredSensors() const {
  SensorConfig config;
  config.imu.axes = ImuAxes::kRFU;
  config.imu.gyro_bias_radps = imu.gyro_bias_sigma_radps;
  config.imu.gyro_arw_radpsqrts = imu.gyro_arw_radpsqrts;
  config.imu.accel_bias_mps2 = imu.accel_bias_sigma_mps2;
  config.imu.accel_vrw_mpspsqrts = imu.accel_vrw_mpspsqrts;
  config.ldv.wavelength_m = ldv.wavelength_m;
  config.ldv.design_tilt_rad = ldv.design_tilt_rad;
  config.ldv.velocity_noise_mps = ldv.velocity_noise_mps;
  config.ldv.lever_arm_b_m = ldv.lever_arm_b_m;
  config.gnss.lever_arm_b_m = gnss.lever_arm_b_m;
  config.gnss.sigma_enu_m = gnss.TotalSigma_enu_m();  // the total, as a receiver reports it
  config.alignment.static_start_s = 0.0;
  config.alignment.static_end_s = drive.StaticDuration_s();
  if (declare_error_processes) {
    // Every 1-sigma figure (0: known to be absent); a correlation time only where it is
    // positive, since a zero one describes no process. The LDV scale wander has no key.
    config.imu.gyro_bias_instability_radps = imu.gyro_bias_instability_radps;
    config.imu.accel_bias_instability_mps2 = imu.accel_bias_instability_mps2;
    if (imu.bias_correlation_s > 0.0) config.imu.bias_correlation_s = imu.bias_correlation_s;
    config.imu.gyro_scale_factor = imu.gyro_scale_factor_sigma;
    config.imu.accel_scale_factor = imu.accel_scale_factor_sigma;
    config.ldv.velocity_noise_rel = ldv.velocity_noise_rel;
    config.gnss.markov_sigma_enu_m = gnss.markov_sigma_enu_m;
    if (gnss.markov_tau_s > 0.0) config.gnss.markov_tau_s = gnss.markov_tau_s;
  }
  return config;
}

Scenario PaperSimScenario() {
  Scenario s;
  s.name = "paper-sim";
  s.description =
      "Wang et al. 2019 section 3.1: initial attitude (0,0,0); static 780 s; 1 m/s^2 to 20 m/s; "
      "1000 s straight; right turn 90 deg; 1000 s straight; left turn 90 deg; 2000 s straight. "
      "Unstated details (place, turn rate, jolts, lever arms) as docs/scenarios.md explains.";
  RoadDrive& d = s.drive;
  d.start_yaw_rad = 0.0;  // heading North: the paper's initial attitude (0, 0, 0) of the vehicle
  d.segments = {Stop(780),       Speed(20, 1.0, 2.0), CruiseFor(1000), Turn(-90, 3.0, 3.0),
                CruiseFor(1000), Turn(90, 3.0, 3.0),  CruiseFor(2000)};
  d.body = PassengerCar();
  d.jolts.pitch_rms_rad = 0.2 * kDegToRad;
  d.jolts.roll_rms_rad = 0.1 * kDegToRad;
  d.jolts.heave_rms_m = 0.01;
  d.jolts.min_frequency_hz = 1.0;
  d.jolts.max_frequency_hz = 1.5;
  d.jolts.components = 5;
  d.jolts.full_speed_mps = 5.0;
  d.jolts.seed = 2019;
  // Paper: (0.5, 0.3, 1) deg, read as (pitch, roll, heading) as Chinese navigation papers list them.
  s.misalignment = {1.0 * kDegToRad, 0.5 * kDegToRad, 0.3 * kDegToRad};
  s.imu.rate_hz = 100.0;
  s.imu.gyro_bias_sigma_radps = 0.01 * kDphToRadps;
  s.imu.gyro_bias_radps = Eigen::Vector3d::Constant(0.01 * kDphToRadps);
  s.imu.gyro_arw_radpsqrts = 0.0005 * kDpshToRadpss;
  s.imu.accel_bias_sigma_mps2 = 50.0 * kMicroGToMps2;
  s.imu.accel_bias_mps2 = Eigen::Vector3d::Constant(50.0 * kMicroGToMps2);
  s.imu.accel_vrw_mpspsqrts = 20.0 * kUgpsHzToMpsps;
  s.ldv.tilt_error_beam1_rad = 1.0 * kDegToRad;
  s.ldv.tilt_error_beam2_rad = 1.0 * kDegToRad;
  s.ldv.velocity_noise_mps = 0.02;
  s.ldv.lever_arm_b_m = Eigen::Vector3d(0.0, 0.8, -0.3);
  s.gnss.rate_hz = 10.0;
  s.gnss.sigma_enu_m = Eigen::Vector3d::Constant(0.5);
  s.gnss.lever_arm_b_m = Eigen::Vector3d(0.0, 0.5, 1.2);
  return s;
}

Scenario PaperDriveScenario() {
  Scenario s;
  s.name = "paper-drive";
  s.description =
      "A drive shaped like Wang et al. 2019 section 3.2: 2.1 h, 55.4 km, 13 min static start, "
      "two rounds out and back over urban and suburban roads with U-turns, stops and speed "
      "changes; the paper's calibrated misalignment (-0.31209 deg) and tilt error (0.60414 deg).";
  RoadDrive& d = s.drive;
  d.start_yaw_rad = 0.0;
  std::vector<DriveSegment>& seg = d.segments;
  // Waits at gates and traffic lights, s (16 stops, 12 min in all).
  constexpr double kWaits[16] = {45, 30, 60, 40, 55, 35, 50, 45, 40, 60, 35, 50, 45, 30, 55, 45};
  seg.push_back(Stop(780));  // 13 min standing still for the alignment
  LegOut(seg, &kWaits[0]);
  LegBack(seg, &kWaits[4]);
  seg.push_back(Speed(3, 1.2, 2));  // U-turn at the start, second round
  seg.push_back(Turn(180, 18, 2));
  LegOut(seg, &kWaits[8]);
  LegBack(seg, &kWaits[12]);
  seg.push_back(Speed(0, 1.0, 2));  // park at the start
  seg.push_back(Stop(60));
  for (const auto& g : kPaperDriveGrades) {
    d.grade_changes.push_back({g[0], std::atan(g[1] / 100.0), g[2]});
  }
  d.body = PassengerCar();
  d.jolts.pitch_rms_rad = 0.4 * kDegToRad;
  d.jolts.roll_rms_rad = 0.2 * kDegToRad;
  d.jolts.heave_rms_m = 0.015;
  d.jolts.min_frequency_hz = 1.0;
  d.jolts.max_frequency_hz = 1.5;
  d.jolts.components = 5;
  d.jolts.full_speed_mps = 5.0;
  d.jolts.seed = 2018;
  s.misalignment = {-0.31209 * kDegToRad, 0.25 * kDegToRad, -0.15 * kDegToRad};
  s.imu.rate_hz = 100.0;
  s.imu.gyro_bias_sigma_radps = 0.003 * kDphToRadps;
  s.imu.gyro_arw_radpsqrts = 0.002 * kDpshToRadpss;
  s.imu.accel_bias_sigma_mps2 = 50.0 * kMicroGToMps2;
  s.imu.accel_vrw_mpspsqrts = 20.0 * kUgpsHzToMpsps;
  // The paper's calibrated tilt error as the mean of the beams; the fore beam 0.2 deg less
  // tilted than the aft one, so that it alone reads higher than the pair, as in Fig. 7.
  s.ldv.tilt_error_beam1_rad = 0.50414 * kDegToRad;
  s.ldv.tilt_error_beam2_rad = 0.70414 * kDegToRad;
  s.ldv.velocity_noise_mps = 0.02;
  s.ldv.lever_arm_b_m = Eigen::Vector3d(0.0, 0.8, -0.3);
  s.gnss.rate_hz = 10.0;
  s.gnss.sigma_enu_m = Eigen::Vector3d(0.1, 0.1, 0.2);
  s.gnss.lever_arm_b_m = Eigen::Vector3d(0.0, 0.5, 1.2);
  return s;
}

Scenario RealisticScenario() {
  Scenario s = PaperSimScenario();  // the drive, mount, tilts, lever arms and IMU class
  s.name = "realistic";
  s.description =
      "paper-sim's drive, mount and IMU with realistic error processes, not declared in dataset.yaml: "
      "DGPS white 0.3/0.3/0.5 m plus Gauss-Markov 0.3/0.3/0.5 m (tau 60 s); bias instability "
      "0.002 deg/h and 10 micro-g (tau 3600 s); scale factors 7 ppm (gyro), 45 ppm (accel); "
      "LDV noise 0.05 % of the frequency.";
  s.gnss.sigma_enu_m = Eigen::Vector3d(0.3, 0.3, 0.5);
  s.gnss.markov_sigma_enu_m = Eigen::Vector3d(0.3, 0.3, 0.5);
  s.gnss.markov_tau_s = 60.0;
  s.imu.gyro_bias_instability_radps = 0.002 * kDphToRadps;
  s.imu.accel_bias_instability_mps2 = 10.0 * kMicroGToMps2;
  s.imu.bias_correlation_s = 3600.0;
  s.imu.gyro_scale_factor_sigma = 7.0 * kPpm;
  s.imu.accel_scale_factor_sigma = 45.0 * kPpm;
  s.ldv.velocity_noise_rel = 0.0005;
  s.declare_error_processes = false;
  return s;
}

Scenario RealisticDeclaredScenario() {
  Scenario s = RealisticScenario();
  s.name = "realistic-declared";
  s.description =
      "realistic, with its error processes declared in dataset.yaml (bias instability, scale-factor "
      "sigmas, LDV relative noise, DGPS Gauss-Markov sigma and tau).";
  s.declare_error_processes = true;
  return s;
}

std::vector<std::string> BuiltInScenarioNames() {
  return {"paper-sim", "paper-drive", "realistic", "realistic-declared"};
}

Scenario WithPerfectSensors(Scenario scenario) {
  scenario.perfect_sensors = true;
  scenario.misalignment = {};
  scenario.ldv.tilt_error_beam1_rad = 0.0;
  scenario.ldv.tilt_error_beam2_rad = 0.0;
  scenario.ldv.time_offset_s = 0.0;
  scenario.ldv.min_trackable_speed_mps = 0.0;
  scenario.ldv.dropouts = {};
  scenario.gnss.outliers.fraction = 0.0;
  scenario.gnss.outages.clear();
  return scenario;
}

}  // namespace ldvcal::sim
