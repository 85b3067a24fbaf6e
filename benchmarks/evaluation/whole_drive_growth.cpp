// Whole-drive cost of the batch smoother and the paper's filter (method A) against drive
// length: for paper-sim and for paper-sim-like drives of 1, 2, 5 and 10 h (paper-sim's sensors,
// mount and jolts; a 780 s static alignment, 1 m/s^2 to 20 m/s, then the repeated cycle
// 1000 s straight / right 90 deg / 1000 s straight / left 90 deg, cut to the length), the
// dataset is simulated and written to a temporary directory, then timed files -> result:
// reading, preintegration, solve and covariance for the smoother (SmootherSummary stage times),
// reading and the filter run for the filter. Each (drive, method) runs in a fresh child process
// (this program re-executes itself with --child) so that its peak resident memory
// (getrusage RUSAGE_CHILDREN ru_maxrss = the child's VmHWM) is its own. Prints a Markdown table
// and writes CSV.
//
//   whole_drive_growth [--hours 1,2,5,10] [--no-paper-sim] [--realistic] [--threads T] [--csv FILE] [--keep]
//
// --realistic: the drives carry the `realistic` scenario's error processes (DGPS Gauss-Markov
// error, bias instability, scale factors, proportional LDV noise) undeclared, so the smoother
// estimates the correlated DGPS error (its default kAuto) as `ldvcal calibrate` would.
//
// --threads: the smoother's num_threads and the reading's (default 1, so that wall ~ CPU on a
// loaded machine; the filter is single-threaded). Both read as `ldvcal calibrate` does, without
// truth.csv. Temporary datasets go to $TMPDIR/ldvcal_growth_<pid>/ and are
// removed unless --keep.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "ldvcal/core/allocator_tuning.h"
#include "ldvcal/estimation/kalman_calibrator.h"
#include "ldvcal/estimation/smoother.h"
#include "ldvcal/io/atomic_file.h"
#include "ldvcal/io/dataset.h"
#include "ldvcal/sim/scenario.h"
#include "ldvcal/sim/simulate.h"

namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// paper-sim's drive cut or extended to `hours` in all (static period included); 0 = paper-sim.
ldvcal::sim::Scenario GrowthScenario(double hours, bool realistic) {
  ldvcal::sim::Scenario s = realistic ? ldvcal::sim::RealisticScenario() : ldvcal::sim::PaperSimScenario();
  if (hours <= 0.0) return s;
  s.name = "paper-sim-like " + std::to_string(hours) + " h";
  const std::vector<ldvcal::sim::DriveSegment> paper = s.drive.segments;
  // paper-sim: stop, speed, cruise, right turn, cruise, left turn, cruise.
  const ldvcal::sim::DriveSegment stop = paper[0], speed = paper[1], right = paper[3], left = paper[5];
  ldvcal::sim::DriveSegment cruise = paper[2];
  s.drive.segments = {stop, speed};
  const double total_s = hours * 3600.0;
  const double turn_s = right.Duration_s(20.0);
  for (int k = 0;; ++k) {
    const double left_s = total_s - s.drive.Duration_s();
    if (left_s <= 1000.0 + turn_s) {
      cruise.duration_s = std::max(1.0, left_s);
      s.drive.segments.push_back(cruise);
      break;
    }
    cruise.duration_s = 1000.0;
    s.drive.segments.push_back(cruise);
    s.drive.segments.push_back(k % 2 == 0 ? right : left);
  }
  return s;
}

struct Rusage {
  double cpu_s = 0.0;
  double max_rss_mib = 0.0;
};

// Runs this program with `args` in a child; returns its stdout, and its CPU time and peak RSS.
std::string RunChild(const std::vector<std::string>& args, Rusage* usage) {
  int pipefd[2];
  if (pipe(pipefd) != 0) throw std::runtime_error("pipe failed");
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    dup2(pipefd[1], STDOUT_FILENO);
    close(pipefd[0]);
    close(pipefd[1]);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv("/proc/self/exe", argv.data());
    _exit(127);
  }
  close(pipefd[1]);
  std::string out;
  char buffer[4096];
  ssize_t n;
  while ((n = read(pipefd[0], buffer, sizeof buffer)) > 0) out.append(buffer, static_cast<size_t>(n));
  close(pipefd[0]);
  int status = 0;
  struct rusage ru {};
  wait4(pid, &status, 0, &ru);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) throw std::runtime_error("child failed: " + args[2]);
  usage->cpu_s = ru.ru_utime.tv_sec + 1e-6 * ru.ru_utime.tv_usec + ru.ru_stime.tv_sec + 1e-6 * ru.ru_stime.tv_usec;
  usage->max_rss_mib = ru.ru_maxrss / 1024.0;  // kilobytes on Linux
  return out;
}

