#include "ldvcal/estimation/kalman_calibrator.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <memory>

#include "ldvcal/core/error.h"
#include "ldvcal/estimation/beam_tilt_check.h"
#include "ldvcal/estimation/kf_error_model.h"
#include "ldvcal/geodesy/earth.h"
#include "ldvcal/ins/mechanization.h"
#include "ldvcal/math/rotation.h"
#include "ldvcal/sensors/janus_ldv.h"

namespace ldvcal {
namespace {

using kf::HorizontalJacobian;
using kf::StateMatrix;
using kf::StateVector;
// Observations stacked in one update: at most the 6 rows of a method-A window or the 2 LDV rows
// and a few fixes of method C; bounded sizes keep them off the heap.
constexpr int kMaxRows = 12;
using ObservationVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxRows, 1>;
using ObservationMatrix = Eigen::Matrix<double, Eigen::Dynamic, kf::kNumStates, 0, kMaxRows, kf::kNumStates>;
using ObservationCovariance = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxRows, kMaxRows>;
using GainMatrix = Eigen::Matrix<double, kf::kNumStates, Eigen::Dynamic, 0, kf::kNumStates, kMaxRows>;

// A parameter counts as observable when the data shrank its sigma to less than this fraction
// of the prior: below that the estimate is the data's, not the prior's.
constexpr double kObservableSigmaRatio = 0.5;
// Windows of DGPS fixes break at gaps longer than this many nominal periods.
constexpr double kMaxGapPeriods = 2.0;

// ---- DGPS height profile (vertical channel) ---------------------------------------------------

// Centred least-squares line through the antenna heights of each fix's neighbourhood: height and
// vertical velocity at every fix, linearly interpolated in between (docs/kalman-filter.md §6).
class HeightProfile {
 public:
  HeightProfile(const std::vector<GnssSample>& gnss, double window_s) {
    const std::size_t n = gnss.size();
    time_.resize(n);
    height_.resize(n);
    rate_.resize(n);
    std::size_t lo = 0, hi = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double t = gnss[i].time_s;
      while (gnss[lo].time_s < t - 0.5 * window_s) ++lo;
      while (hi + 1 < n && gnss[hi + 1].time_s <= t + 0.5 * window_s) ++hi;
      double s_t = 0.0, s_h = 0.0;
      for (std::size_t j = lo; j <= hi; ++j) {
        s_t += gnss[j].time_s - t;
        s_h += gnss[j].height_m;
      }
      const double m = static_cast<double>(hi - lo + 1);
      const double t_mean = s_t / m, h_mean = s_h / m;
      double s_tt = 0.0, s_th = 0.0;
      for (std::size_t j = lo; j <= hi; ++j) {
        const double dt = gnss[j].time_s - t - t_mean;
        s_tt += dt * dt;
        s_th += dt * (gnss[j].height_m - h_mean);
      }
      const double slope = s_tt > 0.0 ? s_th / s_tt : 0.0;
      time_[i] = t;
      height_[i] = h_mean - slope * t_mean;
      rate_[i] = slope;
    }
  }

  /// Antenna height (m) and its rate (m/s) at t; the nearest end's values outside the data.
  void At(double t, double* height_m, double* rate_mps) {
    if (t <= time_.front()) {
      *height_m = height_.front();
      *rate_mps = rate_.front();
      return;
    }
    if (t >= time_.back()) {
      *height_m = height_.back();
      *rate_mps = rate_.back();
      return;
    }
    while (hint_ > 0 && time_[hint_] > t) --hint_;
    while (time_[hint_ + 1] < t) ++hint_;
    const double a = (t - time_[hint_]) / (time_[hint_ + 1] - time_[hint_]);
    *height_m = (1 - a) * height_[hint_] + a * height_[hint_ + 1];
    *rate_mps = (1 - a) * rate_[hint_] + a * rate_[hint_ + 1];
  }

 private:
  std::vector<double> time_, height_, rate_;
  std::size_t hint_ = 0;
};

// ---- Pending observations ---------------------------------------------------------------------

// One DGPS fix: residual INS antenna position minus fix (East, North, m) with its Jacobian at
// the fix's time and its variance.
struct DgpsResidual {
  double time_s;
  Eigen::Vector2d r;
  HorizontalJacobian H;
  Eigen::Vector2d variance;
};

// LDV residuals d = v_LDV - v_INS(LDV origin) (East, North, m/s), accumulated as moments: the sum
// of d, of H and of (t - t_ref) H, and of the noise covariances.
struct LdvAccumulator {
  int count = 0;
  double t_ref = 0.0;
  Eigen::Vector2d sum_d = Eigen::Vector2d::Zero();
  HorizontalJacobian sum_H = HorizontalJacobian::Zero();
  HorizontalJacobian sum_tH = HorizontalJacobian::Zero();
  Eigen::Matrix2d sum_R = Eigen::Matrix2d::Zero();

