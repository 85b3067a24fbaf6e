// dataset.yaml's alignment window against the data: the LDV and DGPS must show a standing
// vehicle in it (unit-independent, so it runs before the at-rest checks), and the stops the
// detector finds in the IMU and LDV data (ins/stop_detection.h) must cover it.

#include <algorithm>
#include <cmath>

#include "checks.h"
#include "ldvcal/inspection/thresholds.h"
#include "ldvcal/ins/stop_detection.h"

namespace ldvcal::inspection {
namespace {

// The DGPS antenna "moves" within the window when the median positions of its first and last
// quarters differ by more than this multiple of the median horizontal sigma plus this, m (a
// time-correlated DGPS error wanders by about its sigma in minutes).
constexpr double kStaticDisplacementSigmas = 5.0;
constexpr double kStaticDisplacementSlack_m = 1.0;

}  // namespace

void CheckStaticWindowMotion(const Context& c, std::vector<CheckResult>* out) {
  const Dataset& d = *c.dataset;
  const AlignmentConfig& a = d.config.alignment;
  const std::string window = Format("alignment window %.1f-%.1f s", a.static_start_s, a.static_end_s);
  std::vector<CheckValue> values = {{"ldv_signal_fraction", c.window_ldv_signal_fraction, "-"}};
  if (c.window_ldv_signal_fraction > kMaxStaticLdvSignalFraction) {
    out->push_back(Make("static_window_motion", CheckStatus::kError, c.files.dataset_yaml,
                        window + Format(", but %s has a Doppler signal in %.0f %% of it, from %.1f s: the vehicle "
                                        "moves (alignment.static_end_s too late?)",
                                        c.files.ldv.c_str(), 100.0 * c.window_ldv_signal_fraction,
                                        c.first_ldv_signal_in_window_s),
                        values));
    return;
  }
  std::vector<size_t> fixes;
  for (size_t j = 0; j < d.gnss.size(); ++j) {
    if (d.gnss[j].time_s >= a.static_start_s && d.gnss[j].time_s <= a.static_end_s) fixes.push_back(j);
  }
  double moved_m = 0.0, allowed_m = 0.0;
  if (fixes.size() >= 8) {
    const size_t quarter = fixes.size() / 4;
    auto median_of = [&](size_t from, size_t to) {
      Eigen::Vector3d m;
      for (int axis = 0; axis < 2; ++axis) {
        std::vector<double> v;
        for (size_t i = from; i < to; ++i) v.push_back(c.gnss_enu_m[fixes[i]][axis]);
        m[axis] = Median(std::move(v));
      }
      m.z() = 0.0;
      return m;
    };
    std::vector<double> sigma;
    for (size_t j : fixes) sigma.push_back(d.gnss[j].sigma_enu_m.head<2>().norm());
    moved_m = (median_of(0, quarter) - median_of(fixes.size() - quarter, fixes.size())).norm();
    allowed_m = kStaticDisplacementSigmas * Median(sigma) + kStaticDisplacementSlack_m;
  }
  values.push_back({"gnss_displacement", moved_m, "m"});
  values.push_back({"gnss_displacement_allowed", allowed_m, "m"});
  if (moved_m > allowed_m) {
    out->push_back(Make("static_window_motion", CheckStatus::kError, c.files.dataset_yaml,
                        window + Format(", but the DGPS antenna (%s) moves %.1f m within it (allowed %.1f m): the "
                                        "vehicle is not standing (alignment.static_* wrong?)",
                                        c.files.gnss.c_str(), moved_m, allowed_m),
                        values));
    return;
  }
  out->push_back(Make("static_window_motion", CheckStatus::kOk, c.files.dataset_yaml,
                      window + Format(": LDV without signal (%.1f %% of its rows), DGPS still (%.2f m)",
                                      100.0 * c.window_ldv_signal_fraction, moved_m),
                      values));
}

void CheckStopsAgainstWindow(const Context& c, std::vector<CheckResult>* out) {
  const Dataset& d = *c.dataset;
  const std::vector<StopInterval> stops = DetectStops(d);
  const AlignmentConfig& a = d.config.alignment;
  const double start = std::max(a.static_start_s, d.imu.front().time_s);
  const double end = std::min(a.static_end_s, d.imu.back().time_s);
  double covered = 0.0, standing = 0.0;
  std::string list;
  for (size_t i = 0; i < stops.size(); ++i) {
    const StopInterval& s = stops[i];
    standing += s.end_s - s.start_s;
    covered += std::max(0.0, std::min(end, s.end_s) - std::max(start, s.start_s));
    if (i < 4) list += Format("%s%.1f-%.1f s", i == 0 ? "" : ", ", s.start_s, s.end_s);
  }
  if (stops.size() > 4) list += Format(", ... (%zu in all)", stops.size());
  const double share = end > start ? covered / (end - start) : 0.0;
  std::vector<CheckValue> values = {{"stops", static_cast<double>(stops.size()), "-"},
                                    {"standing_time", standing, "s"},
                                    {"alignment_window_covered", share, "-"}};
  const std::string found = stops.empty() ? std::string("no stop found in the data")
                                          : Format("%zu stop%s found in the data (%.0f s standing: %s)", stops.size(), stops.size() == 1 ? "" : "s",
                                                   standing, list.c_str());
  if (end <= start) {
    out->push_back(Make("static_periods", CheckStatus::kOk, c.files.dataset_yaml,
                        found + ": the alignment window holds no IMU data (compared: not determinable)", values));
  } else if (share >= kMinStaticCoverage) {
    out->push_back(Make("static_periods", CheckStatus::kOk, c.files.dataset_yaml,
                        found + Format("; they cover %.1f %% of the alignment window %.1f-%.1f s", 100.0 * share,
                                       a.static_start_s, a.static_end_s),
                        values));
  } else {
    out->push_back(Make("static_periods", CheckStatus::kWarning, c.files.dataset_yaml,
                        found + Format("; they cover only %.1f %% of the alignment window %.1f-%.1f s: the window "
                                       "is not a stop in the IMU data (motion, or IMU data not those of a standing "
                                       "vehicle)?",
                                       100.0 * share, a.static_start_s, a.static_end_s),
                        values));
  }
}

}  // namespace ldvcal::inspection
