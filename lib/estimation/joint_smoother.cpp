#include "ldvcal/estimation/joint_smoother.h"

#include <Eigen/Cholesky>
#include <Eigen/SVD>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <optional>
#include <utility>

#include "ldvcal/core/error.h"
#include "ldvcal/estimation/chain_covariance.h"
#include "ldvcal/math/chi_square.h"
#include "smoother_covariance.h"
#include "smoother_drive.h"
#include "smoother_problem.h"

namespace ldvcal {

const char* JointBlockName(JointBlock block) {
  switch (block) {
    case JointBlock::kMisalignment: return "misalignment";
    case JointBlock::kTiltError: return "tilt_error";
    case JointBlock::kLeverArm: return "lever_arm";
    case JointBlock::kTimeOffset: return "time_offset";
  }
  return "?";
}

bool JointBlockFromName(const std::string& name, JointBlock* block) {
  for (JointBlock b : {JointBlock::kMisalignment, JointBlock::kTiltError, JointBlock::kLeverArm, JointBlock::kTimeOffset}) {
    if (name == JointBlockName(b)) {
      *block = b;
      return true;
    }
  }
  return false;
}

bool JointCalibrationOptions::IsValid(std::string* why) const {
  if (!(agreement_alpha > 0.0 && agreement_alpha < 1.0)) {
    if (why != nullptr) *why = "agreement_alpha must be in (0, 1)";
    return false;
  }
  return true;
}

namespace {

using namespace smoother;  // the smoother's internal stages (smoother_drive.h, smoother_problem.h)

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool PerDrive(const JointCalibrationOptions& o, JointBlock b) {
  return std::find(o.per_drive.begin(), o.per_drive.end(), b) != o.per_drive.end();
}

/// The shared LDV blocks' values, owned here and pointed to by every drive's Parameters.
struct SharedBlocks {
  std::array<double, 3> misalignment{};
  std::array<double, 2> tilt{};
  std::array<double, 3> lever{};
  std::array<double, 1> time_offset{};
};

/// The SPEC §5 names of the shared, estimated LDV parameters: the agreement test's.
std::vector<std::string> SharedParameterNames(const SmootherOptions& o, const JointCalibrationOptions& j) {
  std::vector<std::string> names;
  if (!PerDrive(j, JointBlock::kMisalignment)) {
    names.push_back("heading_misalignment_deg");
    if (o.estimate_pitch_misalignment) names.push_back("pitch_misalignment_deg");
  }
  if (!PerDrive(j, JointBlock::kTiltError)) {
    names.push_back("tilt_error_deg");
    // beam 2 is 2 mean - beam 1: one of the two carries the half difference.
    if (o.estimate_beam_tilts) names.push_back("tilt_error_beam1_deg");
  }
  if (!PerDrive(j, JointBlock::kLeverArm) && o.estimate_lever_arm) {
    for (const char* a : {"x", "y", "z"}) names.push_back(std::string("ldv_lever_arm_") + a + "_m");
  }
  if (!PerDrive(j, JointBlock::kTimeOffset) && o.estimate_ldv_time_offset) names.push_back("ldv_time_offset_s");
  return names;
}

/// The sub-vector and sub-covariance of `names` in a result; false where one is missing or has
/// no finite sigma.
bool Extract(const CalibrationResult& r, const std::vector<std::string>& names, Eigen::VectorXd* value,
             Eigen::MatrixXd* covariance) {
  const size_t m = names.size();
  value->resize(static_cast<Eigen::Index>(m));
  covariance->resize(static_cast<Eigen::Index>(m), static_cast<Eigen::Index>(m));
  std::vector<Eigen::Index> index(m);
  for (size_t i = 0; i < m; ++i) {
    const CalibrationParameter* p = r.Find(names[i]);
    const auto it = std::find(r.covariance_names.begin(), r.covariance_names.end(), names[i]);
    if (p == nullptr || it == r.covariance_names.end() || !std::isfinite(p->sigma) || !(p->sigma > 0.0)) return false;
    (*value)(static_cast<Eigen::Index>(i)) = p->value;
    index[i] = it - r.covariance_names.begin();
  }
  for (size_t i = 0; i < m; ++i) {
    for (size_t j = 0; j < m; ++j) (*covariance)(Eigen::Index(i), Eigen::Index(j)) = r.covariance(index[i], index[j]);
  }
  return true;
}

/// The agreement test (calibration_result.h JointAgreement) of the drives' alone estimates about
/// the joint one. For independent drives x_i = x + e_i, e_i ~ N(0, P_i), and the joint estimate
/// the information-weighted mean of the x_i (what the one problem gives to first order), the sum
/// is chi-square with (N - 1) m degrees of freedom: the chi-square test of a common mean of
/// independent Gaussian estimates (for N = 2 the track-to-track association test of Bar-Shalom,
/// Li & Kirubarajan 2001).
JointAgreement TestAgreement(const std::vector<JointDriveRun>& drives, const CalibrationResult& joint,
                             const std::vector<std::string>& candidates, double alpha) {
  JointAgreement a;
  a.alpha = alpha;
  // A parameter that some drive leaves without a sigma cannot be tested.
  for (const std::string& name : candidates) {
    bool ok = joint.Find(name) != nullptr;
    for (const JointDriveRun& d : drives) {
      const CalibrationParameter* p = d.alone.result.Find(name);
      ok = ok && p != nullptr && std::isfinite(p->sigma) && p->sigma > 0.0;
    }
    if (ok) a.parameters.push_back(name);
  }
  const size_t m = a.parameters.size();
  if (m == 0 || drives.size() < 2) {
    a.verdict = "no shared parameter with a sigma on every drive: the agreement test is not applicable";
    return a;
  }
  Eigen::VectorXd x_joint(static_cast<Eigen::Index>(m));
  for (size_t i = 0; i < m; ++i) x_joint(Eigen::Index(i)) = joint.Find(a.parameters[i])->value;
  a.chi2_per_parameter.assign(m, 0.0);
  for (const JointDriveRun& d : drives) {
    Eigen::VectorXd x;
    Eigen::MatrixXd P;
    Extract(d.alone.result, a.parameters, &x, &P);
    const Eigen::VectorXd delta = x - x_joint;
    // P_i is positive definite where its parameters are observable; the pseudo-inverse keeps a
    // near-degenerate pair (pitch with the beam tilts) from blowing the sum up.
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(P, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::VectorXd inv_s = svd.singularValues();
    const double s_max = inv_s.size() > 0 ? inv_s(0) : 0.0;
    constexpr double kRelativeRank = 1e-12;  // below this share of the largest: a null direction
    for (Eigen::Index i = 0; i < inv_s.size(); ++i) inv_s(i) = inv_s(i) > kRelativeRank * s_max ? 1.0 / inv_s(i) : 0.0;
    const Eigen::VectorXd u = svd.matrixU().transpose() * delta;
    a.chi2 += u.cwiseProduct(u).dot(inv_s);
    for (size_t i = 0; i < m; ++i) {
      a.chi2_per_parameter[i] += delta(Eigen::Index(i)) * delta(Eigen::Index(i)) / P(Eigen::Index(i), Eigen::Index(i));
    }
  }
  const int n_drives = static_cast<int>(drives.size());
  a.dof = (n_drives - 1) * static_cast<int>(m);
  a.p_value = 1.0 - ChiSquareCdf(a.chi2, a.dof);
  a.consistent = a.p_value >= alpha;
  size_t worst = 0;
  for (size_t i = 0; i < m; ++i) {
    a.p_value_per_parameter.push_back(1.0 - ChiSquareCdf(a.chi2_per_parameter[i], n_drives - 1));
    if (a.chi2_per_parameter[i] > a.chi2_per_parameter[worst]) worst = i;
  }
  char buf[600];
  if (a.consistent) {
    std::snprintf(buf, sizeof(buf),
                  "the %d drives agree with one calibration (chi2 %.3g on %d dof, p %.3g >= %.3g)", n_drives, a.chi2,
                  a.dof, a.p_value, alpha);
  } else {
    const std::string& name = a.parameters[worst];
    const char* block = name.find("misalignment") != std::string::npos ? "misalignment"
                        : name.find("tilt") != std::string::npos      ? "tilt_error"
                        : name.find("lever") != std::string::npos     ? "lever_arm"
                                                                      : "time_offset";
    std::snprintf(buf, sizeof(buf),
                  "the %d drives do not agree with one calibration (chi2 %.4g on %d dof, p %.3g < %.3g), most of all "
                  "in %s (chi2 %.4g on %d dof): if the LDV was remounted or changed between the drives, let that "
                  "block differ per drive (calibrate --config: joint.per_drive: [%s])",
                  n_drives, a.chi2, a.dof, a.p_value, alpha, name.c_str(), a.chi2_per_parameter[worst], n_drives - 1,
                  block);
  }
  a.verdict = buf;
  return a;
}

/// Horizontal length of a run's smoothed track, km.
double TrackLength_km(const SmootherRun& run) {
  double length_m = 0.0;
  for (size_t k = 1; k < run.trajectory.size(); ++k) {
    const NavState& a = run.trajectory[k - 1];
    const NavState& b = run.trajectory[k];
    // Node spacing of seconds: the local plane is exact to far below a metre per step.
    const Eigen::Vector2d step = 0.5 * (a.v_n_mps + b.v_n_mps).head<2>() * (b.time_s - a.time_s);
    length_m += step.norm();
  }
  return length_m / 1000.0;
}

bool IsImuParameter(const std::string& name) { return name.rfind("gyro_", 0) == 0 || name.rfind("accel_", 0) == 0; }

/// The joint result: the last drive's LDV parameters at the joint solution (the shared ones are
/// every drive's), without the drive's own IMU biases and scale factors.
CalibrationResult TopLevelResult(const SmootherRun& last) {
  const CalibrationResult& r = last.result;
  CalibrationResult out;
  out.method = r.method;
  std::vector<Eigen::Index> keep;
  for (const CalibrationParameter& p : r.parameters) {
    if (!IsImuParameter(p.name)) out.parameters.push_back(p);
  }
  for (size_t i = 0; i < r.covariance_names.size(); ++i) {
    if (!IsImuParameter(r.covariance_names[i])) {
      out.covariance_names.push_back(r.covariance_names[i]);
      keep.push_back(static_cast<Eigen::Index>(i));
    }
  }
  const Eigen::Index m = static_cast<Eigen::Index>(keep.size());
  out.covariance.resize(m, m);
  for (Eigen::Index i = 0; i < m; ++i) {
    for (Eigen::Index j = 0; j < m; ++j) {
      out.covariance(i, j) = r.covariance.size() > 0 ? r.covariance(keep[i], keep[j]) : kNaN;
    }
  }
  out.calibration = r.calibration;
  out.assumptions = r.assumptions;
  out.identified_as = r.identified_as;
  return out;
}

/// The joint result (the last drive's LDV parameters at the joint solution), each drive's summary,
/// the agreement test and the assumptions, into run->result.
void SummarizeJoint(const SmootherOptions& o, const JointCalibrationOptions& j, JointSmootherRun* run) {
  JointSmootherRun& out = *run;
  const size_t n_drives = out.drives.size();
  out.result = TopLevelResult(out.drives.back().joint);
  JointCalibration jc;
  for (JointBlock b : j.per_drive) jc.per_drive.push_back(JointBlockName(b));
  for (const JointDriveRun& d : out.drives) {
    JointDriveSummary s;
    s.label = d.label;
    s.alone = d.alone.result.parameters;
    s.joint = d.joint.result.parameters;
    for (const SensorResidualStatistics& r : d.joint.residuals) {
      s.residuals.push_back({r.sensor, r.unit, r.count, r.rms_raw, r.rms_normalised, r.max_abs_normalised});
    }
    s.gnss_epochs_used = d.joint.summary.gnss_epochs_used;
    s.rejected_gnss_epochs = d.joint.summary.rejected_gnss_epochs;
    s.distance_km = TrackLength_km(d.joint);
    s.noise_model = d.joint.result.noise_model;
    jc.drives.push_back(std::move(s));
    for (const std::string& w : d.joint.result.warnings) out.result.warnings.push_back("drive " + d.label + ": " + w);
  }
  // The report and calibration.json's noise_model: the last drive's, as its parameters.
  out.result.noise_model = out.drives.back().joint.result.noise_model;
  jc.agreement = TestAgreement(out.drives, out.result, SharedParameterNames(o, j), j.agreement_alpha);
  if (!jc.agreement.consistent) out.result.warnings.push_back("joint calibration: " + jc.agreement.verdict);
  std::string shared_names, own_names;
  for (JointBlock b : {JointBlock::kMisalignment, JointBlock::kTiltError, JointBlock::kLeverArm, JointBlock::kTimeOffset}) {
    std::string& list = PerDrive(j, b) ? own_names : shared_names;
    list += (list.empty() ? "" : ", ") + std::string(JointBlockName(b));
  }
  out.result.assumptions.insert(
      out.result.assumptions.begin(),
      "joint calibration of " + std::to_string(n_drives) + " drives of one vehicle: shared " +
          (shared_names.empty() ? std::string("nothing") : shared_names) +
          (own_names.empty() ? std::string() : "; per drive " + own_names + " (reported: the last drive's)") +
          "; each drive its own trajectory, IMU biases, scale factors and DGPS error model");
  out.result.summary = {{"drives", static_cast<double>(n_drives)},
                        {"joint_iterations", out.iterations},
                        {"joint_converged", out.converged ? 1.0 : 0.0},
                        {"agreement_chi2", jc.agreement.chi2},
                        {"agreement_dof", jc.agreement.dof},
                        {"agreement_p_value", jc.agreement.p_value}};
  out.result.joint = std::move(jc);
}

/// Drive i's part of the joint covariance `cov` of `all_blocks` (stacked at `all_offset`): its own
/// static blocks `blocks` (shared ones among them) in StaticBlocks' order.
StaticCovariance DriveCovariance(const ChainCovarianceResult& cov, const std::vector<std::pair<double*, int>>& all_blocks,
                                 const std::vector<int>& all_offset, const std::vector<std::pair<double*, int>>& blocks) {
  StaticCovariance sc;
  sc.blocks = blocks;
  sc.ok = cov.ok;
  sc.message = cov.ok ? std::string() : "joint covariance: " + cov.message;
  std::vector<int> where;  // each block's offset in the joint stacked vector
  for (const auto& b : sc.blocks) {
    sc.offset.push_back(sc.dim);
    sc.dim += b.second;
    const auto it = std::find_if(all_blocks.begin(), all_blocks.end(), [&b](const auto& a) { return a.first == b.first; });
    where.push_back(all_offset[static_cast<size_t>(it - all_blocks.begin())]);
  }
  if (cov.ok) {
    sc.covariance.resize(sc.dim, sc.dim);
    for (size_t a = 0; a < sc.blocks.size(); ++a) {
      for (size_t b = 0; b < sc.blocks.size(); ++b) {
        sc.covariance.block(sc.offset[a], sc.offset[b], sc.blocks[a].second, sc.blocks[b].second) =
            cov.covariance.block(where[a], where[b], sc.blocks[a].second, sc.blocks[b].second);
      }
    }
  }
  return sc;
}

/// Every drive's factors in one new problem, at the values their Parameters hold (the shared
/// LDV blocks, which their Parameters point to, once) into *problem. A previous joint problem
/// is released first: it refers to the drives' manifolds, which the new build replaces.
void BuildJointProblem(const std::vector<std::unique_ptr<DriveSolve>>& solves, std::shared_ptr<ceres::Problem>* problem) {
  for (const auto& ds : solves) ds->s.built = BuiltProblem{};
  problem->reset();
  for (const auto& ds : solves) ds->s.manifolds.clear();
  *problem = NewSmootherProblem();
  for (const auto& ds : solves) {
    ds->s.built = BuildProblem(ds->c, ds->s.intervals, ds->s.rejected, &ds->x, &ds->s.so3, ds->s.loss.get(),
                               &ds->s.manifolds, *problem);
  }
}

/// The joint problem built again at the joint solution with each drive's estimated bias wander
/// at the sigma its covariance is taken at, where one is above its estimate (as a drive alone,
/// smoother.cpp's RebuildAtWanderSigmasForCovariance); the sigmas are the estimates again after.
void RebuildAtWanderSigmasForCovariance(const std::vector<std::unique_ptr<DriveSolve>>& solves,
                                        std::shared_ptr<ceres::Problem>* problem) {
  std::vector<std::optional<std::array<double, 2>>> estimates;
  for (const auto& ds : solves) estimates.push_back(RaiseWanderSigmasForCovariance(ds->s, &ds->x));
  const bool any = std::any_of(estimates.begin(), estimates.end(), [](const auto& e) { return e.has_value(); });
  if (any) BuildJointProblem(solves, problem);
  for (size_t i = 0; i < solves.size(); ++i) {
    if (estimates[i]) RestoreWanderSigmas(*estimates[i], &solves[i]->x);
  }
}

}  // namespace

JointSmootherRun RunJointSmoother(const std::vector<const Dataset*>& drives, const std::vector<std::string>& labels,
                                  const SmootherOptions& o, const JointCalibrationOptions& j,
                                  ProgressCallback progress) {
  const Clock::time_point t_start = Clock::now();
  std::string why;
  if (drives.size() < 2) throw InputError("joint calibration: needs at least two drives");
  if (labels.size() != drives.size()) throw InputError("joint calibration: one label per drive");
  if (!j.IsValid(&why)) throw InputError("joint calibration: " + why);
  const size_t n_drives = drives.size();
  // Progress: each drive alone, then the joint solve and covariance as one more share.
  const double share = 1.0 / static_cast<double>(n_drives + 1);
  auto report = [&progress](double f) {
    if (progress) progress(std::clamp(f, 0.0, 1.0));
  };

  // 1. Each drive alone: its noise model, rejected fixes and solution, and its own estimates.
  std::vector<std::unique_ptr<DriveSolve>> solves;
  JointSmootherRun out;
  out.drives.resize(n_drives);
  for (size_t i = 0; i < n_drives; ++i) {
    const double base = share * static_cast<double>(i);
    solves.push_back(SolveDrive(*drives[i], o, nullptr, [&report, base, share](double f) { report(base + share * f); }));
    DriveSolve& ds = *solves.back();
    FinishDrive(&ds);
    out.drives[i].label = labels[i];
    out.drives[i].alone = std::move(ds.run);
    // The alone problem is done with: its blocks go into the joint one below.
    ds.s.built = BuiltProblem{};
    ds.s.manifolds.clear();
  }

  // 2. One problem: every drive's factors at its solution, the shared LDV blocks started from the
  // first drive's values (the others are within a few sigma of them, or the test says not).
  SharedBlocks shared;
  const Parameters& x0 = solves.front()->x;
  shared.misalignment = x0.misalignment;
  shared.tilt = x0.tilt;
  shared.lever = x0.lever;
  shared.time_offset = x0.time_offset;
  for (const auto& ds : solves) {
    Parameters::SharedLdvBlocks& s = ds->x.shared;
    s.misalignment = PerDrive(j, JointBlock::kMisalignment) ? nullptr : shared.misalignment.data();
    s.tilt = PerDrive(j, JointBlock::kTiltError) ? nullptr : shared.tilt.data();
    s.lever = PerDrive(j, JointBlock::kLeverArm) ? nullptr : shared.lever.data();
    s.time_offset = PerDrive(j, JointBlock::kTimeOffset) ? nullptr : shared.time_offset.data();
  }
  std::shared_ptr<ceres::Problem> problem;
  BuildJointProblem(solves, &problem);
  std::string solver_report;
  const Clock::time_point t_solve = Clock::now();
  out.iterations = SolveAssembled(problem.get(), o, &out.converged, &solver_report);
  const double time_solve_s = SecondsSince(t_solve);
  report(share * (static_cast<double>(n_drives) + 0.6));

  // 3. The covariance of every drive's static blocks (the shared ones once) from the one
  // problem: the drives' chains one after the other (no factor links two drives). Each drive's
  // estimated bias wander enters it at the sigma that drive's own covariance is taken at
  // (FinishDrive; docs/smoother.md §3.3 item 4): the problem is rebuilt at the joint solution
  // with those prior weights, the estimates staying the joint solve's.
  const Clock::time_point t_cov = Clock::now();
  if (o.max_iterations > 0) RebuildAtWanderSigmasForCovariance(solves, &problem);
  ChainLayout chain;
  std::vector<std::vector<std::pair<double*, int>>> drive_blocks(n_drives);
  std::vector<std::pair<double*, int>> all_blocks;
  for (size_t i = 0; i < n_drives; ++i) {
    AppendChainNodes(solves[i]->x, &chain);
    drive_blocks[i] = StaticBlocks(&solves[i]->x, o);
    for (const auto& b : drive_blocks[i]) {
      const bool seen = std::any_of(all_blocks.begin(), all_blocks.end(), [&b](const auto& a) { return a.first == b.first; });
      if (!seen) all_blocks.push_back(b);
    }
  }
  std::vector<int> all_offset;
  int all_dim = 0;
  for (const auto& b : all_blocks) {
    chain.statics.push_back(b.first);
    all_offset.push_back(all_dim);
    all_dim += b.second;
  }
  ChainCovarianceOptions chain_options;
  chain_options.num_threads = o.num_threads;
  const ChainCovarianceResult cov = ComputeChainMarginalCovariance(*problem, chain, chain_options);
  const double time_covariance_s = SecondsSince(t_cov);

  // 4. Each drive's outputs at the joint solution, with its part of the joint covariance.
  for (size_t i = 0; i < n_drives; ++i) {
    DriveSolve& ds = *solves[i];
    const StaticCovariance sc = DriveCovariance(cov, all_blocks, all_offset, drive_blocks[i]);
    // The outputs read the drive's own arrays: give them the shared values.
    Parameters& x = ds.x;
    x.misalignment = {x.Misalignment()[0], x.Misalignment()[1], x.Misalignment()[2]};
    x.tilt = {x.Tilt()[0], x.Tilt()[1]};
    x.lever = {x.Lever()[0], x.Lever()[1], x.Lever()[2]};
    x.time_offset = {x.TimeOffset()[0]};
    const SmootherRun& alone = out.drives[i].alone;
    ds.run = SmootherRun{};
    ds.run.result.method = "smoother";
    ds.run.result.noise_model = alone.result.noise_model;
    ds.run.summary = alone.summary;
    ds.run.summary.iterations = out.iterations;
    ds.run.summary.converged = out.converged;
    ds.run.summary.solver_report = solver_report;
    ds.run.summary.time_solve_s = time_solve_s;
    ds.run.summary.time_covariance_s = time_covariance_s;
    FinishDrive(&ds, &sc);
    out.drives[i].joint = std::move(ds.run);
  }

  // 5. The joint result and the agreement test.
  SummarizeJoint(o, j, &out);
  if (!cov.ok) out.result.warnings.push_back("joint calibration: no joint covariance (" + cov.message + ")");
  if (!out.converged) out.result.warnings.push_back("joint calibration: Ceres did not report convergence: " + solver_report);
  out.result.summary["time_solve_s"] = time_solve_s;
  out.result.summary["time_covariance_s"] = time_covariance_s;
  out.result.runtime_s = SecondsSince(t_start);
  out.result.summary["time_total_s"] = out.result.runtime_s;
  report(1.0);
  return out;
}

}  // namespace ldvcal
