#include "ldvcal/estimation/chain_covariance.h"

#include <ceres/cost_function.h>
#include <ceres/manifold.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <thread>
#include <unordered_map>

namespace ldvcal::smoother {
namespace {

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

constexpr int kStatic = -1;

/// Where a parameter block's tangent coordinates live.
struct BlockInfo {
  int node = kStatic;      // chain node, or kStatic
  int tangent_offset = 0;  // within its node's (or the static) tangent vector
  int tangent_size = 0;    // 0: constant
  int ambient_size = 0;
  RowMajorMatrix plus_jacobian;  // ambient x tangent (identity without a manifold)
};

std::string Format(const char* format, double value) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, value);
  return buf;
}

/// One residual block, assigned to the lower of the (at most two consecutive) nodes it touches.
struct Assigned {
  ceres::ResidualBlockId id;
  std::vector<double*> blocks;
};

/// The information of the residual blocks assigned to node k, over [x_k | x_{k+1} | s].
struct NodeRecord {
  Eigen::MatrixXd H;
};

// Adds J^T J of one residual block to H, over [x_k (d_k) | x_k+1 (d_k1) | statics]. Returns false
// (with *why) if the cost function fails or gives non-finite values.
bool Accumulate(const ceres::Problem& problem, const Assigned& a,
                const std::unordered_map<const double*, BlockInfo>& info, int d_k, int d_k1, int node_k,
                Eigen::MatrixXd* H, std::string* why) {
  const ceres::CostFunction* f = problem.GetCostFunctionForResidualBlock(a.id);
  const int m = f->num_residuals();
  const std::vector<int32_t>& sizes = f->parameter_block_sizes();
  std::vector<RowMajorMatrix> ambient(a.blocks.size());
  std::vector<double*> jac(a.blocks.size(), nullptr);
  int cols = 0;
  for (size_t i = 0; i < a.blocks.size(); ++i) {
    const BlockInfo& b = info.at(a.blocks[i]);
    if (b.tangent_size == 0) continue;
    ambient[i].resize(m, sizes[i]);
    jac[i] = ambient[i].data();
    cols += b.tangent_size;
  }
  Eigen::VectorXd r(m);
  if (!f->Evaluate(a.blocks.data(), r.data(), jac.data()) || !r.allFinite()) {
    *why = "a residual block failed to evaluate";
    return false;
  }
  // Tangent Jacobian of the block's free coordinates, and where each column goes in H.
  RowMajorMatrix J(m, cols);
  std::vector<int> where(static_cast<size_t>(cols));
  int c = 0;
  for (size_t i = 0; i < a.blocks.size(); ++i) {
    const BlockInfo& b = info.at(a.blocks[i]);
    if (b.tangent_size == 0) continue;
    J.middleCols(c, b.tangent_size) = ambient[i] * b.plus_jacobian;
    const int base = b.node == kStatic ? d_k + d_k1 : (b.node == node_k ? 0 : d_k);
    for (int j = 0; j < b.tangent_size; ++j) where[static_cast<size_t>(c + j)] = base + b.tangent_offset + j;
    c += b.tangent_size;
  }
  if (!J.allFinite()) {
    *why = "a residual block has a non-finite Jacobian";
    return false;
  }
  const Eigen::MatrixXd JtJ = J.transpose() * J;
  for (int i = 0; i < cols; ++i) {
    for (int j = 0; j < cols; ++j) (*H)(where[static_cast<size_t>(i)], where[static_cast<size_t>(j)]) += JtJ(i, j);
  }
  return true;
}

}  // namespace

