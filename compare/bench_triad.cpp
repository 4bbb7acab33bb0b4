// STREAM-like triad a = b + s c (see the header): the machine's attainable memory bandwidth in GB/s; and the
// divider's rate, the roof of kernels bound by their divisions.
#include "compare/bench_triad.hpp"

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <limits>
#include <memory>
#include <stdexcept>
#include <vector>

#include "core/settings_reader.hpp"

namespace masslab::compare {
namespace {

// Elements per array: 4 x the last-level cache (sysconf; 0 where the system does not say), at least 64 MiB,
// at most 128 MiB (4 x the 32 MiB L3 of one core complex; glibc reports 256 MiB on this project's VM, lscpu
// 32 MiB), while the three arrays take at most a quarter of the machine's memory.
long triad_elements() {
  long cache = ::sysconf(_SC_LEVEL3_CACHE_SIZE);
  if (cache <= 0) cache = ::sysconf(_SC_LEVEL2_CACHE_SIZE);
  constexpr double kMiB = 1024.0 * 1024.0;
  double bytes = std::clamp(4.0 * static_cast<double>(std::max(cache, 0L)), 64 * kMiB, 128 * kMiB);
  const double memory = core::physical_memory_bytes();
  while (memory > 0 && 3 * bytes > memory / 4 && bytes > kMiB) bytes /= 2;
  return static_cast<long>(bytes / sizeof(double));
}

}  // namespace

TriadBandwidth triad_bandwidth(int threads, int repeats) {
  if (repeats < 1) throw std::invalid_argument("triad_bandwidth: repeats must be >= 1");
  const int team = threads > 0 ? threads : omp_get_max_threads();
  const long n = triad_elements();
  // Uninitialised storage: the first touch below places the pages where the threads that use them run.
  std::unique_ptr<double[]> a(new double[static_cast<std::size_t>(n)]);
  std::unique_ptr<double[]> b(new double[static_cast<std::size_t>(n)]);
  std::unique_ptr<double[]> c(new double[static_cast<std::size_t>(n)]);
  double* pa = a.get();
  double* pb = b.get();
  double* pc = c.get();
#pragma omp parallel for schedule(static) num_threads(team)
  for (long i = 0; i < n; ++i) {
    pa[i] = 0.0;
    pb[i] = 1.0;
    pc[i] = 2.0;
  }
  double best = std::numeric_limits<double>::infinity();
  for (int r = 0; r < repeats; ++r) {
    const double s = 0.5 + 1e-3 * r;  // a new scalar each repeat: no repeat is the same work as the last
    const auto start = std::chrono::steady_clock::now();
#pragma omp parallel for schedule(static) num_threads(team)
    for (long i = 0; i < n; ++i) pa[i] = pb[i] + s * pc[i];
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  // The result is read, so the stores cannot be dropped: a[n-1] = 1 + (0.5 + 1e-3 (repeats-1)) 2.
  if (!(pa[n - 1] > 1.0)) throw std::logic_error("triad_bandwidth: the triad did not run");
  TriadBandwidth t;
  t.best_s = best;
  t.GB_per_s = 24.0 * static_cast<double>(n) / best * 1e-9;
  t.array_MiB = static_cast<double>(n) * sizeof(double) / (1024.0 * 1024.0);
  t.threads = team;
  t.repeats = repeats;
  return t;
}

DivisionRate division_rate(int threads, int repeats) {
  if (repeats < 1) throw std::invalid_argument("division_rate: repeats must be >= 1");
  const int team = threads > 0 ? threads : omp_get_max_threads();
  constexpr int kValues = 2048, kSweeps = 20000;
  double best = std::numeric_limits<double>::infinity();
  int wrong = 0;
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
#pragma omp parallel num_threads(team) reduction(+ : wrong)
    {
      std::vector<double> a(kValues), b(kValues);
      for (int i = 0; i < kValues; ++i) {
        a[i] = 1.0 + 1e-9 * i;
        b[i] = 1.0 + 1e-12 * (i + 1);
      }
      for (int sweep = 0; sweep < kSweeps; ++sweep) {
        for (int i = 0; i < kValues; ++i) a[i] = a[i] / b[i];
        // Each sweep over the whole array, one after the other: without this fence GCC may interchange the
        // loops and chain every value's divisions (latency, not throughput).
        std::atomic_signal_fence(std::memory_order_seq_cst);
      }
      // (1 + 1e-9 i) / (1 + 1e-12 (i + 1))^20000 stays within 3e-5 of 1: read, so no division can be dropped.
      for (int i = 0; i < kValues; ++i) wrong += !(a[i] > 0.99 && a[i] < 1.01);
    }
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  if (wrong) throw std::logic_error("division_rate: the divisions did not run");
  DivisionRate d;
  d.per_s = static_cast<double>(team) * kValues * kSweeps / best;
  d.threads = team;
  d.repeats = repeats;
  return d;
}

}  // namespace masslab::compare
