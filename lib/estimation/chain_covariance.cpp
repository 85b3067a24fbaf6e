#include "ldvcal/estimation/chain_covariance.h"

#include <ceres/cost_function.h>
#include <ceres/manifold.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <functional>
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

// The tangent Jacobian of one residual block's free coordinates and, per column, its index in a
// record over [x_k (d_k) | x_k+1 (d_k1) | statics]. Returns false (with *why) if the cost function
// fails or gives non-finite values.
bool TangentJacobian(const ceres::Problem& problem, const Assigned& a,
                     const std::unordered_map<const double*, BlockInfo>& info, int d_k, int d_k1, int node_k,
                     RowMajorMatrix* J_out, std::vector<int>* where_out, std::string* why) {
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
  RowMajorMatrix& J = *J_out;
  std::vector<int>& where = *where_out;
  J.resize(m, cols);
  where.assign(static_cast<size_t>(cols), 0);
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
  return true;
}

/// A residual block's own J^T J and its record columns, kept for its leverage.
struct KeptInformation {
  Eigen::MatrixXd JtJ;
  std::vector<int> where;
};

// Adds J^T J of one residual block to H, over [x_k (d_k) | x_k+1 (d_k1) | statics]; with `kept`,
// also keeps the block's own. Returns false (with *why) if the cost function fails or gives
// non-finite values.
bool Accumulate(const ceres::Problem& problem, const Assigned& a,
                const std::unordered_map<const double*, BlockInfo>& info, int d_k, int d_k1, int node_k,
                Eigen::MatrixXd* H, std::string* why, KeptInformation* kept = nullptr) {
  RowMajorMatrix J;
  std::vector<int> where;
  if (!TangentJacobian(problem, a, info, d_k, d_k1, node_k, &J, &where, why)) return false;
  const Eigen::MatrixXd JtJ = J.transpose() * J;
  if (kept != nullptr) {
    // Into the storage sized on the calling thread (same size: no reallocation).
    kept->JtJ = JtJ;
    kept->where = where;
  }
  const Eigen::Index cols = J.cols();
  for (Eigen::Index i = 0; i < cols; ++i) {
    for (Eigen::Index j = 0; j < cols; ++j) {
      (*H)(where[static_cast<size_t>(i)], where[static_cast<size_t>(j)]) += JtJ(i, j);
    }
  }
  return true;
}

/// What the forward elimination leaves at node k for the backward pass (scaled coordinates):
/// A_k^-1 and G_k = A_k^-1 [B_k C_k].
struct Conditional {
  Eigen::MatrixXd A_inv;
  Eigen::MatrixXd G;  // d_k x (d_k1 + ds)
};

/// A residual block whose leverage is wanted: its node (kStatic: statics only) and its J^T J,
/// kept from the forward pass.
struct LeverageJob {
  int node = kStatic;
  KeptInformation kept;
};

// Where a block's tangent coordinates sit in node k's record [x_k | x_k+1 | statics]; -1 if not
// in it.
int RecordOffset(const BlockInfo& b, int k, int d_k, int d_k1) {
  if (b.node == kStatic) return d_k + d_k1 + b.tangent_offset;
  if (b.node == k) return b.tangent_offset;
  if (b.node == k + 1) return d_k + b.tangent_offset;
  return -1;
}

