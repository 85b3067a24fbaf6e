// Jacobians of every smoother cost function against numeric differences through the same
// So3RightManifold::Plus the solver uses (ceres::GradientChecker), at several linearisation
// points with non-zero residuals; and the manifold's own invariants.
#include <ceres/gradient_checker.h>
#include <ceres/manifold_test_utils.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>
#include <utility>
#include <vector>

#include "ldvcal/core/units.h"
#include "ldvcal/estimation/bias_factor.h"
#include "ldvcal/estimation/ecef_earth.h"
#include "ldvcal/estimation/gauss_markov.h"
#include "ldvcal/estimation/gnss_factor.h"
#include "ldvcal/estimation/imu_factor.h"
#include "ldvcal/estimation/ldv_factor.h"
#include "ldvcal/estimation/preintegration.h"
#include "ldvcal/estimation/so3_manifold.h"
#include "ldvcal/estimation/static_factor.h"
#include "ldvcal/geodesy/coordinates.h"
#include "ldvcal/math/rotation.h"

namespace ldvcal::smoother {
namespace {

// Each entry of the analytic (tangent-space) Jacobian must agree with the numeric one to this
// fraction of the largest entry of its residual row: central differences of these residuals
// are good to ~1e-8 of the row scale, while a wrong sign or a missing Earth-rate term is an error
// of order 1e-5..1 of it. (Ceres' own per-entry relative test fails on entries that are 1e-9 of
// their row, where only rounding noise is left.)
constexpr double kRowRelativePrecision = 1e-6;

std::mt19937 rng(20190417);
double Uniform(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }
Eigen::Vector3d RandomVector(double scale) { return {Uniform(-scale, scale), Uniform(-scale, scale), Uniform(-scale, scale)}; }
Eigen::Quaterniond RandomQuaternion() { return Eigen::Quaterniond(ExpSO3(RandomVector(3.0))).normalized(); }

const Eigen::Vector3d kOrigin = geodesy::EcefFromGeodetic({28.2 * kDegToRad, 113.0 * kDegToRad, 50.0});

/// A preintegration over ~1 s of random motion, with its covariance and Jacobians.
PreintegratedImu RandomPreintegration(int samples, const Eigen::Vector3d& bg, const Eigen::Vector3d& ba) {
  ImuNoiseDensities noise{0.0005 * kDpshToRadpss, 20.0 * kUgpsHzToMpsps};
  ImuPreintegrator integ(bg, ba, noise);
  ImuIncrement prev;
  const double dt = 0.01;
  const Eigen::Vector3d w = RandomVector(0.3), f = Eigen::Vector3d(0, 0, 9.8) + RandomVector(2.0);
  for (int i = 0; i < samples; ++i) {
    ImuIncrement inc;
    inc.dt_s = dt;
    inc.dtheta_rad = (w + RandomVector(0.05)) * dt;
    inc.dvel_mps = (f + RandomVector(0.5)) * dt;
    integ.Integrate(inc, i > 0 ? &prev : nullptr);
    prev = inc;
  }
  return integ.Result();
}

/// Central differences of the residual through each block's manifold Plus (the solver's), per
/// tangent coordinate, step h (rad for attitude, the block's unit otherwise).
std::vector<Eigen::MatrixXd> TangentNumericJacobians(const ceres::CostFunction& cost,
                                                     const std::vector<const ceres::Manifold*>& manifolds,
                                                     const std::vector<double*>& parameters,
                                                     const std::vector<double>& step_scale = {}) {
  const int rows = cost.num_residuals();
  std::vector<Eigen::MatrixXd> jacobians;
  for (size_t b = 0; b < parameters.size(); ++b) {
    const int ambient = cost.parameter_block_sizes()[b];
    const int tangent = manifolds[b] != nullptr ? manifolds[b]->TangentSize() : ambient;
    const std::vector<double> saved(parameters[b], parameters[b] + ambient);
    // A step of 1e-7 of the block's scale: truncation (h^2) and rounding (eps/h) both < 1e-9.
    const double scale = std::max(1.0, Eigen::Map<const Eigen::VectorXd>(saved.data(), ambient).norm());
    const double h = 1e-7 * (manifolds[b] != nullptr ? 1.0 : scale) * (b < step_scale.size() ? step_scale[b] : 1.0);
    Eigen::MatrixXd J(rows, tangent);
    for (int c = 0; c < tangent; ++c) {
      Eigen::VectorXd r[2] = {Eigen::VectorXd(rows), Eigen::VectorXd(rows)};
      for (int side = 0; side < 2; ++side) {
        std::vector<double> delta(tangent, 0.0), moved(ambient);
        delta[c] = side == 0 ? h : -h;
        if (manifolds[b] != nullptr) {
          manifolds[b]->Plus(saved.data(), delta.data(), moved.data());
        } else {
          for (int a = 0; a < ambient; ++a) moved[a] = saved[a] + delta[a];
        }
        std::copy(moved.begin(), moved.end(), parameters[b]);
        cost.Evaluate(parameters.data(), r[side].data(), nullptr);
      }
      std::copy(saved.begin(), saved.end(), parameters[b]);
      J.col(c) = (r[0] - r[1]) / (2.0 * h);
    }
    jacobians.push_back(J);
  }
  return jacobians;
}

/// The factor's Jacobians as Ceres uses them (ambient Jacobian times the manifold's
/// PlusJacobian, taken from ceres::GradientChecker) against central differences through Plus.
/// (The checker's own numeric Jacobian differentiates the 4 ambient quaternion coordinates, off
/// the unit sphere, where the matrix-to-quaternion branch of a Log makes the extension of the
/// residual non-smooth: it disagreed by 1e-5 at points where differences along the manifold
/// agree with the analytic Jacobian to 1e-9. So the reference here moves along the manifold.)
/// `step_scale` (per block, default 1) widens the step where the residual is affine in a block.
void ExpectJacobiansCorrect(const ceres::CostFunction& cost, const std::vector<const ceres::Manifold*>& manifolds,
                            const std::vector<double*>& parameters, const std::vector<double>& step_scale = {}) {
  ceres::GradientChecker checker(&cost, &manifolds, ceres::NumericDiffOptions());
  ceres::GradientChecker::ProbeResults results;
  checker.Probe(parameters.data(), 1.0, &results);
  ASSERT_TRUE(results.return_value) << "cost function evaluation failed";
  const std::vector<Eigen::MatrixXd> numeric = TangentNumericJacobians(cost, manifolds, parameters, step_scale);
  const size_t blocks = numeric.size();
  const Eigen::Index rows = results.residuals.size();
  for (Eigen::Index i = 0; i < rows; ++i) {
    double row_scale = 0.0;
    for (size_t b = 0; b < blocks; ++b) row_scale = std::max(row_scale, numeric[b].row(i).cwiseAbs().maxCoeff());
    for (size_t b = 0; b < blocks; ++b) {
      const Eigen::RowVectorXd diff = results.local_jacobians[b].row(i) - numeric[b].row(i);
      EXPECT_LE(diff.cwiseAbs().maxCoeff(), kRowRelativePrecision * row_scale + 1e-12)
          << "block " << b << " row " << i << "\nanalytic " << results.local_jacobians[b].row(i)
          << "\nnumeric  " << numeric[b].row(i);
    }
  }
  // Non-zero residuals: the point is not a trivial one.
  EXPECT_GT(results.residuals.norm(), 1e-3);
}

TEST(So3RightManifold, InvariantsHold) {
  using namespace ceres;  // the macro names Ceres' matchers unqualified
  So3RightManifold manifold;
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd x = RandomQuaternion().coeffs(), y = RandomQuaternion().coeffs();
    const Eigen::VectorXd delta = RandomVector(0.5);
    EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, x, delta, y, 1e-9);
  }
}

TEST(So3RightManifold, PlusIsRightMultiplicationByExp) {
  So3RightManifold manifold;
  const Eigen::Quaterniond q = RandomQuaternion();
  const Eigen::Vector3d d(0.1, -0.2, 0.3);
  Eigen::Quaterniond out;
  manifold.Plus(q.coeffs().data(), d.data(), out.coeffs().data());
  EXPECT_LT((out.toRotationMatrix() - q.toRotationMatrix() * ExpSO3(d)).norm(), 1e-14);
}

TEST(ImuFactor, JacobiansMatchNumericDifferencesThroughTheManifold) {
  So3RightManifold so3;
  for (int trial = 0; trial < 4; ++trial) {
    const Eigen::Vector3d bg_lin = RandomVector(1e-6), ba_lin = RandomVector(1e-3);
    const PreintegratedImu pre = RandomPreintegration(100, bg_lin, ba_lin);
    // Node states near, not at, the prediction: every residual component is non-zero.
    EcefNavState k;
    k.q_e_b = RandomQuaternion();
    k.v_e_mps = RandomVector(20.0);
    k.r_e_m = kOrigin + RandomVector(2000.0);
    const EcefNavState k1 = ImuFactor::Predict(k, pre, bg_lin, ba_lin);
    const Eigen::Vector3d p_k = k.r_e_m - kOrigin;
    const GravitationLinearization g_k = GravitationLinearization::At(kOrigin, p_k + RandomVector(5.0));
    const GravitationLinearization g_k1 = GravitationLinearization::At(kOrigin, k1.r_e_m - kOrigin + RandomVector(5.0));
    ImuFactor factor(pre, kOrigin, g_k, g_k1);

    Eigen::Quaterniond q0 = k.q_e_b, q1 = (k1.q_e_b * ExpQuaternion(RandomVector(1e-5))).normalized();
    Eigen::Vector3d v0 = k.v_e_mps, p0 = p_k;
    Eigen::Vector3d v1 = k1.v_e_mps + RandomVector(1e-3), p1 = k1.r_e_m - kOrigin + RandomVector(1e-3);
    Eigen::Vector3d bg = bg_lin + RandomVector(1e-6), ba = ba_lin + RandomVector(1e-3);
    std::vector<double*> params = {q0.coeffs().data(), v0.data(), p0.data(), q1.coeffs().data(),
                                   v1.data(),          p1.data(), bg.data(), ba.data()};
    std::vector<const ceres::Manifold*> manifolds = {&so3, nullptr, nullptr, &so3, nullptr, nullptr, nullptr, nullptr};
    ExpectJacobiansCorrect(factor, manifolds, params);
  }
}

// The factors share their sums (ldv_factor.h): a test's own, as the smoother's block would.
std::shared_ptr<const LdvBeamSums> Shared(LdvBeamSums s) { return std::make_shared<const LdvBeamSums>(std::move(s)); }

