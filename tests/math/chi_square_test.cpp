// Chi-square quantiles against published tables and closed forms.
#include "ldvcal/math/chi_square.h"

#include <gtest/gtest.h>

#include <cmath>

namespace ldvcal {
namespace {

// NIST/SEMATECH e-Handbook of Statistical Methods, §1.3.6.7.4 "Critical Values of the
// Chi-Square Distribution" (upper-tail table, 3 decimals): {dof, lower-tail probability, value}.
struct Tabulated {
  double dof, p, value;
};
constexpr Tabulated kNistTable[] = {
    {1, 0.975, 5.024},   {1, 0.95, 3.841},    {1, 0.025, 0.001},   {2, 0.975, 7.378},  {2, 0.025, 0.051},
    {10, 0.95, 18.307},  {10, 0.05, 3.940},   {20, 0.975, 34.170}, {20, 0.025, 9.591}, {40, 0.975, 59.342},
    {40, 0.025, 24.433}, {100, 0.975, 129.561}, {100, 0.025, 74.222}, {100, 0.999, 149.449},
};

TEST(ChiSquare, QuantilesMatchTheNistTable) {
  for (const Tabulated& t : kNistTable) {
    EXPECT_NEAR(ChiSquareQuantile(t.p, t.dof), t.value, 6e-4) << "dof " << t.dof << " p " << t.p;
  }
}

TEST(ChiSquare, CdfIsTheInverseOfTheQuantileAndKnownInClosedForm) {
  // dof 2: F(x) = 1 - exp(-x/2) exactly (an exponential); dof 1: F(x) = erf(sqrt(x/2)).
  for (double x : {0.01, 0.5, 2.0, 7.0, 30.0}) {
    EXPECT_NEAR(ChiSquareCdf(x, 2.0), 1.0 - std::exp(-0.5 * x), 1e-13) << x;
    EXPECT_NEAR(ChiSquareCdf(x, 1.0), std::erf(std::sqrt(0.5 * x)), 1e-13) << x;
  }
  for (double dof : {1.0, 3.0, 20.0, 600.0, 2000.0}) {
    for (double p : {0.001, 0.025, 0.5, 0.975, 0.999}) {
      EXPECT_NEAR(ChiSquareCdf(ChiSquareQuantile(p, dof), dof), p, 1e-10) << dof << " " << p;
    }
  }
  EXPECT_TRUE(std::isnan(ChiSquareQuantile(0.0, 3.0)));
  EXPECT_TRUE(std::isnan(ChiSquareQuantile(0.5, -1.0)));
}

}  // namespace
}  // namespace ldvcal
