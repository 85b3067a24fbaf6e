// Monte Carlo of the batch smoother against the paper's filter (method A) on paper-sim, a thin
// front end of ldvcal::evaluation::RunMonteCarlo (the same as `ldvcal montecarlo --scenario
// paper-sim --methods smoother,kf`, plus the options below): per-run errors on stdout, then the
// statistics table of docs/evaluation.md. Usage:
//   smoother_monte_carlo [--seeds N] [--node-interval S] [--no-kf] [--outliers N] [--threads T]
// --outliers N moves N DGPS fixes per drive 20 m north (40 sigma), spread evenly after the
// static period, before either method sees the data.
#include <cstdio>
#include <string>

#include "ldvcal/evaluation/monte_carlo.h"
#include "ldvcal/evaluation/report.h"
#include "ldvcal/sim/scenario.h"

int main(int argc, char** argv) {
  using namespace ldvcal::evaluation;
  MonteCarloOptions options;
  options.methods = {Method::kSmoother, Method::kKalman};
  int outliers = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--seeds" && i + 1 < argc) options.runs = std::stoi(argv[++i]);
    else if (a == "--node-interval" && i + 1 < argc) options.smoother.node_interval_s = std::stod(argv[++i]);
    else if (a == "--no-kf") options.methods = {Method::kSmoother};
    else if (a == "--outliers" && i + 1 < argc) outliers = std::stoi(argv[++i]);
    else if (a == "--threads" && i + 1 < argc) options.threads = std::stoi(argv[++i]);
    else {
      std::fprintf(stderr,
                   "usage: smoother_monte_carlo [--seeds N] [--node-interval S] [--no-kf] [--outliers N] [--threads T]\n");
      return 2;
    }
  }
  if (outliers > 0) {
    options.modify_dataset = [outliers](std::uint64_t, ldvcal::Dataset* d) {
      size_t first = 0;
      while (first < d->gnss.size() && d->gnss[first].time_s < d->config.alignment.static_end_s) ++first;
      const size_t step = (d->gnss.size() - first) / (outliers + 1);
      // 20 m north: d(lat) = 20 m / (meridian radius + h), ~ 20 / 6.37e6 rad.
      for (int k = 1; k <= outliers; ++k) d->gnss[first + k * step].lat_rad += 20.0 / 6.37e6;
    };
  }
  const MonteCarloResult result = RunMonteCarlo(ldvcal::sim::LoadScenario("paper-sim"), options);
  for (const MethodRunRecord& rec : result.runs) {
    std::printf("seed %2llu %-8s:", static_cast<unsigned long long>(rec.seed), MethodName(rec.method));
    if (!rec.ok) std::printf(" FAILED: %s", rec.failure.c_str());
    for (const ParameterRecord& p : rec.parameters) std::printf(" %s %+.5f (%.5f)", p.name.c_str(), p.error(), p.sigma);
    const auto rejected = rec.summary.find("rejected_gnss_epochs");
    if (rejected != rec.summary.end()) std::printf(" | rejected %.0f", rejected->second);
    std::printf("\n");
  }
  std::printf("\n%s", SummaryMarkdown(result, "").c_str());
  return 0;
}