// Random epochs in two runs (a lost sample after the first third), so that the time-offset
// rate term has two runs' differences in it.
LdvBeamSums RandomSums(int n) {
  LdvBeamSums s;
  const PreintegratedImu pre = RandomPreintegration(100, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  for (int j = 0; j < n; ++j) {
    const double tau = 0.01 * (j + 1);
    s.Add(2.5e7 + Uniform(-1e5, 1e5), tau, ExpSO3(RandomVector(0.05)), pre.delta_v_mps * tau, pre.delta_p_m * tau * tau,
          pre.d_R_d_bg * tau, pre.d_v_d_bg * tau, pre.d_v_d_ba * tau, RandomVector(0.1), j != n / 3);
  }
  s.Finish();
  return s;
}

LdvIntervalContext RandomContext() {
  LdvIntervalContext c;
  c.interval_s = 1.0;
  c.gravity_e_mps2 = -9.79 * kOrigin.normalized();
  c.gravitation_change_e_mps2 = RandomVector(1e-4);
  c.gyro_bias_lin_radps = RandomVector(1e-7);
  c.accel_bias_lin_mps2 = RandomVector(1e-4);
  return c;
}

TEST(LdvFactor, FrequencyJacobiansMatchNumericDifferences) {
  So3RightManifold so3;
  for (int trial = 0; trial < 4; ++trial) {
    LdvFrequencyResidual r;
    r.beam[0] = Shared(RandomSums(100));
    r.beam[1] = Shared(RandomSums(trial == 3 ? 0 : 97));  // one trial with a beam without signal
    r.context = RandomContext();
    r.sigma_f_hz[0] = 1.6e5;
    r.sigma_f_hz[1] = 1.9e5;  // beams of different noise (the proportional part)
    r.use_time_offset = trial != 2;  // one trial without the offset term
    std::unique_ptr<ceres::CostFunction> cost(LdvFrequencyResidual::Create(r));
    Eigen::Quaterniond q = RandomQuaternion();
    Eigen::Vector3d v = RandomVector(20.0), bg = RandomVector(1e-6), ba = RandomVector(1e-3);
    Eigen::Vector3d mis(Uniform(-0.02, 0.02), Uniform(-0.02, 0.02), Uniform(-0.01, 0.01));
    Eigen::Vector2d tilt(Uniform(-0.02, 0.02), Uniform(-0.01, 0.01));
    Eigen::Vector3d lever = RandomVector(1.0);
    double offset = Uniform(-0.05, 0.05);
    std::vector<double*> params = {q.coeffs().data(), v.data(),     bg.data(),    ba.data(),
                                   mis.data(),        tilt.data(),  lever.data(), &offset};
    ExpectJacobiansCorrect(*cost, {&so3, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr}, params);
  }
}

TEST(LdvFactor, SpeedJacobiansMatchNumericDifferences) {
  So3RightManifold so3;
  for (int trial = 0; trial < 3; ++trial) {
    LdvSpeedResidual r;
    LdvBeamSums sums = RandomSums(100);
    sums.sum_measured = 100 * 19.5;
    r.sums = Shared(std::move(sums));
    r.context = RandomContext();
    r.use_time_offset = true;
    std::unique_ptr<ceres::CostFunction> cost(LdvSpeedResidual::Create(r));
    Eigen::Quaterniond q = RandomQuaternion();
    Eigen::Vector3d v = RandomVector(20.0), bg = RandomVector(1e-6), ba = RandomVector(1e-3);
    Eigen::Vector3d mis(Uniform(-0.02, 0.02), Uniform(-0.02, 0.02), 0.0);
    Eigen::Vector2d tilt(Uniform(-0.02, 0.02), 0.0);
    Eigen::Vector3d lever = RandomVector(1.0);
    double offset = Uniform(-0.05, 0.05);
    std::vector<double*> params = {q.coeffs().data(), v.data(),     bg.data(),    ba.data(),
                                   mis.data(),        tilt.data(),  lever.data(), &offset};
    ExpectJacobiansCorrect(*cost, {&so3, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr}, params);
  }
}

// The analytic LDV factors against the templated model differentiated automatically (Jet), both
// in the attitude's tangent space: the autodiff ambient Jacobian differentiates Eigen's
// quaternion-to-matrix map, whose extension off the unit sphere is not the analytic one's
// pseudo-inverse extension, so both are multiplied by the manifold's PlusJacobian (for the
// analytic one J_t 4 P^T P = J_t). Both are exact derivatives of the same double formulas, so
// they agree to rounding: 1e-9 of each block's norm leaves room for the cancellations of the
// sums and is still 1e4 below any missing chain-rule term of this test's magnitudes.
constexpr double kAutoDiffRelativePrecision = 1e-9;

/// Evaluates `cost` with the Jacobians of the blocks in `wanted` (nullptr for the others) and
/// returns the residuals and the Jacobians (the attitude's in the tangent space).
struct LdvEvaluation {
  Eigen::VectorXd residuals;
  std::vector<Eigen::MatrixXd> jacobians;  // empty matrix where not wanted
};
LdvEvaluation EvaluateLdv(const ceres::CostFunction& cost, const std::vector<double*>& params,
                          const std::vector<bool>& wanted) {
  const int rows = cost.num_residuals();
  // 8 blocks, or 10 with the scale factors (cost.parameter_block_sizes()).
  const std::vector<int32_t>& sizes = cost.parameter_block_sizes();
  const int blocks = static_cast<int>(sizes.size());
  std::vector<std::vector<double>> storage(blocks);
  std::vector<double*> J(blocks, nullptr);
  for (int b = 0; b < blocks; ++b) {
    // NaN-filled: a wanted entry the factor does not write shows up as a mismatch.
    storage[b].assign(rows * sizes[b], std::nan(""));
    if (wanted[b]) J[b] = storage[b].data();
  }
  LdvEvaluation out;
  out.residuals.resize(rows);
  EXPECT_TRUE(cost.Evaluate(params.data(), out.residuals.data(), J.data()));
  for (int b = 0; b < blocks; ++b) {
    if (!wanted[b]) {
      out.jacobians.emplace_back();
      continue;
    }
    Eigen::MatrixXd Jb = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        storage[b].data(), rows, sizes[b]);
    if (b == 0) Jb = Jb * QuaternionPlusJacobian(params[0]);
    out.jacobians.push_back(Jb);
  }
  return out;
}

/// Analytic against autodiff at one point: residuals to 1e-12 relative, every block's Jacobian
/// to kAutoDiffRelativePrecision of its norm; then with the Jacobians of `constant` blocks
/// nullptr (as Ceres passes for constant blocks) and residual-only: the same residuals and the
/// same Jacobians of the other blocks.
void ExpectLdvMatchesAutoDiff(const ceres::CostFunction& analytic, const ceres::CostFunction& reference,
                              const std::vector<double*>& params, const std::vector<bool>& constant,
                              bool use_time_offset) {
  const int blocks = static_cast<int>(analytic.parameter_block_sizes().size());
  ASSERT_EQ(reference.parameter_block_sizes(), analytic.parameter_block_sizes());
  ASSERT_EQ(params.size(), static_cast<size_t>(blocks));
  ASSERT_EQ(constant.size(), static_cast<size_t>(blocks));
  const std::vector<bool> all(blocks, true);
  const LdvEvaluation a = EvaluateLdv(analytic, params, all), r = EvaluateLdv(reference, params, all);
  EXPECT_GT(r.residuals.norm(), 1e-3);  // not a trivial point
  EXPECT_LE((a.residuals - r.residuals).cwiseAbs().maxCoeff(), 1e-12 * r.residuals.cwiseAbs().maxCoeff())
      << "analytic " << a.residuals.transpose() << "\nautodiff " << r.residuals.transpose();
  for (int b = 0; b < blocks; ++b) {
    const double scale = r.jacobians[b].norm();
    EXPECT_LE((a.jacobians[b] - r.jacobians[b]).norm(), kAutoDiffRelativePrecision * scale)
        << "block " << b << "\nanalytic\n" << a.jacobians[b] << "\nautodiff\n" << r.jacobians[b];
  }
  // Without the offset term the time offset does not enter: an exactly zero column. With it,
  // and for every other block here, the Jacobian is non-zero, so the comparison above is a test.
  if (use_time_offset) {
    EXPECT_GT(r.jacobians[7].norm(), 0.0);
  } else {
    EXPECT_EQ(a.jacobians[7].norm(), 0.0);
  }
  for (int b = 0; b < blocks; ++b) {
    if (b != 7) {
      EXPECT_GT(r.jacobians[b].norm(), 0.0) << "block " << b;
    }
  }

  std::vector<bool> wanted(blocks);
  for (int b = 0; b < blocks; ++b) wanted[b] = !constant[b];
  const LdvEvaluation partial = EvaluateLdv(analytic, params, wanted);
  EXPECT_EQ(partial.residuals, a.residuals);
  for (int b = 0; b < blocks; ++b) {
    if (wanted[b]) {
      EXPECT_EQ(partial.jacobians[b], a.jacobians[b]) << "block " << b;
    }
  }
  Eigen::VectorXd only(analytic.num_residuals());
  ASSERT_TRUE(analytic.Evaluate(params.data(), only.data(), nullptr));
  EXPECT_EQ(only, a.residuals);
}

/// A random linearisation point: misalignment up to 3 deg, tilt errors up to 1.7 deg, biases
/// of a tactical IMU, a lever arm up to 1 m per axis, |tau_L| < 50 ms.
struct LdvPoint {
  Eigen::Quaterniond q = RandomQuaternion();
  Eigen::Vector3d v = RandomVector(20.0), bg = RandomVector(1e-5), ba = RandomVector(1e-2);
  Eigen::Vector3d mis = RandomVector(0.05);
  Eigen::Vector2d tilt{Uniform(-0.03, 0.03), Uniform(-0.01, 0.01)};
  Eigen::Vector3d lever = RandomVector(1.0);
  double offset = Uniform(-0.05, 0.05);
  std::vector<double*> Params() {
    return {q.coeffs().data(), v.data(), bg.data(), ba.data(), mis.data(), tilt.data(), lever.data(), &offset};
  }
};

// The other suites' random points follow from the shared generator's stream: these tests draw
// from it and put it back, so that adding them changed no other test's linearisation points.
struct RestoreRngOnExit {
  std::mt19937 saved = rng;
  ~RestoreRngOnExit() { rng = saved; }
};

TEST(LdvFactor, FrequencyAnalyticJacobiansMatchAutoDiff) {
  const RestoreRngOnExit restore;
  for (int trial = 0; trial < 6; ++trial) {
    SCOPED_TRACE(trial);
    LdvFrequencyResidual r;
    r.beam[0] = Shared(RandomSums(trial == 4 ? 0 : 100));  // trial 4: beam 1 (and the lateral row) without signal
    r.beam[1] = Shared(RandomSums(trial == 3 ? 0 : 97));   // trial 3: beam 2 without signal
    r.context = RandomContext();
    r.sigma_f_hz[0] = 1.6e5;
    r.sigma_f_hz[1] = 1.9e5;  // beams of different noise (the proportional part)
    r.use_time_offset = trial % 2 == 0;
    std::unique_ptr<ceres::CostFunction> analytic(LdvFrequencyResidual::Create(r));
    std::unique_ptr<ceres::CostFunction> reference(LdvFrequencyResidual::CreateAutoDiff(r));
    LdvPoint x;
    // Constant blocks as in the smoother (lever arm, time offset), and others in some trials.
    std::vector<bool> constant = {false, false, false, false, false, false, true, true};
    if (trial == 1) constant = {true, false, true, false, true, false, false, false};
    if (trial == 5) constant = {false, true, false, true, false, true, false, false};
    std::vector<double*> params = x.Params();
    // A beam without signal has zero rows; the blocks' norms over the other rows stay non-zero.
    ExpectLdvMatchesAutoDiff(*analytic, *reference, params, constant, r.use_time_offset);
    Eigen::Vector3d res;
    analytic->Evaluate(params.data(), res.data(), nullptr);
    if (trial == 3) {
      EXPECT_EQ(res[1], 0.0);  // beam 2 without signal
    }
    if (trial == 4) {
      EXPECT_EQ(res[0], 0.0);  // beam 1 without signal, and the lateral row taken over its epochs
      EXPECT_EQ(res[2], 0.0);
    }
  }
}

TEST(LdvFactor, SpeedAnalyticJacobiansMatchAutoDiff) {
  const RestoreRngOnExit restore;
  for (int trial = 0; trial < 5; ++trial) {
    SCOPED_TRACE(trial);
    LdvSpeedResidual r;
    LdvBeamSums sums = RandomSums(100);
    sums.sum_measured = 100 * 19.5;
    r.sums = Shared(std::move(sums));
    r.context = RandomContext();
    r.use_time_offset = trial % 2 == 0;
    std::unique_ptr<ceres::CostFunction> analytic(LdvSpeedResidual::Create(r));
    std::unique_ptr<ceres::CostFunction> reference(LdvSpeedResidual::CreateAutoDiff(r));
    LdvPoint x;
    std::vector<bool> constant = {false, false, false, false, false, false, true, true};
    if (trial == 1) constant = {true, true, false, false, false, true, false, true};
    std::vector<double*> params = x.Params();
    ExpectLdvMatchesAutoDiff(*analytic, *reference, params, constant, r.use_time_offset);
  }
}

