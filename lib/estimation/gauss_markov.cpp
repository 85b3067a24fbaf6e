#include "ldvcal/estimation/gauss_markov.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <functional>
#include <thread>

namespace ldvcal::smoother {

GaussMarkovStep GaussMarkovStep::Over(double dt_s, double tau_s) {
  GaussMarkovStep s;
  s.phi = std::exp(-dt_s / tau_s);
  // 1 - phi^2 = -expm1(-2 dt / tau), accurate for dt << tau.
  s.noise_factor = std::sqrt(-std::expm1(-2.0 * dt_s / tau_s));
  return s;
}

bool GaussMarkovPriorFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  const Eigen::Map<const Eigen::Vector3d> e(x[0]);
  Eigen::Map<Eigen::Vector3d>{residuals} = inv_sigma_.cwiseProduct(e);
  if (jacobians != nullptr && jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>{jacobians[0]} = inv_sigma_.asDiagonal();
  }
  return true;
}

GaussMarkovStepFactor::GaussMarkovStepFactor(const Eigen::Vector3d& sigma, double tau_s, double dt_s) {
  const GaussMarkovStep step = GaussMarkovStep::Over(dt_s, tau_s);
  phi_ = step.phi;
  inv_step_sigma_ = (sigma * step.noise_factor).cwiseInverse();
}

bool GaussMarkovStepFactor::Evaluate(double const* const* x, double* residuals, double** jacobians) const {
  const Eigen::Map<const Eigen::Vector3d> e0(x[0]), e1(x[1]);
  Eigen::Map<Eigen::Vector3d>{residuals} = inv_step_sigma_.cwiseProduct(e1 - phi_ * e0);
  if (jacobians == nullptr) return true;
  using RowMajor33 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
  if (jacobians[0] != nullptr) Eigen::Map<RowMajor33>{jacobians[0]} = (-phi_ * inv_step_sigma_).asDiagonal();
  if (jacobians[1] != nullptr) Eigen::Map<RowMajor33>{jacobians[1]} = inv_step_sigma_.asDiagonal();
  return true;
}

GaussMarkovBridge GaussMarkovBridge::At(double t_s, double interval_s, double tau_s) {
  GaussMarkovBridge b;
  if (!(interval_s > 0.0) || !(t_s > 0.0)) return b;
  const double a = std::exp(-t_s / tau_s), r = std::exp(-(interval_s - t_s) / tau_s);
  const double c = std::exp(-interval_s / tau_s);
  const double one_minus_c2 = -std::expm1(-2.0 * interval_s / tau_s);
  b.w0 = (a - r * c) / one_minus_c2;
  b.w1 = (r - a * c) / one_minus_c2;
  b.variance_fraction = std::max(0.0, 1.0 - (a * a + r * r - 2.0 * a * r * c) / one_minus_c2);
  return b;
}

