// The stable counting sort of the cell lists (see the header); in a file of its own so that its parallel
// regions leave the inlining of the neighbour-list code alone (in neighbours.cpp they made GCC build the
// Verlet lists 1.7x slower).
#include "sph/cell_sort.hpp"

#include <omp.h>

#include <algorithm>

#include "sph/parallel.hpp"

namespace masslab::sph {

namespace {

void serial_sort(std::span<const int> key, int keys, std::vector<int>& start, std::vector<int>& order) {
  const int n = static_cast<int>(key.size());
  start.assign(static_cast<std::size_t>(keys) + 1, 0);
  for (int i = 0; i < n; ++i) ++start[key[i] + 1];
  for (int c = 0; c < keys; ++c) start[c + 1] += start[c];
  std::vector<int> fill(start.begin(), start.end() - 1);
  order.resize(n);
  for (int i = 0; i < n; ++i) order[fill[key[i]]++] = i;
}

}  // namespace

void counting_sort(std::span<const int> key, int keys, std::vector<int>& start, std::vector<int>& order) {
  const int n = static_cast<int>(key.size());
  const int threads = std::max(1, omp_get_max_threads());
  // A count array per thread: only where the cells are not many more than the items (an open box can have up
  // to 4 n + 64 cells, a periodic one with a tiny radius up to 2^24).
  if (threads == 1 || !worth_threads(n) || static_cast<long>(keys) > 4L * n + 64) {
    serial_sort(key, keys, start, order);
    return;
  }
  std::vector<int> count(static_cast<std::size_t>(threads) * keys);
  std::vector<int> block_total(threads + 1, 0);
  start.assign(static_cast<std::size_t>(keys) + 1, 0);
  order.resize(n);
  int team = 1;
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num(), size = omp_get_num_threads();
#pragma omp single
    team = size;  // implied barrier
    const int i0 = static_cast<int>(static_cast<long>(n) * t / team),
              i1 = static_cast<int>(static_cast<long>(n) * (t + 1) / team);
    int* mine = count.data() + static_cast<std::size_t>(t) * keys;
    for (int i = i0; i < i1; ++i) ++mine[key[i]];
#pragma omp barrier
    // Offsets over (cell, thread): each thread sums a block of cells, the blocks' totals are scanned, then each
    // thread turns its block's counts into offsets.
    const int c0 = static_cast<int>(static_cast<long>(keys) * t / team),
              c1 = static_cast<int>(static_cast<long>(keys) * (t + 1) / team);
    int total = 0;
    for (int c = c0; c < c1; ++c)
      for (int s = 0; s < team; ++s) total += count[static_cast<std::size_t>(s) * keys + c];
    block_total[t + 1] = total;
#pragma omp barrier
#pragma omp single
    for (int s = 0; s < team; ++s) block_total[s + 1] += block_total[s];  // implied barrier
    int running = block_total[t];
    for (int c = c0; c < c1; ++c) {
      start[c] = running;
      for (int s = 0; s < team; ++s) {
        int& k = count[static_cast<std::size_t>(s) * keys + c];
        const int here = k;
        k = running;
        running += here;
      }
    }
#pragma omp barrier
    for (int i = i0; i < i1; ++i) order[mine[key[i]]++] = i;
  }
  start[keys] = n;
}

}  // namespace masslab::sph