// The LDV time offset (docs/smoother.md §4.4): the first-order shifted mean from the `rate`
// sums against the mean of the exact model evaluated at the shifted epochs, on a drive with a
// forward acceleration, a turn and 2-Hz jolts in specific force and pitch rate. A sample stamped
// t_j measures v(t_j - tau_L); tau_L = 20 ms is two IMU samples, so the shifted epochs are
// earlier epochs of the same preintegration. The error must stay inside the bound
// tau^2/2 max|dv^2/dt^2| + 2 tau max|dv/dt| / N of the docs and below a tenth of the LDV's
// noise on the interval mean; leaving the term out errs by tau |mean dv/dt|.
TEST(LdvFactor, TimeOffsetTermMatchesTheShiftedMeanWithinItsBound) {
  const double dt = 0.01, tau_l = 0.02;
  const int shift = 2, first = 10, n = 190;  // epochs first .. first + n - 1 of 200 samples
  ImuPreintegrator integ(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoiseDensities{}, false, true);
  std::vector<LdvEpoch> epochs(1);  // epoch 0: the node itself
  ImuIncrement prev;
  for (int i = 1; i <= first + n; ++i) {
    const double t = (i - 0.5) * dt;
    const double jolt = std::sin(2.0 * kPi * 2.0 * t);
    const Eigen::Vector3d omega(0.02 * jolt, 0.0, 0.05);                      // pitch jolts, 3 deg/s turn
    const Eigen::Vector3d f(0.05, 1.0 + 0.3 * jolt, 9.8 + 0.5 * jolt);        // accelerate 1 m/s^2
    ImuIncrement inc;
    inc.dt_s = dt;
    inc.dtheta_rad = omega * dt;
    inc.dvel_mps = f * dt;
    integ.Integrate(inc, i > 1 ? &prev : nullptr);
    prev = inc;
    LdvEpoch e;
    e.tau_s = i * dt;
    e.delta_R = integ.delta_R();
    e.delta_v_mps = integ.delta_v_mps();
    e.delta_p_m = integ.delta_p_m();
    e.d_R_d_bg = integ.d_R_d_bg();
    e.d_v_d_bg = integ.d_v_d_bg();
    e.d_v_d_ba = integ.d_v_d_ba();
    e.omega_ib_radps = omega;
    epochs.push_back(e);
  }
  LdvIntervalContext c = RandomContext();
  c.gravitation_change_e_mps2.setZero();
  c.interval_s = (first + n) * dt;
  c.gyro_bias_lin_radps.setZero();
  c.accel_bias_lin_mps2.setZero();
  const Eigen::Matrix3d C_k = ExpSO3(RandomVector(1.0));
  c.gravity_e_mps2 = C_k * Eigen::Vector3d(0.0, 0.0, -9.8);  // level: the specific force holds the car up
  const Eigen::Vector3d v_k = C_k * Eigen::Vector3d(0.1, 15.0, 0.0), zero = Eigen::Vector3d::Zero();
  const Eigen::Vector3d lever(0.1, 0.8, -0.3);
  const LdvNodeTerms<double> terms(c, C_k.transpose(), v_k, zero, zero);
  auto single = [&](const LdvEpoch& e) {
    LdvBeamSums s;
    s.Add(0.0, LdvEpochTerms(e), false);
    Eigen::Vector3d imu;
    return MeanLdvOriginVelocity_b<double>(s, c, terms, lever, nullptr, &imu);
  };
  LdvBeamSums stamped;
  Eigen::Vector3d truth = Eigen::Vector3d::Zero();
  double max_rate = 0.0, max_rate2 = 0.0;
  for (int j = first; j < first + n; ++j) {
    stamped.Add(0.0, LdvEpochTerms(epochs[j]), j > first);
    truth += single(epochs[j - shift]) / n;
    const Eigen::Vector3d rate = (single(epochs[j + 1]) - single(epochs[j - 1])) / (2.0 * dt);
    const Eigen::Vector3d rate2 = (single(epochs[j + 1]) - 2.0 * single(epochs[j]) + single(epochs[j - 1])) / (dt * dt);
    max_rate = std::max(max_rate, rate.norm());
    max_rate2 = std::max(max_rate2, rate2.norm());
  }
  stamped.Finish();
  Eigen::Vector3d imu;
  const Eigen::Vector3d predicted = MeanLdvOriginVelocity_b<double>(stamped, c, terms, lever, &tau_l, &imu);
  const Eigen::Vector3d unshifted = MeanLdvOriginVelocity_b<double>(stamped, c, terms, lever, nullptr, &imu);
  const double bound = 0.5 * tau_l * tau_l * max_rate2 + 2.0 * tau_l * max_rate / n;
  std::printf("time offset: error %.3g m/s (bound %.3g), without the term %.3g m/s\n", (predicted - truth).norm(), bound,
              (unshifted - truth).norm());
  EXPECT_LT((predicted - truth).norm(), bound);
  // Measured 6.9e-5 m/s: 5 % of the noise of this mean (0.02 m/s per sample / sqrt(N)).
  EXPECT_LT((predicted - truth).norm(), 0.1 * 0.02 / std::sqrt(double(n)));
  EXPECT_GT((unshifted - truth).norm(), 0.015);  // tau * 1 m/s^2 = 0.02 m/s, less the turn's share
}

// The run state of LdvBeamSums (its first and last epoch) exists only while it is built:
// Finish() frees it, a later Add starts a new run, and a copy of unfinished sums carries its
// open run on. With Delta R = I and Delta v = a tau^3 the rate of a run of N_r epochs is
// N_r a (t_l^3 - t_f^3) / (t_l - t_f) (docs/smoother.md §4.4), different for one run of 10 and
// for runs of 6 and 4, so each path is checked against its own analytic value.
TEST(LdvBeamSums, RunStateIsFreedByFinishAndCarriedByCopies) {
  const double dt = 0.01;
  const Eigen::Vector3d a(0.3, -1.2, 0.5);
  auto epoch = [&](int j) {
    LdvEpoch e;
    e.tau_s = j * dt;
    e.delta_v_mps = a * std::pow(e.tau_s, 3);
    return LdvEpochTerms(e);
  };
  auto run_rate = [&](int first, int last) {
    const double tf = first * dt, tl = last * dt;
    return (last - first + 1) * (std::pow(tl, 3) - std::pow(tf, 3)) / (tl - tf) * a;
  };
  LdvBeamSums split;
  for (int j = 0; j < 6; ++j) split.Add(0.0, epoch(j), j > 0);
  LdvBeamSums carried = split;  // unfinished: the open run 0..5 goes with the copy
  split.Finish();
  for (int j = 6; j < 10; ++j) split.Add(0.0, epoch(j), true);  // after Finish: a new run 6..9
  split.Finish();
  for (int j = 6; j < 10; ++j) carried.Add(0.0, epoch(j), true);  // one run 0..9
  carried.Finish();
  carried.Finish();  // idempotent
  EXPECT_LT((split.rate()->dRt_dv - (run_rate(0, 5) + run_rate(6, 9))).norm(), 1e-12 * a.norm());
  EXPECT_LT((carried.rate()->dRt_dv - run_rate(0, 9)).norm(), 1e-12 * a.norm());
  EXPECT_GT((split.rate()->dRt_dv - carried.rate()->dRt_dv).norm(), 1e-4 * a.norm());
  EXPECT_EQ(split.count, 10);
  EXPECT_EQ(carried.count, 10);
  // What a finished LdvBeamSums holds (one per beam and interval for the drive): its sums, not
  // the two run epochs besides them (the rate is on the heap, LdvBeamSums.KeepOnly... below).
  EXPECT_LT(sizeof(LdvBeamSums), sizeof(LdvAffineSums) + sizeof(LdvEpochTerms));
}

TEST(GnssFactor, JacobiansMatchNumericDifferencesAtAndBetweenNodes) {
  So3RightManifold so3;
  for (int trial = 0; trial < 4; ++trial) {
    // tau = 0 (fix at the node) and fixes inside the interval.
    const int samples = trial == 0 ? 0 : 20 * trial;
    const PreintegratedImu at = RandomPreintegration(samples, RandomVector(1e-7), RandomVector(1e-4));
    const Eigen::Vector3d fix = kOrigin + RandomVector(1000.0);
    const GnssResidual r = GnssResidual::Make(at, Eigen::Vector3d(0.1, 0.5, 1.2), kOrigin, fix,
                                              Eigen::Vector3d(0.5, 0.4, 0.9), GravitationEcef(kOrigin),
                                              RandomVector(1e-4), 1.0);
    std::unique_ptr<ceres::CostFunction> cost(GnssResidual::Create(r));
    std::unique_ptr<ceres::CostFunction> reference(GnssResidual::CreateAutoDiff(r));
    Eigen::Quaterniond q = RandomQuaternion();
    Eigen::Vector3d v = RandomVector(20.0), p = fix - kOrigin + RandomVector(3.0);
    Eigen::Vector3d bg = RandomVector(1e-6), ba = RandomVector(1e-3);
    std::vector<double*> params = {q.coeffs().data(), v.data(), p.data(), bg.data(), ba.data()};
    // The ~2000-sigma terms that cancel in the residual (fix and position ~1000 m apart from the
    // origin, sigma 0.5 m) round to ~2e-16 * 2000 = 4e-13 per evaluation: 2e-6 of a Jacobian entry
    // at h = 1e-7, as large as the tolerance (it failed on half of the random draws,
    // --gtest_repeat=300). So wider steps: the residual is affine in the biases (GnssResidual:
    // x_b = x_b0 + B_g b_g + B_a b_a), no truncation error at 1000x; in the attitude it is
    // R (lever arm + preintegrated displacement), whose second derivative (~|lever| / sigma ~ 3)
    // makes the truncation at h = 1e-5 ~ 3e-10, against rounding 4e-13 / 1e-5 = 4e-8.
    ExpectJacobiansCorrect(*cost, {&so3, nullptr, nullptr, nullptr, nullptr}, params, {1e2, 1.0, 1.0, 1e3, 1e3});
    // The analytic factor evaluates the same residual as the templated model.
    Eigen::Vector3d r_analytic, r_reference;
    cost->Evaluate(params.data(), r_analytic.data(), nullptr);
    reference->Evaluate(params.data(), r_reference.data(), nullptr);
    EXPECT_LT((r_analytic - r_reference).norm(), 1e-9 * r_reference.norm());
  }
}

/// 1 / the white sigma the test fixes' correlated error is divided by, 1/m: not the sigma their SC
/// was made with (0.5, 0.4, 0.9 m), so that a factor mixing the two up fails.
const Eigen::Vector3d kTestErrorInvSigma(2.0, 2.5, 1.1);

/// The correlated error's terms of `fixes` (GnssErrorTerms): every fix's white sigma
/// 1 / kTestErrorInvSigma, the weights of the bridge at the fix's tau into a 2-s interval with a
/// 30-s correlation time.
GnssErrorTerms TestErrorTerms(const std::vector<GnssResidual>& fixes) {
  auto sigma = std::make_shared<std::vector<Eigen::Vector3d>>(fixes.size(), kTestErrorInvSigma.cwiseInverse());
  GnssErrorTerms error;
  error.white_sigma_enu_m = std::shared_ptr<const Eigen::Vector3d>(sigma, sigma->data());
  for (const GnssResidual& f : fixes) {
    const GaussMarkovBridge bridge = GaussMarkovBridge::At(f.tau_s, 2.0, 30.0);
    error.weights.push_back({bridge.w0, bridge.w1});
  }
  return error;
}

// The node block with the correlated DGPS error states (e_k, e_k+1) and the per-fix Huber loss,
// some fixes beyond its corner: every block's Jacobian through the manifold.
TEST(GnssNodeFactor, JacobiansMatchNumericDifferencesWithErrorStatesAndLoss) {
  So3RightManifold so3;
  ceres::HuberLoss huber(3.0);
  for (int error_blocks = 0; error_blocks <= 2; ++error_blocks) {
    std::vector<GnssResidual> fixes;
    const Eigen::Vector3d base = RandomVector(100.0);  // small offsets: little cancellation in the residual
    for (int i = 0; i < 3; ++i) {
      const PreintegratedImu at = RandomPreintegration(10 * i, RandomVector(1e-7), RandomVector(1e-4));
      // Residuals of a few sigma to tens of sigma: inside and beyond the loss's corner.
      const Eigen::Vector3d fix = kOrigin + base + RandomVector(5.0 * (i + 1));
      GnssResidual r = GnssResidual::Make(at, Eigen::Vector3d(0.1, 0.5, 1.2), kOrigin, fix,
                                          Eigen::Vector3d(0.5, 0.4, 0.9), GravitationEcef(kOrigin), RandomVector(1e-4),
                                          1.0);
      fixes.push_back(r);
    }
    const GnssErrorTerms error = TestErrorTerms(fixes);
    const GnssNodeFactor factor(fixes, &huber, error_blocks, false, GnssNodeRows::kPerFix, error);
    Eigen::Quaterniond q = RandomQuaternion();
    Eigen::Vector3d v = RandomVector(20.0), p = base + RandomVector(3.0);
    Eigen::Vector3d bg = RandomVector(1e-6), ba = RandomVector(1e-3), e0 = RandomVector(0.5), e1 = RandomVector(0.5);
    std::vector<double*> params = {q.coeffs().data(), v.data(), p.data(), bg.data(), ba.data()};
    std::vector<const ceres::Manifold*> manifolds = {&so3, nullptr, nullptr, nullptr, nullptr};
    std::vector<double> steps = {1.0, 1.0, 1.0, 1e3, 1e3};
    if (error_blocks >= 1) params.push_back(e0.data());
    if (error_blocks >= 2) params.push_back(e1.data());
    for (int b = 0; b < error_blocks; ++b) {
      manifolds.push_back(nullptr);
      steps.push_back(1e3);  // affine in the error states
    }
    ExpectJacobiansCorrect(factor, manifolds, params, steps);
    // The error term enters as + diag(1/sigma) (w_k e_k + w_k1 e_k1), whatever the loss.
    if (error_blocks == 2) {
      const GnssNodeFactor without(fixes, nullptr, 0), with(fixes, nullptr, 2, false, GnssNodeRows::kPerFix, error);
      for (size_t i = 0; i < fixes.size(); ++i) {
        const GnssErrorWeights& w = error.weights[i];
        const Eigen::Vector3d expected =
            without.RawResidual(i, params.data()) + kTestErrorInvSigma.cwiseProduct(w.w_k * e0 + w.w_k1 * e1);
        EXPECT_LT((with.RawResidual(i, params.data()) - expected).norm(), 1e-9);
      }
    }
  }
}

