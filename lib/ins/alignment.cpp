#include "ldvcal/ins/alignment.h"

#include <cmath>

#include "ldvcal/core/error.h"
#include "ldvcal/geodesy/earth.h"

namespace ldvcal {
namespace {

namespace as = alignment_state;
using StateVector = Eigen::Matrix<double, as::kNumStates, 1>;
using StateMatrix = AlignmentCovariance;

// Start of the interval of IMU sample i: the previous sample's time, or one nominal period
// before the first sample (SPEC §3: the first row's interval is one nominal period long).
double IntervalStart(const std::vector<ImuSample>& imu, std::size_t i) {
  if (i > 0) return imu[i - 1].time_s;
  const double period = imu.size() > 1 ? imu[1].time_s - imu[0].time_s : 0.01;
  return imu[0].time_s - period;
}

// F of the phi-angle error model for a vehicle at rest (docs/alignment.md §2; the general
// model with v = 0 and the position errors dropped, kf_error_model.h / docs/kalman-filter.md §2).
StateMatrix StaticSystemMatrix(const Eigen::Matrix3d& C_n_b, const Eigen::Vector3d& f_n_mps2,
                               const geodesy::Geodetic& position) {
  const double lat = position.lat_rad;
  const double rm = geodesy::MeridianRadius_m(lat) + position.height_m;
  const double rn = geodesy::TransverseRadius_m(lat) + position.height_m;
  const Eigen::Vector3d omega_ie_n = geodesy::EarthRate_n(lat);
  StateMatrix F = StateMatrix::Zero();
  // phi_dot = -omega_ie x phi + d omega_en(dV) - C_n_b eps.
  F.block<3, 3>(as::kAttitude, as::kAttitude) = -Skew(omega_ie_n);
  F(as::kAttitude + 0, as::kVelocity + 1) = -1.0 / rm;
  F(as::kAttitude + 1, as::kVelocity + 0) = 1.0 / rn;
  F(as::kAttitude + 2, as::kVelocity + 0) = std::tan(lat) / rn;
  F.block<3, 3>(as::kAttitude, as::kGyroBias) = -C_n_b;
  // dV_dot = f x phi + C_n_b nabla - 2 omega_ie x dV (East, North).
  F.block<2, 3>(as::kVelocity, as::kAttitude) = Skew(f_n_mps2).topRows<2>();
  F.block<2, 2>(as::kVelocity, as::kAccelBias) = C_n_b.topLeftCorner<2, 2>();
  F(as::kVelocity + 0, as::kVelocity + 1) = 2.0 * omega_ie_n.z();
  F(as::kVelocity + 1, as::kVelocity + 0) = -2.0 * omega_ie_n.z();
  return F;
}

}  // namespace

bool AlignmentOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (!(update_interval_s > 0.0)) return fail("update_interval_s must be > 0");
  if (!(zero_velocity_sigma_mps > 0.0)) return fail("zero_velocity_sigma_mps must be > 0");
  if (!(prior_tilt_sigma_rad > 0.0) || !(prior_heading_sigma_rad > 0.0)) {
    return fail("prior sigmas must be > 0");
  }
  if (known_gyro_bias_b_radps) {
    if (!known_gyro_bias_b_radps->allFinite()) return fail("known_gyro_bias_b_radps must be finite");
    if (!(known_gyro_bias_sigma_radps.minCoeff() > 0.0) || !known_gyro_bias_sigma_radps.allFinite()) {
      return fail("known_gyro_bias_sigma_radps must be > 0 and finite on every axis");
    }
  }
  return mechanization.IsValid(why);
}

CoarseAlignment CoarseAlign(const Eigen::Vector3d& f, const Eigen::Vector3d& omega) {
  CoarseAlignment out;
  // f_b = C_b_n [0, 0, g] = g [-cos p sin r, sin p, cos p cos r] (third row of Rz Rx Ry).
  out.euler.roll_rad = std::atan2(-f.x(), f.z());
  out.euler.pitch_rad = std::atan2(f.y(), std::hypot(f.x(), f.z()));
  // Level the rate: omega_l = Rx(p) Ry(r) omega_b = Rz(y)^T omega_ie_n
  //                        = [Omega cos L sin y, Omega cos L cos y, Omega sin L].
  const Eigen::Vector3d omega_l = RotX(out.euler.pitch_rad) * RotY(out.euler.roll_rad) * omega;
  out.euler.yaw_rad = std::atan2(omega_l.x(), omega_l.y());
  out.C_n_b = DcmFromEuler(out.euler);
  return out;
}

