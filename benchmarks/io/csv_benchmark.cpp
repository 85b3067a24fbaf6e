// imu.csv throughput: parse (ReadImuCsv) and write (WriteImuCsv, atomic, fsync included) of an
// 80-minute drive at 100 Hz, 480,000 rows of full-precision increments as the simulator writes
// them. Reported as bytes_per_second of the file. BM_ReadImuCsv/N parses on N threads
// (CsvReadOptions::num_threads; 1 is the one-thread reader), timed on the wall clock.
//
//   ./build/benchmarks/io/ldvcal_bench_io_csv --benchmark_repetitions=3

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "ldvcal/io/dataset.h"

namespace {

constexpr int kRows = 480000;         // 80 min at 100 Hz
constexpr double kPeriod_s = 0.01;    // 100 Hz
constexpr double kStart_s = 172800;   // a GPS time of week

// A navigation-grade IMU standing and driving: earth rate plus noise on the gyros, gravity plus
// noise on the accelerometers, every value with its full 17 digits.
std::vector<ldvcal::ImuSample> Drive() {
  std::mt19937_64 engine(1);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<ldvcal::ImuSample> imu(kRows);
  for (int i = 0; i < kRows; ++i) {
    ldvcal::ImuSample& sample = imu[static_cast<std::size_t>(i)];
    sample.time_s = kStart_s + kPeriod_s * (i + 1);
    sample.dtheta_b_rad = Eigen::Vector3d(7.3e-7 + 1e-6 * noise(engine), 1e-6 * noise(engine), 3e-7 + 1e-6 * noise(engine))
                              .cast<ldvcal::SampleScalar>();
    sample.dvel_b_mps = Eigen::Vector3d(1e-3 * noise(engine), 1e-2 * noise(engine), 0.0979 + 1e-3 * noise(engine))
                            .cast<ldvcal::SampleScalar>();
  }
  return imu;
}

// The data and one written file, in a scratch directory removed at exit.
struct Fixture {
  Fixture()
      : directory(std::filesystem::temp_directory_path() / ("ldvcal_csv_benchmark_" + std::to_string(::getpid()))),
        imu(Drive()) {
    std::filesystem::create_directories(directory);
    path = (directory / "imu.csv").string();
    ldvcal::WriteImuCsv(path, imu);
    bytes = static_cast<std::int64_t>(std::filesystem::file_size(path));
  }
  ~Fixture() {
    std::error_code ignored;
    std::filesystem::remove_all(directory, ignored);
  }
  std::filesystem::path directory;
  std::vector<ldvcal::ImuSample> imu;
  std::string path;
  std::int64_t bytes = 0;
};

Fixture& Data() {
  static Fixture fixture;
  return fixture;
}

void BM_ReadImuCsv(benchmark::State& state) {
  Fixture& data = Data();
  ldvcal::CsvReadOptions options;
  options.num_threads = static_cast<int>(state.range(0));
  for (auto _ : state) {
    std::vector<ldvcal::ImuSample> imu = ldvcal::ReadImuCsv(data.path, ldvcal::ImuAxes::kRFU, options);
    benchmark::DoNotOptimize(imu.data());
  }
  state.SetBytesProcessed(state.iterations() * data.bytes);
  state.SetItemsProcessed(state.iterations() * kRows);
  state.counters["file_MB"] = static_cast<double>(data.bytes) / 1e6;
}
BENCHMARK(BM_ReadImuCsv)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_WriteImuCsv(benchmark::State& state) {
  Fixture& data = Data();
  const std::string path = (data.directory / "imu_written.csv").string();
  for (auto _ : state) ldvcal::WriteImuCsv(path, data.imu);
  state.SetBytesProcessed(state.iterations() * data.bytes);
  state.SetItemsProcessed(state.iterations() * kRows);
}
BENCHMARK(BM_WriteImuCsv)->Unit(benchmark::kMillisecond)->UseRealTime();  // fsync is wall time

}  // namespace

BENCHMARK_MAIN();