TEST(GaussMarkovFactors, JacobiansMatchNumericDifferences) {
  const GaussMarkovPriorFactor prior(Eigen::Vector3d(0.3, 0.4, 0.5));
  const GaussMarkovStepFactor step(Eigen::Vector3d(0.3, 0.4, 0.5), 60.0, 2.0);
  Eigen::Vector3d e0 = RandomVector(0.5), e1 = RandomVector(0.5);
  ExpectJacobiansCorrect(prior, {nullptr}, {e0.data()});
  ExpectJacobiansCorrect(step, {nullptr, nullptr}, {e0.data(), e1.data()});
}

TEST(StaticFactors, JacobiansMatchNumericDifferences) {
  So3RightManifold so3;
  for (int trial = 0; trial < 3; ++trial) {
    ZeroRotationFactor zaru(1e-6);
    Eigen::Quaterniond q0 = RandomQuaternion();
    Eigen::Quaterniond q1 = (q0 * ExpQuaternion(RandomVector(1e-3))).normalized();
    ExpectJacobiansCorrect(zaru, {&so3, &so3}, {q0.coeffs().data(), q1.coeffs().data()});
    ZeroVelocityFactor zupt(1e-3);
    Eigen::Vector3d v = RandomVector(0.01);
    ExpectJacobiansCorrect(zupt, {nullptr}, {v.data()});
  }
}

TEST(BiasFactors, JacobiansMatchNumericDifferences) {
  BiasPriorFactor prior(RandomVector(1e-4), 5e-4);
  Eigen::Vector3d b = RandomVector(1e-3);
  ExpectJacobiansCorrect(prior, {nullptr}, {b.data()});
  BiasRandomWalkFactor walk(1e-7);
  Eigen::Vector3d b0 = RandomVector(1e-6), b1 = RandomVector(1e-6);
  ExpectJacobiansCorrect(walk, {nullptr, nullptr}, {b0.data(), b1.data()});
}

// ---- IMU scale-factor errors s_g, s_a (preintegration.h; optional blocks of the factors) ----
// These tests draw from the shared generator and put it back (RestoreRngOnExit).

/// A fixed sequence of ~1 s of IMU increments of a turning, accelerating, jolting vehicle, and its
/// preintegration with the increments corrected by scale factors s: (1 - s) * measured.
std::vector<ImuIncrement> TurningIncrements(int samples) {
  std::vector<ImuIncrement> incs(samples);
  const Eigen::Vector3d w = RandomVector(0.3) + Eigen::Vector3d(0.0, 0.0, 0.3), f = Eigen::Vector3d(0, 0, 9.8) + RandomVector(2.0);
  for (auto& inc : incs) {
    inc.dt_s = 0.01;
    inc.dtheta_rad = (w + RandomVector(0.05)) * inc.dt_s;
    inc.dvel_mps = (f + RandomVector(0.5)) * inc.dt_s;
  }
  return incs;
}

ImuPreintegrator ScaledPreintegrator(const std::vector<ImuIncrement>& incs, int samples, const Eigen::Vector3d& sg,
                                     const Eigen::Vector3d& sa) {
  ImuPreintegrator integ(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                         ImuNoiseDensities{0.0005 * kDpshToRadpss, 20.0 * kUgpsHzToMpsps});
  ImuIncrement prev;
  for (int i = 0; i < samples; ++i) {
    ImuIncrement inc = incs[i];
    inc.dtheta_rad -= sg.cwiseProduct(inc.dtheta_rad);
    inc.dvel_mps -= sa.cwiseProduct(inc.dvel_mps);
    integ.Integrate(inc, i > 0 ? &prev : nullptr);
    prev = inc;
  }
  return integ;
}

TEST(ImuFactor, ScaleFactorJacobiansMatchNumericDifferencesThroughTheManifold) {
  const RestoreRngOnExit restore;
  So3RightManifold so3;
  for (int trial = 0; trial < 4; ++trial) {
    SCOPED_TRACE(trial);
    const Eigen::Vector3d bg_lin = RandomVector(1e-6), ba_lin = RandomVector(1e-3);
    const PreintegratedImu pre = RandomPreintegration(100, bg_lin, ba_lin);
    EcefNavState k;
    k.q_e_b = RandomQuaternion();
    k.v_e_mps = RandomVector(20.0);
    k.r_e_m = kOrigin + RandomVector(2000.0);
    const EcefNavState k1 = ImuFactor::Predict(k, pre, bg_lin, ba_lin);
    const Eigen::Vector3d p_k = k.r_e_m - kOrigin;
    const GravitationLinearization g_k = GravitationLinearization::At(kOrigin, p_k + RandomVector(5.0));
    const GravitationLinearization g_k1 = GravitationLinearization::At(kOrigin, k1.r_e_m - kOrigin + RandomVector(5.0));
    const ImuFactor factor(pre, kOrigin, g_k, g_k1, true), without(pre, kOrigin, g_k, g_k1);
    ASSERT_EQ(factor.parameter_block_sizes(), (std::vector<int32_t>{4, 3, 3, 4, 3, 3, 3, 3, 3, 3}));
    ASSERT_EQ(without.parameter_block_sizes().size(), 8u);

    Eigen::Quaterniond q0 = k.q_e_b, q1 = (k1.q_e_b * ExpQuaternion(RandomVector(1e-5))).normalized();
    Eigen::Vector3d v0 = k.v_e_mps, p0 = p_k;
    Eigen::Vector3d v1 = k1.v_e_mps + RandomVector(1e-3), p1 = k1.r_e_m - kOrigin + RandomVector(1e-3);
    Eigen::Vector3d bg = bg_lin + RandomVector(1e-6), ba = ba_lin + RandomVector(1e-3);
    Eigen::Vector3d sg = RandomVector(1e-4), sa = RandomVector(1e-4);
    std::vector<double*> params = {q0.coeffs().data(), v0.data(), p0.data(), q1.coeffs().data(), v1.data(),
                                   p1.data(),          bg.data(), ba.data(), sg.data(),          sa.data()};
    std::vector<const ceres::Manifold*> manifolds = {&so3,    nullptr, nullptr, &so3,    nullptr,
                                                     nullptr, nullptr, nullptr, nullptr, nullptr};
    ExpectJacobiansCorrect(factor, manifolds, params);

    // At s = 0 the factor is the 8-block one: the same residual and the same Jacobians.
    sg.setZero();
    sa.setZero();
    Eigen::Matrix<double, 9, 1> r_with, r_without;
    std::vector<std::vector<double>> J_with(10), J_without(8);
    std::vector<double*> pw(10), pwo(8);
    for (int b = 0; b < 10; ++b) {
      J_with[b].assign(9 * factor.parameter_block_sizes()[b], 0.0);
      pw[b] = J_with[b].data();
      if (b < 8) {
        J_without[b].assign(9 * factor.parameter_block_sizes()[b], 0.0);
        pwo[b] = J_without[b].data();
      }
    }
    ASSERT_TRUE(factor.Evaluate(params.data(), r_with.data(), pw.data()));
    ASSERT_TRUE(without.Evaluate(params.data(), r_without.data(), pwo.data()));
    EXPECT_EQ(r_with, r_without);
    for (int b = 0; b < 8; ++b) EXPECT_EQ(J_with[b], J_without[b]) << "block " << b;
    const Eigen::Map<const Eigen::Matrix<double, 9, 3, Eigen::RowMajor>> J_sg(J_with[8].data());
    EXPECT_GT(J_sg.norm(), 0.0);
  }
}

