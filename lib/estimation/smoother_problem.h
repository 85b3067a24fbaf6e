#pragma once
/// \file
/// The smoother's problem assembly (internal to lib/estimation): the node layout, the sensor
/// data of each node interval, the parameter blocks Ceres estimates, and the building of the
/// residual blocks from them (docs/smoother.md §2-§6). smoother.cpp runs the passes over it,
/// smoother_covariance.cpp computes the static parameters' covariance, smoother_outputs.cpp
/// reads the solution back. Frames as in the factors: e (ECEF) for the states, ENU per fix for
/// the DGPS residuals and the correlated DGPS error states.

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <array>
#include <chrono>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "ldvcal/estimation/ecef_state.h"
#include "ldvcal/estimation/gnss_factor.h"
#include "ldvcal/estimation/imu_factor.h"
#include "ldvcal/estimation/ldv_factor.h"
#include "ldvcal/estimation/preintegration.h"
#include "ldvcal/estimation/smoother.h"
#include "ldvcal/io/dataset.h"

namespace ldvcal::smoother {

using Clock = std::chrono::steady_clock;
inline double SecondsSince(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Times closer than this are the same instant (data are on a common time base, us resolution).
constexpr double kSameTime_s = 1e-7;

/// Which IMU samples are nodes.
struct NodeLayout {
  std::vector<size_t> imu_index;
  std::vector<double> time_s;
  double nominal_dt_s = 0.01;
};
NodeLayout MakeLayout(const std::vector<ImuSample>& imu, double interval_s);

/// Everything the factors of one node interval need from the sensor data. The preintegration
/// and the LDV sums are held once for the drive (PreintegrateAll: one block for all intervals)
/// and shared, not copied, with the interval's factors in every build; a rebuild or a joint
/// problem refers to them again, and a new PreintegrateAll (bias re-linearisation) makes a new
/// block, the old one living on while a problem still refers to it.
struct IntervalData {
  std::shared_ptr<const PreintegratedImu> imu;  // node k -> k+1 (a default one for the last node)
  std::shared_ptr<const LdvBeamSums> beam[2];   // frequency mode: beams 1, 2; speed mode: beam[0]
  // The interval's fixes, consecutive in Dataset::gnss from first_fix, and
  // GnssResidual::Displacement at each (what the preintegration to it gives, B_sg, B_sa only
  // where GnssScaleTermsModelled: displacements->scale), shared with the node's GnssNodeFactor:
  // one copy, not one here and one in the factor, and one block for the drive.
  struct Gnss {
    size_t first_fix = 0;
    std::shared_ptr<const GnssNodeDisplacements> displacements = std::make_shared<const GnssNodeDisplacements>();
    size_t Fix(size_t j) const { return first_fix + j; }  ///< fix j's index into Dataset::gnss
  } gnss;
};

struct SensorTimes {
  std::vector<double> gnss_s;  // the LDV rows' times are read from Dataset::ldv (no copy)
  double ldv_nominal_dt_s = 0.01;  // median spacing of the LDV rows
};
SensorTimes MakeSensorTimes(const Dataset& d);
/// Each fix's antenna position, ECEF (m), by index into Dataset::gnss: for the DGPS start. The
/// builds convert each fix as they use it (the same function on the same numbers), so that the
/// drive holds no copy of them (24 bytes a fix, 8.6 MB at 10 h; docs/results.md "Memory on long
/// drives (session 12)").
std::vector<Eigen::Vector3d> FixPositionsEcef(const Dataset& d);

bool InStatic(const AlignmentConfig& a, double t);
/// Whether t lies in one of the stops (sorted, disjoint), to within kSameTime_s.
bool InStops(const std::vector<StopInterval>& stops, double t);
/// The stops found in the data that carry static factors: DetectStops with
/// options.stop_detection where options.use_detected_stops, none otherwise.
std::vector<StopInterval> DetectedStops(const Dataset& d, const SmootherOptions& options);
/// Standing still at t: in dataset.yaml's alignment period or in one of the detected stops.
inline bool AtRest(const AlignmentConfig& a, const std::vector<StopInterval>& stops, double t) {
  return InStatic(a, t) || InStops(stops, t);
}

/// Whether the IMU scale factors are parameters: options.estimate_scale_factors and a declared
/// scale-factor sigma (> 0) of either sensor.
bool ScaleFactorsModelled(const SmootherOptions& o, const ImuConfig& imu);

/// The DGPS fixes' scale-factor terms B_sg s_g + B_sa s_a stay out of their model where the
/// terms' bound at the scale factors' prior 1-sigma is below this fraction of the smallest DGPS
/// sigma: what the fixes then leave unmodelled is an order below their noise even at the prior
/// (paper-sim, realistic: 2.5 cm at 1000 ppm, a twentieth of 0.42-0.5 m), while an RTK drive
/// (2.2 cm) keeps them (docs/smoother.md §5.4).
constexpr double kGnssScaleTermFraction = 0.1;

/// Whether the DGPS fixes carry the IMU scale factors' displacement terms (docs/smoother.md §5.4):
/// where the scale factors are modelled and GnssScaleDisplacementBound_m over the longest node
/// interval, at the prior 1-sigma of the scale factors (declared, or the loose one of unknown
/// ones) and the drive's largest measured specific force and rotation rate, reaches
/// kGnssScaleTermFraction of the smallest DGPS sigma. Below it the fixes' model leaves them out
/// (the IMU and LDV factors keep them): no per-fix B_sg, B_sa and no scale-factor columns in the
/// DGPS blocks.
bool GnssScaleTermsModelled(const Dataset& d, const NodeLayout& layout, const SmootherOptions& o);

/// Preintegrates every node interval at the biases (bg, ba) and collects its LDV sums and fixes
/// (their scale-factor terms where GnssScaleTermsModelled).
std::vector<IntervalData> PreintegrateAll(const Dataset& d, const NodeLayout& layout, const SensorTimes& times,
                                          const Eigen::Vector3d& bg, const Eigen::Vector3d& ba,
                                          const SmootherOptions& o);

/// The values Ceres estimates.
struct Parameters {
  std::vector<std::array<double, 4>> q;  // q_e_b [x, y, z, w]
  std::vector<std::array<double, 3>> v, p;
  std::vector<std::array<double, 3>> bg, ba;  // one entry (constant) or one per node
  /// The turn-on biases that the per-node ones wander about (bias_factor.h), where the bias of
  /// that sensor is a Gauss-Markov wander; unused otherwise.
  std::array<double, 3> bg_turn_on{}, ba_turn_on{};
  bool gyro_wander = false, accel_wander = false;
  /// The wander's 1-sigma (gyro rad/s, accelerometer m/s^2) and correlation time (s) the build
  /// uses: dataset.yaml's, or where it leaves the instability unknown the drive's estimate
  /// (smoother_bias_wander.h; *_wander_estimated).
  double gyro_wander_sigma = 0.0, accel_wander_sigma = 0.0;
  double wander_tau_s = 0.0;
  bool gyro_wander_estimated = false, accel_wander_estimated = false;
  /// The correlated (Gauss-Markov) DGPS error at each node, ENU, m; empty under the white model.
  std::vector<std::array<double, 3>> gnss_error;
  std::array<double, 3> misalignment{};       // heading, pitch, roll (rad)
  std::array<double, 2> tilt{};               // mean error, half difference (rad)
  std::array<double, 3> lever{};              // LDV lever arm in b (m)
  std::array<double, 1> time_offset{};        // LDV time offset tau_L (s)
  /// IMU scale-factor errors s_g, s_a (dimensionless, per body axis; preintegration.h), used
  /// where scale_factors (ScaleFactorsModelled).
  std::array<double, 3> sg{}, sa{};
  bool scale_factors = false;
  /// The 1-sigma of their zero-mean priors (dataset.yaml); 0: that sensor's block is held at 0.
  double sg_prior_sigma = 0.0, sa_prior_sigma = 0.0;
  /// A sensor whose scale factors dataset.yaml leaves unknown, with the loose prior sigma,
  /// until FinishDrive takes its Gauss-Newton step (smoother_scale_factors.h) and clears the
  /// flag. Held: its block is held at 0 in the solves (under the white DGPS model, the one solve
  /// of a white-noise drive); released into the solves once the DGPS model goes Gauss-Markov.
  bool sg_unknown = false, sa_unknown = false;
  bool sg_held = false, sa_held = false;
  /// The prior sigma above is the loose one of an unknown sensor (not dataset.yaml's).
  bool sg_prior_loose = false, sa_prior_loose = false;
  /// Joint calibration of several drives (joint_smoother.h): the LDV blocks this drive shares
  /// with the others, held by the joint problem's owner; null: this drive's own arrays above.
  struct SharedLdvBlocks {
    double* misalignment = nullptr;
    double* tilt = nullptr;
    double* lever = nullptr;
    double* time_offset = nullptr;
  } shared;
  /// The LDV blocks the factors use: the shared ones where set, else this drive's own.
  double* Misalignment() { return shared.misalignment != nullptr ? shared.misalignment : misalignment.data(); }
  double* Tilt() { return shared.tilt != nullptr ? shared.tilt : tilt.data(); }
  double* Lever() { return shared.lever != nullptr ? shared.lever : lever.data(); }
  double* TimeOffset() { return shared.time_offset != nullptr ? shared.time_offset : time_offset.data(); }
  double* Bg(size_t k) { return bg.size() == 1 ? bg[0].data() : bg[k].data(); }
  double* Ba(size_t k) { return ba.size() == 1 ? ba[0].data() : ba[k].data(); }
  /// The drive's static gyro / accelerometer bias block (the constant bias, or the turn-on
  /// bias of a wander), nullptr under the random walk.
  const double* GyroStatic() const {
    return gyro_wander ? bg_turn_on.data() : bg.size() == 1 ? bg[0].data() : nullptr;
  }
  const double* AccelStatic() const {
    return accel_wander ? ba_turn_on.data() : ba.size() == 1 ? ba[0].data() : nullptr;
  }
};

inline Eigen::Vector3d Vec(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }
EcefNavState NodeState(const Parameters& x, const Eigen::Vector3d& origin, size_t k, double t);

/// The DGPS error model of one build: white only, or white plus a first-order Gauss-Markov
/// process per ENU axis carried by error states at the nodes (gauss_markov.h).
struct GnssNoiseModel {
  bool markov = false;
  Eigen::Vector3d markov_sigma_enu_m = Eigen::Vector3d::Zero();
  double markov_tau_s = 60.0;
  /// The white part's 1-sigma at the median total sigma of gnss.csv, ENU, m, where estimated
  /// (each fix's then scales with its own total); empty: the total less the Gauss-Markov part.
  std::optional<Eigen::Vector3d> white_sigma_at_median_enu_m;
  Eigen::Vector3d median_total_sigma_enu_m = Eigen::Vector3d::Ones();
  /// Per fix: the white 1-sigma each fix is whitened with (plus what the bridge leaves), ENU, m.
  /// Shared with the DGPS factors built on it (GnssErrorTerms), which read it and 1/sigma from
  /// here instead of keeping copies; SetGnssWhitening makes a new vector, never changes one.
  std::shared_ptr<const std::vector<Eigen::Vector3d>> white_sigma_enu_m;
};

/// One assembled problem and what is needed to read its residuals back.
struct BuiltProblem {
  /// Shared by the drives of a joint calibration (joint_smoother.h), one per drive otherwise.
  std::shared_ptr<ceres::Problem> problem;
  struct Imu { ceres::ResidualBlockId id; const ImuFactor* factor; std::vector<double*> blocks; };
  struct Ldv { ceres::ResidualBlockId id; double sigma_mean[3]; int n_res; size_t node; };  // sigma 0: unused
  // One residual block per node with all its fixes (GnssNodeFactor, compressed rows).
  struct Gnss {
    ceres::ResidualBlockId id;
    const GnssNodeFactor* factor;
    std::vector<double*> blocks;           // node k's 5 blocks (+ the error states of k, k + 1)
    std::vector<size_t> fixes;             // indices into Dataset::gnss, in the factor's order
    /// The white sigma fix f is whitened with (m, ENU): the noise model's where the correlated
    /// error is modelled (the factor's, the one it was built with), else the fix's own total.
    const Eigen::Vector3d& WhiteSigma(size_t f, const Dataset& d) const {
      return factor->num_error_blocks() > 0 ? factor->white_sigma_enu_m(f) : d.gnss[fixes[f]].sigma_enu_m;
    }
  };
  std::vector<Imu> imu;
  std::vector<Ldv> ldv;
  std::vector<Gnss> gnss;
  int gnss_fixes = 0;
  int ldv_epochs = 0;
  int zero_velocity_factors = 0;  // static factors (alignment period and detected stops)
  int zero_rotation_factors = 0;
};

struct Context {
  const Dataset& d;
  const SmootherOptions& options;
  const NodeLayout& layout;
  Eigen::Vector3d origin;
  GnssNoiseModel gnss_model;
  double sigma_f_hz = 1.0;
  /// Stops found in the data (DetectedStops); the static factors go there as in the
  /// alignment period. Empty: the alignment period only.
  std::vector<StopInterval> detected_stops = {};
};

/// An empty problem as the smoother's builds use it: manifolds and losses owned by the caller
/// (PassState), fast removal off (only DropRejectedFixes removes, a few blocks per pass).
std::shared_ptr<ceres::Problem> NewSmootherProblem();

/// The white sigma of every fix under c->gnss_model, into its white_sigma_enu_m where the model
/// is Gauss-Markov (a white model whitens each fix with its own total sigma). The whitening
/// itself, diag(1 / sigma) C_n_e, is made per fix by each build (BuildProblem), not kept.
void SetGnssWhitening(Context* c);

/// Builds the whole problem at the current values of *x (gravitation at the node positions),
/// into `into` where given (a joint calibration's one problem for all drives), else a new one.
BuiltProblem BuildProblem(const Context& c, const std::vector<IntervalData>& intervals,
                          const std::vector<bool>& rejected, Parameters* x, ceres::Manifold* so3,
                          ceres::LossFunction* gnss_loss, std::vector<std::unique_ptr<ceres::Manifold>>* manifolds,
                          std::shared_ptr<ceres::Problem> into = nullptr);

/// Removes newly rejected DGPS fixes from an assembled problem: each node block that lost a fix
/// is replaced by one without it (dropped if none is left). The other factors, their
/// linearisation and the problem's structure stay, so only the outlier pass is redone.
void DropRejectedFixes(const std::vector<bool>& rejected, ceres::LossFunction* gnss_loss, BuiltProblem* b);

}  // namespace ldvcal::smoother