CoarseAlignment CoarseAlignFromImu(const std::vector<ImuSample>& imu, double start_s, double end_s,
                                   double lat_rad, const ImuConfig& config,
                                   const Eigen::Vector3d& gyro_bias_b_radps) {
  Eigen::Vector3d sum_dv = Eigen::Vector3d::Zero(), sum_dtheta = Eigen::Vector3d::Zero();
  double duration = 0.0;
  for (std::size_t i = 0; i < imu.size(); ++i) {
    if (imu[i].time_s <= start_s || imu[i].time_s > end_s) continue;
    sum_dv += imu[i].dvel_b_mps.cast<double>();
    sum_dtheta += imu[i].dtheta_b_rad.cast<double>();
    duration += imu[i].time_s - IntervalStart(imu, i);
  }
  if (!(duration > 0.0)) {
    throw InputError("alignment: no IMU data in the static period (" + std::to_string(start_s) +
                     ", " + std::to_string(end_s) + "] s");
  }
  CoarseAlignment out = CoarseAlign(sum_dv / duration, sum_dtheta / duration - gyro_bias_b_radps);
  // Expected errors (docs/alignment.md §1): tilt nabla/g and VRW/(g sqrt T); heading
  // eps/(Omega cos L) and ARW/(Omega cos L sqrt T), plus the tilt seen through tan L.
  const double g = sum_dv.norm() / duration;
  const double tilt_var = std::pow(config.accel_bias_mps2 / g, 2) +
                          std::pow(config.accel_vrw_mpspsqrts / g, 2) / duration;
  const double omega_h = geodesy::kEarthRate_radps * std::cos(lat_rad);
  const double heading_var = (std::pow(config.gyro_bias_radps, 2) +
                              std::pow(config.gyro_arw_radpsqrts, 2) / duration) / (omega_h * omega_h) +
                             tilt_var * std::pow(std::tan(lat_rad), 2);
  out.tilt_sigma_rad = std::sqrt(tilt_var);
  out.heading_sigma_rad = std::sqrt(heading_var);
  return out;
}

