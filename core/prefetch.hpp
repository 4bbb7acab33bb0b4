// Software prefetch of a row of doubles: one request a 64-byte cache line, for reading or for writing (a line
// fetched with the intent to write is owned before the store arrives). The grid sweeps
// (fv/flux_divergence.cpp, fv/fused_runge_kutta.cpp) read and write half a dozen arrays at once, a kilobyte
// row of each, and jump a plane every 16 rows; the hardware's prefetchers did not keep up, so a sweep asks
// for the rows it will touch two rows ahead. Measured on the 2-vCPU project VM (AMD Zen 5), donor SSPRK3 at
// 128^3: 4.4e8 -> 6.6e8 cell-stage updates/s on one thread, 7.7e8 -> 1.15e9 on two. A prefetch is a hint: it
// never faults, and it changes no result. Always inlined, and a caller should not wrap it in a small function
// or lambda of its own: GCC 12 finds a function whose only effect is a prefetch to have no side effects and
// deletes the calls to it (the sweep's prefetches were all gone at -O1 while they sat in a lambda).
#pragma once

#include <cstddef>

namespace masslab::core {

inline constexpr int kDoublesPerLine = 64 / sizeof(double);
// How many rows ahead a sweep asks for the rows it will touch (the sweep's cells and the row updates' arrays
// alike): 1 and 3 were slower than 2 at 128^3.
inline constexpr int kPrefetchRowsAhead = 2;

// Where one field array (ghosts included) is smaller than this, a sweep's arrays stay in the caches from
// stage to stage and the requests only cost instructions. Donor SSPRK3, 2 threads, with against without: 32^3
// (0.44 MiB an array) -4 to -7 %, 48^3 (1.3 MiB) +6 %, 64^3 +7 to +9 %, 96^3 +11 to +17 %, 128^3 +50 %.
inline constexpr std::size_t kPrefetchMinBytes = std::size_t{1} << 20;
inline bool worth_prefetching(std::size_t array_bytes) {
  return array_bytes >= kPrefetchMinBytes;
}

[[gnu::always_inline]] inline void prefetch_row(const double* p, int n) {
  for (int m = 0; m < n; m += kDoublesPerLine) __builtin_prefetch(p + m, 0, 3);
  __builtin_prefetch(p + n - 1, 0, 3);  // the last line, where the row does not start on a line
}

[[gnu::always_inline]] inline void prefetch_row_for_write(double* p, int n) {
  for (int m = 0; m < n; m += kDoublesPerLine) __builtin_prefetch(p + m, 1, 3);
  __builtin_prefetch(p + n - 1, 1, 3);
}

}  // namespace masslab::core