  void Add(double t, const Eigen::Vector2d& d, const HorizontalJacobian& H, const Eigen::Matrix2d& R) {
    if (count == 0) t_ref = t;
    ++count;
    sum_d += d;
    sum_H += H;
    sum_tH += (t - t_ref) * H;
    sum_R += R;
  }
  // The mean residual, and its Jacobian with respect to the state at t_now:
  // mean of H_j Phi(t_j, t_now) ~ H_j (I - F (t_now - t_j)).
  void Mean(double t_now, const StateMatrix& F, Eigen::Vector2d* d, HorizontalJacobian* H,
            Eigen::Matrix2d* R) const {
    const double n = count;
    *d = sum_d / n;
    const HorizontalJacobian sum_dtH = (t_now - t_ref) * sum_H - sum_tH;
    *H = (sum_H - sum_dtH * F) / n;
    *R = sum_R / (n * n);
  }
  // Feedback of x at t_now: the residuals were formed against the state before it.
  void Correct(const StateVector& x) { sum_d -= sum_H * x; }
};

// One method-A window of DGPS fixes and the LDV samples within its span.
struct Window {
  std::size_t first = 0, last = 0;  // DGPS indices, inclusive
  double span_start_s = 0.0, span_end_s = 0.0;
  std::vector<DgpsResidual> fixes;
  LdvAccumulator ldv;
};

// A stacked observation z = H x + v, v ~ N(0, R), H with respect to the state at the update time.
struct Observation {
  ObservationVector z;
  ObservationMatrix H;
  ObservationCovariance R;

  int rows() const { return static_cast<int>(z.size()); }
  /// Appends k rows; `cross` (k x rows(), optional) is their covariance with the rows already in.
  template <typename Z, typename HB, typename RB>
  void Append(const Z& z_add, const HB& H_add, const RB& R_add,
              const Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, kMaxRows>* cross = nullptr) {
    const int m = rows(), k = static_cast<int>(z_add.size());
    z.conservativeResize(m + k);
    z.tail(k) = z_add;
    H.conservativeResize(m + k, Eigen::NoChange);
    H.bottomRows(k) = H_add;
    ObservationCovariance R_new = ObservationCovariance::Zero(m + k, m + k);
    R_new.topLeftCorner(m, m) = R;
    R_new.bottomRightCorner(k, k) = R_add;
    if (cross) {
      R_new.bottomLeftCorner(k, m) = *cross;
      R_new.topRightCorner(m, k) = cross->transpose();
    }
    R = R_new;
  }
};

// The state at t in [a.time, b.time]: linear in position and velocity, normalised linear
// interpolation of the quaternion (over one IMU interval the rotation is below 0.01 rad, where
// it differs from slerp by less than 1e-7 rad).
NavState Interpolate(const NavState& a, const NavState& b, double t) {
  if (t >= b.time_s) return b;
  if (t <= a.time_s) return a;
  const double alpha = (t - a.time_s) / (b.time_s - a.time_s);
  NavState s;
  s.time_s = t;
  Eigen::Quaterniond qb = b.q_n_b;
  if (a.q_n_b.dot(qb) < 0.0) qb.coeffs() = -qb.coeffs();
  s.q_n_b.coeffs() = (1 - alpha) * a.q_n_b.coeffs() + alpha * qb.coeffs();
  s.q_n_b.normalize();
  s.v_n_mps = (1 - alpha) * a.v_n_mps + alpha * b.v_n_mps;
  s.position.lat_rad = (1 - alpha) * a.position.lat_rad + alpha * b.position.lat_rad;
  s.position.lon_rad = (1 - alpha) * a.position.lon_rad + alpha * b.position.lon_rad;
  s.position.height_m = (1 - alpha) * a.position.height_m + alpha * b.position.height_m;
  return s;
}

// Raw LDV speed of a sample (eq. 11 from the frequencies, or the combined-speed column); false
// for "no signal" samples (a zero frequency on either beam, or a zero speed).
bool LdvSpeed(const LdvSeries& ldv, const LdvSample& sample, const LdvConfig& config, double* speed_mps) {
  if (ldv.mode == LdvMode::kFrequencies) {
    if (!(sample.f1_hz > 0.0) || !(sample.f2_hz > 0.0)) return false;
    *speed_mps = JanusSpeed_mps(static_cast<double>(sample.f1_hz), static_cast<double>(sample.f2_hz),
                                config.wavelength_m, config.design_tilt_rad);
  } else {
    if (!(sample.speed_mps > 0.0)) return false;
    *speed_mps = static_cast<double>(sample.speed_mps);
  }
  return true;
}

CalibrationParameter Parameter(const std::string& name, double value, double sigma, double prior_sigma) {
  CalibrationParameter p;
  p.name = name;
  p.value = value;
  p.sigma = sigma;
  p.observable = sigma < kObservableSigmaRatio * prior_sigma;
  return p;
}

// The filter proper.
class KalmanCalibrator {
 public:
  KalmanCalibrator(const Dataset& dataset, const KalmanOptions& options)
      : data_(dataset),
        options_(options),
        heights_(dataset.gnss, options.height_smoothing_window_s) {}

  KalmanRun Run(const ProgressCallback& progress);

 private:
  void Initialize();
  void Propagate(double t_now);
  void Update(const Observation& obs);
  void Feedback(const StateVector& x);
  void ProcessWindow(Window& w, double t_now);
  void ProcessVelocityDifference(double t_now);
  void RecordSamples(const NavState& a, const NavState& b, const Eigen::Vector3d& omega_ib_b);
  void RecordHistory(double t);
  void BuildWindows(double t_start);
  void ZeroVelocityUpdate(double t_now);
  KalmanRun Finish();

  const Dataset& data_;
  KalmanOptions options_;
  HeightProfile heights_;
  AlignmentResult alignment_;
  std::unique_ptr<StrapdownMechanization> mech_;
  NavState previous_;  // state at the previous IMU epoch (interpolation of samples)

  StateMatrix P_ = StateMatrix::Zero();
  StateMatrix F_ = StateMatrix::Zero();  // at the last propagation
  StateMatrix P0_ = StateMatrix::Zero();  // prior variances for the observability verdict
  double t_propagated_ = 0.0;
  Eigen::Vector3d sum_dv_n_ = Eigen::Vector3d::Zero();  // specific force increments since then
  double sum_dt_ = 0.0;
  Eigen::Vector3d gyro_psd_, accel_psd_;

