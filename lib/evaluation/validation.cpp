#include "ldvcal/evaluation/validation.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>

#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/geodesy/coordinates.h"

namespace ldvcal::evaluation {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// Midpoints over a quarter turn for HorizontalRadius: the integrand is smooth and periodic, so
/// the midpoint rule converges geometrically; 64 points are exact to ~1e-12 for axis ratios
/// up to 1e3.
constexpr int kRadiusAngles = 64;
constexpr int kRadiusBisections = 60;

using Track = std::vector<Eigen::Vector2d>;  // error_en_m per row

// How one calibration.json name changes the LdvCalibration the dead reckoning applies: adds
// `delta` (in the name's unit). Empty function: the name is not applied to this drive.
using Perturbation = std::function<void(double delta, LdvCalibration*)>;

Perturbation PerturbationOf(const std::string& name, const CalibrationResult& calibration, bool lever_arm_applied) {
  const bool per_beam = calibration.Find("tilt_error_beam1_deg") && calibration.Find("tilt_error_beam2_deg");
  if (name == "heading_misalignment_deg") return [](double d, LdvCalibration* c) { c->heading_misalignment_rad += d * kDegToRad; };
  if (name == "pitch_misalignment_deg") return [](double d, LdvCalibration* c) { c->pitch_misalignment_rad += d * kDegToRad; };
  if (name == "roll_misalignment_deg") return [](double d, LdvCalibration* c) { c->roll_misalignment_rad += d * kDegToRad; };
  if (per_beam && name == "tilt_error_beam1_deg") return [](double d, LdvCalibration* c) { c->tilt_error_beam1_rad += d * kDegToRad; };
  if (per_beam && name == "tilt_error_beam2_deg") return [](double d, LdvCalibration* c) { c->tilt_error_beam2_rad += d * kDegToRad; };
  if (!per_beam && name == "tilt_error_deg") {
    // ReadCalibrationJson applies the mean tilt error to both beams.
    return [](double d, LdvCalibration* c) {
      c->tilt_error_beam1_rad += d * kDegToRad;
      c->tilt_error_beam2_rad += d * kDegToRad;
    };
  }
  if (name == "ldv_time_offset_s") return [](double d, LdvCalibration* c) { c->time_offset_s += d; };
  if (lever_arm_applied) {
    for (int axis = 0; axis < 3; ++axis) {
      if (name == std::string("ldv_lever_arm_") + "xyz"[axis] + "_m") {
        return [axis](double d, LdvCalibration* c) { c->lever_arm_b_m[axis] += d; };
      }
    }
  }
  return {};
}

double Get(const std::map<std::string, double>& values, const std::string& key, double fallback) {
  const auto it = values.find(key);
  return it == values.end() ? fallback : it->second;
}

// The true calibration of a simulated drive (truth.yaml names), lever arm as applied.
bool TrueCalibration(const Dataset& dataset, const LdvCalibration& applied, bool lever_arm_applied,
                     LdvCalibration* truth) {
  const std::map<std::string, double>& t = dataset.truth_values;
  if (t.find("heading_misalignment_deg") == t.end()) return false;
  *truth = applied;
  truth->heading_misalignment_rad = Get(t, "heading_misalignment_deg", 0.0) * kDegToRad;
  truth->pitch_misalignment_rad = Get(t, "pitch_misalignment_deg", 0.0) * kDegToRad;
  truth->roll_misalignment_rad = Get(t, "roll_misalignment_deg", 0.0) * kDegToRad;
  const double mean_tilt_deg = Get(t, "tilt_error_deg", 0.0);
  truth->tilt_error_beam1_rad = Get(t, "tilt_error_beam1_deg", mean_tilt_deg) * kDegToRad;
  truth->tilt_error_beam2_rad = Get(t, "tilt_error_beam2_deg", mean_tilt_deg) * kDegToRad;
  truth->time_offset_s = Get(t, "ldv_time_offset_s", 0.0);
  if (lever_arm_applied) {
    for (int axis = 0; axis < 3; ++axis) {
      truth->lever_arm_b_m[axis] = Get(t, std::string("ldv_lever_arm_") + "xyz"[axis] + "_m", applied.lever_arm_b_m[axis]);
    }
  }
  return true;
}

HorizontalPrediction Predict(const Eigen::Matrix2d& covariance) {
  HorizontalPrediction p;
  p.covariance_en_m2 = 0.5 * (covariance + covariance.transpose());
  p.sigma_h_m = std::sqrt(std::max(0.0, p.covariance_en_m2.trace()));
  p.r95_m = HorizontalRadius(p.covariance_en_m2, 0.95);
  return p;
}

double Nees(const Eigen::Vector2d& e, const Eigen::Matrix2d& P) {
  const Eigen::LDLT<Eigen::Matrix2d> ldlt(P);
  if (!P.allFinite() || ldlt.info() != Eigen::Success || !(ldlt.vectorD().array() > 0.0).all()) return kNaN;
  return e.dot(ldlt.solve(e));
}

// Index of the DGPS sample at time t (the error rows are at DGPS epochs), or the nearest.
std::size_t GnssIndexAt(const std::vector<GnssSample>& gnss, double t) {
  const auto it = std::lower_bound(gnss.begin(), gnss.end(), t,
                                   [](const GnssSample& g, double time) { return g.time_s < time; });
  if (it == gnss.end()) return gnss.size() - 1;
  if (it != gnss.begin() && std::abs(std::prev(it)->time_s - t) < std::abs(it->time_s - t)) {
    return static_cast<std::size_t>(std::prev(it) - gnss.begin());
  }
  return static_cast<std::size_t>(it - gnss.begin());
}

double MedianLdvInterval_s(const std::vector<LdvSample>& ldv) {
  if (ldv.size() < 2) return 0.0;
  std::vector<double> dt;
  dt.reserve(ldv.size() - 1);
  for (std::size_t k = 1; k < ldv.size(); ++k) dt.push_back(ldv[k].time_s - ldv[k - 1].time_s);
  std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
  return dt[dt.size() / 2];
}

// What `ldvcal deadreckon` applies: the calibration's lever arm if it estimated one, else the
// dataset's; the alignment is this drive's own (no known gyro bias).
DeadReckoningOptions AsDeadReckon(DeadReckoningOptions dr, bool lever_arm_applied) {
  dr.alignment.known_gyro_bias_b_radps.reset();
  dr.lever_arm_source = lever_arm_applied ? LeverArmSource::kCalibration : LeverArmSource::kDataset;
  return dr;
}
LdvCalibration AppliedCalibration(const Dataset& dataset, const CalibrationResult& calibration, bool lever_arm_applied) {
  LdvCalibration applied = calibration.calibration;
  if (!lever_arm_applied) applied.lever_arm_b_m = dataset.config.ldv.lever_arm_b_m;
  return applied;
}

// The parameters to propagate: those of the covariance (or, without one, the sigmas) that this
// drive's dead reckoning applies; the others' names go to *ignored.
struct Propagated {
  std::string name;
  Perturbation perturb;
  int index = -1;  // in calibration.covariance_names; -1: sigma only
  double sigma = 0.0;
};

std::vector<Propagated> PropagatedParameters(const CalibrationResult& calibration, bool lever_arm_applied,
                                             std::vector<std::string>* ignored) {
  std::vector<Propagated> propagated;
  const bool have_covariance = calibration.covariance.size() > 0;
  std::vector<std::string> names = calibration.covariance_names;
  if (!have_covariance) {
    names.clear();
    for (const CalibrationParameter& p : calibration.parameters) names.push_back(p.name);
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    Perturbation perturb = PerturbationOf(names[i], calibration, lever_arm_applied);
    double sigma = kNaN;
    if (have_covariance) {
      sigma = std::sqrt(calibration.covariance(static_cast<int>(i), static_cast<int>(i)));
    } else if (const CalibrationParameter* p = calibration.Find(names[i])) {
      sigma = p->sigma;
    }
    if (!perturb || !std::isfinite(sigma) || !(sigma > 0.0)) {
      ignored->push_back(names[i]);
      continue;
    }
    propagated.push_back({names[i], std::move(perturb), have_covariance ? static_cast<int>(i) : -1, sigma});
  }
  return propagated;
}

// Their covariance: the calibration's rows and columns, or diagonal from the sigmas.
Eigen::MatrixXd PropagatedCovariance(const CalibrationResult& calibration, const std::vector<Propagated>& propagated) {
  const bool have_covariance = calibration.covariance.size() > 0;
  const int k = static_cast<int>(propagated.size());
  Eigen::MatrixXd P_c = Eigen::MatrixXd::Zero(k, k);
  for (int a = 0; a < k; ++a) {
    for (int b = 0; b < k; ++b) {
      P_c(a, b) = have_covariance ? calibration.covariance(propagated[a].index, propagated[b].index)
                                  : (a == b ? propagated[a].sigma * propagated[a].sigma : 0.0);
    }
  }
  return P_c;
}

// *out = imu with a constant bias (rad/s on axes 0-2, m/s^2 on axes 3-5 of dtheta, dvel) added.
void WithImuBias(const std::vector<ImuSample>& imu, int axis, double bias, std::vector<ImuSample>* out) {
  *out = imu;
  for (std::size_t s = 0; s < out->size(); ++s) {
    // Each increment integrates the bias over its own interval; the first one is one nominal
    // period long (SPEC §3).
    const double dt = s > 0 ? imu[s].time_s - imu[s - 1].time_s : (imu.size() > 1 ? imu[1].time_s - imu[0].time_s : 0.0);
    // Added in double, stored at the samples' storage precision (measurements.h): the central
    // difference's +h and -h runs round alike, so the slope keeps its sign and size.
    SampleScalar& stored = axis < 3 ? (*out)[s].dtheta_b_rad[axis] : (*out)[s].dvel_b_mps[axis - 3];
    stored = static_cast<SampleScalar>(static_cast<double>(stored) + bias * dt);
  }
}

// Trapezoidal moments along the dead-reckoned track, from its start: of the time (M0), of the
// displacement d (M1, M2) and of the direction of travel uu^T (U), for the angle random walk's and
// the LDV noise's covariance (the file comment).
struct TrackMoments {
  explicit TrackMoments(double start_time_s) : t_prev(start_time_s) {}
  void Add(double t, const Eigen::Vector2d& d, const Eigen::Matrix2d& uu) {
    const double ds = t - t_prev;
    M0 += ds;
    M1 += 0.5 * ds * (d + d_prev);
    M2 += 0.5 * ds * (d * d.transpose() + d_prev * d_prev.transpose());
    U += 0.5 * ds * (uu + uu_prev);
    d_prev = d;
    uu_prev = uu;
    t_prev = t;
  }
  // The integral of (d - d(t))(d - d(t))^T dt to now, d the present displacement: the position
  // covariance per unit ARW variance, before the 90° turn.
  Eigen::Matrix2d ArwPart(const Eigen::Vector2d& d) const {
    return M0 * d * d.transpose() - d * M1.transpose() - M1 * d.transpose() + M2;
  }
  double M0 = 0.0;
  Eigen::Vector2d M1 = Eigen::Vector2d::Zero(), d_prev = Eigen::Vector2d::Zero();
  Eigen::Matrix2d M2 = Eigen::Matrix2d::Zero(), U = Eigen::Matrix2d::Zero(), uu_prev = Eigen::Matrix2d::Zero();
  double t_prev;
};

// The comparison at the last row: the error against the total and the calibration's prediction.
ValidationComparison FinalEpoch(const ValidationRow& last, bool has_truth) {
  ValidationComparison c;
  c.calibration_error_m = c.calibration_normalized_error = c.calibration_nees = kNaN;
  c.time_s = last.time_s;
  c.horizontal_error_m = last.horizontal_error_m;
  c.normalized_error = last.horizontal_error_m / last.total.sigma_h_m;
  c.nees = Nees(last.error_en_m, last.total.covariance_en_m2);
  if (has_truth) {
    c.calibration_error_m = last.calibration_error_en_m.norm();
    c.calibration_normalized_error = c.calibration_error_m / last.calibration.sigma_h_m;
    c.calibration_nees = Nees(last.calibration_error_en_m, last.calibration.covariance_en_m2);
  }
  return c;
}

}  // namespace

