// The Monte Carlo driver: reference values of the 14-state methods, option checks, identical
// results for any number of threads, the smoother's sigma against its spread over seeds, the
// dataset hook and failure records, the statistics of hand-made records and the reports.
#include "ldvcal/evaluation/monte_carlo.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "evaluation_test_util.h"
#include "ldvcal/core/error.h"
#include "ldvcal/core/units.h"
#include "ldvcal/evaluation/report.h"
#include "ldvcal/math/rotation.h"

namespace ldvcal::evaluation {
namespace {

using testing::ShortPaperSim;

TEST(ReferenceValues, SmootherIsTheTruthAnd14StateMethodsSeeTheHorizontalProjection) {
  const std::map<std::string, double> truth = {{"heading_misalignment_deg", 1.0},
                                               {"pitch_misalignment_deg", 0.5},
                                               {"roll_misalignment_deg", 0.3},
                                               {"tilt_error_deg", 1.0}};
  const double design = 70.0 * kDegToRad;
  const auto s = ReferenceValues(Method::kSmoother, truth, design);
  EXPECT_EQ(s.at("heading_misalignment_deg"), 1.0);
  EXPECT_EQ(s.at("tilt_error_deg"), 1.0);
  EXPECT_EQ(s.at("ldv_time_offset_s"), 0.0);  // missing keys are 0
  // Independent check of the heading from the mount's rotation (SPEC §2: C_b_m = Rz Rx Ry).
  const Eigen::Matrix3d C_b_m = DcmFromEuler({0.3 * kDegToRad, 0.5 * kDegToRad, 1.0 * kDegToRad});
  // No side slip: the (level) vehicle's velocity is horizontal and has no X_m component, so it
  // points along e_z x x_m, at atan2(x_m.y, x_m.x) counter-clockwise from the IMU's Y axis.
  const Eigen::Vector3d x_m_b = C_b_m * Eigen::Vector3d::UnitX();
  const double heading_from_x = std::atan2(x_m_b.y(), x_m_b.x()) * kRadToDeg;
  for (Method m : {Method::kKalman, Method::kKalmanVelocityDifference, Method::kFixedPoint}) {
    const auto r = ReferenceValues(m, truth, design);
    EXPECT_NEAR(r.at("heading_misalignment_deg"), heading_from_x, 1e-9) << MethodName(m);
    EXPECT_NEAR(r.at("heading_misalignment_deg") - 1.0, 0.00262, 1e-5);  // docs/results.md
    EXPECT_NEAR(r.at("tilt_error_deg") - 1.0, 0.00075, 1e-5);
    EXPECT_EQ(r.at("pitch_misalignment_deg"), 0.5);
  }
  // Without pitch misalignment the 14-state model is exact.
  const auto exact = ReferenceValues(Method::kKalman, {{"heading_misalignment_deg", 2.0}, {"tilt_error_deg", -1.0},
                                                       {"roll_misalignment_deg", 3.0}},
                                     design);
  EXPECT_NEAR(exact.at("heading_misalignment_deg"), 2.0, 1e-12);
  EXPECT_NEAR(exact.at("tilt_error_deg"), -1.0, 1e-12);
}

TEST(MonteCarloOptions, MethodListsAndBadValues) {
  const std::vector<Method> m = ParseMethodList("smoother,kf,kf-veldiff,fixed-point");
  ASSERT_EQ(m.size(), 4u);
  EXPECT_EQ(m[2], Method::kKalmanVelocityDifference);
  EXPECT_THROW(ParseMethodList("smoother,ekf"), InputError);
  EXPECT_THROW(ParseMethodList("kf,kf"), InputError);
  EXPECT_THROW(ParseMethodList(""), InputError);
  MonteCarloOptions o;
  std::string why;
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.runs = 0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("runs"), std::string::npos);
  o = MonteCarloOptions();
  o.threads = 0;
  EXPECT_FALSE(o.IsValid(&why));
  o = MonteCarloOptions();
  o.methods = {Method::kKalman, Method::kKalman};
  EXPECT_FALSE(o.IsValid(&why));
  o = MonteCarloOptions();
  o.smoother.node_interval_s = -1.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("smoother"), std::string::npos);
  EXPECT_THROW(RunMonteCarlo(ShortPaperSim(), o), InputError);
}

