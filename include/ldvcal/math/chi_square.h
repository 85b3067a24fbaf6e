#pragma once
/// \file
/// The chi-square distribution: its CDF and quantiles, for consistency tests (NEES bands,
/// evaluation/consistency.h) and for the agreement test of a joint calibration
/// (estimation/joint_smoother.h).

namespace ldvcal {

/// Regularised lower incomplete gamma function P(a, x) = gamma(a, x) / Gamma(a), a > 0, x >= 0:
/// the series for x < a + 1 and the modified-Lentz continued fraction otherwise (Press et al.
/// 2007, "Numerical Recipes", 3rd ed., §6.2, gser/gcf), to a relative accuracy of ~1e-14.
double RegularizedLowerGamma(double a, double x);

/// Chi-square cumulative distribution with `dof` > 0 degrees of freedom at x >= 0:
/// P(dof / 2, x / 2) (Abramowitz & Stegun 1964, eq. 26.4.19).
double ChiSquareCdf(double x, double dof);

/// The p-quantile (0 < p < 1) of the chi-square distribution with `dof` > 0 degrees of freedom:
/// ChiSquareCdf inverted by bracketing and bisection to a relative 1e-12 (so it is exact to the
/// printed digits of any table; tests: NIST/SEMATECH e-Handbook §1.3.6.7.4 values).
double ChiSquareQuantile(double p, double dof);

}  // namespace ldvcal