double GaussMarkovPlusWhiteNll(const std::vector<double>& time_s, const std::vector<double>& y, double markov_sigma,
                               double white_sigma, double tau_s) {
  // Gaps equal to within this are one gap: fix times that are multiples of 0.1 s differ by
  // rounding (~1e-13 s at 1e4 s), and phi over the two differs by ~1e-15 of itself.
  constexpr double kSameGap_s = 1e-9;
  // Once the posterior variance repeats to this (relative) from one fix to the next over equal
  // gaps, the filter is in its steady state (the Riccati recursion has converged, which it does
  // geometrically): P, F and K stay as they are until the gap changes, and only the innovations
  // are computed. The same sums to rounding, for a fraction of the work of the full recursion.
  constexpr double kSteadyRelative = 1e-15;
  const double q = markov_sigma * markov_sigma, r = white_sigma * white_sigma;
  double g = 0.0, P = q, nll_log = 0.0, nll_quadratic = 0.0;
  double last_dt = -1.0, phi = 1.0, step_q = 0.0;  // most gaps are the nominal one: exp once
  bool steady = false;
  double steady_K = 0.0, steady_inv_F = 0.0, steady_log_F = 0.0;
  for (size_t i = 0; i < y.size(); ++i) {
    if (i > 0) {
      const double dt = time_s[i] - time_s[i - 1];
      if (std::abs(dt - last_dt) > kSameGap_s) {
        phi = std::exp(-dt / tau_s);
        step_q = q * (-std::expm1(-2.0 * dt / tau_s));
        last_dt = dt;
        steady = false;
      }
      g *= phi;
      if (steady) {
        const double nu = y[i] - g;
        nll_log += steady_log_F;
        nll_quadratic += nu * nu * steady_inv_F;
        g += steady_K * nu;
        continue;
      }
      P = phi * phi * P + step_q;
    }
    const double F = P + r;
    const double nu = y[i] - g;
    const double log_F = std::log(F);
    nll_log += log_F;
    nll_quadratic += nu * nu / F;
    const double K = P / F;
    g += K * nu;
    const double P_prior = P;
    P *= (1.0 - K);
    if (i > 0 && std::abs(P_prior - (phi * phi * P + step_q)) <= kSteadyRelative * P_prior) {
      steady = true;
      steady_K = K;
      steady_inv_F = 1.0 / F;
      steady_log_F = log_F;
    }
  }
  return 0.5 * (nll_log + nll_quadratic);
}

namespace {

/// Golden-section minimisation of f on [a, b] (Press et al. 2007 §10.2).
template <typename F>
double GoldenMinimum(F f, double a, double b, int iterations) {
  constexpr double kInvPhi = 0.6180339887498949;
  double c = b - kInvPhi * (b - a), d = a + kInvPhi * (b - a);
  double fc = f(c), fd = f(d);
  for (int i = 0; i < iterations; ++i) {
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - kInvPhi * (b - a);
      fc = f(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + kInvPhi * (b - a);
      fd = f(d);
    }
  }
  return 0.5 * (a + b);
}

/// f(a) for the three axes, axis 2 on a second thread (the axes are independent; each call
/// writes only its own axis' results).
void ForEachAxis(const std::function<void(int)>& f) {
  std::thread other([&f] { f(2); });
  f(0);
  f(1);
  other.join();
}

}  // namespace

