#include "ldvcal/ins/dead_reckoning.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/geodesy/earth.h"
#include "ldvcal/ins/mechanization.h"
#include "ldvcal/math/rotation.h"
#include "ldvcal/sensors/janus_ldv.h"

namespace ldvcal {
namespace {

// Horizontal difference a - b as [East, North] metres (first order, radii at b).
Eigen::Vector2d HorizontalDifference_m(const geodesy::Geodetic& a, const geodesy::Geodetic& b) {
  return geodesy::EnuFromGeodeticDelta(b.lat_rad, b.height_m,
                                       {a.lat_rad - b.lat_rad, a.lon_rad - b.lon_rad, 0.0})
      .head<2>();
}

geodesy::Geodetic Offset(const geodesy::Geodetic& p, const Eigen::Vector3d& d_enu_m) {
  const Eigen::Vector3d d = geodesy::GeodeticDeltaFromEnu(p.lat_rad, p.height_m, d_enu_m);
  return {p.lat_rad + d.x(), p.lon_rad + d.y(), p.height_m + d.z()};
}

// Dead-reckoned state at one LDV sample.
struct DrNode {
  double time_s = 0.0;
  Eigen::Quaterniond q_n_b = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_n = Eigen::Vector3d::Zero();
  geodesy::Geodetic position;
  double distance_m = 0.0;
};

// DGPS antenna height at t, linear between fixes (the nearest fix outside them).
double DgpsHeight(const std::vector<GnssSample>& gnss, double t, std::size_t* hint) {
  if (t <= gnss.front().time_s) return gnss.front().height_m;
  if (t >= gnss.back().time_s) return gnss.back().height_m;
  std::size_t& i = *hint;
  while (i > 0 && gnss[i].time_s > t) --i;
  while (gnss[i + 1].time_s < t) ++i;
  const double a = (t - gnss[i].time_s) / (gnss[i + 1].time_s - gnss[i].time_s);
  return (1 - a) * gnss[i].height_m + a * gnss[i + 1].height_m;
}

Eigen::Quaterniond Nlerp(const Eigen::Quaterniond& a, Eigen::Quaterniond b, double alpha) {
  if (a.dot(b) < 0.0) b.coeffs() = -b.coeffs();
  Eigen::Quaterniond q;
  q.coeffs() = (1 - alpha) * a.coeffs() + alpha * b.coeffs();
  return q.normalized();
}

}  // namespace

bool DeadReckoningOptions::IsValid(std::string* why) const {
  if (!(output_interval_s >= 0.0)) {
    if (why) *why = "output_interval_s must be >= 0";
    return false;
  }
  if (!(standstill_speed_mps >= 0.0)) {
    if (why) *why = "standstill_speed_mps must be >= 0";
    return false;
  }
  if (gyro_bias_b_radps && !gyro_bias_b_radps->allFinite()) {
    if (why) *why = "gyro_bias_b_radps must be finite";
    return false;
  }
  return alignment.IsValid(why);
}

bool UseCalibratedGyroBias(const CalibrationResult& calibration, DeadReckoningOptions* options) {
  static const char* const kNames[3] = {"gyro_bias_x_dph", "gyro_bias_y_dph", "gyro_bias_z_dph"};
  Eigen::Vector3d bias_radps, sigma_radps;
  for (int i = 0; i < 3; ++i) {
    const CalibrationParameter* p = calibration.Find(kNames[i]);
    if (p == nullptr || !p->observable || !std::isfinite(p->value) || !(p->sigma > 0.0) ||
        !std::isfinite(p->sigma)) {
      return false;
    }
    bias_radps[i] = p->value * kDphToRadps;
    sigma_radps[i] = p->sigma * kDphToRadps;
  }
  options->alignment.known_gyro_bias_b_radps = bias_radps;
  options->alignment.known_gyro_bias_sigma_radps = sigma_radps;
  return true;
}

Eigen::Quaterniond AttitudeFromTrajectory(const std::vector<TruthSample>& trajectory, const NavState& start,
                                          const std::string& source) {
  const double time_s = start.time_s;
  char at[64];
  std::snprintf(at, sizeof at, "t = %.3f s", time_s);
  if (trajectory.empty()) throw InputError::In(source, "no trajectory sample for the attitude at " + std::string(at));
  if (time_s < trajectory.front().time_s || time_s > trajectory.back().time_s) {
    char span[96];
    std::snprintf(span, sizeof span, "%.3f .. %.3f s", trajectory.front().time_s, trajectory.back().time_s);
    throw InputError::In(source, "the trajectory (" + std::string(span) +
                                     ") does not reach the start of the dead reckoning, " + at);
  }
  // First sample at or after time_s (the reader keeps time_s increasing).
  const auto after = std::lower_bound(trajectory.begin(), trajectory.end(), time_s,
                                      [](const TruthSample& s, double t) { return s.time_s < t; });
  const auto before = after == trajectory.begin() ? after : after - 1;
  const double span_s = after->time_s - before->time_s;
  if (span_s > kMaxAttitudeInterpolationSpan_s) {
    char gap[96];
    std::snprintf(gap, sizeof gap, "no sample between %.3f and %.3f s", before->time_s, after->time_s);
    throw InputError::In(source, std::string(gap) + ", around the start of the dead reckoning, " + at);
  }
  const double alpha = span_s > 0.0 ? (time_s - before->time_s) / span_s : 1.0;
  const geodesy::Geodetic position{(1 - alpha) * before->lat_rad + alpha * after->lat_rad,
                                   (1 - alpha) * before->lon_rad + alpha * after->lon_rad, start.position.height_m};
  const double offset_m = HorizontalDifference_m(position, start.position).norm();
  if (!(offset_m <= kMaxTrajectoryStartOffset_m)) {
    char why[160];
    std::snprintf(why, sizeof why,
                  "the trajectory is %.1f m from the static DGPS position at %s (more than %.0f m): not this "
                  "drive's?", offset_m, at, kMaxTrajectoryStartOffset_m);
    throw InputError::In(source, why);
  }
  const auto quaternion = [](const TruthSample& s) {
    return QuaternionFromEuler({s.roll_rad, s.pitch_rad, s.yaw_rad});
  };
  return Nlerp(quaternion(*before), quaternion(*after), alpha);
}

const char* LdvVelocityModelName(LdvVelocityModel model) {
  switch (model) {
    case LdvVelocityModel::kJanusSpeed: return "janus";
    case LdvVelocityModel::kJanusBeamPlane: return "janus-beam-plane";
    case LdvVelocityModel::kSingleBeam: return "single-beam";
  }
  return "?";
}

bool CalibratedLdvVelocity_m(const LdvSample& sample, LdvMode mode, const LdvConfig& config,
                             const LdvCalibration& calibration, LdvVelocityModel model,
                             Eigen::Vector3d* v_m) {
  const double th_d = config.design_tilt_rad;
  if (mode == LdvMode::kCombinedSpeed) {
    if (!(sample.speed_mps > 0.0)) return false;
    // Eq. 11 at the design tilt reads cos(th)/cos(th_d) of the speed for equal true tilts.
    *v_m = {0.0, static_cast<double>(sample.speed_mps) * std::cos(th_d) / std::cos(th_d + calibration.mean_tilt_error_rad()), 0.0};
    return true;
  }
  const double th1 = th_d + calibration.tilt_error_beam1_rad;
  if (model == LdvVelocityModel::kSingleBeam) {
    if (!(sample.f1_hz > 0.0)) return false;
    *v_m = {0.0, SingleBeamSpeed_mps(static_cast<double>(sample.f1_hz), config.wavelength_m, th1), 0.0};
    return true;
  }
  if (!(sample.f1_hz > 0.0) || !(sample.f2_hz > 0.0)) return false;
  const double th2 = th_d + calibration.tilt_error_beam2_rad;
  // [cos th1, -sin th1; cos th2, sin th2] [v_y; v_z] = lambda / 2 [f1; f2] (paper eqs. 8-9).
  const double half_lambda = 0.5 * config.wavelength_m;
  const double det = std::sin(th1 + th2);
  const double f1_hz = static_cast<double>(sample.f1_hz), f2_hz = static_cast<double>(sample.f2_hz);
  const double v_y = half_lambda * (f1_hz * std::sin(th2) + f2_hz * std::sin(th1)) / det;
  const double v_z = half_lambda * (f2_hz * std::cos(th1) - f1_hz * std::cos(th2)) / det;
  if (model == LdvVelocityModel::kJanusBeamPlane) {
    *v_m = {0.0, v_y, v_z};
  } else {
    *v_m = {0.0, std::hypot(v_y, v_z), 0.0};
  }
  return true;
}

namespace {

/// What the dead reckoning applies besides the data: the mount C_b_m = Rz(heading) Rx(pitch) Ry(roll)
/// (SPEC §2), the LDV lever arm (options.lever_arm_source), the gyro bias removed and the start attitude.
struct AppliedModel {
  Eigen::Matrix3d C_b_m;
  Eigen::Vector3d ldv_lever_arm_b_m;
  bool beam_plane = false;  // both beam-plane components measured (the lever-arm velocity's Z_m kept)
  Eigen::Vector3d gyro_bias_b_radps;
  Eigen::Quaterniond q_n_b_start;
};

/// The model from the calibration and the options: the gyro bias given, else the alignment's (or none),
/// the attitude options.initial_attitude's, else the alignment's (DeadReckoningOptions).
AppliedModel AppliedModelOf(const Dataset& dataset, const LdvCalibration& calibration,
                            const DeadReckoningOptions& options, const AlignmentResult& alignment) {
  AppliedModel model;
  model.C_b_m = DcmFromEuler({calibration.roll_misalignment_rad, calibration.pitch_misalignment_rad,
                              calibration.heading_misalignment_rad});
  model.ldv_lever_arm_b_m = options.lever_arm_source == LeverArmSource::kCalibration
                                ? calibration.lever_arm_b_m
                                : dataset.config.ldv.lever_arm_b_m;
  model.beam_plane = options.velocity_model == LdvVelocityModel::kJanusBeamPlane &&
                     dataset.ldv.mode == LdvMode::kFrequencies;
  model.gyro_bias_b_radps =
      options.gyro_bias_b_radps ? *options.gyro_bias_b_radps
                                : (options.use_alignment_gyro_bias ? alignment.gyro_bias_b_radps : Eigen::Vector3d::Zero());
  model.q_n_b_start = options.initial_attitude ? options.initial_attitude(alignment.state).normalized()
                                               : alignment.state.q_n_b;
  return model;
}

/// HeightSource::kDgps: the IMU height is the DGPS antenna's (interpolated) less the antenna lever arm's Up
/// part, so that an unmodelled pitch misalignment cannot make the height drift (dead_reckoning.h).
class HeightFromDgps {
 public:
  HeightFromDgps(const Dataset& dataset, HeightSource source)
      : gnss_(dataset.gnss), gnss_arm_b_m_(dataset.config.gnss.lever_arm_b_m), used_(source == HeightSource::kDgps) {}
  void Apply(double time_s, const Eigen::Quaterniond& q_n_b, geodesy::Geodetic* position) {
    if (used_) position->height_m = DgpsHeight(gnss_, time_s, &hint_) - (q_n_b * gnss_arm_b_m_).z();
  }

