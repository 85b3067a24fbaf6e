#include "ldvcal/sim/ideal_imu.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>

#include "ldvcal/core/error.h"
#include "ldvcal/geodesy/earth.h"

namespace ldvcal::sim {
namespace {

constexpr int kMaxGaussPoints = 5;
// A sample whose interval ends within this fraction of a period after the trajectory's end is
// still produced: it absorbs the rounding of (end - start) * rate.
constexpr double kEndTolerancePeriods = 1e-9;
// Progress is reported about this many times over a run.
constexpr int kProgressReports = 100;

struct GaussRule {
  int points = 0;
  std::array<double, kMaxGaussPoints> nodes{};    ///< on [-1, 1]
  std::array<double, kMaxGaussPoints> weights{};  ///< sum to 2
};

// Gauss-Legendre rules in closed form (Abramowitz & Stegun 1964, table 25.4).
GaussRule MakeGaussRule(int points) {
  GaussRule r;
  r.points = points;
  switch (points) {
    case 1:
      r.nodes = {0.0};
      r.weights = {2.0};
      break;
    case 2:
      r.nodes = {-1.0 / std::sqrt(3.0), 1.0 / std::sqrt(3.0)};
      r.weights = {1.0, 1.0};
      break;
    case 3:
      r.nodes = {-std::sqrt(0.6), 0.0, std::sqrt(0.6)};
      r.weights = {5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0};
      break;
    case 4: {
      const double inner = std::sqrt(3.0 / 7.0 - 2.0 / 7.0 * std::sqrt(1.2));
      const double outer = std::sqrt(3.0 / 7.0 + 2.0 / 7.0 * std::sqrt(1.2));
      const double w_inner = (18.0 + std::sqrt(30.0)) / 36.0;
      const double w_outer = (18.0 - std::sqrt(30.0)) / 36.0;
      r.nodes = {-outer, -inner, inner, outer};
      r.weights = {w_outer, w_inner, w_inner, w_outer};
      break;
    }
    default: {  // 5
      const double inner = std::sqrt(5.0 - 2.0 * std::sqrt(10.0 / 7.0)) / 3.0;
      const double outer = std::sqrt(5.0 + 2.0 * std::sqrt(10.0 / 7.0)) / 3.0;
      const double w_inner = (322.0 + 13.0 * std::sqrt(70.0)) / 900.0;
      const double w_outer = (322.0 - 13.0 * std::sqrt(70.0)) / 900.0;
      r.nodes = {-outer, -inner, 0.0, inner, outer};
      r.weights = {w_outer, w_inner, 128.0 / 225.0, w_inner, w_outer};
      break;
    }
  }
  return r;
}

const GaussRule& Rule(int points) {
  static const std::array<GaussRule, kMaxGaussPoints> rules = {
      MakeGaussRule(1), MakeGaussRule(2), MakeGaussRule(3), MakeGaussRule(4), MakeGaussRule(5)};
  return rules[points - 1];
}

void CheckOptions(const IdealImuOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("IdealImuOptions: " + why);
}

ImuSampleDouble Increment(const Trajectory& trajectory, double t0_s, double t1_s,
                    const IdealImuOptions& options) {
  const GaussRule& rule = Rule(options.gauss_points);
  const double h = (t1_s - t0_s) / options.subintervals;
  Eigen::Vector3d sum_omega = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_f = Eigen::Vector3d::Zero();
  for (int s = 0; s < options.subintervals; ++s) {
    const double middle = t0_s + (s + 0.5) * h;
    for (int i = 0; i < rule.points; ++i) {
      const ImuRates rates = IdealImuRates(trajectory.At(middle + 0.5 * h * rule.nodes[i]));
      sum_omega += rule.weights[i] * rates.omega_ib_b_radps;
      sum_f += rule.weights[i] * rates.f_ib_b_mps2;
    }
  }
  ImuSampleDouble sample;
  sample.time_s = t1_s;
  sample.dtheta_b_rad = (0.5 * h) * sum_omega;
  sample.dvel_b_mps = (0.5 * h) * sum_f;
  return sample;
}

}  // namespace

bool IdealImuOptions::IsValid(std::string* why) const {
  if (subintervals < 1) {
    if (why) *why = "subintervals must be at least 1";
    return false;
  }
  if (gauss_points < 1 || gauss_points > kMaxGaussPoints) {
    if (why) *why = "gauss_points must be between 1 and " + std::to_string(kMaxGaussPoints);
    return false;
  }
  return true;
}

ImuRates IdealImuRates(const KinematicState& state) {
  const double lat = state.position.lat_rad, h = state.position.height_m;
  const Eigen::Vector3d omega_ie_n = geodesy::EarthRate_n(lat);
  const Eigen::Vector3d omega_en_n = geodesy::TransportRate_n(lat, h, state.v_n_mps);
  const Eigen::Matrix3d C_b_n = state.C_n_b.transpose();
  ImuRates rates;
  // omega_ib = omega_ie + omega_en + omega_nb, resolved in b.
  rates.omega_ib_b_radps = state.omega_nb_b_radps + C_b_n * (omega_ie_n + omega_en_n);
  // Groves 2013 eq. 5.53, d(v_eb^n)/dt = C_b^n f + g^n - (Omega_en + 2 Omega_ie) v, solved for f.
  const Eigen::Vector3d f_n = state.a_n_mps2 +
                              (2.0 * omega_ie_n + omega_en_n).cross(state.v_n_mps) -
                              geodesy::Gravity_n(lat, h);
  rates.f_ib_b_mps2 = C_b_n * f_n;
  return rates;
}

ImuSampleDouble IdealImuIncrement(const Trajectory& trajectory, double t0_s, double t1_s,
                            const IdealImuOptions& options) {
  CheckOptions(options);
  return Increment(trajectory, t0_s, t1_s, options);
}

std::vector<ImuSampleDouble> IdealImuIncrements(const Trajectory& trajectory, double rate_hz,
                                                const ProgressCallback& progress,
                                                const IdealImuOptions& options) {
  CheckOptions(options);
  if (!(rate_hz > 0.0 && std::isfinite(rate_hz))) {
    throw InputError("IdealImuIncrements: rate_hz must be positive and finite");
  }
  const double start = trajectory.start_time_s();
  const double span_periods = (trajectory.end_time_s() - start) * rate_hz;
  const long count =
      span_periods > 0.0 ? static_cast<long>(std::floor(span_periods + kEndTolerancePeriods)) : 0;
  std::vector<ImuSampleDouble> samples;
  samples.reserve(static_cast<size_t>(count));
  const long report_every = std::max(1L, count / kProgressReports);
  for (long k = 1; k <= count; ++k) {
    samples.push_back(Increment(trajectory, start + static_cast<double>(k - 1) / rate_hz,
                                start + static_cast<double>(k) / rate_hz, options));
    if (progress && k % report_every == 0) progress(static_cast<double>(k) / count);
  }
  if (progress) progress(1.0);
  return samples;
}

}  // namespace ldvcal::sim