GaussMarkovFit FitGaussMarkovPlusWhite(const std::vector<double>& time_s, const std::vector<double> series[3],
                                       double min_tau_s, double max_tau_s) {
  GaussMarkovFit fit;
  const size_t n = time_s.size();
  fit.samples = static_cast<int>(n);
  if (n < 10) return fit;
  Eigen::Vector3d var;
  for (int a = 0; a < 3; ++a) {
    double s2 = 0.0;
    for (double v : series[a]) s2 += v * v;
    var(a) = std::max(s2 / double(n), 1e-30);
  }
  // Coordinate descent by golden sections: log tau (all axes), then per axis the variance split
  // rho = sigma_m^2 / (sigma_m^2 + sigma_w^2) and the total's scale (from the sample variance,
  // which is not the total's maximum-likelihood estimate for a correlated series); twice.
  constexpr int kIterations = 16;
  Eigen::Vector3d rho = Eigen::Vector3d::Constant(0.5);
  auto axis_nll = [&](int a, double rho_a, double tau) {
    return GaussMarkovPlusWhiteNll(time_s, series[a], std::sqrt(rho_a * var(a)), std::sqrt((1.0 - rho_a) * var(a)), tau);
  };
  double log_tau = 0.5 * (std::log(min_tau_s) + std::log(max_tau_s));
  for (int sweep = 0; sweep < 2; ++sweep) {
    log_tau = GoldenMinimum(
        [&](double lt) {
          double nll[3];
          ForEachAxis([&](int a) { nll[a] = axis_nll(a, rho(a), std::exp(lt)); });
          return nll[0] + nll[1] + nll[2];
        },
        std::log(min_tau_s), std::log(max_tau_s), kIterations);
    ForEachAxis([&](int a) {
      rho(a) = GoldenMinimum([&](double r) { return axis_nll(a, r, std::exp(log_tau)); }, 1e-4, 1.0 - 1e-4, kIterations);
      const double base = var(a);
      const double log_scale = GoldenMinimum(
          [&](double ls) {
            var(a) = base * std::exp(ls);
            const double f = axis_nll(a, rho(a), std::exp(log_tau));
            var(a) = base;
            return f;
          },
          -1.0, 1.0, kIterations);
      var(a) = base * std::exp(log_scale);
    });
  }
  fit.tau_s = std::exp(log_tau);
  for (int a = 0; a < 3; ++a) {
    fit.markov_sigma(a) = std::sqrt(rho(a) * var(a));
    fit.white_sigma(a) = std::sqrt((1.0 - rho(a)) * var(a));
  }
  // Uncertainty: numeric Hessian of the NLL in (ln sigma_m, ln sigma_w) per axis and ln tau.
  // The axes are independent given tau, so the Hessian has a 2x2 block per axis and a row and
  // column for tau only: 2 + 2 + 2 x 2 terms per axis instead of the full 7 x 7.
  constexpr double h = 1e-3;
  auto f = [&](int a, double lm, double lw, double lt) {
    return GaussMarkovPlusWhiteNll(time_s, series[a], std::exp(lm), std::exp(lw), std::exp(lt));
  };
  Eigen::Matrix<double, 7, 7> H = Eigen::Matrix<double, 7, 7>::Zero();
  double tau_tau[3];  // each axis' share of H(6, 6), summed after the threads
  ForEachAxis([&](int a) {
    const double lm = std::log(fit.markov_sigma(a)), lw = std::log(fit.white_sigma(a)), lt = log_tau;
    const double f0 = f(a, lm, lw, lt);
    H(a, a) = (f(a, lm + h, lw, lt) - 2.0 * f0 + f(a, lm - h, lw, lt)) / (h * h);
    H(3 + a, 3 + a) = (f(a, lm, lw + h, lt) - 2.0 * f0 + f(a, lm, lw - h, lt)) / (h * h);
    tau_tau[a] = (f(a, lm, lw, lt + h) - 2.0 * f0 + f(a, lm, lw, lt - h)) / (h * h);
    H(a, 3 + a) = H(3 + a, a) = (f(a, lm + h, lw + h, lt) - f(a, lm + h, lw - h, lt) - f(a, lm - h, lw + h, lt) +
                                 f(a, lm - h, lw - h, lt)) / (4.0 * h * h);
    H(a, 6) = H(6, a) = (f(a, lm + h, lw, lt + h) - f(a, lm + h, lw, lt - h) - f(a, lm - h, lw, lt + h) +
                         f(a, lm - h, lw, lt - h)) / (4.0 * h * h);
    H(3 + a, 6) = H(6, 3 + a) = (f(a, lm, lw + h, lt + h) - f(a, lm, lw + h, lt - h) - f(a, lm, lw - h, lt + h) +
                                 f(a, lm, lw - h, lt - h)) / (4.0 * h * h);
  });
  H(6, 6) = tau_tau[0] + tau_tau[1] + tau_tau[2];
  const Eigen::Matrix<double, 7, 7> C = H.ldlt().solve(Eigen::Matrix<double, 7, 7>::Identity());
  for (int a = 0; a < 3; ++a) {
    fit.markov_sigma_sigma(a) = fit.markov_sigma(a) * std::sqrt(std::max(0.0, C(a, a)));
    fit.white_sigma_sigma(a) = fit.white_sigma(a) * std::sqrt(std::max(0.0, C(3 + a, 3 + a)));
  }
  fit.tau_sigma_s = fit.tau_s * std::sqrt(std::max(0.0, C(6, 6)));
  return fit;
}

