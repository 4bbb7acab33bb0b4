// The memory bandwidth a kernel can hope for, measured in the same run (issue 10): a STREAM-like triad
// a[i] = b[i] + s c[i] over three arrays much larger than the last-level cache, OpenMP static schedule with
// the arrays first touched by the same threads, best of `repeats`. Bytes counted as STREAM does: 24 per
// element (two reads, one write; write-allocate traffic not counted, as in the kernels' own estimates).
// McCalpin, "Memory Bandwidth and Machine Balance in Current High Performance Computers", IEEE TCCA
// Newsletter, 1995.
#pragma once

namespace masslab::compare {

struct TriadBandwidth {
  double GB_per_s = 0;   // 24 bytes x elements / fastest repeat
  double array_MiB = 0;  // each of the three arrays
  double best_s = 0;     // the fastest repeat
  int threads = 0;
  int repeats = 0;
};

// threads <= 0: OpenMP's current default. Each array holds max(64 MiB, 4 x the last-level cache), at most
// 128 MiB, and halves while three of them would not fit in a quarter of the physical memory.
TriadBandwidth triad_bandwidth(int threads, int repeats = 6);

// The other roof of a finite-volume kernel, where divisions bind it rather than memory (WENO5: four a face):
// the divider's rate, a[i] = a[i] / b[i] over 2048 doubles a thread (16 KiB, in the L1 cache), vectorised,
// swept 20,000 times, on every thread at once, best of `repeats`; the loads and the store of each division do
// not bind from L1.
struct DivisionRate {
  double per_s = 0;  // divisions a second, all threads together
  int threads = 0;
  int repeats = 0;
};

// threads <= 0: OpenMP's current default.
DivisionRate division_rate(int threads, int repeats = 5);

}  // namespace masslab::compare