 private:
  const std::vector<GnssSample>& gnss_;
  const Eigen::Vector3d& gnss_arm_b_m_;
  bool used_;
  std::size_t hint_ = 0;  // DgpsHeight's search start: the times only increase
};

/// The gyro-only attitude (Savage 1998 part 1 via UpdateAttitude, two-sample coning) from IMU epoch to
/// epoch, with the navigation-frame rate at the dead-reckoned position and velocity; between the last two
/// epochs by nlerp, for the LDV samples in that interval.
class GyroAttitude {
 public:
  GyroAttitude(double start_time_s, const Eigen::Quaterniond& q_n_b_start, const Eigen::Vector3d& gyro_bias_b_radps,
               bool coning)
      : time_s_(start_time_s), q_previous_(q_n_b_start), q_(q_n_b_start), gyro_bias_b_radps_(gyro_bias_b_radps),
        coning_(coning) {}
  /// Advances to the epoch of `sample`, at the state of `node` (the last dead-reckoned one).
  void Step(const ImuSample& sample, const DrNode& node) {
    previous_time_s_ = time_s_;
    time_s_ = sample.time_s;
    dt_s_ = sample.time_s - previous_time_s_;
    const Eigen::Vector3d dtheta = sample.dtheta_b_rad.cast<double>() - gyro_bias_b_radps_ * dt_s_;
    omega_ib_b_ = dtheta / dt_s_;
    const Eigen::Vector3d omega_in_n = geodesy::EarthRate_n(node.position.lat_rad) +
                                       geodesy::TransportRate_n(node.position.lat_rad, node.position.height_m, node.v_n);
    q_previous_ = q_;
    // previous_dtheta_ is zero before the first epoch: no coning term there.
    q_ = UpdateAttitude(q_, dtheta, previous_dtheta_, omega_in_n, dt_s_, coning_);
    previous_dtheta_ = dtheta;
  }
  /// C_n_b (as q_n_b) at time_s within the last step.
  Eigen::Quaterniond At(double time_s) const { return Nlerp(q_previous_, q_, (time_s - previous_time_s_) / dt_s_); }
  double time_s() const { return time_s_; }
  /// The bias-corrected rotation rate of the last step, rad/s.
  const Eigen::Vector3d& omega_ib_b() const { return omega_ib_b_; }