AlignmentResult Align(const std::vector<ImuSample>& imu, const geodesy::Geodetic& position,
                      const ImuConfig& config, double static_start_s, double static_end_s,
                      const AlignmentOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("alignment options: " + why);
  if (!(static_end_s - static_start_s >= 2.0 * options.update_interval_s)) {
    throw InputError("alignment: the static period must last at least two update intervals");
  }
  AlignmentResult result;
  // With a known gyro bias its sigma takes the place of the turn-on sigma in every expected
  // error and prior below (the largest axis for the scalar ones: conservative).
  const Eigen::Vector3d known_bias =
      options.known_gyro_bias_b_radps ? *options.known_gyro_bias_b_radps : Eigen::Vector3d::Zero();
  const Eigen::Vector3d gyro_bias_prior_sigma =
      options.known_gyro_bias_b_radps ? options.known_gyro_bias_sigma_radps
                                      : Eigen::Vector3d::Constant(config.gyro_bias_radps);
  ImuConfig effective = config;
  effective.gyro_bias_radps = gyro_bias_prior_sigma.maxCoeff();
  result.coarse =
      CoarseAlignFromImu(imu, static_start_s, static_end_s, position.lat_rad, effective, known_bias);

  std::size_t first = 0;
  while (first < imu.size() && imu[first].time_s <= static_start_s) ++first;

  NavState initial;
  initial.time_s = IntervalStart(imu, first);
  initial.q_n_b = Eigen::Quaterniond(result.coarse.C_n_b);
  initial.position = position;
  MechanizationOptions mech_options = options.mechanization;
  mech_options.vertical = VerticalChannel::kExternalHeight;
  StrapdownMechanization mech(initial, mech_options);

  // Prior (docs/alignment.md §2): wide around the coarse attitude; biases at their turn-on
  // sigma; velocity known to be zero.
  StateMatrix P = StateMatrix::Zero();
  P(as::kAttitude + 0, as::kAttitude + 0) = std::pow(options.prior_tilt_sigma_rad, 2);
  P(as::kAttitude + 1, as::kAttitude + 1) = std::pow(options.prior_tilt_sigma_rad, 2);
  P(as::kAttitude + 2, as::kAttitude + 2) = std::pow(options.prior_heading_sigma_rad, 2);
  for (int i = 0; i < 2; ++i) {
    P(as::kVelocity + i, as::kVelocity + i) = std::pow(options.zero_velocity_sigma_mps, 2);
    P(as::kAccelBias + i, as::kAccelBias + i) = std::pow(config.accel_bias_mps2, 2);
  }
  for (int i = 0; i < 3; ++i) {
    P(as::kGyroBias + i, as::kGyroBias + i) = std::pow(gyro_bias_prior_sigma(i), 2);
  }
  // Continuous process noise: ARW on the attitude, VRW on the horizontal velocity (isotropic,
  // so their rotation into n leaves them unchanged).
  StateMatrix Qc = StateMatrix::Zero();
  for (int i = 0; i < 3; ++i) Qc(as::kAttitude + i, as::kAttitude + i) = std::pow(config.gyro_arw_radpsqrts, 2);
  for (int i = 0; i < 2; ++i) Qc(as::kVelocity + i, as::kVelocity + i) = std::pow(config.accel_vrw_mpspsqrts, 2);
  const double r_zv = std::pow(options.zero_velocity_sigma_mps, 2);

  Eigen::Vector3d gyro_bias = known_bias, accel_bias = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_dv_n = Eigen::Vector3d::Zero();
  double interval_s = 0.0;
  double next_update_s = initial.time_s + options.update_interval_s;
  std::size_t i = first;
  for (; i < imu.size() && imu[i].time_s <= static_end_s; ++i) {
    const double dt = imu[i].time_s - mech.state().time_s;
    ImuSampleDouble corrected = ToDouble(imu[i]);
    corrected.dtheta_b_rad -= gyro_bias * dt;
    corrected.dvel_b_mps -= accel_bias * dt;
    sum_dv_n += mech.state().q_n_b * corrected.dvel_b_mps;
    interval_s += dt;
    mech.Update(corrected, position.height_m, 0.0);
    // Update at the IMU epoch nearest each multiple of the interval (half a sample early).
    if (imu[i].time_s < next_update_s - 0.5 * dt) continue;
    next_update_s += options.update_interval_s;

    const NavState& s = mech.state();
    const Eigen::Matrix3d C_n_b = s.q_n_b.toRotationMatrix();
    StateMatrix Phi, Q;
    DiscretizeLinearModel<as::kNumStates>(StaticSystemMatrix(C_n_b, sum_dv_n / interval_s, position),
                                          Qc, interval_s, &Phi, &Q);
    P = Phi * P * Phi.transpose() + Q;
    sum_dv_n.setZero();
    interval_s = 0.0;

    // Zero-velocity update: z = v_computed - 0 = dV.
    Eigen::Matrix<double, 2, as::kNumStates> H = Eigen::Matrix<double, 2, as::kNumStates>::Zero();
    H(0, as::kVelocity + 0) = 1.0;
    H(1, as::kVelocity + 1) = 1.0;
    const Eigen::Vector2d z = s.v_n_mps.head<2>();
    const Eigen::Matrix2d S = H * P * H.transpose() + r_zv * Eigen::Matrix2d::Identity();
    const Eigen::Matrix<double, as::kNumStates, 2> K = P * H.transpose() * S.inverse();
    const StateVector x = K * z;
    const StateMatrix I_KH = StateMatrix::Identity() - K * H;
    P = I_KH * P * I_KH.transpose() + r_zv * K * K.transpose();  // Joseph form
    P = (0.5 * (P + P.transpose())).eval();  // eval: the transpose aliases P
    ++result.zero_velocity_updates;

    // Closed-loop feedback (docs/kalman-filter.md §5).
    NavState fed = s;
    fed.q_n_b = (ExpQuaternion(x.segment<3>(as::kAttitude)) * s.q_n_b).normalized();
    fed.v_n_mps.head<2>() -= x.segment<2>(as::kVelocity);
    fed.v_n_mps.z() = 0.0;
    mech.set_state(fed);
    gyro_bias += x.segment<3>(as::kGyroBias);
    accel_bias.head<2>() += x.segment<2>(as::kAccelBias);

    result.trajectory.push_back(fed);
    AlignmentHistoryRow row;
    row.time_s = fed.time_s;
    row.euler = EulerFromQuaternion(fed.q_n_b);
    row.phi_sigma_rad = P.diagonal().segment<3>(as::kAttitude).cwiseSqrt();
    row.gyro_bias_b_radps = gyro_bias;
    result.history.push_back(row);
  }
  if (result.zero_velocity_updates < 2) {
    throw InputError("alignment: the static period holds fewer than two update intervals of IMU data");
  }
  result.state = mech.state();
  // The vehicle stood still at the known position: the mechanization's integrated position, off
  // it by what the zero-velocity updates left of the velocity (4-9 cm on paper-sim, session 10),
  // is not the better one (the header's promise, docs/alignment.md).
  result.state.position = position;
  result.next_imu_index = i;
  result.covariance = P;
  result.gyro_bias_b_radps = gyro_bias;
  result.accel_bias_b_mps2 = accel_bias;
  result.heading_sigma_rad = std::sqrt(P(as::kAttitude + 2, as::kAttitude + 2));
  // The East gyro's bias sigma; the body axes are not yet known in n, so the largest axis.
  result.heading_limit_rad =
      effective.gyro_bias_radps / (geodesy::kEarthRate_radps * std::cos(position.lat_rad));
  return result;
}