// Where two records of one seed and method part, for a failure message: the estimates'
// difference in sigmas and the summary entries that differ (iterations, solves, costs, rejected
// fixes, the noise model's values; the times left out, they always differ).
std::string WhereTheyPart(const MethodRunRecord& a, const MethodRunRecord& b) {
  std::ostringstream out;
  out.precision(17);
  out << "\n  seed " << a.seed << " " << MethodName(a.method) << ":";
  for (std::size_t k = 0; k < a.parameters.size() && k < b.parameters.size(); ++k) {
    const ParameterRecord &p = a.parameters[k], &q = b.parameters[k];
    if (p.estimate != q.estimate) {
      out << "\n    " << p.name << " " << p.estimate << " vs " << q.estimate << " ("
          << (q.estimate - p.estimate) / p.sigma << " sigma)";
    }
  }
  for (const auto& [key, value] : a.summary) {
    if (key.rfind("time_", 0) == 0) continue;
    const auto it = b.summary.find(key);
    if (it == b.summary.end()) {
      out << "\n    summary " << key << " only in the first";
    } else if (!(it->second == value) && !(std::isnan(value) && std::isnan(it->second))) {
      out << "\n    summary " << key << " " << value << " vs " << it->second;
    }
  }
  return out.str();
}

// Expects the records of two Monte Carlo runs of the same seeds to be the same: the estimates
// bit for bit, the sigmas to rounding.
void ExpectSameRecords(const MonteCarloResult& one, const MonteCarloResult& two, const std::string& what) {
  SCOPED_TRACE(what);
  ASSERT_EQ(one.runs.size(), two.runs.size());
  for (std::size_t i = 0; i < one.runs.size(); ++i) {
    const MethodRunRecord &a = one.runs[i], &b = two.runs[i];
    EXPECT_EQ(a.seed, b.seed);
    EXPECT_EQ(a.method, b.method);
    ASSERT_TRUE(a.ok) << a.failure;
    ASSERT_TRUE(b.ok) << b.failure;
    ASSERT_EQ(a.parameters.size(), b.parameters.size());
    bool same = true;
    for (std::size_t k = 0; k < a.parameters.size(); ++k) {
      EXPECT_EQ(a.parameters[k].estimate, b.parameters[k].estimate) << a.parameters[k].name;  // bit for bit
      same = same && a.parameters[k].estimate == b.parameters[k].estimate;
      // The smoother's sigma comes from the chain elimination (smoother.covariance_algorithm's
      // default), in time order: bit for bit in every run measured (session 9). Rounding is
      // allowed for ceres::Covariance, its fallback where the problem is not a chain, whose
      // sparse QR orders the parameter blocks by address (1e-14 relative, measured when it was
      // the default).
      EXPECT_NEAR(a.parameters[k].sigma, b.parameters[k].sigma, 1e-10 * a.parameters[k].sigma)
          << a.parameters[k].name;
    }
    EXPECT_NEAR(a.joint_nees, b.joint_nees, 1e-8 * a.joint_nees);
    if (!same) ADD_FAILURE() << "the runs part:" << WhereTheyPart(a, b);
  }
}

// The records depend neither on the number of workers (runs one after the other on this thread,
// or two at a time, each on a worker) nor on where the heap puts the parameter blocks: a third
// pass, after blocks of many sizes were allocated and every other one freed on this thread
// (whose arena the one-thread pass uses), must give the same bits. Ceres keeps its parameter
// blocks in maps and sets keyed by address (ProblemImpl::parameter_map, ParameterBlockOrdering's
// std::set<double*>), but the solve orders the columns by the problem's insertion order (one
// ordering group: AMD on the program's block structure) and the chain covariance by the chain's
// (its maps keyed by address are only looked up); only ceres::Covariance's fallback problem takes
// its blocks in address order. The smoother of each run has num_threads = 1 (monte_carlo.cpp):
// its filter runs before the solve, on the same thread, not beside it.
TEST(MonteCarlo, ResultsDoNotDependOnTheNumberOfThreads) {
  MonteCarloOptions o;
  o.runs = 2;
  o.first_seed = 11;
  o.methods = {Method::kSmoother, Method::kKalman};
  o.threads = 1;
  const sim::Scenario scenario = ShortPaperSim();
  const MonteCarloResult one = RunMonteCarlo(scenario, o);
  o.threads = 2;
  const MonteCarloResult two = RunMonteCarlo(scenario, o);
  ASSERT_EQ(one.runs.size(), 4u);
  ASSERT_EQ(two.runs.size(), 4u);
  for (std::size_t i = 0; i < one.runs.size(); ++i) EXPECT_EQ(one.runs[i].seed, 11u + i / 2);
  ExpectSameRecords(one, two, "threads 1 and 2");

  // Stir the heap: 400 blocks from 16 B to 256 KiB (above glibc's initial mmap threshold of
  // 128 KiB too), every other one freed, the rest held through the third pass.
  constexpr std::size_t kBlocks = 400, kMaxBlock_bytes = 256 * 1024;
  std::vector<std::vector<char>> held;
  std::uint32_t lcg = 12345u;  // Numerical Recipes' LCG: fixed sizes, no library dependence
  for (std::size_t j = 0; j < kBlocks; ++j) {
    lcg = 1664525u * lcg + 1013904223u;
    held.emplace_back(16 + (lcg >> 8) % kMaxBlock_bytes, '\0');
  }
  for (std::size_t j = 0; j < held.size(); j += 2) std::vector<char>().swap(held[j]);
  o.threads = 1;
  const MonteCarloResult stirred = RunMonteCarlo(scenario, o);
  ExpectSameRecords(one, stirred, "before and after stirring the heap");

  // Different seeds give different errors (the seeds really change the data).
  EXPECT_NE(one.runs[0].parameters[0].estimate, one.runs[2].parameters[0].estimate);
}

