// Coverage: duration, rate, gaps of each sensor file and its overlap with the IMU data.

#include <algorithm>
#include <cmath>

#include "checks.h"
#include "ldvcal/inspection/thresholds.h"

namespace ldvcal::inspection {
namespace {

struct Span {
  double begin_s = 0.0, end_s = 0.0;
  int gaps = 0;
  double longest_gap_s = 0.0;
};

template <typename Sample>
Span SpanOf(const std::vector<Sample>& samples, double period_s) {
  Span s;
  if (samples.empty()) return s;
  s.begin_s = samples.front().time_s;
  s.end_s = samples.back().time_s;
  if (!std::isfinite(period_s)) return s;
  for (size_t i = 1; i < samples.size(); ++i) {
    const double dt = samples[i].time_s - samples[i - 1].time_s;
    if (dt > kGapFactor * period_s) {
      ++s.gaps;
      s.longest_gap_s = std::max(s.longest_gap_s, dt);
    }
  }
  return s;
}

double Overlap(const Span& a, const Span& b) { return std::max(0.0, std::min(a.end_s, b.end_s) - std::max(a.begin_s, b.begin_s)); }

std::string Describe(size_t rows, double period_s, const Span& s) {
  return Format("%zu rows, %.4g Hz, %.3f-%.3f s (%.1f s), %d gaps%s", rows, 1.0 / period_s, s.begin_s, s.end_s,
                s.end_s - s.begin_s, s.gaps, s.gaps > 0 ? Format(", longest %.3g s", s.longest_gap_s).c_str() : "");
}

}  // namespace

void CheckCoverage(const Context& c, std::vector<CheckResult>* out) {
  const Dataset& d = *c.dataset;
  const Span imu = SpanOf(d.imu, c.imu_period_s);
  const double imu_span_s = std::max(imu.end_s - imu.begin_s, 1e-9);
  {
    const double rate_hz = 1.0 / c.imu_period_s;
    std::vector<CheckValue> values = {{"rows", static_cast<double>(d.imu.size()), "-"},
                                      {"rate", rate_hz, "Hz"},
                                      {"duration", imu_span_s, "s"},
                                      {"gaps", static_cast<double>(imu.gaps), "-"},
                                      {"longest_gap", imu.longest_gap_s, "s"}};
    const std::string text = Describe(d.imu.size(), c.imu_period_s, imu);
    if (!std::isfinite(rate_hz) || rate_hz < kMinImuRate_hz || rate_hz > kMaxImuRate_hz) {
      out->push_back(Make("imu_coverage", CheckStatus::kError, c.files.imu,
                          text + Format(": no strapdown IMU samples at %.4g Hz: time_s not in seconds?", rate_hz),
                          values));
    } else if (imu.longest_gap_s > kMaxImuGap_s) {
      out->push_back(Make("imu_coverage", CheckStatus::kWarning, c.files.imu,
                          text + ": increments missing in the gaps (rows lost by the logger?)", values));
    } else {
      out->push_back(Make("imu_coverage", CheckStatus::kOk, c.files.imu, text, values));
    }
  }
  {
    const Span ldv = SpanOf(d.ldv.samples, c.ldv_period_s);
    const double share = Overlap(ldv, imu) / imu_span_s;
    std::vector<CheckValue> values = {{"rows", static_cast<double>(d.ldv.samples.size()), "-"},
                                      {"rate", 1.0 / c.ldv_period_s, "Hz"},
                                      {"imu_span_covered", share, "-"},
                                      {"gaps", static_cast<double>(ldv.gaps), "-"},
                                      {"longest_gap", ldv.longest_gap_s, "s"}};
    const std::string text = Describe(d.ldv.samples.size(), c.ldv_period_s, ldv) +
                             Format(", %.1f %% of the IMU span", 100.0 * share);
    const CheckStatus status = share < kMinCoverageFraction ? CheckStatus::kWarning : CheckStatus::kOk;
    out->push_back(Make("ldv_coverage", status, c.files.ldv,
                        text + (status == CheckStatus::kOk ? "" : ": part of the drive has no LDV"), values));
  }
  {
    const Span gnss = SpanOf(d.gnss, c.gnss_period_s);
    const double share = Overlap(gnss, imu) / imu_span_s;
    std::vector<CheckValue> values = {{"rows", static_cast<double>(d.gnss.size()), "-"},
                                      {"rate", 1.0 / c.gnss_period_s, "Hz"},
                                      {"imu_span_covered", share, "-"},
                                      {"gaps", static_cast<double>(gnss.gaps), "-"},
                                      {"longest_gap", gnss.longest_gap_s, "s"}};
    std::string text = Describe(d.gnss.size(), c.gnss_period_s, gnss) +
                       Format(", %.1f %% of the IMU span", 100.0 * share);
    CheckStatus status = CheckStatus::kOk;
    if (share < kMinCoverageFraction) {
      status = CheckStatus::kWarning;
      text += ": part of the drive has no DGPS reference";
    } else if (gnss.longest_gap_s > kMaxGnssGap_s) {
      status = CheckStatus::kWarning;
      text += Format(": a DGPS outage of %.0f s (the calibration bridges it on the INS alone)", gnss.longest_gap_s);
    }
    out->push_back(Make("gnss_coverage", status, c.files.gnss, text, values));
  }
}

}  // namespace ldvcal::inspection