 private:
  double time_s_, previous_time_s_ = 0.0, dt_s_ = 0.0;
  Eigen::Quaterniond q_previous_, q_;
  Eigen::Vector3d previous_dtheta_ = Eigen::Vector3d::Zero(), omega_ib_b_ = Eigen::Vector3d::Zero();
  const Eigen::Vector3d gyro_bias_b_radps_;
  const bool coning_;
};

/// v_n = C_n_b C_b_m (v_m - P C_m_b (omega_eb_b x l_LDV)) (dead_reckoning.h): the IMU's velocity in n from
/// the LDV's in m, less the lever arm's rotation velocity in the components the LDV measures.
Eigen::Vector3d ImuVelocity_n(const Eigen::Vector3d& v_ldv_m, const Eigen::Matrix3d& C_n_b,
                              const Eigen::Vector3d& omega_ib_b, double lat_rad, const AppliedModel& model) {
  const Eigen::Vector3d omega_eb_b = omega_ib_b - C_n_b.transpose() * geodesy::EarthRate_n(lat_rad);
  Eigen::Vector3d arm_m = model.C_b_m.transpose() * omega_eb_b.cross(model.ldv_lever_arm_b_m);
  arm_m.x() = 0.0;
  if (!model.beam_plane) arm_m.z() = 0.0;  // a speed along Y_m only
  return C_n_b * model.C_b_m * (v_ldv_m - arm_m);
}

/// The node at the next LDV sample (time_s, q_n_b, v_n): position and path length by the trapezoidal
/// rule on the velocity (Groves 2013 eq. 5.45 integrated).
DrNode NextNode(const DrNode& node, double time_s, const Eigen::Quaterniond& q_n_b, const Eigen::Vector3d& v_n,
                HeightFromDgps* height) {
  DrNode next;
  next.time_s = time_s;
  next.q_n_b = q_n_b;
  next.v_n = v_n;
  const Eigen::Vector3d v_mean = 0.5 * (node.v_n + v_n);
  const double step = time_s - node.time_s;
  next.position = Offset(node.position, v_mean * step);
  height->Apply(time_s, q_n_b, &next.position);
  next.distance_m = node.distance_m + v_mean.head<2>().norm() * step;
  return next;
}

/// The dead-reckoned state and path length at time_s between nodes a and b (nlerp attitude, the rest
/// linear): the DGPS fixes fall between the LDV samples.
NavState Interpolated(const DrNode& a, const DrNode& b, double time_s, double* distance_m) {
  const double span = b.time_s - a.time_s;
  const double alpha = span > 0.0 ? (time_s - a.time_s) / span : 1.0;
  NavState s;
  s.time_s = time_s;
  s.q_n_b = Nlerp(a.q_n_b, b.q_n_b, alpha);
  s.v_n_mps = (1 - alpha) * a.v_n + alpha * b.v_n;
  s.position = {(1 - alpha) * a.position.lat_rad + alpha * b.position.lat_rad,
                (1 - alpha) * a.position.lon_rad + alpha * b.position.lon_rad,
                (1 - alpha) * a.position.height_m + alpha * b.position.height_m};
  *distance_m = (1 - alpha) * a.distance_m + alpha * b.distance_m;
  return s;
}

/// The comparison with DGPS (SPEC §4): every fix, in time order, against the dead-reckoned antenna
/// position between the LDV nodes around it; all of them in the summary, one per output_interval_s
/// (every one for 0) in the error rows and the trajectory.
class DgpsComparison {
 public:
  DgpsComparison(const Dataset& dataset, const DeadReckoningOptions& options, std::size_t next_gnss,
                 double start_time_s, DeadReckoningResult* result)
      : gnss_(dataset.gnss), gnss_arm_b_m_(dataset.config.gnss.lever_arm_b_m),
        output_interval_s_(options.output_interval_s), next_gnss_(next_gnss), next_output_s_(start_time_s),
        result_(*result) {}
  /// Compares the fixes up to time_s, the last node `node` and the one before it `previous`.
  void CompareUpTo(double time_s, const DrNode& previous, const DrNode& node) {
    DeadReckoningSummary& summary = result_.summary;
    for (; next_gnss_ < gnss_.size() && gnss_[next_gnss_].time_s <= time_s; ++next_gnss_) {
      const GnssSample& g = gnss_[next_gnss_];
      double distance = 0.0;
      const NavState s = Interpolated(previous, node, g.time_s, &distance);
      const geodesy::Geodetic antenna = Offset(s.position, s.q_n_b * gnss_arm_b_m_);
      const Eigen::Vector2d error = HorizontalDifference_m(antenna, {g.lat_rad, g.lon_rad, g.height_m});
      ++summary.dgps_epochs;
      if (error.norm() > summary.max_horizontal_error_m) {
        summary.max_horizontal_error_m = error.norm();
        summary.max_error_time_s = g.time_s;
      }
      summary.final_horizontal_error_m = error.norm();
      summary.distance_m = distance;
      summary.end_time_s = g.time_s;
      if (g.time_s >= next_output_s_) {
        result_.errors.push_back({g.time_s, distance, error, error.norm()});
        result_.trajectory.push_back(s);
        if (output_interval_s_ > 0.0) {
          while (next_output_s_ <= g.time_s) next_output_s_ += output_interval_s_;
        } else {
          next_output_s_ = g.time_s;  // every epoch
        }
      }
    }
  }