/// The backward pass (chain_covariance.h, ChainPosteriorRequest): from Y_n = the static block's
/// scaled covariance, node by node down to 0, the joint covariance of node k's record
/// [x_k | x_k+1 | s]; the requested pairs and the requested residual blocks' leverages
/// tr(P J^T J) (with J^T J kept from the forward pass) are read from it.
bool BackwardPass(const ChainPosteriorRequest& request, const std::unordered_map<const double*, BlockInfo>& info,
                  const std::vector<int>& d, int ds, const std::vector<LeverageJob>& jobs,
                  const std::vector<Conditional>& conditional, const std::vector<Eigen::VectorXd>& record_scale,
                  const Eigen::VectorXd& s_static, const Eigen::MatrixXd& static_cov_scaled,
                  ChainPosteriorResult* posterior, std::string* why) {
  const int n = static_cast<int>(conditional.size());
  // Each request to the node whose record holds it.
  std::vector<std::vector<size_t>> pairs_at(static_cast<size_t>(n));
  for (size_t i = 0; i < request.block_pairs.size(); ++i) {
    const auto f = info.find(request.block_pairs[i].first), g = info.find(request.block_pairs[i].second);
    if (f == info.end() || g == info.end()) {
      *why = "posterior request: a block of no node";
      return false;
    }
    int lo = std::numeric_limits<int>::max(), hi = -1;
    for (const BlockInfo* b : {&f->second, &g->second}) {
      if (b->node == kStatic) continue;
      lo = std::min(lo, b->node);
      hi = std::max(hi, b->node);
    }
    if (hi < 0) lo = hi = 0;
    if (hi - lo > 1 || n == 0) {
      *why = "posterior request: a pair of blocks more than one node apart";
      return false;
    }
    pairs_at[static_cast<size_t>(lo)].push_back(i);
  }
  // tr(P J^T J) over the block's record columns.
  auto leverage = [](const LeverageJob& job, const auto& cov_at) {
    double sum = 0.0;
    const std::vector<int>& w = job.kept.where;
    for (size_t r = 0; r < w.size(); ++r) {
      for (size_t q = 0; q < w.size(); ++q) {
        sum += cov_at(w[r], w[q]) * job.kept.JtJ(static_cast<Eigen::Index>(q), static_cast<Eigen::Index>(r));
      }
    }
    return sum;
  };
  posterior->residual_leverage.assign(jobs.size(), 0.0);
  std::vector<std::vector<size_t>> jobs_at(static_cast<size_t>(n));
  for (size_t i = 0; i < jobs.size(); ++i) {
    if (jobs[i].node == kStatic) {
      posterior->residual_leverage[i] = leverage(jobs[i], [&](int r, int q) {
        return static_cov_scaled(r, q) * s_static(r) * s_static(q);
      });
    } else {
      jobs_at[static_cast<size_t>(jobs[i].node)].push_back(i);
    }
  }
  posterior->block_pair_covariance.assign(request.block_pairs.size(), Eigen::MatrixXd());

  Eigen::MatrixXd Y = static_cov_scaled;  // Cov([x_k+1; s]), scaled; at k = n - 1 the statics alone
  for (int k = n - 1; k >= 0; --k) {
    const int dk = d[static_cast<size_t>(k)], dk1 = d[static_cast<size_t>(k) + 1];
    const int dr = dk + dk1 + ds;
    Eigen::MatrixXd joint(dr, dr);
    const Conditional& cond = conditional[static_cast<size_t>(k)];
    if (dk > 0) {
      const Eigen::MatrixXd GY = cond.G * Y;
      joint.topLeftCorner(dk, dk) = cond.A_inv;
      joint.topLeftCorner(dk, dk).noalias() += GY * cond.G.transpose();
      joint.topRightCorner(dk, dk1 + ds) = -GY;
      joint.bottomLeftCorner(dk1 + ds, dk) = -GY.transpose();
    }
    joint.bottomRightCorner(dk1 + ds, dk1 + ds) = Y;
    const Eigen::VectorXd& scale = record_scale[static_cast<size_t>(k)];
    auto unscaled = [&](int i, int j) { return joint(i, j) * scale(i) * scale(j); };
    for (size_t i : pairs_at[static_cast<size_t>(k)]) {
      const BlockInfo& f = info.at(request.block_pairs[i].first);
      const BlockInfo& g = info.at(request.block_pairs[i].second);
      const int fo = RecordOffset(f, k, dk, dk1), go = RecordOffset(g, k, dk, dk1);
      const int nf = f.tangent_size, ng = g.tangent_size;
      Eigen::MatrixXd& c = posterior->block_pair_covariance[i];
      c.setZero(nf + ng, nf + ng);
      for (int r = 0; r < nf + ng; ++r) {
        const int rr = r < nf ? fo + r : go + r - nf;
        for (int q = 0; q < nf + ng; ++q) c(r, q) = unscaled(rr, q < nf ? fo + q : go + q - nf);
      }
    }
    for (size_t i : jobs_at[static_cast<size_t>(k)]) posterior->residual_leverage[i] = leverage(jobs[i], unscaled);
    // Y for node k - 1: Cov([x_k; s]), the record without x_k+1.
    Eigen::MatrixXd next(dk + ds, dk + ds);
    next.topLeftCorner(dk, dk) = joint.topLeftCorner(dk, dk);
    next.topRightCorner(dk, ds) = joint.topRightCorner(dk, ds);
    next.bottomLeftCorner(ds, dk) = joint.bottomLeftCorner(ds, dk);
    next.bottomRightCorner(ds, ds) = joint.bottomRightCorner(ds, ds);
    Y = std::move(next);
  }

  return true;
}