/// As RandomSums, with the scale-factor Jacobians of the epochs (those of a ~1-s preintegration
/// scaled by tau, as RandomSums does for the bias Jacobians).
LdvBeamSums RandomSumsWithScaleFactors(int n) {
  LdvBeamSums s;
  const PreintegratedImu pre = RandomPreintegration(100, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  for (int j = 0; j < n; ++j) {
    const double tau = 0.01 * (j + 1);
    LdvEpoch e;
    e.tau_s = tau;
    e.delta_R = ExpSO3(RandomVector(0.05));
    e.delta_v_mps = pre.delta_v_mps * tau;
    e.delta_p_m = pre.delta_p_m * tau * tau;
    e.d_R_d_bg = pre.d_R_d_bg * tau;
    e.d_v_d_bg = pre.d_v_d_bg * tau;
    e.d_v_d_ba = pre.d_v_d_ba * tau;
    e.omega_ib_radps = RandomVector(0.1);
    e.d_R_d_sg = pre.d_R_d_sg * tau;
    e.d_v_d_sg = pre.d_v_d_sg * tau;
    e.d_v_d_sa = pre.d_v_d_sa * tau;
    s.Add(2.5e7 + Uniform(-1e5, 1e5), LdvEpochTerms(e), j != n / 3 && j > 0);
  }
  s.Finish();
  return s;
}

struct LdvScalePoint : LdvPoint {
  Eigen::Vector3d sg = RandomVector(1e-3), sa = RandomVector(1e-3);
  std::vector<double*> Params() {
    std::vector<double*> p = LdvPoint::Params();
    p.push_back(sg.data());
    p.push_back(sa.data());
    return p;
  }
};

const std::vector<const ceres::Manifold*> LdvManifolds(const ceres::Manifold* so3) {
  return {so3, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr};
}

/// The flag on at s = 0 against the flag off: the same residuals and the same 8 Jacobians.
void ExpectLdvScaleFreeAtZero(const ceres::CostFunction& with, const ceres::CostFunction& without,
                              LdvScalePoint x) {
  x.sg.setZero();
  x.sa.setZero();
  const LdvEvaluation a = EvaluateLdv(with, x.Params(), std::vector<bool>(10, true));
  const LdvEvaluation b = EvaluateLdv(without, x.LdvPoint::Params(), std::vector<bool>(8, true));
  EXPECT_EQ(a.residuals, b.residuals);
  for (int k = 0; k < 8; ++k) EXPECT_EQ(a.jacobians[k], b.jacobians[k]) << "block " << k;
}

TEST(LdvFactor, FrequencyScaleFactorJacobiansMatchNumericDifferencesAndAutoDiff) {
  const RestoreRngOnExit restore;
  So3RightManifold so3;
  for (int trial = 0; trial < 4; ++trial) {
    SCOPED_TRACE(trial);
    LdvFrequencyResidual r;
    r.beam[0] = Shared(RandomSumsWithScaleFactors(100));
    r.beam[1] = Shared(RandomSumsWithScaleFactors(trial == 3 ? 0 : 97));  // trial 3: beam 2 without signal
    r.context = RandomContext();
    r.sigma_f_hz[0] = 1.6e5;
    r.sigma_f_hz[1] = 1.9e5;
    r.use_time_offset = trial != 2;
    LdvFrequencyResidual r_off = r;
    r.with_scale_factors = true;
    std::unique_ptr<ceres::CostFunction> analytic(LdvFrequencyResidual::Create(r));
    std::unique_ptr<ceres::CostFunction> reference(LdvFrequencyResidual::CreateAutoDiff(r));
    std::unique_ptr<ceres::CostFunction> without(LdvFrequencyResidual::Create(r_off));
    ASSERT_EQ(analytic->parameter_block_sizes(), (std::vector<int32_t>{4, 3, 3, 3, 3, 2, 3, 1, 3, 3}));
    LdvScalePoint x;
    std::vector<bool> constant = {false, false, false, false, false, false, true, true, false, false};
    if (trial == 1) constant = {true, false, true, false, true, false, false, false, true, false};
    if (trial == 3) constant = {false, true, false, true, false, true, false, false, false, true};
    ExpectLdvMatchesAutoDiff(*analytic, *reference, x.Params(), constant, r.use_time_offset);
    // Affine in s_g and s_a (and in the biases): wide steps there.
    ExpectJacobiansCorrect(*analytic, LdvManifolds(&so3), x.Params(), {1, 1, 1, 1, 1, 1, 1, 1, 1e3, 1e3});
    ExpectLdvScaleFreeAtZero(*analytic, *without, x);
  }
}

TEST(LdvFactor, SpeedScaleFactorJacobiansMatchNumericDifferencesAndAutoDiff) {
  const RestoreRngOnExit restore;
  So3RightManifold so3;
  for (int trial = 0; trial < 3; ++trial) {
    SCOPED_TRACE(trial);
    LdvSpeedResidual r;
    LdvBeamSums sums = RandomSumsWithScaleFactors(100);
    sums.sum_measured = 100 * 19.5;
    r.sums = Shared(std::move(sums));
    r.context = RandomContext();
    r.use_time_offset = trial != 1;
    LdvSpeedResidual r_off = r;
    r.with_scale_factors = true;
    std::unique_ptr<ceres::CostFunction> analytic(LdvSpeedResidual::Create(r));
    std::unique_ptr<ceres::CostFunction> reference(LdvSpeedResidual::CreateAutoDiff(r));
    std::unique_ptr<ceres::CostFunction> without(LdvSpeedResidual::Create(r_off));
    LdvScalePoint x;
    x.mis[2] = 0.0;
    x.tilt[1] = 0.0;
    std::vector<bool> constant = {false, false, false, false, false, false, true, true, false, false};
    if (trial == 2) constant = {true, true, false, false, false, true, false, true, false, true};
    ExpectLdvMatchesAutoDiff(*analytic, *reference, x.Params(), constant, r.use_time_offset);
    ExpectJacobiansCorrect(*analytic, LdvManifolds(&so3), x.Params(), {1, 1, 1, 1, 1, 1, 1, 1, 1e3, 1e3});
    ExpectLdvScaleFreeAtZero(*analytic, *without, x);
  }
}

// The scale-factor model of the LDV sums (ldv_factor.h) against the physics: the mean velocities
// from sums of epochs preintegrated with (1 - s) * measured increments (and the gyro rate of the
// lever-arm term scaled likewise), at s = 0, against the first-order model from the unscaled sums
// at s. 2 s of a 17 deg/s turn with pitch jolts at 15 m/s: the model must take out > 99 % of the
// scale factors' effect; without the turn of Delta R^T on the node terms (the bilinear part) it
// would take out much less.
TEST(LdvFactor, ScaleFactorModelMatchesSumsOfScaledIncrements) {
  const RestoreRngOnExit restore;
  const double dt = 0.01;
  const int n = 200;
  const Eigen::Vector3d sg(1e-3, -2e-3, 3e-3), sa(2e-3, 1e-3, -1e-3);  // 100x a 10-30 ppm error
  std::vector<ImuIncrement> incs(n);
  std::vector<Eigen::Vector3d> rates(n);
  for (int i = 0; i < n; ++i) {
    const double t = (i + 0.5) * dt;
    const double jolt = std::sin(2.0 * kPi * 2.0 * t);
    rates[i] = Eigen::Vector3d(0.05 * jolt, 0.01, 0.3);
    incs[i].dt_s = dt;
    incs[i].dtheta_rad = rates[i] * dt;
    incs[i].dvel_mps = Eigen::Vector3d(0.05, 1.0 + 0.3 * jolt, 9.8 + 0.5 * jolt) * dt;
  }
  auto sums = [&](const Eigen::Vector3d& s_g, const Eigen::Vector3d& s_a) {
    ImuPreintegrator integ(Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), ImuNoiseDensities{}, true, true);
    LdvBeamSums out;
    ImuIncrement prev;
    for (int i = 0; i < n; ++i) {
      ImuIncrement inc = incs[i];
      inc.dtheta_rad -= s_g.cwiseProduct(inc.dtheta_rad);
      inc.dvel_mps -= s_a.cwiseProduct(inc.dvel_mps);
      integ.Integrate(inc, i > 0 ? &prev : nullptr);
      prev = inc;
      LdvEpoch e;
      e.tau_s = (i + 1) * dt;
      e.delta_R = integ.delta_R();
      e.delta_v_mps = integ.delta_v_mps();
      e.delta_p_m = integ.delta_p_m();
      e.d_R_d_bg = integ.d_R_d_bg();
      e.d_v_d_bg = integ.d_v_d_bg();
      e.d_v_d_ba = integ.d_v_d_ba();
      e.d_R_d_sg = integ.d_R_d_sg();
      e.d_v_d_sg = integ.d_v_d_sg();
      e.d_v_d_sa = integ.d_v_d_sa();
      e.omega_ib_radps = rates[i];  // the raw rate; the model applies s_g to it
      if (s_g != Eigen::Vector3d::Zero()) e.omega_ib_radps -= s_g.cwiseProduct(rates[i]);
      out.Add(0.0, LdvEpochTerms(e), i > 0);
    }
    out.Finish();
    return out;
  };
  LdvIntervalContext c = RandomContext();
  c.gravitation_change_e_mps2.setZero();
  c.interval_s = n * dt;
  c.gyro_bias_lin_radps.setZero();
  c.accel_bias_lin_mps2.setZero();
  const Eigen::Matrix3d C_k = ExpSO3(RandomVector(1.0));
  c.gravity_e_mps2 = C_k * Eigen::Vector3d(0.0, 0.0, -9.8);
  const Eigen::Vector3d v_k = C_k * Eigen::Vector3d(0.1, 15.0, 0.0), zero = Eigen::Vector3d::Zero();
  const Eigen::Vector3d lever(0.1, 0.8, -0.3);
  const LdvBeamSums unscaled = sums(zero, zero), scaled = sums(sg, sa);
  const LdvNodeTerms<double> plain(c, C_k.transpose(), v_k, zero, zero);
  const LdvNodeTerms<double> with_s(c, C_k.transpose(), v_k, zero, zero, sg.data(), sa.data());
  // Without the bilinear part: the scale factors' constant terms only.
  LdvBeamSums constant_only = unscaled;
  for (LdvAffineSums* a : {&constant_only.mean, constant_only.mutable_rate()}) {
    LdvScaleFactorSums& f = a->mutable_scale_factor_terms();
    for (int i = 0; i < 3; ++i) f.d_dRt_d_sg[i].setZero(), f.d_tau_dRt_d_sg[i].setZero();
  }
  const double tau_l = 0.02;
  Eigen::Vector3d imu_truth, imu_model, imu_zero, imu_constant;
  const Eigen::Vector3d truth = MeanLdvOriginVelocity_b<double>(scaled, c, plain, lever, &tau_l, &imu_truth);
  const Eigen::Vector3d model = MeanLdvOriginVelocity_b<double>(unscaled, c, with_s, lever, &tau_l, &imu_model);
  const Eigen::Vector3d at_zero = MeanLdvOriginVelocity_b<double>(unscaled, c, plain, lever, &tau_l, &imu_zero);
  const Eigen::Vector3d constant =
      MeanLdvOriginVelocity_b<double>(constant_only, c, with_s, lever, &tau_l, &imu_constant);
  const double effect = (truth - at_zero).norm(), error = (model - truth).norm();
  std::printf("LDV scale-factor model: effect %.3g m/s, first-order error %.3g m/s, without the bilinear part %.3g m/s; "
              "IMU origin %.3g / %.3g m/s\n",
              effect, error, (constant - truth).norm(), (imu_truth - imu_zero).norm(), (imu_model - imu_truth).norm());
  EXPECT_GT(effect, 1e-2);
  EXPECT_LT(error, 1e-2 * effect);
  EXPECT_LT((imu_model - imu_truth).norm(), 1e-2 * (imu_truth - imu_zero).norm());
  EXPECT_GT((constant - truth).norm(), 10.0 * error);
}

TEST(GnssNodeFactor, ScaleFactorJacobiansMatchNumericDifferencesAndAutoDiff) {
  const RestoreRngOnExit restore;
  So3RightManifold so3;
  ceres::HuberLoss huber(3.0);
  for (int error_blocks = 0; error_blocks <= 2; ++error_blocks) {
    SCOPED_TRACE(error_blocks);
    std::vector<GnssResidual> fixes;
    const Eigen::Vector3d base = RandomVector(100.0);
    for (int i = 0; i < 3; ++i) {
      const PreintegratedImu at = RandomPreintegration(10 * i + 5, RandomVector(1e-7), RandomVector(1e-4));
      const Eigen::Vector3d fix = kOrigin + base + RandomVector(5.0 * (i + 1));
      GnssResidual r = GnssResidual::Make(at, Eigen::Vector3d(0.1, 0.5, 1.2), kOrigin, fix,
                                          Eigen::Vector3d(0.5, 0.4, 0.9), GravitationEcef(kOrigin), RandomVector(1e-4),
                                          1.0);
      EXPECT_GT(r.B_sg.norm(), 0.0);
      EXPECT_GT(r.B_sa.norm(), 0.0);
      fixes.push_back(r);
    }
    const GnssErrorTerms error = TestErrorTerms(fixes);
    const GnssNodeFactor factor(fixes, &huber, error_blocks, true, GnssNodeRows::kPerFix, error),
        without(fixes, &huber, error_blocks, false, GnssNodeRows::kPerFix, error);
    ASSERT_EQ(factor.parameter_block_sizes().size(), static_cast<size_t>(7 + error_blocks));
    Eigen::Quaterniond q = RandomQuaternion();
    Eigen::Vector3d v = RandomVector(20.0), p = base + RandomVector(3.0);
    Eigen::Vector3d bg = RandomVector(1e-6), ba = RandomVector(1e-3), e0 = RandomVector(0.5), e1 = RandomVector(0.5);
    // Scale factors of 1000 ppm: a displacement change of a few mm, the residual's mm..m scale.
    Eigen::Vector3d sg = RandomVector(1e-3), sa = RandomVector(1e-3);
    std::vector<double*> params = {q.coeffs().data(), v.data(), p.data(), bg.data(), ba.data()};
    std::vector<const ceres::Manifold*> manifolds = {&so3, nullptr, nullptr, nullptr, nullptr};
    std::vector<double> steps = {1.0, 1.0, 1.0, 1e3, 1e3};
    if (error_blocks >= 1) params.push_back(e0.data());
    if (error_blocks >= 2) params.push_back(e1.data());
    for (int b = 0; b < error_blocks; ++b) {
      manifolds.push_back(nullptr);
      steps.push_back(1e3);
    }
    std::vector<double*> params_without = params;
    params.push_back(sg.data());
    params.push_back(sa.data());
    for (int b = 0; b < 2; ++b) {
      manifolds.push_back(nullptr);
      steps.push_back(1e3);  // affine in the scale factors
    }
    ExpectJacobiansCorrect(factor, manifolds, params, steps);

    // Per fix, without loss and error states, against the templated model differentiated
    // automatically: x_b = x_b0 + B_g b_g + B_a b_a + B_sg s_g + B_sa s_a.
    std::vector<double*> node_params = {q.coeffs().data(), v.data(), p.data(), bg.data(), ba.data(), sg.data(), sa.data()};
    for (const GnssResidual& fix : fixes) {
      const GnssNodeFactor single({fix}, nullptr, 0, true);
      std::unique_ptr<ceres::CostFunction> reference(GnssResidual::CreateAutoDiffWithScaleFactors(fix));
      Eigen::Vector3d r_a, r_r;
      std::vector<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> Jq(2);
      std::vector<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> J3(12);
      double* Ja[7] = {Jq[0].data(), J3[0].data(), J3[1].data(), J3[2].data(), J3[3].data(), J3[4].data(), J3[5].data()};
      double* Jr[7] = {Jq[1].data(), J3[6].data(), J3[7].data(), J3[8].data(), J3[9].data(), J3[10].data(), J3[11].data()};
      ASSERT_TRUE(single.Evaluate(node_params.data(), r_a.data(), Ja));
      ASSERT_TRUE(reference->Evaluate(node_params.data(), r_r.data(), Jr));
      EXPECT_LT((r_a - r_r).norm(), 1e-9 * r_r.norm());
      const Eigen::Matrix<double, 4, 3> P = QuaternionPlusJacobian(q.coeffs().data());
      EXPECT_LT((Jq[0] * P - Jq[1] * P).norm(), 1e-9 * (Jq[1] * P).norm());
      for (int b = 0; b < 6; ++b) EXPECT_LT((J3[b] - J3[6 + b]).norm(), 1e-9 * J3[6 + b].norm()) << "block " << b + 1;
    }

    // At s = 0 the factor is the one without the scale-factor blocks.
    sg.setZero();
    sa.setZero();
    const int rows = factor.num_residuals();
    Eigen::VectorXd r_with(rows), r_without(rows);
    ASSERT_TRUE(factor.Evaluate(params.data(), r_with.data(), nullptr));
    ASSERT_TRUE(without.Evaluate(params_without.data(), r_without.data(), nullptr));
    EXPECT_EQ(r_with, r_without);
    for (size_t i = 0; i < fixes.size(); ++i) {
      EXPECT_EQ(factor.RawResidual(i, params.data()), without.RawResidual(i, params_without.data()));
    }
  }
}