 private:
  const std::vector<GnssSample>& gnss_;
  const Eigen::Vector3d& gnss_arm_b_m_;
  const double output_interval_s_;
  std::size_t next_gnss_;
  double next_output_s_;
  DeadReckoningResult& result_;
};

/// The errors as percentages of the distance travelled; throws if no DGPS fix was compared.
void FinishSummary(DeadReckoningSummary* summary) {
  if (summary->dgps_epochs == 0) throw InputError("dead reckoning: no DGPS epoch within the dead reckoning");
  if (summary->distance_m > 0.0) {
    summary->max_error_percent = 100.0 * summary->max_horizontal_error_m / summary->distance_m;
    summary->final_error_percent = 100.0 * summary->final_horizontal_error_m / summary->distance_m;
  }
}

}  // namespace

DeadReckoningResult DeadReckon(const Dataset& dataset, const LdvCalibration& calibration,
                               const DeadReckoningOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("dead reckoning options: " + why);
  DeadReckoningResult result;
  result.alignment = AlignDataset(dataset, options.alignment);
  const AlignmentResult& alignment = result.alignment;
  const std::vector<ImuSample>& imu = dataset.imu;
  const std::size_t first = alignment.next_imu_index;
  if (first >= imu.size()) throw InputError("dead reckoning: no IMU data after the static period");

  const AppliedModel model = AppliedModelOf(dataset, calibration, options, alignment);
  result.initial_q_n_b = model.q_n_b_start;
  result.gyro_bias_b_radps = model.gyro_bias_b_radps;
  DeadReckoningSummary& summary = result.summary;
  summary.velocity_model = options.velocity_model;
  summary.start_time_s = alignment.state.time_s;

  // Dead-reckoned state at the last LDV sample (or the start).
  HeightFromDgps height(dataset, options.height_source);
  DrNode node;
  node.time_s = alignment.state.time_s;
  node.q_n_b = model.q_n_b_start;
  node.position = alignment.state.position;
  height.Apply(node.time_s, node.q_n_b, &node.position);

  // The first LDV sample (at its measurement time, t - time_offset_s) and DGPS fix after the start.
  const std::vector<LdvSample>& ldv = dataset.ldv.samples;
  auto ldv_time = [&](std::size_t j) { return ldv[j].time_s - calibration.time_offset_s; };
  std::size_t next_ldv = 0;
  while (next_ldv < ldv.size() && ldv_time(next_ldv) <= node.time_s) ++next_ldv;
  std::size_t next_gnss = 0;
  while (next_gnss < dataset.gnss.size() && dataset.gnss[next_gnss].time_s <= node.time_s) ++next_gnss;
  if (next_ldv >= ldv.size()) throw InputError("dead reckoning: no LDV data after the static period");
  if (next_gnss >= dataset.gnss.size()) throw InputError("dead reckoning: no DGPS data after the static period");

  DgpsComparison dgps(dataset, options, next_gnss, node.time_s, &result);
  GyroAttitude attitude(alignment.state.time_s, model.q_n_b_start, model.gyro_bias_b_radps, options.coning);
  DrNode previous_node = node;  // for the DGPS comparison between LDV samples
  double last_valid_speed = 0.0;
  for (std::size_t k = first; k < imu.size(); ++k) {
    attitude.Step(imu[k], node);
    for (; next_ldv < ldv.size() && ldv_time(next_ldv) <= attitude.time_s(); ++next_ldv) {
      const double t = ldv_time(next_ldv);
      Eigen::Vector3d v_ldv_m;
      const bool valid = CalibratedLdvVelocity_m(ldv[next_ldv], dataset.ldv.mode, dataset.config.ldv, calibration,
                                                 options.velocity_model, &v_ldv_m);
      const Eigen::Quaterniond q_t = attitude.At(t);
      Eigen::Vector3d v_n = Eigen::Vector3d::Zero();  // a "no signal" sample at a standstill
      if (valid) {
        v_n = ImuVelocity_n(v_ldv_m, q_t.toRotationMatrix(), attitude.omega_ib_b(), node.position.lat_rad, model);
        last_valid_speed = v_ldv_m.norm();
        ++summary.ldv_samples_used;
      } else if (last_valid_speed >= options.standstill_speed_mps) {
        ++summary.ldv_dropouts;  // moving and no signal: bridge to the next valid sample
        continue;
      }
      previous_node = node;
      node = NextNode(node, t, q_t, v_n, &height);
      dgps.CompareUpTo(node.time_s, previous_node, node);
    }
  }
  FinishSummary(&summary);
  return result;
}

}  // namespace ldvcal
