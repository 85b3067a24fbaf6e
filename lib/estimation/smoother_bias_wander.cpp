// An IMU bias instability dataset.yaml leaves unknown: the wander test of the constant-bias
// solution and the evidence update of the wander's sigma (smoother_bias_wander.h).
#include "smoother_bias_wander.h"

#include <ceres/ceres.h>

#include "ldvcal/estimation/level_stationarity.h"

namespace ldvcal::smoother {

BiasScoreSeries BiasScores(const BuiltProblem& built, const Parameters& x) {
  const size_t n = x.q.size();
  BiasScoreSeries out;
  out.score.assign(n, std::array<double, 6>{});
  out.information.assign(n, std::array<double, 6>{});
  const ceres::Problem& P = *built.problem;
  // The constant bias blocks (a sensor whose bias wanders has none: its scores stay 0).
  const double* constant[2] = {x.bg.size() == 1 ? x.bg[0].data() : nullptr,
                               x.ba.size() == 1 ? x.ba[0].data() : nullptr};
  std::vector<double*> blocks;
  std::vector<double> r, J[2];
  auto add = [&](ceres::ResidualBlockId id, size_t k) {
    P.GetParameterBlocksForResidualBlock(id, &blocks);
    const ceres::CostFunction* f = P.GetCostFunctionForResidualBlock(id);
    const int m = f->num_residuals();
    r.resize(static_cast<size_t>(m));
    std::vector<double*> jacobians(blocks.size(), nullptr);
    bool any = false;
    for (size_t i = 0; i < blocks.size(); ++i) {
      for (int s = 0; s < 2; ++s) {
        if (constant[s] == nullptr || blocks[i] != constant[s]) continue;
        J[s].resize(3 * static_cast<size_t>(m));
        jacobians[i] = J[s].data();
        any = true;
      }
    }
    if (!any || !f->Evaluate(blocks.data(), r.data(), jacobians.data())) return;
    // J^T r of the block's rows (its compressed rows where it compresses: gnss_factor.h keeps
    // J^T r exact), row-major m x 3.
    for (size_t i = 0; i < blocks.size(); ++i) {
      for (int s = 0; s < 2; ++s) {
        if (jacobians[i] != J[s].data() || constant[s] == nullptr || blocks[i] != constant[s]) continue;
        for (int row = 0; row < m; ++row) {
          for (int a = 0; a < 3; ++a) {
            const double j = J[s][3 * static_cast<size_t>(row) + a];
            out.score[k][3 * s + a] += j * r[row];
            out.information[k][3 * s + a] += j * j;
          }
        }
      }
    }
  };
  for (size_t k = 0; k < built.imu.size(); ++k) add(built.imu[k].id, k);  // interval k: node k
  for (const auto& l : built.ldv) add(l.id, l.node);
  for (const auto& g : built.gnss) {
    const auto* q = reinterpret_cast<const std::array<double, 4>*>(g.blocks[0]);  // node k's q_e_b
    add(g.id, static_cast<size_t>(q - x.q.data()));
  }
  return out;
}

BiasWanderTest TestBiasWander(const BuiltProblem& built, const Parameters& x, double level) {
  BiasWanderTest out;
  if (x.ba.size() != 1 || x.q.size() < 3) return out;  // the accelerometers' bias is not constant
  const BiasScoreSeries scores = BiasScores(built, x);
  out.tested = true;
  constexpr int kAxes = 3;  // Bonferroni over the accelerometer axes
  out.critical_value = KpssCriticalValue(level / kAxes);
  const size_t n = scores.score.size();
  std::vector<double> series(n);
  for (int a = 0; a < kAxes; ++a) {
    double information = 0.0;
    for (size_t k = 0; k < n; ++k) {
      series[k] = scores.score[k][3 + a];
      information += scores.information[k][3 + a] / static_cast<double>(n);
    }
    const LevelStationarity t = TestLevelStationarity(series);
    out.statistic[a] = t.statistic;
    out.bandwidth = t.bandwidth;
    out.variance_ratio[a] = information > 0.0 ? t.long_run_variance / information : 0.0;
    if (out.variance_ratio[a] < kMinScoreVariance) continue;  // no noise to test on this axis
    out.wanders |= t.statistic > out.critical_value;
  }
  return out;
}

void StartEstimatedBiasWander(Parameters* x, size_t nodes, bool gyro, bool accel, double gyro_sigma,
                              double accel_sigma) {
  struct Sensor {
    bool start;
    bool* wander;
    bool* estimated;
    double* sigma;
    double sigma0;
    std::vector<std::array<double, 3>>* b;
    std::array<double, 3>* turn_on;
  };
  const Sensor sensors[2] = {
      {gyro, &x->gyro_wander, &x->gyro_wander_estimated, &x->gyro_wander_sigma, gyro_sigma, &x->bg, &x->bg_turn_on},
      {accel, &x->accel_wander, &x->accel_wander_estimated, &x->accel_wander_sigma, accel_sigma, &x->ba,
       &x->ba_turn_on}};
  for (const Sensor& s : sensors) {
    if (!s.start || *s.wander) continue;
    *s.wander = *s.estimated = true;
    *s.sigma = s.sigma0;
    *s.turn_on = s.b->front();
    s.b->assign(nodes, s.b->front());
  }
}

namespace {
struct EstimatedSensor {
  bool estimated;
  std::vector<std::array<double, 3>>* b;
  std::array<double, 3>* turn_on;
  double sigma;
};
std::array<EstimatedSensor, 2> Sensors(Parameters* x) {
  return {{{x->gyro_wander && x->gyro_wander_estimated, &x->bg, &x->bg_turn_on, x->gyro_wander_sigma},
           {x->accel_wander && x->accel_wander_estimated, &x->ba, &x->ba_turn_on, x->accel_wander_sigma}}};
}
}  // namespace

size_t RequestWanderPosterior(Parameters* x, ChainPosteriorRequest* request) {
  const size_t first = request->block_pairs.size();
  for (const EstimatedSensor& s : Sensors(x)) {
    if (!s.estimated) continue;
    std::vector<std::array<double, 3>>& b = *s.b;
    for (size_t k = 0; k + 1 < b.size(); ++k) request->block_pairs.emplace_back(b[k].data(), b[k + 1].data());
    for (size_t k = 0; k < b.size(); ++k) request->block_pairs.emplace_back(b[k].data(), s.turn_on->data());
  }
  return first;
}

std::array<GaussMarkovSigmaUpdate, 2> UpdateWanderSigmas(Parameters* x, const NodeLayout& layout,
                                                         const ChainPosteriorResult& posterior, size_t first_pair) {
  std::array<GaussMarkovSigmaUpdate, 2> out{};
  size_t pair = first_pair;
  const std::array<EstimatedSensor, 2> sensors = Sensors(x);
  for (size_t i = 0; i < sensors.size(); ++i) {
    const EstimatedSensor& s = sensors[i];
    if (!s.estimated) continue;
    const std::vector<std::array<double, 3>>& b = *s.b;
    const size_t n = b.size();
    const std::vector<Eigen::MatrixXd>& cov = posterior.block_pair_covariance;
    const size_t steps = pair, with_turn_on = pair + (n - 1);
    pair += (n - 1) + n;
    if (cov.size() < pair) return out;
    GaussMarkovChainPosterior p;
    p.time_s = layout.time_s;
    p.mean.resize(n);
    p.variance.resize(n);
    p.lag_one.resize(n - 1);
    const Eigen::Vector3d c = Vec(*s.turn_on);
    for (size_t k = 0; k < n; ++k) {
      const Eigen::MatrixXd& bc = cov[with_turn_on + k];  // [b_k; c]
      p.mean[k] = Vec(b[k]) - c;
      for (int a = 0; a < 3; ++a) p.variance[k](a) = bc(a, a) + bc(3 + a, 3 + a) - 2.0 * bc(a, 3 + a);
    }
    for (size_t k = 0; k + 1 < n; ++k) {
      const Eigen::MatrixXd& bb = cov[steps + k];  // [b_k; b_k+1]
      const Eigen::MatrixXd& c0 = cov[with_turn_on + k];
      const Eigen::MatrixXd& c1 = cov[with_turn_on + k + 1];
      for (int a = 0; a < 3; ++a) {
        p.lag_one[k](a) = bb(a, 3 + a) - c0(a, 3 + a) - c1(a, 3 + a) + c0(3 + a, 3 + a);
      }
    }
    out[i] = UpdateGaussMarkovSigma(p, s.sigma, x->wander_tau_s);
  }
  return out;
}

}  // namespace ldvcal::smoother