MeanPosition MeanGnssPosition(const std::vector<GnssSample>& gnss, double start_s, double end_s) {
  MeanPosition out;
  double lat = 0.0, lon = 0.0, h = 0.0;
  Eigen::Vector3d sum_var = Eigen::Vector3d::Zero();
  for (const GnssSample& g : gnss) {
    if (g.time_s < start_s || g.time_s > end_s) continue;
    // Averaging latitude and longitude directly is exact to first order in the spread (metres
    // over a radius of 6.4e6 m) and the vehicle is at rest.
    lat += g.lat_rad;
    lon += g.lon_rad;
    h += g.height_m;
    sum_var += g.sigma_enu_m.cwiseAbs2();
    ++out.samples;
  }
  if (out.samples == 0) return out;
  const double n = out.samples;
  out.position = {lat / n, lon / n, h / n};
  // Standard error of the mean for independent samples.
  out.sigma_enu_m = (sum_var / (n * n)).cwiseSqrt();
  return out;
}

AlignmentResult AlignDataset(const Dataset& dataset, const AlignmentOptions& options) {
  const AlignmentConfig& window = dataset.config.alignment;
  const MeanPosition antenna = MeanGnssPosition(dataset.gnss, window.static_start_s, window.static_end_s);
  if (antenna.samples == 0) {
    throw InputError("alignment: no DGPS sample in the static period [" +
                     std::to_string(window.static_start_s) + ", " +
                     std::to_string(window.static_end_s) + "] s");
  }
  const CoarseAlignment coarse = CoarseAlignFromImu(dataset.imu, window.static_start_s, window.static_end_s,
                                                    antenna.position.lat_rad, dataset.config.imu);
  // IMU = antenna - C_n_b l (the coarse attitude is good to 1e-3 rad: millimetres for metre arms).
  const Eigen::Vector3d arm_n = coarse.C_n_b * dataset.config.gnss.lever_arm_b_m;
  const Eigen::Vector3d d_geo =
      geodesy::GeodeticDeltaFromEnu(antenna.position.lat_rad, antenna.position.height_m, arm_n);
  const geodesy::Geodetic imu_position{antenna.position.lat_rad - d_geo.x(),
                                       antenna.position.lon_rad - d_geo.y(),
                                       antenna.position.height_m - d_geo.z()};
  return Align(dataset.imu, imu_position, dataset.config.imu, window.static_start_s,
               window.static_end_s, options);
}

}  // namespace ldvcal