// The smoother's reported sigma describes its errors over seeds: the joint NEES of (heading,
// pitch, tilt) over 10 seeds lies in its 95 % chi-square band, and the progress reaches 1.
TEST(MonteCarlo, SmootherSigmaDescribesItsSpreadOnAShortDrive) {
  MonteCarloOptions o;
  o.runs = 10;
  o.methods = {Method::kSmoother};
  o.threads = 2;
  double last = 0.0;
  int calls = 0;
  const MonteCarloResult r = RunMonteCarlo(ShortPaperSim(), o, [&](double f) {
    EXPECT_GE(f, last);
    last = f;
    ++calls;
  });
  EXPECT_EQ(calls, 10);
  EXPECT_DOUBLE_EQ(last, 1.0);
  ASSERT_EQ(r.methods.size(), 1u);
  const MethodStatistics& m = r.methods[0];
  EXPECT_EQ(m.runs_ok, 10);
  EXPECT_EQ(m.joint.dimension, 3);
  EXPECT_TRUE(m.joint.Consistent()) << "joint NEES " << m.joint.mean << " band [" << m.joint.bounds_95.lower << ", "
                                    << m.joint.bounds_95.upper << "]";
  for (const ParameterStatistics& p : r.parameters) {
    EXPECT_EQ(p.errors.runs, 10) << p.parameter;
    EXPECT_TRUE(p.errors.NeesConsistent()) << p.parameter << " NEES " << p.errors.nees;
    EXPECT_EQ(p.reference, p.truth);
  }
}

TEST(MonteCarlo, DatasetHookSeesEverySeedAndFailuresAreRecorded) {
  MonteCarloOptions o;
  o.runs = 3;
  o.first_seed = 5;
  o.methods = {Method::kSmoother, Method::kKalman};
  o.threads = 2;
  std::mutex mutex;
  std::set<std::uint64_t> seen;
  o.modify_dataset = [&](std::uint64_t seed, Dataset* d) {
    std::lock_guard<std::mutex> lock(mutex);
    seen.insert(seed);
    if (seed == 6) d->gnss.clear();  // both methods need DGPS: they throw InputError
  };
  const MonteCarloResult r = RunMonteCarlo(ShortPaperSim(), o);
  EXPECT_EQ(seen, (std::set<std::uint64_t>{5, 6, 7}));
  for (const MethodRunRecord& rec : r.runs) {
    EXPECT_EQ(rec.ok, rec.seed != 6) << rec.seed << " " << MethodName(rec.method);
    if (!rec.ok) {
      EXPECT_FALSE(rec.failure.empty());
      EXPECT_TRUE(rec.parameters.empty());
    }
  }
  for (const MethodStatistics& m : r.methods) {
    EXPECT_EQ(m.runs_ok, 2);
    EXPECT_EQ(m.runs_failed, 1);
  }
  const nlohmann::json j = nlohmann::json::parse(SummaryJson(r, "test"));
  EXPECT_EQ(j["methods"][0]["failures"][0]["seed"], 6);
}