  Eigen::Vector3d gyro_bias_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_bias_ = Eigen::Vector3d::Zero();
  kf::LdvEstimate ldv_;
  kf::LdvGeometry ldv_geometry_{ldv_};  // of ldv_, renewed where ldv_ changes (Feedback)

  // Method A.
  std::vector<Window> windows_;
  std::size_t next_window_ = 0;      // first window not yet processed
  std::size_t window_for_ldv_ = 0;   // search hint for LDV samples
  // Method C.
  LdvAccumulator pending_ldv_;
  std::vector<DgpsResidual> pending_fixes_;

  std::size_t next_gnss_ = 0, next_ldv_ = 0;
  std::vector<NavState> trajectory_;
  std::vector<KalmanHistoryRow> history_;
  double next_history_s_ = 0.0;

  // ZUPTs in the stops found in the data (options_.zupt_at_detected_stops).
  std::vector<StopInterval> stops_;
  std::size_t next_stop_ = 0;
  int zupt_updates_ = 0;

  int updates_ = 0, ldv_observations_ = 0, dgps_observations_ = 0;
  double nis_sum_ = 0.0;
  int nis_dof_ = 0;
};

void KalmanCalibrator::Initialize() {
  namespace as = alignment_state;
  alignment_ = AlignDataset(data_, options_.alignment);
  const NavState& start = alignment_.state;
  MechanizationOptions mech_options = options_.alignment.mechanization;
  mech_options.vertical = VerticalChannel::kExternalHeight;
  mech_ = std::make_unique<StrapdownMechanization>(start, mech_options);
  previous_ = start;
  gyro_bias_ = alignment_.gyro_bias_b_radps;
  accel_bias_ = alignment_.accel_bias_b_mps2;
  ldv_.heading_misalignment_rad = options_.initial_heading_misalignment_rad;
  ldv_.tilt_error_rad = options_.initial_tilt_error_rad;
  ldv_.design_tilt_rad = data_.config.ldv.design_tilt_rad;
  ldv_geometry_ = kf::LdvGeometry(ldv_);

  // P(0): the alignment's covariance (with its heading / East-gyro and tilt / accelerometer
  // correlations), the static DGPS mean for the position, wide priors for the LDV.
  const int map[as::kNumStates] = {kf::kAttitude,      kf::kAttitude + 1,  kf::kAttitude + 2,
                                   kf::kVelocity,      kf::kVelocity + 1,  kf::kGyroBias,
                                   kf::kGyroBias + 1,  kf::kGyroBias + 2,  kf::kAccelBias,
                                   kf::kAccelBias + 1};
  for (int i = 0; i < as::kNumStates; ++i) {
    for (int j = 0; j < as::kNumStates; ++j) P_(map[i], map[j]) = alignment_.covariance(i, j);
  }
  const MeanPosition fix = MeanGnssPosition(data_.gnss, data_.config.alignment.static_start_s,
                                            data_.config.alignment.static_end_s);
  P_(kf::kLon, kf::kLon) = std::pow(fix.sigma_enu_m.x(), 2);
  P_(kf::kLat, kf::kLat) = std::pow(fix.sigma_enu_m.y(), 2);
  P_(kf::kHeadingMis, kf::kHeadingMis) = std::pow(options_.initial_heading_misalignment_sigma_rad, 2);
  P_(kf::kTiltError, kf::kTiltError) = std::pow(options_.initial_tilt_error_sigma_rad, 2);
  // Priors for the observability verdict: the turn-on sigmas of the dataset (the alignment has
  // already learnt part of them at rest) and the LDV priors.
  P0_ = P_;
  for (int i = 0; i < 3; ++i) {
    P0_(kf::kGyroBias + i, kf::kGyroBias + i) = std::pow(data_.config.imu.gyro_bias_radps, 2);
  }
  for (int i = 0; i < 2; ++i) {
    P0_(kf::kAccelBias + i, kf::kAccelBias + i) = std::pow(data_.config.imu.accel_bias_mps2, 2);
  }
  t_propagated_ = start.time_s;
  gyro_psd_ = Eigen::Vector3d::Constant(std::pow(data_.config.imu.gyro_arw_radpsqrts, 2));
  accel_psd_ = Eigen::Vector3d::Constant(std::pow(data_.config.imu.accel_vrw_mpspsqrts, 2));

  trajectory_ = alignment_.trajectory;
  // One state per update interval and one history row per history interval to the end of the
  // data, reserved rather than grown by doubling (each growth copies the whole trajectory);
  // + 2 for the last epoch and the rounding of the division.
  const double remaining_s = std::max(0.0, data_.imu.back().time_s - start.time_s);
  trajectory_.reserve(trajectory_.size() + static_cast<std::size_t>(remaining_s / options_.update_interval_s) + 2);
  history_.reserve(
      static_cast<std::size_t>(remaining_s / std::max(options_.history_interval_s, options_.update_interval_s)) + 2);
  while (next_gnss_ < data_.gnss.size() && data_.gnss[next_gnss_].time_s <= start.time_s) ++next_gnss_;
  while (next_ldv_ < data_.ldv.samples.size() && data_.ldv.samples[next_ldv_].time_s <= start.time_s) {
    ++next_ldv_;
  }
  if (options_.variant == KalmanVariant::kPaperA) BuildWindows(start.time_s);
  next_history_s_ = start.time_s;
  if (options_.zupt_at_detected_stops) stops_ = DetectStops(data_, options_.stop_detection);
}

void KalmanCalibrator::ZeroVelocityUpdate(double t_now) {
  while (next_stop_ < stops_.size() && stops_[next_stop_].end_s < t_now) ++next_stop_;
  if (next_stop_ == stops_.size() || t_now < stops_[next_stop_].start_s) return;
  // Standing still: the INS velocity is its error, z = v_INS = dV + noise (East, North; the
  // vertical channel is held to the DGPS height).
  Observation obs;
  HorizontalJacobian H = HorizontalJacobian::Zero();
  H(0, kf::kVelocity + 0) = 1.0;
  H(1, kf::kVelocity + 1) = 1.0;
  const Eigen::Vector2d z = mech_->state().v_n_mps.head<2>();
  obs.Append(z, H, Eigen::Matrix2d(std::pow(options_.zupt_sigma_mps, 2) * Eigen::Matrix2d::Identity()));
  Update(obs);
  ++zupt_updates_;
}

void KalmanCalibrator::BuildWindows(double t_start) {
  const std::vector<GnssSample>& g = data_.gnss;
  std::size_t i = next_gnss_;
  if (i >= g.size()) return;
  // Nominal period: the median spacing of the fixes.
  std::vector<double> spacing;
  for (std::size_t k = i + 1; k < g.size(); ++k) spacing.push_back(g[k].time_s - g[k - 1].time_s);
  double period = 1.0;
  if (!spacing.empty()) {
    std::nth_element(spacing.begin(), spacing.begin() + spacing.size() / 2, spacing.end());
    period = spacing[spacing.size() / 2];
  }
  const std::size_t per_window = static_cast<std::size_t>(options_.dgps_window_samples);
  while (i < g.size()) {
    Window w;
    w.first = i;
    w.last = i;
    while (w.last + 1 < g.size() && w.last + 1 - w.first < per_window &&
           g[w.last + 1].time_s - g[w.last].time_s <= kMaxGapPeriods * period) {
      ++w.last;
    }
    // LDV samples belong to the window whose fixes they fall among (half a period each side).
    w.span_start_s = std::max(t_start, g[w.first].time_s - 0.5 * period);
    w.span_end_s = g[w.last].time_s + 0.5 * period;
    if (!windows_.empty()) w.span_start_s = std::max(w.span_start_s, windows_.back().span_end_s);
    windows_.push_back(std::move(w));
    i = windows_.back().last + 1;
  }
}

void KalmanCalibrator::Propagate(double t_now) {
  const double dt = t_now - t_propagated_;
  if (dt <= 0.0) return;
  const NavState& s = mech_->state();
  kf::LinearizationPoint point;
  point.C_n_b = s.q_n_b.toRotationMatrix();
  point.v_n_mps = s.v_n_mps;
  point.lat_rad = s.position.lat_rad;
  point.height_m = s.position.height_m;
  point.f_n_mps2 = sum_dt_ > 0.0 ? Eigen::Vector3d(sum_dv_n_ / sum_dt_) : Eigen::Vector3d::Zero();
  F_ = kf::SystemMatrix(point);
  StateMatrix Phi, Q;
  kf::Discretize(F_, kf::NoiseInputMatrix(point.C_n_b), gyro_psd_, accel_psd_, dt, &Phi, &Q);
  kf::PropagateCovariance(Phi, Q, &P_);
  P_ = (0.5 * (P_ + P_.transpose())).eval();  // eval: the transpose aliases P_
  t_propagated_ = t_now;
  sum_dv_n_.setZero();
  sum_dt_ = 0.0;
}

void KalmanCalibrator::Update(const Observation& obs) {
  if (obs.rows() == 0) return;
  const GainMatrix PHt = P_ * obs.H.transpose();
  const ObservationCovariance S = obs.H * PHt + obs.R;
  const Eigen::LDLT<ObservationCovariance> S_ldlt(S);
  const GainMatrix K = S_ldlt.solve(PHt.transpose()).transpose();
  const StateVector x = K * obs.z;
  const StateMatrix I_KH = StateMatrix::Identity() - K * obs.H;
  P_ = I_KH * P_ * I_KH.transpose() + K * obs.R * K.transpose();  // Joseph form
  P_ = (0.5 * (P_ + P_.transpose())).eval();  // eval: the transpose aliases P_
  nis_sum_ += obs.z.dot(S_ldlt.solve(obs.z));
  nis_dof_ += obs.rows();
  ++updates_;
  Feedback(x);
}

void KalmanCalibrator::Feedback(const StateVector& x) {
  // docs/kalman-filter.md §5: the INS, the biases and the LDV parameters take the estimate and
  // the error state returns to zero. The previous epoch's state (used to interpolate samples)
  // gets the same correction: within one IMU interval the error state changes by O(F dt).
  mech_->set_state(kf::CorrectNavState(mech_->state(), x));
  previous_ = kf::CorrectNavState(previous_, x);
  gyro_bias_ += x.segment<3>(kf::kGyroBias);
  accel_bias_.head<2>() += x.segment<2>(kf::kAccelBias);
  ldv_.heading_misalignment_rad += x(kf::kHeadingMis);
  ldv_.tilt_error_rad += x(kf::kTiltError);
  ldv_geometry_ = kf::LdvGeometry(ldv_);
  // Residuals already formed but not yet used were formed against the old estimate.
  // Only the window being filled and the next can hold samples.
  for (std::size_t w = next_window_; w < std::min(windows_.size(), next_window_ + 2); ++w) {
    for (DgpsResidual& f : windows_[w].fixes) f.r -= f.H * x;
    windows_[w].ldv.Correct(x);
  }
  for (DgpsResidual& f : pending_fixes_) f.r -= f.H * x;
  pending_ldv_.Correct(x);
}

void KalmanCalibrator::ProcessWindow(Window& w, double t_now) {
  Observation obs;
  const int n = static_cast<int>(w.fixes.size());
  if (n == 0) return;
  // Line r_i = a + b (t_i - t_c) through the INS-minus-DGPS position residuals, t_c their mean
  // time: a is the INS position error at t_c, b = v_INS - V_DGPS the INS velocity error
  // (docs/kalman-filter.md §3.2). With t_c the mean, a and b are uncorrelated up to the
  // unequal sigmas, which R_ab keeps.
  double t_c = 0.0;
  for (const DgpsResidual& f : w.fixes) t_c += f.time_s;
  t_c /= n;
  double s_tt = 0.0;
  for (const DgpsResidual& f : w.fixes) s_tt += std::pow(f.time_s - t_c, 2);
  Eigen::Vector2d a = Eigen::Vector2d::Zero(), b = Eigen::Vector2d::Zero();
  HorizontalJacobian Ha = HorizontalJacobian::Zero(), Hb = HorizontalJacobian::Zero();
  Eigen::Vector2d var_a = Eigen::Vector2d::Zero(), var_b = Eigen::Vector2d::Zero(),
                  cov_ab = Eigen::Vector2d::Zero();
  for (const DgpsResidual& f : w.fixes) {
    const double tau = f.time_s - t_c;
    // H_i Phi(t_i, t_now) ~ H_i (I - F (t_now - t_i)).
    const HorizontalJacobian H = f.H - (t_now - f.time_s) * (f.H * F_);
    a += f.r / n;
    Ha += H / n;
    var_a += f.variance / (double(n) * n);
    if (s_tt > 0.0) {
      b += tau * f.r / s_tt;
      Hb += tau * H / s_tt;
      var_b += tau * tau * f.variance / (s_tt * s_tt);
      cov_ab += tau * f.variance / (n * s_tt);
    }
  }
  const bool has_velocity = n >= 2 && s_tt > 0.0;
  if (has_velocity) {
    obs.Append(b, Hb, var_b.asDiagonal().toDenseMatrix());
    Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, kMaxRows> cross_ab(2, 2);
    cross_ab = Eigen::Matrix2d(cov_ab.asDiagonal());
    obs.Append(a, Ha, var_a.asDiagonal().toDenseMatrix(), &cross_ab);
  } else {
    obs.Append(a, Ha, var_a.asDiagonal().toDenseMatrix());
  }
  dgps_observations_ += n;
  if (has_velocity && w.ldv.count > 0) {
    // LDV velocity error against the DGPS velocity: z_L = mean(v_LDV - v_INS) + (v_INS - V_DGPS).
    Eigen::Vector2d d_mean;
    HorizontalJacobian H_d;
    Eigen::Matrix2d R_d;
    w.ldv.Mean(t_now, F_, &d_mean, &H_d, &R_d);
    // Covariance with [b; a]: Cov(z_L, b) = R_b, Cov(z_L, a) = R_ab.
    Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, kMaxRows> cross(2, 4);
    cross << Eigen::Matrix2d(var_b.asDiagonal()), Eigen::Matrix2d(cov_ab.asDiagonal());
    obs.Append(d_mean + b, H_d + Hb, Eigen::Matrix2d(R_d) + Eigen::Matrix2d(var_b.asDiagonal()), &cross);
    ldv_observations_ += w.ldv.count;
  }
  w.fixes.clear();
  w.ldv = LdvAccumulator();
  Update(obs);
}

void KalmanCalibrator::ProcessVelocityDifference(double t_now) {
  Observation obs;
  if (pending_ldv_.count > 0) {
    Eigen::Vector2d d_mean;
    HorizontalJacobian H_d;
    Eigen::Matrix2d R_d;
    pending_ldv_.Mean(t_now, F_, &d_mean, &H_d, &R_d);
    // INS minus LDV (method C's observation).
    obs.Append(-d_mean, -H_d, R_d);
    ldv_observations_ += pending_ldv_.count;
    pending_ldv_ = LdvAccumulator();
  }
  for (const DgpsResidual& f : pending_fixes_) {
    if (obs.rows() + 2 > kMaxRows) {  // more fixes than one update holds (sparse LDV data)
      Update(obs);
      obs = Observation();
    }
    const HorizontalJacobian H = f.H - (t_now - f.time_s) * (f.H * F_);
    obs.Append(f.r, H, f.variance.asDiagonal().toDenseMatrix());
    ++dgps_observations_;
  }
  pending_fixes_.clear();
  Update(obs);
}

void KalmanCalibrator::RecordSamples(const NavState& a, const NavState& b, const Eigen::Vector3d& omega_ib_b) {
  const bool method_a = options_.variant == KalmanVariant::kPaperA;
  // DGPS fixes in (a.time, b.time].
  const Eigen::Vector3d& gnss_arm = data_.config.gnss.lever_arm_b_m;
  for (; next_gnss_ < data_.gnss.size() && data_.gnss[next_gnss_].time_s <= b.time_s; ++next_gnss_) {
    const GnssSample& g = data_.gnss[next_gnss_];
    if (!method_a && !options_.veldiff_use_dgps_position) continue;
    const NavState s = Interpolate(a, b, g.time_s);
    DgpsResidual f;
    f.time_s = g.time_s;
    f.r = kf::HorizontalDifference_m(kf::PointAtLeverArm(s, gnss_arm), {g.lat_rad, g.lon_rad, g.height_m});
    f.H = kf::PositionJacobian(s.q_n_b.toRotationMatrix(), gnss_arm);
    f.variance = g.sigma_enu_m.head<2>().cwiseAbs2();
    if (method_a) {
      Window* w = nullptr;
      for (std::size_t k = next_window_; k < windows_.size(); ++k) {
        if (next_gnss_ >= windows_[k].first && next_gnss_ <= windows_[k].last) {
          w = &windows_[k];
          break;
        }
      }
      if (w) w->fixes.push_back(f);
    } else {
      pending_fixes_.push_back(f);
    }
  }
  // LDV samples in (a.time, b.time].
  const LdvConfig& ldv_config = data_.config.ldv;
  const kf::LdvGeometry& geometry = ldv_geometry_;
  Eigen::Vector3d omega_eb_b = Eigen::Vector3d::Zero();
  bool have_omega_eb = false;
  for (; next_ldv_ < data_.ldv.samples.size() && data_.ldv.samples[next_ldv_].time_s <= b.time_s; ++next_ldv_) {
    const LdvSample& sample = data_.ldv.samples[next_ldv_];
    double speed = 0.0;
    if (!LdvSpeed(data_.ldv, sample, ldv_config, &speed)) continue;
    LdvAccumulator* acc = &pending_ldv_;
    if (method_a) {
      acc = nullptr;
      if (window_for_ldv_ < next_window_) window_for_ldv_ = next_window_;
      while (window_for_ldv_ < windows_.size() && windows_[window_for_ldv_].span_end_s <= sample.time_s) {
        ++window_for_ldv_;
      }
      if (window_for_ldv_ < windows_.size() && windows_[window_for_ldv_].span_start_s <= sample.time_s) {
        acc = &windows_[window_for_ldv_].ldv;
      }
      if (!acc) continue;  // in a DGPS gap: no reference velocity for it
    }
    const NavState s = Interpolate(a, b, sample.time_s);
    const Eigen::Matrix3d C_n_b = s.q_n_b.toRotationMatrix();
    // omega_eb_b at the epoch: within one IMU interval the Earth rate seen in b turns by
    // < 0.01 rad, 1e-6 m/s through a metre of lever arm.
    if (!have_omega_eb) {
      omega_eb_b = omega_ib_b - b.q_n_b.conjugate() * geodesy::EarthRate_n(b.position.lat_rad);
      have_omega_eb = true;
    }
    // d = v_IMU from the LDV - v_IMU from the INS (docs/kalman-filter.md §3.1).
    Eigen::Vector3d v_ldv;
    HorizontalJacobian H;
    kf::LdvImuVelocityAndJacobian(speed, C_n_b, geometry, omega_eb_b, ldv_config.lever_arm_b_m, &v_ldv, &H);
    H(0, kf::kVelocity + 0) -= 1.0;
    H(1, kf::kVelocity + 1) -= 1.0;
    const Eigen::Vector3d& v_ins = s.v_n_mps;
    // Noise: the speed noise along the LDV's direction of travel (scaled by the tilt
    // correction), a floor across it.
    Eigen::Vector2d along = v_ldv.head<2>();
    const double along_norm = along.norm();
    along = along_norm > 0.0 ? Eigen::Vector2d(along / along_norm) : Eigen::Vector2d::UnitY();
    const double sigma_along = ldv_config.velocity_noise_mps * geometry.speed_scale;
    const Eigen::Matrix2d R = sigma_along * sigma_along * along * along.transpose() +
                              std::pow(options_.ldv_cross_track_sigma_mps, 2) *
                                  (Eigen::Matrix2d::Identity() - along * along.transpose());
    acc->Add(sample.time_s, (v_ldv - v_ins).head<2>(), H, R);
  }
}

void KalmanCalibrator::RecordHistory(double t) {
  KalmanHistoryRow row;
  row.time_s = t;
  row.heading_misalignment_rad = ldv_.heading_misalignment_rad;
  row.heading_sigma_rad = std::sqrt(P_(kf::kHeadingMis, kf::kHeadingMis));
  row.tilt_error_rad = ldv_.tilt_error_rad;
  row.tilt_sigma_rad = std::sqrt(P_(kf::kTiltError, kf::kTiltError));
  row.attitude_sigma_rad = P_.diagonal().segment<3>(kf::kAttitude).cwiseSqrt();
  row.position_sigma_m = {std::sqrt(P_(kf::kLon, kf::kLon)), std::sqrt(P_(kf::kLat, kf::kLat))};
  row.gyro_bias_b_radps = gyro_bias_;
  row.gyro_bias_sigma_radps = P_.diagonal().segment<3>(kf::kGyroBias).cwiseSqrt();
  history_.push_back(row);
}

KalmanRun KalmanCalibrator::Run(const ProgressCallback& progress) {
  Initialize();
  const std::vector<ImuSample>& imu = data_.imu;
  const std::size_t first = alignment_.next_imu_index;
  if (first >= imu.size()) throw InputError("kalman filter: no IMU data after the static period");
  const bool method_a = options_.variant == KalmanVariant::kPaperA;
  const double interval = options_.update_interval_s;
  double next_tick = mech_->state().time_s + interval;
  const std::size_t progress_step = std::max<std::size_t>(1, (imu.size() - first) / 100);
  const Eigen::Vector3d& gnss_arm = data_.config.gnss.lever_arm_b_m;

  for (std::size_t k = first; k < imu.size(); ++k) {
    const NavState before = mech_->state();
    const double dt = imu[k].time_s - before.time_s;
    ImuSampleDouble corrected = ToDouble(imu[k]);
    corrected.dtheta_b_rad -= gyro_bias_ * dt;
    corrected.dvel_b_mps -= accel_bias_ * dt;
    const Eigen::Vector3d omega_ib_b = corrected.dtheta_b_rad / dt;
    sum_dv_n_ += before.q_n_b * corrected.dvel_b_mps;
    sum_dt_ += dt;
    // Vertical channel held to the smoothed DGPS height (antenna height minus the arm's Up part).
    double h_antenna = 0.0, h_rate = 0.0;
    heights_.At(imu[k].time_s, &h_antenna, &h_rate);
    const double h_imu = h_antenna - (before.q_n_b * gnss_arm).z();
    mech_->Update(corrected, h_imu, h_rate);
    previous_ = before;

    const bool tick = imu[k].time_s >= next_tick - 0.5 * dt;
    if (tick) Propagate(imu[k].time_s);
    if (method_a) {
      // A window is complete once the previous epoch is past its span: all its samples are in.
      while (next_window_ < windows_.size() && windows_[next_window_].span_end_s <= previous_.time_s) {
        Propagate(imu[k].time_s);
        ProcessWindow(windows_[next_window_], imu[k].time_s);
        ++next_window_;
      }
    } else if (tick) {
      ProcessVelocityDifference(imu[k].time_s);
    }
    RecordSamples(previous_, mech_->state(), omega_ib_b);
    if (tick && !stops_.empty()) ZeroVelocityUpdate(imu[k].time_s);
    if (tick) {
      while (next_tick <= imu[k].time_s + 0.5 * dt) next_tick += interval;
      trajectory_.push_back(mech_->state());
      if (mech_->state().time_s >= next_history_s_) {
        RecordHistory(mech_->state().time_s);
        next_history_s_ += std::max(options_.history_interval_s, interval);
      }
    }
    if (progress && (k - first) % progress_step == 0) {
      progress(static_cast<double>(k - first) / static_cast<double>(imu.size() - first));
    }
  }
  // What is left at the end of the data.
  const double t_end = mech_->state().time_s;
  Propagate(t_end);
  if (method_a) {
    for (; next_window_ < windows_.size(); ++next_window_) ProcessWindow(windows_[next_window_], t_end);
  } else {
    ProcessVelocityDifference(t_end);
  }
  // The last epoch after its feedback (replacing the tick recorded before it, if any).
  if (!trajectory_.empty() && trajectory_.back().time_s >= t_end) trajectory_.pop_back();
  trajectory_.push_back(mech_->state());
  if (!history_.empty() && history_.back().time_s >= t_end) history_.pop_back();
  RecordHistory(t_end);
  if (progress) progress(1.0);
  return Finish();
}

KalmanRun KalmanCalibrator::Finish() {
  KalmanRun run;
  CalibrationResult& r = run.result;
  r.method = KalmanMethodName(options_.variant);
  // Reported parameters: index in x, name, scale from SI to the name's unit.
  struct Reported {
    int index;
    const char* name;
    double to_unit;
    double value_si;
  };
  const Reported reported[] = {
      {kf::kHeadingMis, "heading_misalignment_deg", kRadToDeg, ldv_.heading_misalignment_rad},
      {kf::kTiltError, "tilt_error_deg", kRadToDeg, ldv_.tilt_error_rad},
      {kf::kGyroBias + 0, "gyro_bias_x_dph", 1.0 / kDphToRadps, gyro_bias_.x()},
      {kf::kGyroBias + 1, "gyro_bias_y_dph", 1.0 / kDphToRadps, gyro_bias_.y()},
      {kf::kGyroBias + 2, "gyro_bias_z_dph", 1.0 / kDphToRadps, gyro_bias_.z()},
      {kf::kAccelBias + 0, "accel_bias_x_ug", 1.0 / kMicroGToMps2, accel_bias_.x()},
      {kf::kAccelBias + 1, "accel_bias_y_ug", 1.0 / kMicroGToMps2, accel_bias_.y()},
  };
  const int n = static_cast<int>(std::size(reported));
  r.covariance.resize(n, n);
  for (int i = 0; i < n; ++i) {
    const Reported& p = reported[i];
    const double sigma = std::sqrt(P_(p.index, p.index));
    const double prior = std::sqrt(P0_(p.index, p.index));
    r.parameters.push_back(Parameter(p.name, p.value_si * p.to_unit, sigma * p.to_unit, prior * p.to_unit));
    if (!r.parameters.back().observable) {
      r.warnings.push_back(std::string(p.name) + ": poorly observable on this drive (sigma " +
                           std::to_string(sigma * p.to_unit) + " vs prior " +
                           std::to_string(prior * p.to_unit) + ")");
    }
    r.covariance_names.push_back(p.name);
    for (int j = 0; j < n; ++j) {
      r.covariance(i, j) = P_(p.index, reported[j].index) * p.to_unit * reported[j].to_unit;
    }
  }
  r.calibration.heading_misalignment_rad = ldv_.heading_misalignment_rad;
  r.calibration.tilt_error_beam1_rad = ldv_.tilt_error_rad;
  r.calibration.tilt_error_beam2_rad = ldv_.tilt_error_rad;
  r.calibration.lever_arm_b_m = data_.config.ldv.lever_arm_b_m;
  // What the paper's 14 states leave out (docs/kalman-filter.md), for calibration.json.
  const auto vector_m = [](const Eigen::Vector3d& v) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "[%.4g, %.4g, %.4g] m", v.x(), v.y(), v.z());
    return std::string(buf);
  };
  char cross_track[160];
  std::snprintf(cross_track, sizeof cross_track,
                "no side-slip: the LDV moves along Y_m (1-sigma %.3g m/s across it per sample), so "
                "heading_misalignment_deg is the direction of travel in the IMU frame",
                options_.ldv_cross_track_sigma_mps);
  r.assumptions = {
      "equal beam tilt errors: the combined Janus speed (paper eq. 11) gives tilt_error_deg, the beams' mean",
      "pitch and roll misalignment 0 (not among the paper's 14 states; the combined speed sees them only to "
      "second order)",
      cross_track,
      "LDV wavelength and design tilt as given: an error in either shows as tilt_error_deg (the speed scale)",
      "LDV lever arm held at " + vector_m(data_.config.ldv.lever_arm_b_m) + " in b (given, not estimated)",
      "DGPS antenna lever arm held at " + vector_m(data_.config.gnss.lever_arm_b_m) + " in b (given, not estimated)",
      "no LDV time offset (not modelled)",
      "gyro and accelerometer biases constant over the drive (random constants); the vertical accelerometer bias "
      "not estimated (0)",
      "no IMU scale-factor errors (not modelled)",
  };
  // The equal-tilt assumption against the LDV's own frequencies (beam_tilt_check.h).
  const BeamTiltCheck tilts =
      CheckBeamTilts(data_.ldv, data_.config.ldv.wavelength_m, data_.config.ldv.design_tilt_rad, ldv_.tilt_error_rad);
  if (tilts.available) {
    r.summary["beam_tilt_check_half_difference_deg"] = tilts.half_difference_rad * kRadToDeg;
    r.summary["beam_tilt_check_sigma_deg"] = tilts.sigma_rad * kRadToDeg;
    if (tilts.unequal) {
      r.warnings.push_back(std::string(r.method) + ": " + UnequalTiltsMessage(tilts) +
                           ". tilt_error_deg is their mean (the combined speed sees the mean to first order)");
    }
  }
  r.summary["updates"] = updates_;
  r.summary["ldv_samples_used"] = ldv_observations_;
  r.summary["dgps_fixes_used"] = dgps_observations_;
  r.summary["mean_nis_per_dof"] = nis_dof_ > 0 ? nis_sum_ / nis_dof_ : 0.0;
  if (options_.zupt_at_detected_stops) {
    r.summary["detected_stops"] = static_cast<double>(stops_.size());
    r.summary["zupt_updates"] = zupt_updates_;
  }
  r.summary["alignment_heading_sigma_deg"] = alignment_.heading_sigma_rad * kRadToDeg;
  r.summary["final_horizontal_position_sigma_m"] =
      std::sqrt(P_(kf::kLat, kf::kLat) + P_(kf::kLon, kf::kLon));
  r.summary["final_heading_sigma_deg"] = std::sqrt(P_(kf::kAttitude + 2, kf::kAttitude + 2)) * kRadToDeg;

  run.trajectory = std::move(trajectory_);
  run.gyro_bias_b_radps = gyro_bias_;
  run.accel_bias_b_mps2 = accel_bias_;
  run.history = std::move(history_);
  run.detected_stops = std::move(stops_);
  run.zupt_updates = zupt_updates_;
  run.alignment = std::move(alignment_);
  return run;
}

}  // namespace