/// The information J^T J of each node record [x_k | x_k+1 | s] (tangent sizes d[k], d[k+1], ds)
/// from the residual blocks assigned to node k, on num_threads threads, each its share of the
/// nodes. The records (and the kept J^T J of ComputeChainMarginalCovariance) are allocated on the
/// calling thread, which frees them during the elimination: memory a worker thread allocates
/// comes from that thread's malloc arena, and once freed it stays resident there, out of reach of
/// the calling thread's later allocations (glibc trims a thread's heap only above
/// M_TRIM_THRESHOLD; docs/results.md "Memory on long drives (session 7)": 56 MiB of the 10-h
/// drive's peak RSS). Returns each thread's error ("" where none).
std::vector<std::string> NodeInformation(const ceres::Problem& problem,
                                         const std::unordered_map<const double*, BlockInfo>& info,
                                         const std::vector<int>& d, int ds,
                                         const std::vector<std::vector<Assigned>>& by_node,
                                         const std::function<KeptInformation*(ceres::ResidualBlockId)>& kept_for,
                                         int num_threads, std::vector<NodeRecord>* record) {
  const int n = static_cast<int>(by_node.size());
  record->assign(static_cast<size_t>(n), NodeRecord{});
  for (int k = 0; k < n; ++k) {
    const int dr = d[static_cast<size_t>(k)] + d[static_cast<size_t>(k) + 1] + ds;
    (*record)[static_cast<size_t>(k)].H.resize(dr, dr);
  }
  std::vector<std::string> errors(static_cast<size_t>(std::max(1, num_threads)));
  auto work = [&](int begin, int end, std::string* why) {
    for (int k = begin; k < end && why->empty(); ++k) {
      const int dk = d[static_cast<size_t>(k)], dk1 = d[static_cast<size_t>(k) + 1];
      Eigen::MatrixXd& H = (*record)[static_cast<size_t>(k)].H;
      H.setZero();
      for (const Assigned& a : by_node[static_cast<size_t>(k)]) {
        if (!Accumulate(problem, a, info, dk, dk1, k, &H, why, kept_for(a.id))) return;
      }
    }
  };
  const int threads = std::max(1, std::min(num_threads, n));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t)
    pool.emplace_back(work, n * t / threads, n * (t + 1) / threads, &errors[static_cast<size_t>(t)]);
  work(0, n / threads, &errors[0]);
  for (auto& th : pool) th.join();
  return errors;
}