namespace {

/// The chain's moments per distinct step: the sums over the steps of one length of E e_k^2,
/// E e_k e_{k+1} and E e_{k+1}^2 (the nodes are regular but for a few steps, so the profile over
/// tau costs a few exponentials, not one per node).
struct StepSums {
  double dt_s = 0.0;
  int count = 0;
  Eigen::Vector3d prev = Eigen::Vector3d::Zero(), lag = Eigen::Vector3d::Zero(), next = Eigen::Vector3d::Zero();
};

std::vector<StepSums> SumsByStep(const GaussMarkovChainMoments& m) {
  constexpr double kSameStep_s = 1e-9;  // node epochs a fraction of a step apart in rounding only
  std::vector<StepSums> sums;
  for (size_t k = 0; k + 1 < m.time_s.size(); ++k) {
    const double dt = m.time_s[k + 1] - m.time_s[k];
    auto it = std::find_if(sums.begin(), sums.end(), [dt](const StepSums& s) { return std::abs(s.dt_s - dt) <= kSameStep_s; });
    if (it == sums.end()) {
      sums.push_back({});
      it = sums.end() - 1;
      it->dt_s = dt;
    }
    ++it->count;
    for (int a = 0; a < 3; ++a) {
      it->prev(a) += m.second[a][k];
      it->lag(a) += m.lag_one[a][k];
      it->next(a) += m.second[a][k + 1];
    }
  }
  return sums;
}

/// Per axis the quadratic term T(tau) = E e_0^2 + sum_k (...) / (1 - phi_k^2), and the
/// determinant term sum_k log(1 - phi_k^2).
void ChainTerms(const GaussMarkovChainMoments& m, const std::vector<StepSums>& sums, double tau_s,
                Eigen::Vector3d* quadratic, double* log_det) {
  *log_det = 0.0;
  for (int a = 0; a < 3; ++a) (*quadratic)(a) = m.second[a].front();
  for (const StepSums& s : sums) {
    const double phi = std::exp(-s.dt_s / tau_s);
    const double one_minus_phi2 = -std::expm1(-2.0 * s.dt_s / tau_s);
    *log_det += s.count * std::log(one_minus_phi2);
    *quadratic += (s.next - 2.0 * phi * s.lag + phi * phi * s.prev) / one_minus_phi2;
  }
}

}  // namespace

GaussMarkovFit FitGaussMarkovChainMoments(const GaussMarkovChainMoments& moments, double min_tau_s, double max_tau_s) {
  GaussMarkovFit fit;
  const size_t n = moments.time_s.size();
  fit.samples = static_cast<int>(n);
  if (n < 3) return fit;
  const std::vector<StepSums> sums = SumsByStep(moments);
  const double nd = static_cast<double>(n);
  // The profile over tau: sigma^2 = T(tau) / n per axis, NLL = (n log sigma^2 + log det + n) / 2.
  auto profile = [&](double log_tau) {
    Eigen::Vector3d quadratic;
    double log_det = 0.0;
    ChainTerms(moments, sums, std::exp(log_tau), &quadratic, &log_det);
    double f = 0.0;
    for (int a = 0; a < 3; ++a) f += 0.5 * (nd * std::log(std::max(quadratic(a), 1e-300) / nd) + log_det + nd);
    return f;
  };
  // The profile is cheap (a few exponentials): iterate the golden sections to ~1e-8 in log tau.
  constexpr int kIterations = 40;
  const double log_tau = GoldenMinimum(profile, std::log(min_tau_s), std::log(max_tau_s), kIterations);
  fit.tau_s = std::exp(log_tau);
  Eigen::Vector3d quadratic;
  double log_det = 0.0;
  ChainTerms(moments, sums, fit.tau_s, &quadratic, &log_det);
  for (int a = 0; a < 3; ++a) fit.markov_sigma(a) = std::sqrt(std::max(quadratic(a), 0.0) / nd);
  // Uncertainty: the Hessian of the expected NLL in (ln sigma_e, ln sigma_n, ln sigma_u, ln tau),
  // by central differences (4 cheap evaluations per entry).
  constexpr double h = 1e-3;
  auto nll = [&](const Eigen::Vector4d& z) {
    Eigen::Vector3d q;
    double ld = 0.0;
    ChainTerms(moments, sums, std::exp(z(3)), &q, &ld);
    double f = 0.0;
    for (int a = 0; a < 3; ++a) f += 0.5 * (2.0 * nd * z(a) + ld + q(a) * std::exp(-2.0 * z(a)));
    return f;
  };
  Eigen::Vector4d z0;
  for (int a = 0; a < 3; ++a) z0(a) = std::log(std::max(fit.markov_sigma(a), 1e-300));
  z0(3) = log_tau;
  Eigen::Matrix4d H;
  for (int i = 0; i < 4; ++i) {
    for (int j = i; j < 4; ++j) {
      Eigen::Vector4d pp = z0, pm = z0, mp = z0, mm = z0;
      pp(i) += h; pp(j) += h;
      pm(i) += h; pm(j) -= h;
      mp(i) -= h; mp(j) += h;
      mm(i) -= h; mm(j) -= h;
      H(i, j) = H(j, i) = (nll(pp) - nll(pm) - nll(mp) + nll(mm)) / (4.0 * h * h);
    }
  }
  const Eigen::Matrix4d C = H.ldlt().solve(Eigen::Matrix4d::Identity());
  for (int a = 0; a < 3; ++a) fit.markov_sigma_sigma(a) = fit.markov_sigma(a) * std::sqrt(std::max(0.0, C(a, a)));
  fit.tau_sigma_s = fit.tau_s * std::sqrt(std::max(0.0, C(3, 3)));
  return fit;
}

