#include "smoother_scale_factors.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "ldvcal/core/units.h"
#include "ldvcal/math/prior_variance.h"

namespace ldvcal::smoother {
namespace {

/// Index of `block` in sc's stacked vector.
int OffsetOf(const StaticCovariance& sc, const double* block) {
  for (size_t i = 0; i < sc.blocks.size(); ++i) {
    if (sc.blocks[i].first == block) return sc.offset[i];
  }
  return -1;
}

}  // namespace
UnknownScaleFactors ReleaseUnknownScaleFactors(BuiltProblem* built, Parameters* x) {
  UnknownScaleFactors u;
  u.gyro = x->scale_factors && x->sg_unknown;
  u.accel = x->scale_factors && x->sa_unknown;
  if (!u.any()) return u;
  u.loose_sigma = u.gyro ? x->sg_prior_sigma : x->sa_prior_sigma;
  u.gradient = Eigen::VectorXd::Zero(3 * (int(u.gyro) + int(u.accel)));
  // A block solved for (not held) is at its optimum: gradient 0. A held one's gradient at s = 0.
  ceres::Problem& P = *built->problem;
  ceres::Problem::EvaluateOptions eo;
  std::vector<int> segment;
  const bool held[2] = {u.gyro && x->sg_held, u.accel && x->sa_held};
  u.held = held[0] || held[1];
  double* const block[2] = {x->sg.data(), x->sa.data()};
  int next = 0;
  for (int i = 0; i < 2; ++i) {
    if (held[i]) {
      eo.parameter_blocks.push_back(block[i]);
      segment.push_back(next);
      P.SetParameterBlockVariable(block[i]);
    }
    if (i == 0 ? u.gyro : u.accel) next += 3;
  }
  if (!eo.parameter_blocks.empty()) {
    double cost = 0.0;
    std::vector<double> gradient;
    P.Evaluate(eo, &cost, nullptr, &gradient, nullptr);
    for (size_t j = 0; j < segment.size(); ++j) {
      u.gradient.segment<3>(segment[j]) = Eigen::Map<const Eigen::Vector3d>(gradient.data() + 3 * j);
    }
  }
  x->sg_unknown = x->sa_unknown = x->sg_held = x->sa_held = false;
  return u;
}

void FinishUnknownScaleFactors(const UnknownScaleFactors& u, Parameters* x, StaticCovariance* sc,
                               std::vector<NoiseModelValue>* notes) {
  if (!u.any()) return;
  struct Sensor {
    bool unknown;
    double* block;
    bool* loose;
    const char* name;
  };
  const Sensor sensors[2] = {{u.gyro, x->sg.data(), &x->sg_prior_loose, "gyro_scale_factor"},
                             {u.accel, x->sa.data(), &x->sa_prior_loose, "accel_scale_factor"}};
  const double kNaN = std::numeric_limits<double>::quiet_NaN();
  for (const Sensor& s : sensors) {
    if (!s.unknown) continue;
    *s.loose = true;
    notes->push_back({std::string(s.name) + "_ppm", u.loose_sigma / kPpm, kNaN,
                      "unknown: estimated with this loose prior (smoother.unknown_scale_factor_prior_ppm)"});
  }
  if (!sc->ok) return;
  // The Gauss-Newton step from the solution at s = 0 to the loose-prior posterior: every
  // gradient but the held blocks' is 0 there.
  Eigen::VectorXd mean(sc->dim);
  for (size_t i = 0; i < sc->blocks.size(); ++i) {
    for (int j = 0; j < sc->blocks[i].second; ++j) mean(sc->offset[i] + j) = sc->blocks[i].first[j];
  }
  int g = 0;
  for (const Sensor& s : sensors) {
    if (!s.unknown) continue;
    const int off = OffsetOf(*sc, s.block);
    if (off >= 0) mean -= sc->covariance.middleCols(off, 3) * u.gradient.segment<3>(g);
    g += 3;
  }
  for (size_t i = 0; i < sc->blocks.size(); ++i) {
    for (int j = 0; j < sc->blocks[i].second; ++j) sc->blocks[i].first[j] = mean(sc->offset[i] + j);
  }
  // What the drive says of the scale factors' sigma (type-II maximum likelihood), for the user
  // to declare: not used as the prior (docs/smoother.md §3.4: from three axes it is too
  // uncertain, and the calibration's sigma then too small).
  for (const Sensor& s : sensors) {
    if (!s.unknown) continue;
    const int off = OffsetOf(*sc, s.block);
    if (off < 0) continue;  // not in the covariance (held): nothing to fit
    const PriorSigmaFit fit = FitPriorSigma(mean.segment<3>(off), sc->covariance.block<3, 3>(off, off), u.loose_sigma);
    char source[200];
    std::snprintf(source, sizeof source,
                  "estimated from the drive (empirical Bayes, %.1f of 3 axes determined%s); not used as the prior",
                  fit.determined_directions,
                  fit.at_zero ? ": the drive shows none" : fit.at_loose_bound ? ": at the loose prior" : "");
    notes->push_back({std::string(s.name) + "_drive_ppm", fit.sigma / kPpm, fit.sigma_sigma / kPpm, source});
  }
}

}  // namespace ldvcal::smoother