/// The Jacobi scaling of the whole problem, 1 / sqrt(diag(J^T J)), per node (its coordinates'
/// diagonal gathered from the records of nodes k - 1 and k) and for the static block. Returns
/// false, with *message, where a coordinate has no information.
bool JacobiScales(const std::vector<NodeRecord>& record, const std::vector<int>& d, int ds,
                  const Eigen::MatrixXd& H_static, std::vector<Eigen::VectorXd>* s_node, Eigen::VectorXd* s_static,
                  std::string* message) {
  const int n = static_cast<int>(record.size());
  std::vector<Eigen::VectorXd> diag_node(static_cast<size_t>(n));
  Eigen::VectorXd diag_static = H_static.diagonal();
  for (int k = 0; k < n; ++k) {
    const int dk = d[static_cast<size_t>(k)];
    const Eigen::MatrixXd& H = record[static_cast<size_t>(k)].H;
    diag_node[static_cast<size_t>(k)] = H.diagonal().head(dk);
    if (k > 0) {
      const int dp = d[static_cast<size_t>(k) - 1];
      diag_node[static_cast<size_t>(k)] += record[static_cast<size_t>(k) - 1].H.diagonal().segment(dp, dk);
    }
    diag_static += H.diagonal().tail(ds);
  }
  auto scale_of = [&](const Eigen::VectorXd& diag, const std::string& where, Eigen::VectorXd* s) {
    *s = Eigen::VectorXd(diag.size());
    for (Eigen::Index i = 0; i < diag.size(); ++i) {
      if (!(diag(i) > 0.0)) {
        *message = "rank deficient: a coordinate of " + where + " has no information";
        return false;
      }
      (*s)(i) = 1.0 / std::sqrt(diag(i));
    }
    return true;
  };
  if (!scale_of(diag_static, "the static parameters", s_static)) return false;
  s_node->resize(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) {
    if (!scale_of(diag_node[static_cast<size_t>(k)], "node " + std::to_string(k), &(*s_node)[static_cast<size_t>(k)])) {
      return false;
    }
  }
  return true;
}

/// The elimination in time order (Schur complements onto node k+1 and the static block) of the
/// Jacobi-scaled records [x_k | x_k+1 | s] (tangent sizes d[k], d[k+1], ds; scales s_node, s_static),
/// each record freed as it is eliminated: node k's block A_k (with what node k-1 carried onto it)
/// is factored, its Schur complement carried onto node k+1 and the static block (Dellaert & Kaess
/// 2017 §3.3). Gives the static block's scaled covariance and, with `backward`, what
/// BackwardPass needs per node (A_k^-1, G_k and the record's scale). Every pivot is tested
/// against min_relative_pivot (the file comment of chain_covariance.h); the smallest seen goes to
/// *min_pivot_out (lowered, not reset). Returns false, with *message, at the first pivot below it.
bool EliminateInTimeOrder(const std::vector<int>& d, int ds, const Eigen::MatrixXd& H_static,
                          const std::vector<Eigen::VectorXd>& s_node, const Eigen::VectorXd& s_static,
                          double min_relative_pivot, bool backward, std::vector<NodeRecord>* record_in,
                          std::vector<Conditional>* conditional_out, std::vector<Eigen::VectorXd>* record_scale_out,
                          Eigen::MatrixXd* static_cov_scaled, double* min_pivot_out, std::string* message) {
  const int n = static_cast<int>(record_in->size());
  auto pivots_ok = [&](const Eigen::LLT<Eigen::MatrixXd>& llt, const std::string& where) {
    const Eigen::VectorXd pivots = llt.matrixLLT().diagonal().cwiseAbs2();
    const double min_pivot = pivots.size() > 0 ? pivots.minCoeff() : 1.0;
    *min_pivot_out = std::min(*min_pivot_out, min_pivot);
    if (llt.info() != Eigen::Success || !(min_pivot >= min_relative_pivot)) {
      *message = "rank deficient at " + where + " (scaled pivot " + Format("%.3g", min_pivot) + ")";
      return false;
    }
    return true;
  };
  Eigen::MatrixXd S = H_static.cwiseProduct(s_static * s_static.transpose());  // static block
  Eigen::MatrixXd carry_nn, carry_ns;                                          // onto node k from node k-1
  std::vector<Conditional>& conditional = *conditional_out;
  std::vector<Eigen::VectorXd>& record_scale = *record_scale_out;
  conditional.assign(backward ? static_cast<size_t>(n) : 0, Conditional{});
  record_scale.assign(backward ? static_cast<size_t>(n) : 0, Eigen::VectorXd());
  std::vector<NodeRecord>& record = *record_in;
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
      if (!pivots_ok(llt, "node " + std::to_string(k))) return false;
      Conditional* kept = backward ? &conditional[static_cast<size_t>(k)] : nullptr;
      if (kept != nullptr) {
        kept->A_inv = llt.solve(Eigen::MatrixXd::Identity(dk, dk));
        kept->G.setZero(dk, dk1 + ds);
        record_scale[static_cast<size_t>(k)] = scale;
      }
      // (Empty blocks skipped: the last node has no successor, and Eigen's triangular solve
      // binds a reference to the null data of a matrix without columns.)
      if (dk1 > 0) {
        const Eigen::MatrixXd AiB = llt.solve(B);
        next_nn.noalias() -= B.transpose() * AiB;
        if (kept != nullptr) kept->G.leftCols(dk1) = AiB;
      }
      if (ds > 0) {
        const Eigen::MatrixXd AiC = llt.solve(C);
        if (dk1 > 0) next_ns.noalias() -= B.transpose() * AiC;
        S.noalias() -= C.transpose() * AiC;
        if (kept != nullptr) kept->G.rightCols(ds) = AiC;
      }
    } else if (backward) {
      record_scale[static_cast<size_t>(k)] = scale;
    }
    carry_nn = std::move(next_nn);
    carry_ns = std::move(next_ns);
  }
  Eigen::MatrixXd& tangent_cov = *static_cov_scaled;
  tangent_cov = Eigen::MatrixXd::Zero(ds, ds);
  if (ds > 0) {
    const Eigen::LLT<Eigen::MatrixXd> llt(S);
    if (!pivots_ok(llt, "the static parameters")) return false;
    tangent_cov = llt.solve(Eigen::MatrixXd::Identity(ds, ds));
  }
  return true;
}