GaussMarkovSigmaUpdate UpdateGaussMarkovSigma(const GaussMarkovChainPosterior& p, double sigma_used, double tau_s) {
  GaussMarkovSigmaUpdate out;
  const size_t n = p.time_s.size();
  if (n == 0 || p.mean.size() != n || p.variance.size() != n || p.lag_one.size() + 1 != n || !(sigma_used > 0.0)) {
    return out;
  }
  // g^T Lambda g = g_0^2 + sum_k (g_{k+1} - phi_k g_k)^2 / (1 - phi_k^2), and the same of the
  // covariance: tr(Lambda P) = P_00 + sum_k (P_{k+1,k+1} - 2 phi_k P_{k,k+1} + phi_k^2 P_kk) / (1 - phi_k^2).
  double fitted = p.mean[0].squaredNorm();
  double trace = p.variance[0].sum();
  for (size_t k = 0; k + 1 < n; ++k) {
    const GaussMarkovStep step = GaussMarkovStep::Over(p.time_s[k + 1] - p.time_s[k], tau_s);
    const double inv = 1.0 / (step.noise_factor * step.noise_factor);
    const Eigen::Vector3d innovation = p.mean[k + 1] - step.phi * p.mean[k];
    fitted += innovation.squaredNorm() * inv;
    trace += (p.variance[k + 1] - 2.0 * step.phi * p.lag_one[k] + step.phi * step.phi * p.variance[k]).sum() * inv;
  }
  const double total = 3.0 * static_cast<double>(n);
  const double used2 = sigma_used * sigma_used;
  out.well_determined = std::max(0.0, total - trace / used2);
  constexpr double kNothingDetermined = 1e-9;
  const double sigma2 = out.well_determined > kNothingDetermined * total ? fitted / out.well_determined
                                                                        : (fitted + trace) / total;
  out.sigma = std::sqrt(std::max(sigma2, 0.0));
  // gamma -> 0: the drive does not determine sigma at all, its error bar grows without bound.
  constexpr double kMinDetermined = 1e-12;
  out.sigma_sigma = out.sigma / std::sqrt(2.0 * std::max(out.well_determined, kMinDetermined));
  return out;
}

double WanderSigmaForCovariance(const GaussMarkovSigmaUpdate& fit, double estimated, double cap) {
  if (!(estimated < cap)) return estimated;
  // Below it exp(1 / (2 gamma)) > e^500: the cap in any case, without the overflow.
  constexpr double kMinGamma = 1e-3;
  if (!(fit.well_determined > kMinGamma)) return cap;
  return std::min(cap, estimated * std::exp(0.5 / fit.well_determined));
}

}  // namespace ldvcal::smoother