// Summarize on hand-made records: references, exclusions and the CSV/JSON/Markdown reports.
TEST(MonteCarlo, SummaryOfHandMadeRecordsAndReports) {
  MonteCarloResult r;
  r.scenario = "hand";
  r.options.runs = 3;
  r.options.methods = {Method::kKalman};
  auto record = [](std::uint64_t seed, double estimate, double sigma, bool observable) {
    MethodRunRecord rec;
    rec.seed = seed;
    rec.method = Method::kKalman;
    ParameterRecord p;
    p.name = "heading_misalignment_deg";
    p.estimate = estimate;
    p.sigma = sigma;
    p.truth = 1.0;
    p.reference = 1.1;
    p.observable = observable;
    rec.parameters.push_back(p);
    rec.joint_nees = std::pow((estimate - 1.1) / sigma, 2);
    rec.joint_dimension = observable ? 1 : 0;
    return rec;
  };
  r.runs = {record(1, 1.2, 0.1, true), record(2, 1.0, 0.1, true), record(3, 5.0, 0.1, false)};
  Summarize(&r);
  ASSERT_EQ(r.parameters.size(), 1u);
  const ParameterStatistics& p = r.parameters[0];
  EXPECT_EQ(p.errors.runs, 2);
  EXPECT_EQ(p.excluded_runs, 1);
  EXPECT_NEAR(p.errors.mean_error, 0.0, 1e-12);      // +0.1 and -0.1 about the reference
  EXPECT_NEAR(p.truth_mean_error, 0.1, 1e-12);       // against the truth
  EXPECT_NEAR(p.errors.nees, 1.0, 1e-12);
  EXPECT_NEAR(r.methods[0].joint.mean, 1.0, 1e-12);
  EXPECT_EQ(r.methods[0].joint.runs, 2);

  const std::string runs = RunsCsv(r);
  std::istringstream lines(runs);
  std::string line;
  int rows = 0;
  while (std::getline(lines, line)) rows += !line.empty() && line[0] != '#';
  EXPECT_EQ(rows, 1 + 3);  // header + one row per record
  EXPECT_NE(runs.find("3,kf,heading_misalignment_deg,5,0.1,1,1.1,3.9,0"), std::string::npos) << runs;
  const nlohmann::json j = nlohmann::json::parse(SummaryJson(r, "cmd"));
  EXPECT_EQ(j["command"], "cmd");
  EXPECT_EQ(j["parameters"][0]["runs"], 2);
  EXPECT_NEAR(j["parameters"][0]["truth_mean_error"].get<double>(), 0.1, 1e-9);
  EXPECT_TRUE(j["parameters"][0]["crlb_sigma"].is_null());
  const std::string md = SummaryMarkdown(r, "cmd");
  EXPECT_NE(md.find("| kf | heading_misalignment_deg | 2 (+1 unobs.) |"), std::string::npos) << md;
  EXPECT_EQ(md.find("CRLB σ |"), std::string::npos);  // no bound attached: no columns
  EXPECT_NE(SummaryCsv(r).find("kf,heading_misalignment_deg,2,1,1,1.1,"), std::string::npos);
  EXPECT_EQ(md.find("noise-model value"), std::string::npos);  // no run carries one: no table
}

// The noise-model values a run used travel in its summary (MakeRecord) and come out per run in
// noise_model.csv and as mean / spread / mean sigma in summary.md.
TEST(MonteCarloReport, NoiseModelValuesPerRunAndOverTheRuns) {
  MonteCarloResult r;
  r.scenario = "s";
  for (std::uint64_t seed : {1u, 2u}) {
    MethodRunRecord rec;
    rec.seed = seed;
    rec.method = Method::kSmoother;
    rec.summary[kNoiseModelPrefix + "gnss_markov_tau_s"] = seed == 1 ? 50.0 : 70.0;
    rec.summary[kNoiseModelPrefix + "gnss_markov_tau_s" + kNoiseModelSigmaSuffix] = seed == 1 ? 8.0 : 12.0;
    rec.summary[kNoiseModelPrefix + "bias_correlation_s"] = 3600.0;  // given: no sigma
    rec.summary["iterations"] = 7.0;                                 // not a noise-model value
    r.runs.push_back(rec);
  }
  const std::string csv = NoiseModelCsv(r);
  EXPECT_NE(csv.find("\n1,smoother,gnss_markov_tau_s,50,8\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\n2,smoother,bias_correlation_s,3600,nan\n"), std::string::npos) << csv;
  EXPECT_EQ(csv.find("iterations"), std::string::npos);
  EXPECT_EQ(csv.find(".sigma"), std::string::npos);
  const std::string md = SummaryMarkdown(r, "");
  // mean 60, spread sqrt(((50-60)^2 + (70-60)^2) / 1) = 14.1, mean sigma 10.
  EXPECT_NE(md.find("| smoother | gnss_markov_tau_s | 2 | 60 | 14.1 | 10 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| smoother | bias_correlation_s | 2 | 3.6e+03 | 0 | – |"), std::string::npos) << md;
}

}  // namespace
}  // namespace ldvcal::evaluation