const char* KalmanMethodName(KalmanVariant variant) {
  return variant == KalmanVariant::kPaperA ? "kf" : "kf-veldiff";
}

bool KalmanOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& message) {
    if (why) *why = message;
    return false;
  };
  if (!(update_interval_s > 0.0)) return fail("update_interval_s must be > 0");
  if (dgps_window_samples < 1) return fail("dgps_window_samples must be >= 1");
  if (!(initial_heading_misalignment_sigma_rad > 0.0) || !(initial_tilt_error_sigma_rad > 0.0)) {
    return fail("initial LDV parameter sigmas must be > 0");
  }
  if (!std::isfinite(initial_heading_misalignment_rad) || !std::isfinite(initial_tilt_error_rad)) {
    return fail("initial LDV parameters must be finite");
  }
  if (!(ldv_cross_track_sigma_mps >= 0.0)) return fail("ldv_cross_track_sigma_mps must be >= 0");
  if (!(height_smoothing_window_s >= 0.0)) return fail("height_smoothing_window_s must be >= 0");
  if (!(history_interval_s >= 0.0)) return fail("history_interval_s must be >= 0");
  if (zupt_at_detected_stops) {
    if (!(zupt_sigma_mps > 0.0) || !std::isfinite(zupt_sigma_mps)) return fail("zupt_sigma_mps must be > 0");
    if (!stop_detection.IsValid(why)) return false;
  }
  return alignment.IsValid(why);
}

KalmanRun RunKalmanCalibration(const Dataset& dataset, const KalmanOptions& options, ProgressCallback progress) {
  const auto start = std::chrono::steady_clock::now();
  std::string why;
  if (!options.IsValid(&why)) throw InputError("kalman filter options: " + why);
  if (dataset.imu.size() < 2) throw InputError("kalman filter: the dataset has no IMU data");
  if (dataset.gnss.empty()) throw InputError("kalman filter: the dataset has no DGPS data");
  if (dataset.ldv.samples.empty()) throw InputError("kalman filter: the dataset has no LDV data");
  KalmanCalibrator filter(dataset, options);
  KalmanRun run = filter.Run(progress);
  run.result.runtime_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return run;
}

}  // namespace ldvcal