/// One node's DGPS fixes for the GnssNodeFactor tests: fix i at tau = 0.1 i s after the node
/// (`at_node`: all at tau = 0), a few sigma to tens of sigma from the prediction (inside and
/// beyond the Huber corner), with the correlated error's weights of a 2-s interval.
std::vector<GnssResidual> NodeFixes(int count, const Eigen::Vector3d& base, bool at_node = false) {
  std::vector<GnssResidual> fixes;
  for (int i = 0; i < count; ++i) {
    const PreintegratedImu at = RandomPreintegration(at_node ? 0 : 10 * i, RandomVector(1e-7), RandomVector(1e-4));
    const Eigen::Vector3d fix = kOrigin + base + RandomVector(2.0 * (i % 4 + 1));
    GnssResidual r = GnssResidual::Make(at, Eigen::Vector3d(0.1, 0.5, 1.2), kOrigin, fix,
                                        Eigen::Vector3d(0.5, 0.4, 0.9), GravitationEcef(kOrigin), RandomVector(1e-4),
                                        2.0);
    fixes.push_back(r);
  }
  return fixes;
}

/// A factor's residual and tangent Jacobian (the quaternion's ambient columns times its Plus
/// Jacobian, as Ceres forms it), all blocks side by side.
void TangentEvaluate(const ceres::CostFunction& cost, const std::vector<double*>& params, Eigen::VectorXd* r,
                     Eigen::MatrixXd* J) {
  const int rows = cost.num_residuals();
  const std::vector<int32_t>& sizes = cost.parameter_block_sizes();
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> ambient;
  std::vector<double*> jac;
  for (const int32_t size : sizes) ambient.emplace_back(rows, size);
  for (auto& a : ambient) jac.push_back(a.data());
  r->resize(rows);
  ASSERT_TRUE(cost.Evaluate(params.data(), r->data(), jac.data()));
  J->resize(rows, 3 * static_cast<Eigen::Index>(sizes.size()));
  J->leftCols(3) = ambient[0] * QuaternionPlusJacobian(params[0]);
  for (size_t b = 1; b < sizes.size(); ++b) J->middleCols(3 * static_cast<Eigen::Index>(b), 3) = ambient[b];
}

/// The cost 1/2 |r|^2 of a residual-only evaluation.
double CostOnly(const ceres::CostFunction& cost, const std::vector<double*>& params) {
  Eigen::VectorXd r(cost.num_residuals());
  cost.Evaluate(params.data(), r.data(), nullptr);
  return 0.5 * r.squaredNorm();
}

// A factor on some of a node's fixes (as DropRejectedFixes builds it) reads each fix's white
// sigma by its displacement index: its residuals are the whole node factor's of the same fixes,
// bit for bit. Error blocks without the white sigma and weights are refused.
TEST(GnssNodeFactor, ErrorTermsFollowTheDisplacementIndex) {
  const RestoreRngOnExit restore;
  const Eigen::Vector3d base = RandomVector(100.0);
  const std::vector<GnssResidual> fixes = NodeFixes(4, base);
  GnssErrorTerms error = TestErrorTerms(fixes);
  auto sigma = std::make_shared<std::vector<Eigen::Vector3d>>();
  for (size_t i = 0; i < fixes.size(); ++i) sigma->push_back(Eigen::Vector3d(0.3, 0.4, 0.5) * (1.0 + double(i)));
  error.white_sigma_enu_m = std::shared_ptr<const Eigen::Vector3d>(sigma, sigma->data());
  const GnssNodeFactor all(fixes, nullptr, 2, false, GnssNodeRows::kPerFix, error);
  const std::vector<uint32_t> kept = {0, 2, 3};
  std::vector<GnssFixTerms> terms;
  GnssErrorTerms kept_error;
  kept_error.white_sigma_enu_m = all.error_terms().white_sigma_enu_m;
  for (const uint32_t k : kept) {
    terms.push_back(all.fix_terms(k));
    kept_error.weights.push_back(all.error_weights(k));
  }
  const GnssNodeFactor some(all.displacements(), kept, terms, nullptr, 2, false, GnssNodeRows::kPerFix, kept_error);
  Eigen::Quaterniond q = RandomQuaternion();
  Eigen::Vector3d v = RandomVector(20.0), p = base + RandomVector(3.0);
  Eigen::Vector3d bg = RandomVector(1e-6), ba = RandomVector(1e-3), e0 = RandomVector(0.5), e1 = RandomVector(0.5);
  const double* x[] = {q.coeffs().data(), v.data(), p.data(), bg.data(), ba.data(), e0.data(), e1.data()};
  for (size_t j = 0; j < kept.size(); ++j) {
    EXPECT_EQ(some.white_sigma_enu_m(j), (*sigma)[kept[j]]) << j;
    EXPECT_EQ(some.RawResidual(j, x), all.RawResidual(kept[j], x)) << j;
  }
  // The error term is divided by the fix's own white sigma (fix 3's: 4 x fix 0's).
  const GnssNodeFactor none(fixes, nullptr, 0);
  const Eigen::Vector3d e3 = all.RawResidual(3, x) - none.RawResidual(3, x);
  const Eigen::Vector3d expected =
      (error.weights[3].w_k * e0 + error.weights[3].w_k1 * e1).cwiseQuotient((*sigma)[3]);
  EXPECT_LT((e3 - expected).norm(), 1e-9 * expected.norm());
  EXPECT_THROW(GnssNodeFactor(fixes, nullptr, 1), std::invalid_argument);
}

/// The compressed factor against the per-fix one: the same cost (with and without Jacobians),
/// the same normal equations J^T J and gradient J^T r, entry by entry relative to
/// sqrt(H_ii H_jj) and sqrt(H_ii) |r| (the Cauchy-Schwarz scale of each entry: a Cholesky or
/// QR reproduces them to ~n eps of it), a zero last Jacobian row, and the gradient against
/// central differences of the cost through the manifold.
void ExpectCompressedEqualsPerFix(const std::vector<GnssResidual>& fixes, int error_blocks, bool scale_factors,
                                  const std::vector<double*>& params, const std::vector<double>& steps) {
  ceres::HuberLoss huber(3.0);
  const GnssNodeFactor per_fix(fixes, &huber, error_blocks, scale_factors, GnssNodeRows::kPerFix,
                               TestErrorTerms(fixes));
  const GnssNodeFactor compressed(fixes, &huber, error_blocks, scale_factors, GnssNodeRows::kCompressed,
                                  TestErrorTerms(fixes));
  const int n_t = 15 + 3 * error_blocks + (scale_factors ? 6 : 0);
  ASSERT_EQ(compressed.tangent_size(), n_t);
  ASSERT_TRUE(compressed.compressed());
  ASSERT_FALSE(per_fix.compressed());
  ASSERT_EQ(compressed.num_residuals(), n_t + 1);
  ASSERT_EQ(per_fix.num_residuals(), static_cast<int>(3 * fixes.size()));
  Eigen::VectorXd r_p, r_c;
  Eigen::MatrixXd J_p, J_c;
  TangentEvaluate(per_fix, params, &r_p, &J_p);
  TangentEvaluate(compressed, params, &r_c, &J_c);
  const double cost = 0.5 * r_p.squaredNorm();
  EXPECT_GT(cost, 10.0);  // residuals well beyond zero: not a trivial point
  EXPECT_NEAR(0.5 * r_c.squaredNorm(), cost, 1e-12 * cost);
  EXPECT_NEAR(CostOnly(compressed, params), cost, 1e-12 * cost);
  EXPECT_NEAR(CostOnly(per_fix, params), cost, 1e-12 * cost);
  EXPECT_EQ(J_c.row(n_t).cwiseAbs().maxCoeff(), 0.0);
  const Eigen::MatrixXd H_p = J_p.transpose() * J_p, H_c = J_c.transpose() * J_c;
  const Eigen::VectorXd g_p = J_p.transpose() * r_p, g_c = J_c.transpose() * r_c;
  const Eigen::VectorXd scale = H_p.diagonal().cwiseSqrt();
  for (int i = 0; i < n_t; ++i) {
    EXPECT_GT(scale(i), 0.0) << "column " << i;
    for (int j = 0; j < n_t; ++j) {
      EXPECT_LE(std::abs(H_c(i, j) - H_p(i, j)), 1e-12 * scale(i) * scale(j)) << "J^T J (" << i << ", " << j << ")";
    }
    EXPECT_LE(std::abs(g_c(i) - g_p(i)), 1e-12 * scale(i) * r_p.norm()) << "J^T r (" << i << ")";
  }
  // The gradient of the cost 1/2 |r|^2 by central differences along each tangent coordinate.
  So3RightManifold so3;
  for (size_t b = 0; b < params.size(); ++b) {
    const int ambient = compressed.parameter_block_sizes()[b];
    const std::vector<double> saved(params[b], params[b] + ambient);
    const double h = 1e-6 * steps[b];
    for (int c = 0; c < 3; ++c) {
      double side_cost[2];
      for (int side = 0; side < 2; ++side) {
        double delta[3] = {0.0, 0.0, 0.0};
        delta[c] = side == 0 ? h : -h;
        if (b == 0) {
          so3.Plus(saved.data(), delta, params[b]);
        } else {
          for (int a = 0; a < ambient; ++a) params[b][a] = saved[a] + delta[a];
        }
        side_cost[side] = CostOnly(compressed, params);
      }
      std::copy(saved.begin(), saved.end(), params[b]);
      const double numeric = (side_cost[0] - side_cost[1]) / (2.0 * h);
      const int i = 3 * static_cast<int>(b) + c;
      // Central differences of a cost of ~1e3: truncation (h^2) and rounding (1e-16 cost / h)
      // below 1e-6 of the entry's scale; a wrong sign, transposed R or missing row is O(1).
      EXPECT_LE(std::abs(g_c(i) - numeric), 1e-6 * scale(i) * r_p.norm()) << "gradient (" << i << ")";
    }
  }
}

TEST(GnssNodeFactor, CompressedRowsCarryTheSameCostNormalEquationsAndGradient) {
  const RestoreRngOnExit restore;
  for (int error_blocks = 0; error_blocks <= 2; ++error_blocks) {
    for (const bool scale_factors : {false, true}) {
      SCOPED_TRACE(testing::Message() << "error blocks " << error_blocks << ", scale factors " << scale_factors);
      const Eigen::Vector3d base = RandomVector(100.0);
      const std::vector<GnssResidual> fixes = NodeFixes(20, base);  // 10 Hz, 2-s node
      Eigen::Quaterniond q = RandomQuaternion();
      Eigen::Vector3d v = RandomVector(20.0), p = base + RandomVector(3.0);
      Eigen::Vector3d bg = RandomVector(1e-6), ba = RandomVector(1e-3), e0 = RandomVector(0.5), e1 = RandomVector(0.5);
      Eigen::Vector3d sg = RandomVector(1e-3), sa = RandomVector(1e-3);
      std::vector<double*> params = {q.coeffs().data(), v.data(), p.data(), bg.data(), ba.data()};
      // Steps per block: rad, m/s, m; wider where the residual is affine (no truncation error).
      std::vector<double> steps = {1.0, 1.0, 1.0, 1e3, 1e3};
      if (error_blocks >= 1) params.push_back(e0.data());
      if (error_blocks >= 2) params.push_back(e1.data());
      if (scale_factors) {
        params.push_back(sg.data());
        params.push_back(sa.data());
      }
      steps.resize(params.size(), 1e3);
      ExpectCompressedEqualsPerFix(fixes, error_blocks, scale_factors, params, steps);
    }
  }
  // Where 3 rows per fix are no more than n_t + 1, the rows stay per fix.
  const std::vector<GnssResidual> few = NodeFixes(5, RandomVector(100.0));
  const GnssNodeFactor small(few, nullptr, 0, false, GnssNodeRows::kCompressed);
  EXPECT_FALSE(small.compressed());
  EXPECT_EQ(small.num_residuals(), 15);
}