/// Describes one parameter block (its node, tangent offset within the node's tangent vector,
/// manifold Jacobian at its value) into *info, the offset advanced by its tangent size (0 for a
/// constant block). False where the block is described already.
bool DescribeBlock(const ceres::Problem& problem, const double* block, int node, int* offset,
                   std::unordered_map<const double*, BlockInfo>* info) {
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
  return info->emplace(block, std::move(b)).second;
}

/// Every block of the layout described (DescribeBlock): each node's tangent size into (*d)[k],
/// the static blocks' tangent size into *ds and their ambient size into *static_ambient. False
/// where a block is listed twice.
bool DescribeLayout(const ceres::Problem& problem, const ChainLayout& layout,
                    std::unordered_map<const double*, BlockInfo>* info, std::vector<int>* d, int* ds,
                    int* static_ambient) {
  for (size_t k = 0; k < layout.nodes.size(); ++k) {
    for (const double* block : layout.nodes[k]) {
      if (!DescribeBlock(problem, block, static_cast<int>(k), &(*d)[k], info)) return false;
    }
  }
  for (const double* block : layout.statics) {
    if (!DescribeBlock(problem, block, kStatic, ds, info)) return false;
    *static_ambient += info->at(block).ambient_size;
  }
  return true;
}

}  // namespace

