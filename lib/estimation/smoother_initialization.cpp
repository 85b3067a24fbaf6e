#include "ldvcal/estimation/smoother_initialization.h"

#include <algorithm>
#include <cmath>

#include "ldvcal/estimation/ecef_earth.h"
#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/geodesy/earth.h"
#include "ldvcal/math/rotation.h"

namespace ldvcal::smoother {
namespace {

// At least this much static data for the coarse alignment (100 Hz: 10 s).
constexpr double kMinStaticDuration_s = 10.0;
// Central-difference half window for the DGPS velocity, s.
constexpr double kVelocityHalfWindow_s = 1.0;
// A DGPS track faster than this gives the heading of the fallback alignment, m/s.
constexpr double kHeadingSpeed_mps = 2.0;

Eigen::Matrix3d Triad(const Eigen::Vector3d& a1, const Eigen::Vector3d& a2) {
  const Eigen::Vector3d u1 = a1.normalized();
  const Eigen::Vector3d u2 = a1.cross(a2).normalized();
  Eigen::Matrix3d m;
  m << u1, u2, u1.cross(u2);
  return m;
}

/// Antenna position at t, linear between fixes, clamped to the first/last fix.
Eigen::Vector3d FixAt(const std::vector<GnssSample>& gnss, const std::vector<Eigen::Vector3d>& fixes, double t) {
  auto it = std::lower_bound(gnss.begin(), gnss.end(), t,
                             [](const GnssSample& g, double time) { return g.time_s < time; });
  if (it == gnss.begin()) return fixes.front();
  if (it == gnss.end()) return fixes.back();
  const size_t j = static_cast<size_t>(it - gnss.begin());
  const double a = (t - gnss[j - 1].time_s) / (gnss[j].time_s - gnss[j - 1].time_s);
  return (1.0 - a) * fixes[j - 1] + a * fixes[j];
}

}  // namespace

InitialValues InitializeFromDgps(const Dataset& d, const std::vector<double>& node_time_s,
                                 const std::vector<Eigen::Matrix3d>& delta_R, const std::vector<Eigen::Vector3d>& fixes) {
  InitialValues init;
  const size_t n = node_time_s.size();
  const AlignmentConfig& al = d.config.alignment;
  const bool has_static = al.static_end_s - al.static_start_s >= kMinStaticDuration_s;
  auto in_static = [&](double t) { return has_static && t >= al.static_start_s && t <= al.static_end_s; };

  // Coarse alignment at the reference node.
  size_t ref = 0;
  Eigen::Matrix3d C_e_b_ref = Eigen::Matrix3d::Identity();
  Eigen::Vector3d sum_dtheta = Eigen::Vector3d::Zero(), sum_dvel = Eigen::Vector3d::Zero();
  double sum_dt = 0.0;
  if (has_static) {
    for (size_t i = 1; i < d.imu.size(); ++i) {
      if (!in_static(d.imu[i - 1].time_s) || !in_static(d.imu[i].time_s)) continue;
      sum_dtheta += d.imu[i].dtheta_b_rad.cast<double>();
      sum_dvel += d.imu[i].dvel_b_mps.cast<double>();
      sum_dt += d.imu[i].time_s - d.imu[i - 1].time_s;
    }
  }
  if (sum_dt >= kMinStaticDuration_s) {
    Eigen::Vector3d r_static = Eigen::Vector3d::Zero();
    int count = 0;
    for (size_t j = 0; j < d.gnss.size(); ++j) {
      if (in_static(d.gnss[j].time_s)) {
        r_static += fixes[j];
        ++count;
      }
    }
    r_static = count > 0 ? Eigen::Vector3d(r_static / count) : FixAt(d.gnss, fixes, al.static_start_s);
    const geodesy::Geodetic pos = geodesy::GeodeticFromEcef(r_static);
    // Standing still, f_b = -C_b_n g_n and omega_ib_b = C_b_n omega_ie_n.
    const Eigen::Vector3d up_n = -geodesy::Gravity_n(pos.lat_rad, pos.height_m);
    const Eigen::Vector3d w_n = geodesy::EarthRate_n(pos.lat_rad);
    const Eigen::Matrix3d C_n_b = Triad(up_n, w_n) * Triad(sum_dvel / sum_dt, sum_dtheta / sum_dt).transpose();
    C_e_b_ref = RotationEcefFromEnu(pos.lat_rad, pos.lon_rad) * C_n_b;
    while (ref + 1 < n && node_time_s[ref] < al.static_start_s) ++ref;
  } else {
    // Level, heading of the first DGPS track segment faster than kHeadingSpeed_mps.
    init.warning = "smoother: no static period for the coarse alignment; initial attitude from the DGPS track";
    double yaw = 0.0;
    for (size_t j = 1; j < d.gnss.size(); ++j) {
      const double dt = d.gnss[j].time_s - d.gnss[j - 1].time_s;
      const geodesy::Geodetic pos = geodesy::GeodeticFromEcef(fixes[j]);
      const Eigen::Vector3d v_n =
          RotationEcefFromEnu(pos.lat_rad, pos.lon_rad).transpose() * (fixes[j] - fixes[j - 1]) / dt;
      if (v_n.head<2>().norm() > kHeadingSpeed_mps) {
        yaw = std::atan2(-v_n.x(), v_n.y());  // body Y forward: (E, N) = (-sin yaw, cos yaw)
        ref = static_cast<size_t>(std::lower_bound(node_time_s.begin(), node_time_s.end(), d.gnss[j].time_s) -
                                  node_time_s.begin());
        ref = std::min(ref, n - 1);
        break;
      }
    }
    const geodesy::Geodetic pos = geodesy::GeodeticFromEcef(FixAt(d.gnss, fixes, node_time_s[ref]));
    C_e_b_ref = RotationEcefFromEnu(pos.lat_rad, pos.lon_rad) * DcmFromEuler({0.0, 0.0, yaw});
  }

  // Attitude to every node through the preintegrated rotations and the Earth rotation.
  std::vector<Eigen::Matrix3d> C(n);
  C[ref] = C_e_b_ref;
  const Eigen::Vector3d w = EarthRate_e();
  for (size_t k = ref; k + 1 < n; ++k) {
    C[k + 1] = ExpSO3(-(node_time_s[k + 1] - node_time_s[k]) * w) * C[k] * delta_R[k];
  }
  for (size_t k = ref; k > 0; --k) {
    C[k - 1] = ExpSO3((node_time_s[k] - node_time_s[k - 1]) * w) * C[k] * delta_R[k - 1].transpose();
  }

  const Eigen::Vector3d lever = d.config.gnss.lever_arm_b_m;
  init.states.resize(n);
  for (size_t k = 0; k < n; ++k) {
    EcefNavState& s = init.states[k];
    const double t = node_time_s[k];
    s.time_s = t;
    s.q_e_b = Eigen::Quaterniond(C[k]).normalized();
    const Eigen::Vector3d r_ant = FixAt(d.gnss, fixes, t);
    s.r_e_m = r_ant - C[k] * lever;
    if (in_static(t)) {
      s.v_e_mps.setZero();
    } else {
      s.v_e_mps = (FixAt(d.gnss, fixes, t + kVelocityHalfWindow_s) - FixAt(d.gnss, fixes, t - kVelocityHalfWindow_s)) /
                  (2.0 * kVelocityHalfWindow_s);
    }
  }
  return init;
}

std::vector<EcefNavState> StatesFromTrajectory(const std::vector<NavState>& trajectory,
                                               const std::vector<double>& node_time_s) {
  std::vector<EcefNavState> states;
  states.reserve(node_time_s.size());
  size_t j = 0;
  for (double t : node_time_s) {
    while (j + 1 < trajectory.size() && trajectory[j + 1].time_s <= t) ++j;
    EcefNavState s = EcefFromNav(trajectory[j]);
    if (j + 1 < trajectory.size() && t > trajectory[j].time_s) {
      const EcefNavState b = EcefFromNav(trajectory[j + 1]);
      const double a = std::min(1.0, (t - trajectory[j].time_s) / (trajectory[j + 1].time_s - trajectory[j].time_s));
      s.r_e_m += a * (b.r_e_m - s.r_e_m);
      s.v_e_mps += a * (b.v_e_mps - s.v_e_mps);
      s.q_e_b = s.q_e_b.slerp(a, b.q_e_b);
    }
    s.time_s = t;
    states.push_back(s);
  }
  return states;
}

}  // namespace ldvcal::smoother