// All fixes at the node's epoch (tau = 0): the velocity and bias columns are zero, J^T J is
// singular and its Cholesky fails; the QR of [J r] must give the same cost and normal equations.
TEST(GnssNodeFactor, CompressedRowsHoldWhereTheNormalEquationsAreSingular) {
  const RestoreRngOnExit restore;
  for (int error_blocks = 0; error_blocks <= 1; ++error_blocks) {
    SCOPED_TRACE(error_blocks);
    const Eigen::Vector3d base = RandomVector(100.0);
    const std::vector<GnssResidual> fixes = NodeFixes(8, base, true);
    Eigen::Quaterniond q = RandomQuaternion();
    Eigen::Vector3d v = RandomVector(20.0), p = base + RandomVector(3.0);
    Eigen::Vector3d bg = RandomVector(1e-6), ba = RandomVector(1e-3), e0 = RandomVector(0.5);
    std::vector<double*> params = {q.coeffs().data(), v.data(), p.data(), bg.data(), ba.data()};
    if (error_blocks >= 1) params.push_back(e0.data());
    ceres::HuberLoss huber(3.0);
    const GnssNodeFactor per_fix(fixes, &huber, error_blocks, false, GnssNodeRows::kPerFix, TestErrorTerms(fixes));
    const GnssNodeFactor compressed(fixes, &huber, error_blocks, false, GnssNodeRows::kCompressed,
                                    TestErrorTerms(fixes));
    ASSERT_TRUE(compressed.compressed());
    Eigen::VectorXd r_p, r_c;
    Eigen::MatrixXd J_p, J_c;
    TangentEvaluate(per_fix, params, &r_p, &J_p);
    TangentEvaluate(compressed, params, &r_c, &J_c);
    EXPECT_EQ(J_p.col(3).cwiseAbs().maxCoeff(), 0.0);  // d/dv at tau = 0
    const double cost = 0.5 * r_p.squaredNorm();
    EXPECT_NEAR(0.5 * r_c.squaredNorm(), cost, 1e-12 * cost);
    const Eigen::MatrixXd H_p = J_p.transpose() * J_p, H_c = J_c.transpose() * J_c;
    const Eigen::VectorXd g_p = J_p.transpose() * r_p, g_c = J_c.transpose() * r_c;
    const double h_scale = H_p.diagonal().maxCoeff();
    EXPECT_LE((H_c - H_p).cwiseAbs().maxCoeff(), 1e-12 * h_scale);
    EXPECT_LE((g_c - g_p).cwiseAbs().maxCoeff(), 1e-12 * std::sqrt(h_scale) * r_p.norm());
  }
}

// The same little problem (one node's attitude, velocity and position against 20 fixes, biases
// held) solved by Ceres' Levenberg-Marquardt as the smoother runs it, with the fixes per fix and
// compressed: the same steps, so the same iterations and the same estimate.
TEST(GnssNodeFactor, CompressedRowsSolveToTheSameEstimate) {
  const RestoreRngOnExit restore;
  const Eigen::Vector3d base = RandomVector(100.0);
  const std::vector<GnssResidual> fixes = NodeFixes(20, base);
  ceres::HuberLoss huber(3.0);
  const Eigen::Quaterniond q0 = RandomQuaternion();
  const Eigen::Vector3d v0 = RandomVector(20.0), p0 = base + RandomVector(3.0);
  const Eigen::Vector3d bg0 = RandomVector(1e-6), ba0 = RandomVector(1e-3);
  struct Outcome {
    Eigen::Quaterniond q;
    Eigen::Vector3d v, p;
    int iterations;
  };
  auto solve = [&](GnssNodeRows rows) {
    Outcome o{q0, v0, p0, 0};
    Eigen::Vector3d bg = bg0, ba = ba0;
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    So3RightManifold so3;
    ceres::Problem problem(po);
    problem.AddResidualBlock(new GnssNodeFactor(fixes, &huber, 0, false, rows), nullptr, o.q.coeffs().data(),
                             o.v.data(), o.p.data(), bg.data(), ba.data());
    problem.SetManifold(o.q.coeffs().data(), &so3);
    problem.SetParameterBlockConstant(bg.data());
    problem.SetParameterBlockConstant(ba.data());
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    so.function_tolerance = 1e-12;
    so.gradient_tolerance = 1e-14;
    so.parameter_tolerance = 1e-12;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    EXPECT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
    o.iterations = static_cast<int>(summary.iterations.size());
    return o;
  };
  const Outcome a = solve(GnssNodeRows::kPerFix), b = solve(GnssNodeRows::kCompressed);
  EXPECT_EQ(a.iterations, b.iterations);
  EXPECT_GT(a.iterations, 2);  // the start is off: the solver has work to do
  EXPECT_LT(a.q.angularDistance(b.q), 1e-10);
  EXPECT_LT((a.v - b.v).norm(), 1e-8);
  EXPECT_LT((a.p - b.p).norm(), 1e-8);
  EXPECT_GT((a.p - p0).norm(), 1e-3);
}

// B_sg, B_sa against the physics: the displacement x_b = Delta p + Delta R l of a preintegration
// of (1 - s) * measured increments, against x_b0 + B_sg s_g + B_sa s_a of the unscaled one.
TEST(GnssResidual, ScaleFactorTermsMatchReintegrationWithScaledIncrements) {
  const RestoreRngOnExit restore;
  // Its own draws whatever ran before: over one 10-ms sample the scale factors move x_b by
  // ~1e-6 m, the size of the check below, so some other draws (a --gtest_filter) failed it.
  rng.seed(20190417);
  const std::vector<ImuIncrement> incs = TurningIncrements(100);
  const Eigen::Vector3d lever(0.1, 0.5, 1.2), zero = Eigen::Vector3d::Zero();
  const Eigen::Vector3d sg(1e-3, -2e-3, 3e-3), sa(2e-3, 1e-3, -1e-3);
  for (int samples : {1, 37, 100}) {
    SCOPED_TRACE(samples);
    const PreintegratedImu lin = ScaledPreintegrator(incs, samples, zero, zero).Result();
    const PreintegratedImu moved = ScaledPreintegrator(incs, samples, sg, sa).Result();
    const GnssResidual r = GnssResidual::Make(lin, lever, kOrigin, kOrigin, Eigen::Vector3d::Ones(),
                                              GravitationEcef(kOrigin), zero, 1.0);
    const GnssResidual m = GnssResidual::Make(moved, lever, kOrigin, kOrigin, Eigen::Vector3d::Ones(),
                                              GravitationEcef(kOrigin), zero, 1.0);
    const Eigen::Vector3d predicted = r.x_b0 + r.B_sg * sg + r.B_sa * sa;
    EXPECT_GT((m.x_b0 - r.x_b0).norm(), 1e-6);
    EXPECT_LT((predicted - m.x_b0).norm(), 1e-2 * (m.x_b0 - r.x_b0).norm());
  }
  // The default arguments of Displacement: no scale-factor terms.
  const PreintegratedImu at = ScaledPreintegrator(incs, 50, zero, zero).Result();
  const GnssResidual d = GnssResidual::Displacement(at.dt_s, at.delta_R, at.delta_p_m, at.d_R_d_bg, at.d_p_d_bg,
                                                    at.d_p_d_ba, at.gyro_bias_lin_radps, at.accel_bias_lin_mps2, lever);
  EXPECT_EQ(d.B_sg, Eigen::Matrix3d::Zero());
  EXPECT_EQ(d.B_sa, Eigen::Matrix3d::Zero());
}

// The bound by which the smoother decides to leave the fixes' scale-factor terms out
// (GnssScaleDisplacementBound_m, docs/smoother.md §5.4) against B_sg s_g + B_sa s_a of real
// preintegrations over a 2-s node interval, turning (up to 0.6 rad/s) under gravity: never
// exceeded, at every epoch, and tight for the accelerometers' term (the one that dominates it).
TEST(GnssResidual, ScaleFactorTermsStayWithinTheirBound) {
  const RestoreRngOnExit restore;
  rng.seed(20261221);
  constexpr int kSamples = 200;  // 2 s at 100 Hz: the default node interval
  constexpr double kScale = 1e-3;  // the loose prior's 1-sigma (kLooseScaleFactorPriorPpm)
  const Eigen::Vector3d lever(0.1, 0.5, 1.2), zero = Eigen::Vector3d::Zero();
  double tightest_accel = 0.0;
  for (int trial = 0; trial < 4; ++trial) {
    SCOPED_TRACE(trial);
    const std::vector<ImuIncrement> incs = TurningIncrements(kSamples);
    double f_max = 0.0, omega_max = 0.0;
    for (const ImuIncrement& inc : incs) {
      f_max = std::max(f_max, inc.dvel_mps.norm() / inc.dt_s);
      omega_max = std::max(omega_max, inc.dtheta_rad.norm() / inc.dt_s);
    }
    // Every sign pattern at |s|_inf = kScale, the accelerometers' and the gyros' apart and together.
    std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> scales;
    for (int signs = 0; signs < 8; ++signs) {
      const Eigen::Vector3d s(signs & 1 ? -kScale : kScale, signs & 2 ? -kScale : kScale, signs & 4 ? -kScale : kScale);
      scales.push_back({zero, s});
      scales.push_back({s, zero});
      scales.push_back({s, s});
    }
    for (int samples = 1; samples <= kSamples; samples += 7) {
      const PreintegratedImu at = ScaledPreintegrator(incs, samples, zero, zero).Result();
      const GnssResidual d = GnssResidual::Displacement(at.dt_s, at.delta_R, at.delta_p_m, at.d_R_d_bg, at.d_p_d_bg,
                                                        at.d_p_d_ba, zero, zero, lever, at.d_R_d_sg, at.d_p_d_sg,
                                                        at.d_p_d_sa);
      for (const auto& [sg, sa] : scales) {
        const double term_m = (d.B_sg * sg + d.B_sa * sa).norm();
        const double bound_m = GnssScaleDisplacementBound_m(at.dt_s, f_max, omega_max, lever.norm(),
                                                            sg.cwiseAbs().maxCoeff(), sa.cwiseAbs().maxCoeff());
        ASSERT_LE(term_m, bound_m) << samples << " samples";
        if (sg.isZero() && samples > 100) tightest_accel = std::max(tightest_accel, term_m / bound_m);
      }
    }
  }
  std::printf("largest accelerometer term / bound: %.3f\n", tightest_accel);
  EXPECT_GT(tightest_accel, 0.8);
  // At the drives' own dynamics (paper-sim and realistic: f <= 11.6 m/s^2, omega <= 0.097 rad/s,
  // docs/smoother.md §5.4) and the loose prior over one 2-s interval the bound is 2.5 cm: a
  // twentieth of their 0.42-0.5 m DGPS sigma, but above a tenth of an RTK drive's 2.2 cm.
  const double drive_bound_m = GnssScaleDisplacementBound_m(2.0, 11.6, 0.097, lever.norm(), kScale, kScale);
  EXPECT_NEAR(drive_bound_m, 0.0249, 0.0005);
}

// GnssDisplacement keeps B_g, B_a in single precision (gnss_factor.h): x_b = x_b0 + B_g b_g + B_a b_a
// from them against the double-precision form, at biases far above the IMUs' here (10 deg/h,
// 1 mg) and linearisation points at zero and in between: float's relative rounding 6e-8 on
// |B_a| ~ 2 m/(m/s^2) times 1e-2 m/s^2 is ~1e-9 m, a hundred-millionth of any DGPS sigma.
TEST(GnssResidual, SinglePrecisionBiasTermsAreBelowTenNanometres) {
  const RestoreRngOnExit restore;
  rng.seed(20261222);
  const Eigen::Vector3d lever(0.1, 0.5, 1.2), zero = Eigen::Vector3d::Zero();
  const Eigen::Vector3d b_g = Eigen::Vector3d(1.0, -1.0, 1.0) * 10.0 * kDphToRadps;
  const Eigen::Vector3d b_a = Eigen::Vector3d(-1.0, 1.0, 1.0) * 1000.0 * kMicroGToMps2;
  double largest_m = 0.0;
  for (int trial = 0; trial < 4; ++trial) {
    const std::vector<ImuIncrement> incs = TurningIncrements(200);
    for (const double lin : {0.0, 0.5}) {
      for (int samples = 1; samples <= 200; samples += 13) {
        const PreintegratedImu at = ScaledPreintegrator(incs, samples, zero, zero).Result();
        const Eigen::Vector3d bg_lin = lin * b_g, ba_lin = lin * b_a;
        const GnssResidual d = GnssResidual::Displacement(at.dt_s, at.delta_R, at.delta_p_m, at.d_R_d_bg,
                                                          at.d_p_d_bg, at.d_p_d_ba, bg_lin, ba_lin, lever);
        const Eigen::Matrix3d B_g = at.d_p_d_bg - at.delta_R * Skew(lever) * at.d_R_d_bg;
        const Eigen::Vector3d exact = at.delta_p_m + at.delta_R * lever + B_g * (b_g - bg_lin) +
                                      at.d_p_d_ba * (b_a - ba_lin);
        const Eigen::Vector3d stored = d.x_b0 + d.B_g.cast<double>() * b_g + d.B_a.cast<double>() * b_a;
        largest_m = std::max(largest_m, (stored - exact).norm());
      }
    }
  }
  std::printf("largest single-precision error of x_b: %.2g m\n", largest_m);
  EXPECT_LT(largest_m, 1e-8);
}