ChainCovarianceResult ComputeChainMarginalCovariance(const ceres::Problem& problem, const ChainLayout& layout,
                                                     const ChainCovarianceOptions& options) {
  ChainCovarianceResult out;
  const int n = static_cast<int>(layout.nodes.size());

  // ---- Parameter blocks: node, tangent offset, manifold Jacobian. ----
  std::unordered_map<const double*, BlockInfo> info;
  auto describe = [&](const double* block, int node, int* offset) {
    BlockInfo b;
    b.node = node;
    b.ambient_size = problem.ParameterBlockSize(block);
    if (!problem.IsParameterBlockConstant(block)) {
      b.tangent_size = problem.ParameterBlockTangentSize(block);
      b.tangent_offset = *offset;
      *offset += b.tangent_size;
      b.plus_jacobian = RowMajorMatrix::Identity(b.ambient_size, b.tangent_size);
      if (const ceres::Manifold* manifold = problem.GetManifold(block)) {
        manifold->PlusJacobian(block, b.plus_jacobian.data());
      }
    }
    return info.emplace(block, std::move(b)).second;
  };
  std::vector<int> d(static_cast<size_t>(n) + 1,
                     0);  // tangent size of each node; d[n] = 0
  for (int k = 0; k < n; ++k) {
    for (const double* block : layout.nodes[static_cast<size_t>(k)]) {
      if (!describe(block, k, &d[static_cast<size_t>(k)])) {
        out.message = "not a chain: a parameter block is listed twice";
        return out;
      }
    }
  }
  int ds = 0;
  int static_ambient = 0;
  for (const double* block : layout.statics) {
    if (!describe(block, kStatic, &ds)) {
      out.message = "not a chain: a parameter block is listed twice";
      return out;
    }
    static_ambient += info.at(block).ambient_size;
  }

  // ---- Residual blocks, each to the lower node it touches. ----
  std::vector<ceres::ResidualBlockId> ids;
  problem.GetResidualBlocks(&ids);
  std::vector<std::vector<Assigned>> by_node(static_cast<size_t>(n));
  std::vector<Assigned> static_only;
  for (const ceres::ResidualBlockId id : ids) {
    if (problem.GetLossFunctionForResidualBlock(id) != nullptr) {
      out.message =
          "a residual block has a LossFunction (put the robust loss "
          "inside the cost function)";
      return out;
    }
    Assigned a{id, {}};
    problem.GetParameterBlocksForResidualBlock(id, &a.blocks);
    int lo = std::numeric_limits<int>::max(), hi = -1;
    for (const double* block : a.blocks) {
      auto it = info.find(block);
      if (it == info.end()) {
        // A constant block may stay out of the layout (e.g. a lever arm that is not estimated).
        if (!problem.IsParameterBlockConstant(block)) {
          out.message = "not a chain: a residual block uses a parameter block of no node";
          return out;
        }
        int unused = 0;
        describe(block, kStatic, &unused);
        it = info.find(block);
      }
      if (it->second.node == kStatic || it->second.tangent_size == 0) continue;
      lo = std::min(lo, it->second.node);
      hi = std::max(hi, it->second.node);
    }
    if (hi < 0) {
      static_only.push_back(std::move(a));
    } else if (hi - lo > 1) {
      out.message = "not a chain: a residual block links nodes " + std::to_string(lo) + " and " + std::to_string(hi);
      return out;
    } else {
      by_node[static_cast<size_t>(lo)].push_back(std::move(a));
    }
  }

  // ---- Information per node record [x_k | x_{k+1} | s], evaluated in parallel. ----
  std::vector<NodeRecord> record(static_cast<size_t>(n));
  std::vector<std::string> errors(static_cast<size_t>(std::max(1, options.num_threads)));
  auto work = [&](int begin, int end, std::string* why) {
    for (int k = begin; k < end && why->empty(); ++k) {
      const int dk = d[static_cast<size_t>(k)], dk1 = d[static_cast<size_t>(k) + 1];
      Eigen::MatrixXd& H = record[static_cast<size_t>(k)].H;
      H.setZero(dk + dk1 + ds, dk + dk1 + ds);
      for (const Assigned& a : by_node[static_cast<size_t>(k)]) {
        if (!Accumulate(problem, a, info, dk, dk1, k, &H, why)) return;
      }
    }
  };
  const int threads = std::max(1, std::min(options.num_threads, n));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t)
    pool.emplace_back(work, n * t / threads, n * (t + 1) / threads, &errors[static_cast<size_t>(t)]);
  work(0, n / threads, &errors[0]);
  for (auto& th : pool) th.join();
  Eigen::MatrixXd H_static = Eigen::MatrixXd::Zero(ds, ds);
  std::string why;
  for (const Assigned& a : static_only) {
    if (!Accumulate(problem, a, info, 0, 0, kStatic, &H_static, &why)) break;
  }
  if (why.empty()) {
    for (const std::string& e : errors) {
      if (!e.empty()) why = e;
    }
  }
  if (!why.empty()) {
    out.message = why;
    return out;
  }

  // ---- Jacobi scaling: the diagonal of J^T J over the whole problem. ----
  std::vector<Eigen::VectorXd> diag_node(static_cast<size_t>(n));
  Eigen::VectorXd diag_static = H_static.diagonal();
  for (int k = 0; k < n; ++k) {
    const int dk = d[static_cast<size_t>(k)], dk1 = d[static_cast<size_t>(k) + 1];
    const Eigen::MatrixXd& H = record[static_cast<size_t>(k)].H;
    diag_node[static_cast<size_t>(k)] = H.diagonal().head(dk);
    if (k > 0) {
      const int dp = d[static_cast<size_t>(k) - 1];
      diag_node[static_cast<size_t>(k)] += record[static_cast<size_t>(k) - 1].H.diagonal().segment(dp, dk);
    }
    diag_static += H.diagonal().tail(ds);
    (void)dk1;
  }
  auto scale_of = [&](const Eigen::VectorXd& diag, const std::string& where, Eigen::VectorXd* s) {
    *s = Eigen::VectorXd(diag.size());
    for (Eigen::Index i = 0; i < diag.size(); ++i) {
      if (!(diag(i) > 0.0)) {
        out.message = "rank deficient: a coordinate of " + where + " has no information";
        return false;
      }
      (*s)(i) = 1.0 / std::sqrt(diag(i));
    }
    return true;
  };
  Eigen::VectorXd s_static;
  if (!scale_of(diag_static, "the static parameters", &s_static)) return out;
  std::vector<Eigen::VectorXd> s_node(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) {
    if (!scale_of(diag_node[static_cast<size_t>(k)], "node " + std::to_string(k), &s_node[static_cast<size_t>(k)])) {
      return out;
    }
  }

  // ---- Elimination in time order (Schur complements onto node k+1 and the static block). ----
  out.min_pivot = std::numeric_limits<double>::infinity();
  auto pivots_ok = [&](const Eigen::LLT<Eigen::MatrixXd>& llt, const std::string& where) {
    const Eigen::VectorXd pivots = llt.matrixLLT().diagonal().cwiseAbs2();
    const double min_pivot = pivots.size() > 0 ? pivots.minCoeff() : 1.0;
    out.min_pivot = std::min(out.min_pivot, min_pivot);
    if (llt.info() != Eigen::Success || !(min_pivot >= options.min_relative_pivot)) {
      out.message = "rank deficient at " + where + " (scaled pivot " + Format("%.3g", min_pivot) + ")";
      return false;
    }
    return true;
  };
  Eigen::MatrixXd S = H_static.cwiseProduct(s_static * s_static.transpose());  // static block
  Eigen::MatrixXd carry_nn, carry_ns;                                          // onto node k from node k-1
  for (int k = 0; k < n; ++k) {
    const int dk = d[static_cast<size_t>(k)], dk1 = d[static_cast<size_t>(k) + 1];
    Eigen::VectorXd scale(dk + dk1 + ds);
    scale.head(dk) = s_node[static_cast<size_t>(k)];
    if (dk1 > 0) scale.segment(dk, dk1) = s_node[static_cast<size_t>(k) + 1];
    scale.tail(ds) = s_static;
    const Eigen::MatrixXd H = record[static_cast<size_t>(k)].H.cwiseProduct(scale * scale.transpose());
    record[static_cast<size_t>(k)].H.resize(0, 0);  // free as we go
    Eigen::MatrixXd A = H.topLeftCorner(dk, dk);
    Eigen::MatrixXd C = H.block(0, dk + dk1, dk, ds);
    if (k > 0) {
      A += carry_nn;
      C += carry_ns;
    }
    const Eigen::MatrixXd B = H.block(0, dk, dk, dk1);
    S += H.bottomRightCorner(ds, ds);
    Eigen::MatrixXd next_nn = H.block(dk, dk, dk1, dk1);
    Eigen::MatrixXd next_ns = H.block(dk, dk + dk1, dk1, ds);
    if (dk > 0) {
      const Eigen::LLT<Eigen::MatrixXd> llt(A);
      if (!pivots_ok(llt, "node " + std::to_string(k))) return out;
      // (Empty blocks skipped: the last node has no successor, and Eigen's triangular solve
      // binds a reference to the null data of a matrix without columns.)
      if (dk1 > 0) {
        const Eigen::MatrixXd AiB = llt.solve(B);
        next_nn.noalias() -= B.transpose() * AiB;
      }
      if (ds > 0) {
        const Eigen::MatrixXd AiC = llt.solve(C);
        if (dk1 > 0) next_ns.noalias() -= B.transpose() * AiC;
        S.noalias() -= C.transpose() * AiC;
      }
    }
    carry_nn = std::move(next_nn);
    carry_ns = std::move(next_ns);
  }
  Eigen::MatrixXd tangent_cov = Eigen::MatrixXd::Zero(ds, ds);
  if (ds > 0) {
    const Eigen::LLT<Eigen::MatrixXd> llt(S);
    if (!pivots_ok(llt, "the static parameters")) return out;
    tangent_cov = llt.solve(Eigen::MatrixXd::Identity(ds, ds));
    tangent_cov = tangent_cov.cwiseProduct(s_static * s_static.transpose());
  }

  // ---- Back to the ambient coordinates of the static blocks. ----
  RowMajorMatrix P = RowMajorMatrix::Zero(static_ambient, ds);
  int row = 0;
  for (const double* block : layout.statics) {
    const BlockInfo& b = info.at(block);
    if (b.tangent_size > 0) P.block(row, b.tangent_offset, b.ambient_size, b.tangent_size) = b.plus_jacobian;
    row += b.ambient_size;
  }
  out.covariance = P * tangent_cov * P.transpose();
  out.ok = out.covariance.allFinite();
  if (!out.ok) out.message = "non-finite covariance";
  return out;
}

}  // namespace ldvcal::smoother