std::map<std::string, double> ParseKeyValues(const std::string& text) {
  std::map<std::string, double> kv;
  std::istringstream in(text);
  std::string key;
  double value;
  while (in >> key >> value) kv[key] = value;
  return kv;
}

// Child: one job, results as "key value" lines on stdout.
int Child(const std::string& job, double hours, const std::string& dir, int threads, bool realistic) {
  if (job == "simulate") {
    const auto t0 = Clock::now();
    ldvcal::sim::SimulationOptions so;
    so.threads = threads;
    ldvcal::sim::SimulationReport report;
    const ldvcal::Dataset d = ldvcal::sim::Simulate(GrowthScenario(hours, realistic), 1, {}, &report, so);
    const double t_sim = Since(t0);
    const auto t1 = Clock::now();
    ldvcal::WriteDataset(dir, d);
    std::printf("simulate_s %.6f\nwrite_s %.6f\nduration_s %.3f\ndistance_m %.3f\nimu_samples %zu\n", t_sim,
                Since(t1), report.duration_s, report.distance_m, report.imu_samples);
    return 0;
  }
  const auto t0 = Clock::now();
  // As `ldvcal calibrate` reads (no truth.csv), with the run's thread count.
  ldvcal::DatasetReadOptions read_options;
  read_options.read_truth_trajectory = false;
  read_options.num_threads = threads;
  const ldvcal::Dataset d = ldvcal::ReadDataset(dir, read_options);
  const double t_read = Since(t0);
  if (job == "smoother") {
    ldvcal::SmootherOptions o;
    o.num_threads = threads;
    const ldvcal::SmootherRun run = ldvcal::RunSmoother(d, o);
    const auto& s = run.summary;
    std::printf("read_s %.6f\npreintegration_s %.6f\ninit_s %.6f\nsolve_s %.6f\ncovariance_s %.6f\ntotal_s %.6f\n"
                "iterations %d\nnodes %d\nheading_sigma_deg %.9g\n",
                t_read, s.time_preintegration_s, s.time_initialization_s, s.time_solve_s, s.time_covariance_s,
                Since(t0), s.iterations, s.num_nodes, run.result.Find("heading_misalignment_deg")->sigma);
  } else {
    const auto t1 = Clock::now();
    const ldvcal::KalmanRun run = ldvcal::RunKalmanCalibration(d);
    std::printf("read_s %.6f\nfilter_s %.6f\ntotal_s %.6f\nheading_sigma_deg %.9g\n", t_read, Since(t1), Since(t0),
                run.result.Find("heading_misalignment_deg")->sigma);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  ldvcal::UseTransparentHugePages(argv);  // as the ldvcal CLI does (allocator_tuning.h)
  ldvcal::TuneAllocatorForLargeBatches();
  if (argc == 7 && std::string(argv[1]) == "--child") {
    return Child(argv[2], std::stod(argv[3]), argv[4], std::stoi(argv[5]), std::string(argv[6]) == "realistic");
  }
  std::vector<double> hours = {1, 2, 5, 10};
  bool paper_sim = true, keep = false, realistic = false;
  int threads = 1;
  std::string csv_path = "whole_drive_growth.csv";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--hours" && i + 1 < argc) {
      hours.clear();
      std::stringstream list(argv[++i]);
      std::string item;
      while (std::getline(list, item, ',')) hours.push_back(std::stod(item));
    } else if (a == "--no-paper-sim") {
      paper_sim = false;
    } else if (a == "--realistic") {
      realistic = true;
    } else if (a == "--threads" && i + 1 < argc) {
      threads = std::stoi(argv[++i]);
    } else if (a == "--csv" && i + 1 < argc) {
      csv_path = argv[++i];
    } else if (a == "--keep") {
      keep = true;
    } else {
      std::fprintf(stderr, "usage: %s [--hours 1,2,5,10] [--no-paper-sim] [--realistic] [--threads T] [--csv FILE] [--keep]\n",
                   argv[0]);
      return 2;
    }
  }
  if (paper_sim) hours.insert(hours.begin(), 0.0);
  const std::filesystem::path root =
      std::filesystem::temp_directory_path() / ("ldvcal_growth_" + std::to_string(getpid()));
  std::string csv =
      "# whole_drive_growth: files -> result per drive and method, one child process each (seconds, MiB)\n"
      "drive,duration_h,imu_samples,method,read_s,preintegration_s,solve_s,covariance_s,filter_s,total_wall_s,"
      "cpu_s,peak_rss_mib,iterations\n";
  std::printf("| drive | length | IMU samples | method | read | preintegration | solve (iterations) | covariance | "
              "filter | files → result, wall | CPU | peak RSS | smoother / filter (CPU) |\n"
              "| --- | ---: | ---: | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
  std::fflush(stdout);
  for (double h : hours) {
    const std::string dir = (root / (h <= 0.0 ? std::string("paper-sim") : std::to_string(int(h)) + "h")).string();
    const std::string hs = std::to_string(h), ts = std::to_string(threads);
    const std::string base = realistic ? "realistic" : "paper-sim";
    Rusage sim_usage, smoother_usage, filter_usage;
    const auto sim = ParseKeyValues(RunChild({argv[0], "--child", "simulate", hs, dir, ts, base}, &sim_usage));
    const auto sm = ParseKeyValues(RunChild({argv[0], "--child", "smoother", hs, dir, ts, base}, &smoother_usage));
    const auto kf = ParseKeyValues(RunChild({argv[0], "--child", "filter", hs, dir, ts, base}, &filter_usage));
    const std::string name = (h <= 0.0 ? std::string("paper-sim") : std::string("paper-sim-like")) +
                             (realistic ? " (realistic errors)" : "");
    const double length_h = sim.at("duration_s") / 3600.0;
    const double ratio = smoother_usage.cpu_s / filter_usage.cpu_s;
    std::printf("| %s | %.2f h | %.0f | smoother | %.2f s | %.2f s | %.2f s (%.0f) | %.2f s | | %.2f s | %.2f s | "
                "%.0f MiB | %.2f |\n",
                name.c_str(), length_h, sim.at("imu_samples"), sm.at("read_s"), sm.at("preintegration_s"),
                sm.at("solve_s"), sm.at("iterations"), sm.at("covariance_s"), sm.at("total_s"), smoother_usage.cpu_s,
                smoother_usage.max_rss_mib, ratio);
    std::printf("| %s | %.2f h | %.0f | filter (A) | %.2f s | | | | %.2f s | %.2f s | %.2f s | %.0f MiB | |\n",
                name.c_str(), length_h, sim.at("imu_samples"), kf.at("read_s"), kf.at("filter_s"), kf.at("total_s"),
                filter_usage.cpu_s, filter_usage.max_rss_mib);
    std::fflush(stdout);
    char line[512];
    std::snprintf(line, sizeof line, "%s,%.4f,%.0f,smoother,%.6f,%.6f,%.6f,%.6f,,%.6f,%.6f,%.1f,%.0f\n", name.c_str(),
                  length_h, sim.at("imu_samples"), sm.at("read_s"), sm.at("preintegration_s"), sm.at("solve_s"),
                  sm.at("covariance_s"), sm.at("total_s"), smoother_usage.cpu_s, smoother_usage.max_rss_mib,
                  sm.at("iterations"));
    csv += line;
    std::snprintf(line, sizeof line, "%s,%.4f,%.0f,filter,%.6f,,,,%.6f,%.6f,%.6f,%.1f,\n", name.c_str(), length_h,
                  sim.at("imu_samples"), kf.at("read_s"), kf.at("filter_s"), kf.at("total_s"), filter_usage.cpu_s,
                  filter_usage.max_rss_mib);
    csv += line;
    std::fprintf(stderr, "%s %.2f h: simulated in %.1f s, written in %.1f s (%.1f s CPU, %.0f MiB)\n", name.c_str(),
                 length_h, sim.at("simulate_s"), sim.at("write_s"), sim_usage.cpu_s, sim_usage.max_rss_mib);
    if (!keep) std::filesystem::remove_all(dir);
  }
  if (!keep) std::filesystem::remove_all(root);
  ldvcal::WriteFileAtomically(csv_path, csv);
  std::printf("\nwrote %s\n", csv_path.c_str());
  return 0;
}
