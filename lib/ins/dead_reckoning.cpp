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

  const LdvConfig& ldv_config = dataset.config.ldv;
  const Eigen::Matrix3d C_b_m = DcmFromEuler({calibration.roll_misalignment_rad, calibration.pitch_misalignment_rad,
                                              calibration.heading_misalignment_rad});
  const Eigen::Vector3d& gnss_arm = dataset.config.gnss.lever_arm_b_m;
  const Eigen::Vector3d& ldv_arm = options.lever_arm_source == LeverArmSource::kCalibration
                                       ? calibration.lever_arm_b_m
                                       : ldv_config.lever_arm_b_m;
  const bool beam_plane = options.velocity_model == LdvVelocityModel::kJanusBeamPlane &&
                          dataset.ldv.mode == LdvMode::kFrequencies;
  const Eigen::Vector3d gyro_bias =
      options.gyro_bias_b_radps ? *options.gyro_bias_b_radps
                                : (options.use_alignment_gyro_bias ? alignment.gyro_bias_b_radps : Eigen::Vector3d::Zero());
  const Eigen::Quaterniond q_start = options.initial_attitude ? options.initial_attitude(alignment.state).normalized()
                                                          : alignment.state.q_n_b;
  result.initial_q_n_b = q_start;
  result.gyro_bias_b_radps = gyro_bias;

  DeadReckoningSummary& summary = result.summary;
  summary.velocity_model = options.velocity_model;
  summary.start_time_s = alignment.state.time_s;

  // Dead-reckoned state at the last LDV sample (or the start).
  DrNode node;
  node.time_s = alignment.state.time_s;
  node.q_n_b = q_start;
  node.position = alignment.state.position;
  double last_valid_speed = 0.0;
  std::size_t height_hint = 0;
  if (options.height_source == HeightSource::kDgps) {
    node.position.height_m = DgpsHeight(dataset.gnss, node.time_s, &height_hint) - (node.q_n_b * gnss_arm).z();
  }

  const std::vector<LdvSample>& ldv = dataset.ldv.samples;
  std::size_t next_ldv = 0;
  auto ldv_time = [&](std::size_t j) { return ldv[j].time_s - calibration.time_offset_s; };
  while (next_ldv < ldv.size() && ldv_time(next_ldv) <= node.time_s) ++next_ldv;
  std::size_t next_gnss = 0;
  while (next_gnss < dataset.gnss.size() && dataset.gnss[next_gnss].time_s <= node.time_s) ++next_gnss;
  if (next_ldv >= ldv.size()) throw InputError("dead reckoning: no LDV data after the static period");
  if (next_gnss >= dataset.gnss.size()) throw InputError("dead reckoning: no DGPS data after the static period");
  double next_output_s = node.time_s;

  // Attitude at the IMU epochs around the samples being processed.
  double t_prev = alignment.state.time_s;
  Eigen::Quaterniond q_prev = q_start, q = q_start;
  Eigen::Vector3d previous_dtheta = Eigen::Vector3d::Zero();
  bool has_previous = false;
  DrNode previous_node = node;  // for the DGPS comparison between LDV samples

  // Compares DGPS fixes up to time t with the DR position, interpolated between the nodes.
  auto compare_gnss = [&](double t) {
    for (; next_gnss < dataset.gnss.size() && dataset.gnss[next_gnss].time_s <= t; ++next_gnss) {
      const GnssSample& g = dataset.gnss[next_gnss];
      const double span = node.time_s - previous_node.time_s;
      const double alpha = span > 0.0 ? (g.time_s - previous_node.time_s) / span : 1.0;
      NavState s;
      s.time_s = g.time_s;
      s.q_n_b = Nlerp(previous_node.q_n_b, node.q_n_b, alpha);
      s.v_n_mps = (1 - alpha) * previous_node.v_n + alpha * node.v_n;
      s.position = {(1 - alpha) * previous_node.position.lat_rad + alpha * node.position.lat_rad,
                    (1 - alpha) * previous_node.position.lon_rad + alpha * node.position.lon_rad,
                    (1 - alpha) * previous_node.position.height_m + alpha * node.position.height_m};
      const double distance = (1 - alpha) * previous_node.distance_m + alpha * node.distance_m;
      const geodesy::Geodetic antenna = Offset(s.position, s.q_n_b * gnss_arm);
      const Eigen::Vector2d error = HorizontalDifference_m(antenna, {g.lat_rad, g.lon_rad, g.height_m});
      ++summary.dgps_epochs;
      if (error.norm() > summary.max_horizontal_error_m) {
        summary.max_horizontal_error_m = error.norm();
        summary.max_error_time_s = g.time_s;
      }
      summary.final_horizontal_error_m = error.norm();
      summary.distance_m = distance;
      summary.end_time_s = g.time_s;
      if (g.time_s >= next_output_s) {
        result.errors.push_back({g.time_s, distance, error, error.norm()});
        result.trajectory.push_back(s);
        if (options.output_interval_s > 0.0) {
          while (next_output_s <= g.time_s) next_output_s += options.output_interval_s;
        } else {
          next_output_s = g.time_s;  // every epoch
        }
      }
    }
  };

  Eigen::Vector3d omega_ib_b = Eigen::Vector3d::Zero();
  for (std::size_t k = first; k < imu.size(); ++k) {
    const double dt = imu[k].time_s - t_prev;
    const Eigen::Vector3d dtheta = imu[k].dtheta_b_rad.cast<double>() - gyro_bias * dt;
    omega_ib_b = dtheta / dt;
    // Gyro-only attitude (Savage 1998 part 1 via UpdateAttitude) with the navigation-frame rate
    // at the dead-reckoned position and velocity.
    const Eigen::Vector3d omega_in_n = geodesy::EarthRate_n(node.position.lat_rad) +
                                       geodesy::TransportRate_n(node.position.lat_rad, node.position.height_m, node.v_n);
    q_prev = q;
    q = UpdateAttitude(q, dtheta, has_previous ? previous_dtheta : Eigen::Vector3d::Zero(), omega_in_n, dt,
                       options.coning);
    previous_dtheta = dtheta;
    has_previous = true;
    const double t_k = imu[k].time_s;

    for (; next_ldv < ldv.size() && ldv_time(next_ldv) <= t_k; ++next_ldv) {
      const double t = ldv_time(next_ldv);
      Eigen::Vector3d v_ldv_m;
      const bool valid = CalibratedLdvVelocity_m(ldv[next_ldv], dataset.ldv.mode, ldv_config, calibration,
                                                 options.velocity_model, &v_ldv_m);
      const Eigen::Quaterniond q_t = Nlerp(q_prev, q, (t - t_prev) / dt);
      const Eigen::Matrix3d C_n_b = q_t.toRotationMatrix();
      Eigen::Vector3d v_n = Eigen::Vector3d::Zero();
      if (valid) {
        // The LDV's lever-arm velocity in m, in the components the LDV measures.
        const Eigen::Vector3d omega_eb_b = omega_ib_b - C_n_b.transpose() * geodesy::EarthRate_n(node.position.lat_rad);
        Eigen::Vector3d arm_m = C_b_m.transpose() * omega_eb_b.cross(ldv_arm);
        arm_m.x() = 0.0;
        if (!beam_plane) arm_m.z() = 0.0;  // a speed along Y_m only
        v_n = C_n_b * C_b_m * (v_ldv_m - arm_m);
        last_valid_speed = v_ldv_m.norm();
        ++summary.ldv_samples_used;
      } else if (last_valid_speed >= options.standstill_speed_mps) {
        ++summary.ldv_dropouts;  // moving and no signal: bridge to the next valid sample
        continue;
      }
      previous_node = node;
      DrNode next;
      next.time_s = t;
      next.q_n_b = q_t;
      next.v_n = v_n;
      // Trapezoidal rule on the velocity (Groves 2013 eq. 5.45 integrated).
      const Eigen::Vector3d v_mean = 0.5 * (node.v_n + v_n);
      const double step = t - node.time_s;
      next.position = Offset(node.position, v_mean * step);
      if (options.height_source == HeightSource::kDgps) {
        next.position.height_m = DgpsHeight(dataset.gnss, t, &height_hint) - (q_t * gnss_arm).z();
      }
      next.distance_m = node.distance_m + v_mean.head<2>().norm() * step;
      node = next;
      compare_gnss(node.time_s);
    }
    t_prev = t_k;
  }
  if (summary.dgps_epochs == 0) throw InputError("dead reckoning: no DGPS epoch within the dead reckoning");
  if (summary.distance_m > 0.0) {
    summary.max_error_percent = 100.0 * summary.max_horizontal_error_m / summary.distance_m;
    summary.final_error_percent = 100.0 * summary.final_horizontal_error_m / summary.distance_m;
  }
  return result;
}

}  // namespace ldvcal