ChainCovarianceResult ComputeChainMarginalCovariance(const ceres::Problem& problem, const ChainLayout& layout,
                                                     const ChainCovarianceOptions& options,
                                                     const ChainPosteriorRequest* request,
                                                     ChainPosteriorResult* posterior) {
  ChainCovarianceResult out;
  const bool backward = request != nullptr && posterior != nullptr;
  const int n = static_cast<int>(layout.nodes.size());

  // ---- Parameter blocks: node, tangent offset, manifold Jacobian. ----
  std::unordered_map<const double*, BlockInfo> info;
  std::vector<int> d(static_cast<size_t>(n) + 1, 0);  // tangent size of each node; d[n] = 0
  int ds = 0, static_ambient = 0;
  if (!DescribeLayout(problem, layout, &info, &d, &ds, &static_ambient)) {
    out.message = "not a chain: a parameter block is listed twice";
    return out;
  }

  // ---- Residual blocks, each to the lower node it touches. ----
  std::vector<ceres::ResidualBlockId> ids;
  problem.GetResidualBlocks(&ids);
  std::vector<std::vector<Assigned>> by_node(static_cast<size_t>(n));
  std::vector<Assigned> static_only;
  // The residual blocks whose leverage is wanted: index into `jobs`.
  std::unordered_map<ceres::ResidualBlockId, size_t> job_of;
  std::vector<LeverageJob> jobs;
  std::vector<bool> job_found;
  if (backward) {
    jobs.resize(request->residual_leverages.size());
    job_found.assign(jobs.size(), false);
    for (size_t i = 0; i < jobs.size(); ++i) {
      if (!job_of.emplace(request->residual_leverages[i], i).second) {
        out.message = "posterior request: a residual block listed twice";
        return out;
      }
    }
  }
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
    int free_coordinates = 0;  // the columns of the block's tangent Jacobian (TangentJacobian)
    for (const double* block : a.blocks) {
      auto it = info.find(block);
      if (it == info.end()) {
        // A constant block may stay out of the layout (e.g. a lever arm that is not estimated).
        if (!problem.IsParameterBlockConstant(block)) {
          out.message = "not a chain: a residual block uses a parameter block of no node";
          return out;
        }
        int unused = 0;
        DescribeBlock(problem, block, kStatic, &unused, &info);
        it = info.find(block);
      }
      free_coordinates += it->second.tangent_size;
      if (it->second.node == kStatic || it->second.tangent_size == 0) continue;
      lo = std::min(lo, it->second.node);
      hi = std::max(hi, it->second.node);
    }
    if (const auto w = job_of.find(id); w != job_of.end()) {
      jobs[w->second].node = hi < 0 ? kStatic : lo;
      job_found[w->second] = true;
      // Allocated here, on the calling thread, and filled in place by the workers (see the
      // records below).
      jobs[w->second].kept.JtJ.resize(free_coordinates, free_coordinates);
      jobs[w->second].kept.where.reserve(static_cast<size_t>(free_coordinates));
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

  if (std::find(job_found.begin(), job_found.end(), false) != job_found.end()) {
    out.message = "posterior request: a residual block not in the problem";
    return out;
  }
  auto kept_for = [&](ceres::ResidualBlockId id) -> KeptInformation* {
    if (job_of.empty()) return nullptr;
    const auto it = job_of.find(id);
    return it == job_of.end() ? nullptr : &jobs[it->second].kept;
  };

  // ---- Information per node record [x_k | x_{k+1} | s], evaluated in parallel. ----
  std::vector<NodeRecord> record;
  std::vector<std::string> errors =
      NodeInformation(problem, info, d, ds, by_node, kept_for, options.num_threads, &record);
  Eigen::MatrixXd H_static = Eigen::MatrixXd::Zero(ds, ds);
  std::string why;
  for (const Assigned& a : static_only) {
    if (!Accumulate(problem, a, info, 0, 0, kStatic, &H_static, &why, kept_for(a.id))) break;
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
  Eigen::VectorXd s_static;
  std::vector<Eigen::VectorXd> s_node;
  if (!JacobiScales(record, d, ds, H_static, &s_node, &s_static, &out.message)) return out;

  // ---- Elimination in time order (Schur complements onto node k+1 and the static block). ----
  out.min_pivot = std::numeric_limits<double>::infinity();
  std::vector<Conditional> conditional;
  std::vector<Eigen::VectorXd> record_scale;
  Eigen::MatrixXd tangent_cov;
  if (!EliminateInTimeOrder(d, ds, H_static, s_node, s_static, options.min_relative_pivot, backward, &record,
                            &conditional, &record_scale, &tangent_cov, &out.min_pivot, &out.message)) {
    return out;
  }
  if (backward) {
    std::string backward_why;
    if (!BackwardPass(*request, info, d, ds, jobs, conditional, record_scale, s_static, tangent_cov, posterior,
                      &backward_why)) {
      out.message = backward_why;
      return out;
    }
  }
  tangent_cov = tangent_cov.cwiseProduct(s_static * s_static.transpose());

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
