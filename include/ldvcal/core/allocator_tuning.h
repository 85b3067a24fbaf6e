#pragma once
// Process-wide allocator settings for programs that run whole-drive solves (the ldvcal CLI and the
// whole-drive benchmarks). The library never calls these: they are the program's choice, made
// once at the top of main().
//
// Why: a calibration allocates a few hundred MB afresh — the parsed samples, the preintegration,
// Ceres' Jacobian and normal equations for every solve (~40 MB each on the 80-min paper-sim
// drive) — and every first touch of a 4 KiB page is a page fault plus the kernel's zero fill. On
// the 2-core development VM (Firecracker) those faults were a fifth to a quarter of the CPU time
// of `ldvcal calibrate` (perf, docs/results.md "Speed, session 5"). Two remedies, both glibc's own:
//  - keep freed blocks in the heap instead of unmapping them (mallopt), so that the next solve
//    reuses pages already faulted in;
//  - transparent huge pages for the heap (the tunable glibc.malloc.hugetlb=1: madvise
//    MADV_HUGEPAGE on what malloc takes from the kernel), one fault per 2 MiB instead of 512.
// The tunable is read only when a process starts, so the program re-executes itself once with it
// set (UseTransparentHugePages). LDVCAL_HUGEPAGES=0 in the environment leaves it off.
// A third setting is for the peak memory of long drives: one malloc arena for all threads
// (kMallocArenas), so that what a worker thread frees is reused by the others. A fourth, for
// long drives only, gives the free pages inside the heap back while the smoother runs
// (PeriodicMallocTrim): the page faults it brings back are what the two above keep away, so it
// is for drives whose peak, not their speed, is the limit (kPeriodicTrimMinDrive_s).

#if defined(__linux__) && defined(__GLIBC__)
#include <malloc.h>
#include <unistd.h>

#include <climits>
#include <cstdlib>
#include <cstring>
#include <string>
#endif

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>

namespace ldvcal {

/// Blocks up to this size come from the heap, not a mapping of their own: glibc's largest
/// allowed mmap threshold on 64-bit systems (DEFAULT_MMAP_THRESHOLD_MAX, mallopt(3)).
inline constexpr int kMmapThreshold_bytes = 32 * 1024 * 1024;
/// Freed memory at the top of the heap is returned to the kernel only above this much: a solve
/// frees and re-allocates its buffers, and returning them would bring the page faults back.
inline constexpr int kTrimThreshold_bytes = 1024 * 1024 * 1024;

/// All threads allocate from the one (main) arena. glibc gives each new thread an arena of its
/// own (up to 8 per core); what a worker thread frees there stays resident (its heap is trimmed
/// only above kTrimThreshold_bytes) and no other thread can reuse it: at the 10-h drive's peak two
/// worker arenas held 112 and 67 MB with < 10 kB in use (docs/results.md "Memory on long drives
/// (session 7)"). With the chain covariance's records allocated on the calling thread, one arena
/// took 67 MiB off that peak (~40 of it the arena's) and 30-55 MiB off the 80-min drives', at no
/// measurable CPU cost, also with two Monte Carlo runs side by side ("... (session 8)"). Small
/// blocks go through each thread's tcache without the arena's lock anyway. Set before the first
/// thread starts (arenas are made when a thread first allocates).
inline constexpr int kMallocArenas = 1;

/// Drives at least this long (s) get PeriodicMallocTrim while the smoother runs: from ~4 h the
/// peak is ~0.5 GB and grows by ~120 MiB an hour (docs/results.md "Memory on long drives",
/// sessions 8-11), while the 80-min drives, whose speed is the goal, stay as they are.
inline constexpr double kPeriodicTrimMinDrive_s = 4.0 * 3600.0;
/// How often PeriodicMallocTrim returns the heap's free pages. The free memory at the 10-h
/// drive's peak is a Ceres solve's own (its evaluation's and factorisation's buffers freed and
/// re-allocated within the solve, ~190 MiB free in the arena at the factorisation), so no phase
/// boundary of the smoother's lies where a single trim would help. At 50 and 200 ms: peak RSS
/// 1218-1283 -> 1155 and 1106 MiB, system CPU +4 s of ~30 s (session 11).
inline constexpr std::chrono::milliseconds kPeriodicTrimInterval{200};

/// Applies the three settings above where the C library is glibc; elsewhere does nothing.
inline void TuneAllocatorForLargeBatches() {
#if defined(__linux__) && defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, kMmapThreshold_bytes);
  mallopt(M_TRIM_THRESHOLD, kTrimThreshold_bytes);
  mallopt(M_ARENA_MAX, kMallocArenas);
#endif
}

/// While it lives, a thread of its own returns the free pages inside the heap to the kernel
/// every `interval` (malloc_trim(0), glibc: MADV_DONTNEED on the free chunks' whole pages, which
/// M_TRIM_THRESHOLD, acting on the heap's top only, does not reach). malloc_trim takes the
/// arena's lock like any malloc, so it is safe beside the solver's threads. Where the C library
/// is not glibc, or `active` is false, it does nothing.
class PeriodicMallocTrim {
 public:
  explicit PeriodicMallocTrim(bool active, std::chrono::milliseconds interval = kPeriodicTrimInterval) {
#if defined(__linux__) && defined(__GLIBC__)
    if (!active) return;
    thread_ = std::thread([this, interval] {
      std::unique_lock<std::mutex> lock(mutex_);
      while (!cv_.wait_for(lock, interval, [this] { return stop_; })) malloc_trim(0);
    });
#else
    (void)active;
    (void)interval;
#endif
  }
  ~PeriodicMallocTrim() {
    if (!thread_.joinable()) return;
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_.notify_one();
    thread_.join();
  }
  PeriodicMallocTrim(const PeriodicMallocTrim&) = delete;
  PeriodicMallocTrim& operator=(const PeriodicMallocTrim&) = delete;

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::thread thread_;
};

/// Re-executes the program (argv as given) with glibc.malloc.hugetlb=1 added to GLIBC_TUNABLES,
/// unless it is already there (so at most once), LDVCAL_HUGEPAGES=0 is set, or this is not
/// Linux with glibc. Returns only if it did not re-execute (or exec failed): the program then
/// runs on as it is. Call it first in main(), before any thread or file is opened.
inline void UseTransparentHugePages(char** argv) {
#if defined(__linux__) && defined(__GLIBC__)
  const char* opt_out = std::getenv("LDVCAL_HUGEPAGES");
  if (opt_out != nullptr && std::strcmp(opt_out, "0") == 0) return;
  constexpr const char* kTunable = "glibc.malloc.hugetlb";
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (tunables != nullptr && std::strstr(tunables, kTunable) != nullptr) return;
  char self[PATH_MAX];
  const ssize_t length = ::readlink("/proc/self/exe", self, sizeof(self) - 1);
  if (length <= 0) return;
  self[length] = '\0';
  std::string value = std::string(kTunable) + "=1";
  if (tunables != nullptr && *tunables != '\0') value = std::string(tunables) + ":" + value;
  if (::setenv("GLIBC_TUNABLES", value.c_str(), 1) != 0) return;
  ::execv(self, argv);
  // exec failed (e.g. the binary was replaced meanwhile): carry on without huge pages, and do
  // not hand the setting to child processes either.
  if (tunables != nullptr) {
    ::setenv("GLIBC_TUNABLES", tunables, 1);
  } else {
    ::unsetenv("GLIBC_TUNABLES");
  }
#else
  (void)argv;
#endif
}

}  // namespace ldvcal