// The smoother keeps one LdvBeamSums per beam and interval for the whole drive (docs/smoother.md
// §4.4), so the sums hold only what their factor reads: the time offset's rate sum where it is
// asked for, the scale-factor part where an epoch carried scale-factor Jacobians. Leaving either
// out must change nothing the factor computes, bit for bit, and a factor that needs the rate must
// refuse sums without it.
TEST(LdvBeamSums, KeepOnlyTheRateAndScaleFactorTermsTheirFactorReads) {
  const RestoreRngOnExit restore;
  const PreintegratedImu pre = RandomPreintegration(100, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  // Epochs with scale-factor Jacobians or without (then exactly zero, as the smoother's are
  // where the scale factors are not modelled); the first epoch's are zero either way (tau = 0).
  auto sums = [&](bool with_rate, bool scale_jacobians) {
    LdvBeamSums s(with_rate);
    for (int j = 0; j < 100; ++j) {
      const double tau = 0.01 * j;
      LdvEpoch e;
      e.tau_s = tau;
      e.delta_R = ExpSO3(pre.d_R_d_bg * Eigen::Vector3d(1e-3, -2e-3, 3e-3) * tau);
      e.delta_v_mps = pre.delta_v_mps * tau;
      e.delta_p_m = pre.delta_p_m * tau * tau;
      e.d_R_d_bg = pre.d_R_d_bg * tau;
      e.d_v_d_bg = pre.d_v_d_bg * tau;
      e.d_v_d_ba = pre.d_v_d_ba * tau;
      e.omega_ib_radps = Eigen::Vector3d(0.01, -0.02, 0.1);
      if (scale_jacobians) {
        e.d_R_d_sg = pre.d_R_d_sg * tau;
        e.d_v_d_sg = pre.d_v_d_sg * tau;
        e.d_v_d_sa = pre.d_v_d_sa * tau;
      }
      s.Add(2.5e7 + 1e3 * j, LdvEpochTerms(e), j != 40);  // two runs
    }
    s.Finish();
    return s;
  };
  const LdvBeamSums full = sums(true, false), compact = sums(false, false), scaled = sums(false, true);
  ASSERT_NE(full.rate(), nullptr);
  EXPECT_EQ(compact.rate(), nullptr);
  EXPECT_EQ(full.mean.scale_factor_terms(), nullptr);
  EXPECT_EQ(full.rate()->scale_factor_terms(), nullptr);
  ASSERT_NE(scaled.mean.scale_factor_terms(), nullptr);
  EXPECT_GT(scaled.mean.scale_factor_terms()->d_dRtdv_d_sg.norm(), 0.0);
  // Neither part is held inline: a sum is smaller than its scale-factor part alone (inline, it
  // was 1064 bytes against 576), and a beam's sums smaller than two sums (the rate inline).
  EXPECT_LT(sizeof(LdvAffineSums), sizeof(LdvScaleFactorSums));
  EXPECT_LT(sizeof(LdvBeamSums), 2 * sizeof(LdvAffineSums));

  LdvPoint x;
  const LdvScalePoint xs;
  for (const bool scale_blocks : {false, true}) {
    SCOPED_TRACE(scale_blocks);
    // Without the time offset the factor reads no rate: the compact sums give what the full ones do.
    LdvFrequencyResidual with_rate, without_rate;
    with_rate.context = without_rate.context = RandomContext();
    with_rate.with_scale_factors = without_rate.with_scale_factors = scale_blocks;
    with_rate.beam[0] = with_rate.beam[1] = Shared(full);
    without_rate.beam[0] = without_rate.beam[1] = Shared(compact);
    std::unique_ptr<ceres::CostFunction> a(LdvFrequencyResidual::Create(with_rate));
    std::unique_ptr<ceres::CostFunction> b(LdvFrequencyResidual::Create(without_rate));
    LdvScalePoint point = xs;
    const std::vector<double*> params = scale_blocks ? point.Params() : x.Params();
    const std::vector<bool> all(params.size(), true);
    const LdvEvaluation ea = EvaluateLdv(*a, params, all), eb = EvaluateLdv(*b, params, all);
    EXPECT_EQ(ea.residuals, eb.residuals);
    for (size_t k = 0; k < params.size(); ++k) EXPECT_EQ(ea.jacobians[k], eb.jacobians[k]) << "block " << k;
  }
  // Absent scale-factor part = a zero one: the factor with the scale-factor blocks on sums
  // without the part against the same sums carrying an explicit zero part.
  LdvBeamSums zero_part = compact;
  zero_part.mean.mutable_scale_factor_terms();
  ASSERT_NE(zero_part.mean.scale_factor_terms(), nullptr);
  LdvFrequencyResidual absent, zero;
  absent.context = zero.context = RandomContext();
  absent.with_scale_factors = zero.with_scale_factors = true;
  absent.beam[0] = absent.beam[1] = Shared(compact);
  zero.beam[0] = zero.beam[1] = Shared(zero_part);
  std::unique_ptr<ceres::CostFunction> fa(LdvFrequencyResidual::Create(absent)), fz(LdvFrequencyResidual::Create(zero));
  LdvScalePoint point = xs;
  const std::vector<bool> all(10, true);
  const LdvEvaluation ea = EvaluateLdv(*fa, point.Params(), all), ez = EvaluateLdv(*fz, point.Params(), all);
  EXPECT_EQ(ea.residuals, ez.residuals);
  for (int k = 0; k < 10; ++k) EXPECT_EQ(ea.jacobians[k], ez.jacobians[k]) << "block " << k;
  // The time offset needs the rate; unset sums are refused too.
  LdvFrequencyResidual needs_rate = absent;
  needs_rate.with_scale_factors = false;
  needs_rate.use_time_offset = true;
  EXPECT_THROW(delete LdvFrequencyResidual::Create(needs_rate), std::invalid_argument);
  EXPECT_THROW(delete LdvFrequencyResidual::CreateAutoDiff(needs_rate), std::invalid_argument);
  LdvSpeedResidual speed;
  speed.use_time_offset = true;
  speed.sums = Shared(compact);
  EXPECT_THROW(delete LdvSpeedResidual::Create(speed), std::invalid_argument);
  speed.sums = nullptr;
  speed.use_time_offset = false;
  EXPECT_THROW(delete LdvSpeedResidual::Create(speed), std::invalid_argument);
  speed.sums = Shared(full);
  speed.use_time_offset = true;
  EXPECT_NO_THROW(delete LdvSpeedResidual::Create(speed));
}

// The smoother's IMU factors refer to the interval's preintegration (one per interval for the
// drive) instead of copying it; a factor on a copy is the same factor. RawResidual undoes the
// whitening with L = chol(covariance): whitening it again gives the residual Evaluate returns.
TEST(ImuFactor, SharesItsPreintegrationAndUnwhitensWithTheCovariance) {
  const RestoreRngOnExit restore;
  const auto pre = std::make_shared<const PreintegratedImu>(
      RandomPreintegration(100, RandomVector(1e-6), RandomVector(1e-3)));
  const GravitationLinearization g = GravitationLinearization::At(kOrigin, Eigen::Vector3d::Zero());
  const ImuFactor shared(pre, kOrigin, g, g), copied(*pre, kOrigin, g, g);
  EXPECT_EQ(&shared.preintegrated(), pre.get());
  EXPECT_NE(&copied.preintegrated(), pre.get());
  Eigen::Quaterniond q0 = RandomQuaternion(), q1 = RandomQuaternion();
  Eigen::Vector3d v0 = RandomVector(20.0), p0 = RandomVector(100.0), v1 = RandomVector(20.0),
                  p1 = RandomVector(100.0), bg = RandomVector(1e-6), ba = RandomVector(1e-3);
  const double* x[] = {q0.coeffs().data(), v0.data(), p0.data(), q1.coeffs().data(),
                       v1.data(),          p1.data(), bg.data(), ba.data()};
  Eigen::Matrix<double, 9, 1> r_shared, r_copied;
  std::vector<std::vector<double>> J_shared(8), J_copied(8);
  double* js[8];
  double* jc[8];
  for (int b = 0; b < 8; ++b) {
    J_shared[b].assign(9 * shared.parameter_block_sizes()[b], 0.0);
    J_copied[b].assign(9 * shared.parameter_block_sizes()[b], 0.0);
    js[b] = J_shared[b].data();
    jc[b] = J_copied[b].data();
  }
  ASSERT_TRUE(shared.Evaluate(x, r_shared.data(), js));
  ASSERT_TRUE(copied.Evaluate(x, r_copied.data(), jc));
  EXPECT_EQ(r_shared, r_copied);
  for (int b = 0; b < 8; ++b) EXPECT_EQ(J_shared[b], J_copied[b]) << "block " << b;
  const Eigen::Matrix<double, 9, 1> raw = shared.RawResidual(x);
  EXPECT_GT(r_shared.norm(), 1.0);  // far from the truth: a test of the scaling
  EXPECT_LT((shared.sqrt_information() * raw - r_shared).norm(), 1e-12 * r_shared.norm());
  EXPECT_THROW(ImuFactor(std::shared_ptr<const PreintegratedImu>(), kOrigin, g, g), std::invalid_argument);
}

// The smoother's DGPS displacements are one block for the drive; each node's factor views its
// fixes in it. A factor on a view into a block holding two nodes' fixes is the factor on the
// node's own fixes; a view's scale terms must be parallel to its displacements.
TEST(GnssNodeDisplacements, AViewIntoTheDrivesBlockGivesTheNodesFactor) {
  const RestoreRngOnExit restore;
  const std::vector<GnssResidual> first = NodeFixes(20, RandomVector(100.0)), second = NodeFixes(20, RandomVector(100.0));
  std::vector<GnssDisplacement> at;
  std::vector<GnssScaleDisplacement> scale;
  for (const auto* node : {&first, &second}) {
    for (const GnssResidual& f : *node) {
      at.push_back(f);
      scale.push_back(f);
    }
  }
  const auto block = GnssNodeDisplacements::Own(std::move(at), std::move(scale));
  ASSERT_EQ(block->count, 40u);
  // The second node's fixes: a view of the last 20, sharing the block's ownership.
  const GnssNodeDisplacements second_view{block->at + 20, block->scale + 20, 20};
  const auto view = std::shared_ptr<const GnssNodeDisplacements>(block, &second_view);
  std::vector<uint32_t> index(20);
  std::vector<GnssFixTerms> terms;
  for (uint32_t i = 0; i < 20; ++i) {
    index[i] = i;
    terms.push_back(second[i]);
  }
  const GnssNodeFactor on_view(view, index, terms, nullptr, 0, true, GnssNodeRows::kCompressed);
  const GnssNodeFactor own(second, nullptr, 0, true, GnssNodeRows::kCompressed);
  Eigen::Quaterniond q = RandomQuaternion();
  Eigen::Vector3d v = RandomVector(20.0), p = RandomVector(100.0), bg = RandomVector(1e-6), ba = RandomVector(1e-3),
                  sg = RandomVector(1e-3), sa = RandomVector(1e-3);
  const double* x[] = {q.coeffs().data(), v.data(), p.data(), bg.data(), ba.data(), sg.data(), sa.data()};
  Eigen::VectorXd r_view(on_view.num_residuals()), r_own(own.num_residuals());
  ASSERT_TRUE(on_view.Evaluate(x, r_view.data(), nullptr));
  ASSERT_TRUE(own.Evaluate(x, r_own.data(), nullptr));
  EXPECT_EQ(r_view, r_own);
  EXPECT_GT(r_own.norm(), 1.0);
  for (size_t i = 0; i < 20; ++i) EXPECT_EQ(on_view.RawResidual(i, x), own.RawResidual(i, x));
  EXPECT_THROW(GnssNodeDisplacements::Own({GnssDisplacement{}}, {GnssScaleDisplacement{}, GnssScaleDisplacement{}}),
               std::invalid_argument);
}

}  // namespace
}  // namespace ldvcal::smoother