bool ValidationOptions::IsValid(std::string* why) const {
  std::string w;
  if (!dead_reckoning.IsValid(&w)) w = "dead_reckoning: " + w;
  else if (!(step_sigmas > 0.0) || !std::isfinite(step_sigmas)) w = "step_sigmas must be > 0";
  if (w.empty()) return true;
  if (why != nullptr) *why = w;
  return false;
}

double HorizontalRadius(const Eigen::Matrix2d& covariance_en_m2, double probability) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(0.5 * (covariance_en_m2 + covariance_en_m2.transpose()));
  const double l1 = std::max(0.0, eig.eigenvalues()(0));
  const double l2 = std::max(0.0, eig.eigenvalues()(1));
  if (!(l1 + l2 > 0.0) || !(probability > 0.0 && probability < 1.0)) return 0.0;
  auto cdf = [&](double r) {
    double sum = 0.0;
    for (int j = 0; j < kRadiusAngles; ++j) {
      const double theta = (j + 0.5) * (0.5 * kPi / kRadiusAngles);
      const double g = l1 * std::cos(theta) * std::cos(theta) + l2 * std::sin(theta) * std::sin(theta);
      sum += g > 0.0 ? 1.0 - std::exp(-r * r / (2.0 * g)) : 1.0;
    }
    return sum / kRadiusAngles;
  };
  // cdf(3 sqrt(l1 + l2)) >= 1 - exp(-4.5) = 0.989; widen for probabilities beyond it.
  double lo = 0.0, hi = 3.0 * std::sqrt(l1 + l2);
  while (cdf(hi) < probability) hi *= 2.0;
  for (int i = 0; i < kRadiusBisections; ++i) {
    const double mid = 0.5 * (lo + hi);
    (cdf(mid) < probability ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

ValidationResult Validate(const Dataset& dataset, const CalibrationResult& calibration,
                          const ValidationOptions& options, ProgressCallback progress) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("validate options: " + why);
  if (calibration.covariance.size() > 0 &&
      (calibration.covariance.rows() != static_cast<int>(calibration.covariance_names.size()) ||
       calibration.covariance.cols() != calibration.covariance.rows())) {
    throw InputError("validate: the calibration's covariance does not match its names");
  }
  ValidationResult result;

  const bool lever_arm_applied = calibration.Find("ldv_lever_arm_x_m") != nullptr;
  const DeadReckoningOptions dr = AsDeadReckon(options.dead_reckoning, lever_arm_applied);
  const LdvCalibration applied = AppliedCalibration(dataset, calibration, lever_arm_applied);
  result.applied = applied;

  const std::vector<Propagated> propagated =
      PropagatedParameters(calibration, lever_arm_applied, &result.ignored_parameters);
  const int k = static_cast<int>(propagated.size());
  const Eigen::MatrixXd P_c = PropagatedCovariance(calibration, propagated);

  LdvCalibration truth;
  result.has_truth = TrueCalibration(dataset, applied, lever_arm_applied, &truth);
  const ImuConfig& imu_config = dataset.config.imu;
  const double imu_sigmas[6] = {imu_config.gyro_bias_radps, imu_config.gyro_bias_radps, imu_config.gyro_bias_radps,
                                imu_config.accel_bias_mps2, imu_config.accel_bias_mps2, imu_config.accel_bias_mps2};
  int imu_axes = 0;
  if (options.include_sensor_errors) {
    for (double s : imu_sigmas) imu_axes += s > 0.0 ? 1 : 0;
  }
  const int total_runs = 1 + 2 * k + 2 * imu_axes + (result.has_truth ? 1 : 0);
  int runs_done = 0;
  auto run = [&](const Dataset& data, const LdvCalibration& c) {
    DeadReckoningResult r = DeadReckon(data, c, dr);
    ++runs_done;
    if (progress) progress(static_cast<double>(runs_done) / total_runs);
    return r;
  };
  auto track_of = [](const DeadReckoningResult& r) {
    Track t;
    for (const DeadReckoningErrorRow& row : r.errors) t.push_back(row.error_en_m);
    return t;
  };

  result.dead_reckoning = run(dataset, applied);
  const std::vector<DeadReckoningErrorRow>& rows = result.dead_reckoning.errors;
  // A perturbed run ends on the same DGPS epochs, but a shifted LDV time can drop or add the
  // last one: the rows compared are the common prefix.
  std::size_t n = rows.size();
  std::vector<std::vector<Eigen::Vector2d>> J_cal(static_cast<std::size_t>(k));  // per parameter, per row (m/unit)
  for (int a = 0; a < k; ++a) {
    const double h = options.step_sigmas * propagated[a].sigma;
    LdvCalibration plus = applied, minus = applied;
    propagated[a].perturb(h, &plus);
    propagated[a].perturb(-h, &minus);
    const Track tp = track_of(run(dataset, plus));
    const Track tm = track_of(run(dataset, minus));
    n = std::min({n, tp.size(), tm.size()});
    for (std::size_t r = 0; r < n; ++r) J_cal[a].push_back((tp[r] - tm[r]) / (2.0 * h));
  }
  std::vector<Eigen::Matrix2d> P_imu(rows.size(), Eigen::Matrix2d::Zero());
  if (imu_axes > 0) {
    Dataset perturbed = dataset;
    for (int axis = 0; axis < 6; ++axis) {
      const double sigma = imu_sigmas[axis];
      if (!(sigma > 0.0)) continue;
      const double h = options.step_sigmas * sigma;
      Track tracks[2];
      for (int side = 0; side < 2; ++side) {
        const double bias = side == 0 ? h : -h;
        WithImuBias(dataset.imu, axis, bias, &perturbed.imu);
        tracks[side] = track_of(run(perturbed, applied));
      }
      n = std::min({n, tracks[0].size(), tracks[1].size()});
      for (std::size_t r = 0; r < n; ++r) {
        const Eigen::Vector2d J = (tracks[0][r] - tracks[1][r]) / (2.0 * h);
        P_imu[r] += J * (sigma * sigma) * J.transpose();
      }
    }
  }
  Track truth_track;
  if (result.has_truth) {
    truth_track = track_of(run(dataset, truth));
    n = std::min(n, truth_track.size());
  }
  result.dead_reckoning_runs = runs_done;

  // Angle random walk and LDV noise along the dead-reckoned track (file comment).
  const double arw = options.include_sensor_errors ? imu_config.gyro_arw_radpsqrts : 0.0;
  // The alignment's heading variance less the turn-on bias's part (eps / (Omega cos L), already
  // in P_imu): what the sensor noise leaves, however far the fine alignment converged.
  const AlignmentResult& alignment = result.dead_reckoning.alignment;
  const double sigma_psi0_sq =
      options.include_sensor_errors
          ? std::max(0.0, alignment.heading_sigma_rad * alignment.heading_sigma_rad -
                              alignment.heading_limit_rad * alignment.heading_limit_rad)
          : 0.0;
  const double ldv_noise_density =
      options.include_sensor_errors
          ? dataset.config.ldv.velocity_noise_mps * dataset.config.ldv.velocity_noise_mps * MedianLdvInterval_s(dataset.ldv.samples)
          : 0.0;
  const geodesy::LocalEnu enu(result.dead_reckoning.alignment.state.position);
  Eigen::Matrix2d R90;
  R90 << 0.0, -1.0, 1.0, 0.0;
  TrackMoments moments(result.dead_reckoning.summary.start_time_s);

  result.rows.resize(n);
  int within = 0;
  for (std::size_t r = 0; r < n; ++r) {
    ValidationRow& row = result.rows[r];
    row.time_s = rows[r].time_s;
    row.distance_m = rows[r].distance_m;
    row.error_en_m = rows[r].error_en_m;
    row.horizontal_error_m = rows[r].horizontal_error_m;

    Eigen::Matrix2d P_cal = Eigen::Matrix2d::Zero();
    if (k > 0) {
      Eigen::MatrixXd J(2, k);
      for (int a = 0; a < k; ++a) J.col(a) = J_cal[a][r];
      P_cal = J * P_c * J.transpose();
    }
    // Trapezoidal moments of the displacement and of the direction of travel.
    const NavState& s = result.dead_reckoning.trajectory[r];
    const Eigen::Vector2d d = enu.Forward(s.position).head<2>();
    const Eigen::Vector2d v = s.v_n_mps.head<2>();
    const Eigen::Matrix2d uu = v.norm() >= dr.standstill_speed_mps ? Eigen::Matrix2d(v * v.transpose() / v.squaredNorm())
                                                                   : Eigen::Matrix2d::Zero();
    moments.Add(row.time_s, d, uu);
    const Eigen::Matrix2d turned = sigma_psi0_sq * d * d.transpose() + arw * arw * moments.ArwPart(d);
    const Eigen::Matrix2d P_sensors = P_imu[r] + R90 * turned * R90.transpose() + ldv_noise_density * moments.U;
    const Eigen::Vector3d& gnss_sigma = dataset.gnss[GnssIndexAt(dataset.gnss, row.time_s)].sigma_enu_m;
    const Eigen::Matrix2d P_dgps = gnss_sigma.head<2>().cwiseAbs2().asDiagonal();

    row.calibration = Predict(P_cal);
    row.total = Predict(P_cal + P_sensors + P_dgps);
    row.sigma_h_sensors_m = std::sqrt(std::max(0.0, P_sensors.trace()));
    row.sigma_h_dgps_m = std::sqrt(P_dgps.trace());
    if (result.has_truth) row.calibration_error_en_m = rows[r].error_en_m - truth_track[r];
    if (row.horizontal_error_m <= row.total.r95_m) ++within;
  }
  result.within_r95 = n > 0 ? static_cast<double>(within) / static_cast<double>(n) : kNaN;

  for (int a = 0; a < k; ++a) {
    PropagatedParameter p;
    p.name = propagated[a].name;
    p.sigma = propagated[a].sigma;
    if (n > 0) p.final_sensitivity_en_m = J_cal[a][n - 1] * propagated[a].sigma;
    result.parameters.push_back(p);
  }
  if (n == 0) throw InputError("validate: the dead reckoning compared no DGPS epoch");
  result.final_epoch = FinalEpoch(result.rows.back(), result.has_truth);
  return result;
}

}  // namespace ldvcal::evaluation
