// The counting sort of a cell list: particles grouped by cell, each cell's particles in increasing index order
// (a stable sort, so the order and every sum over it are the same for any number of threads).
//   start[c] = #{i : key[i] < c},  order[start[key[i]] + #{j < i : key[j] = key[i]}] = i
// Threaded with a count per thread over contiguous index ranges: the offsets run over (cell, thread) in that
// order, so that within a cell the lower thread's (lower) indices come first, as in the serial sort.
#pragma once

#include <span>
#include <vector>

namespace masslab::sph {

// key: one cell number per item, in [0, keys). start gets keys + 1 entries, order key.size().
void counting_sort(std::span<const int> key, int keys, std::vector<int>& start, std::vector<int>& order);

}  // namespace masslab::sph
