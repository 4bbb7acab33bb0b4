// Exact sums (core/exact_sum.hpp) over many pieces of a field, split over the OpenMP threads: each thread streams
// its pieces into sums of its own, merged exactly at the end. Exact sums do not depend on the order of the terms
// or on how they are split, so the bits are those of one thread, on any number of threads.
#pragma once

#include <array>
#include <memory>

#include "core/exact_sum.hpp"
#include "core/parallel_for.hpp"

namespace masslab::core {

// K exact sums over pieces 0 .. pieces - 1: add(p, streams) gives piece p's terms to the K streams
// (std::array<ExactSumStream*, K>). Threads from kParallelMinimumWork terms in all (`work`); below that, this
// thread alone, without a worksharing loop (so it is safe inside another parallel region too).
template <int K, class AddPiece>
std::array<ExactSum, K> parallel_exact_sums(long pieces, long work, const AddPiece& add) {
  std::array<ExactSum, K> total;
  // The streams' 32 KB tables each on the heap, not on a thread's stack.
  auto with_streams = [](std::array<ExactSum, K>& into, const auto& body) {
    std::array<std::unique_ptr<ExactSumStream>, K> owned;
    std::array<ExactSumStream*, K> streams;
    for (int k = 0; k < K; ++k) streams[k] = (owned[k] = std::make_unique<ExactSumStream>(into[k])).get();
    body(streams);
  };  // the streams flush into `into` here
  if (work < kParallelMinimumWork) {
    with_streams(total, [&](const std::array<ExactSumStream*, K>& streams) {
      for (long p = 0; p < pieces; ++p) add(p, streams);
    });
    return total;
  }
#pragma omp parallel
  {
    std::array<ExactSum, K> part;
    with_streams(part, [&](const std::array<ExactSumStream*, K>& streams) {
#pragma omp for schedule(static) nowait
      for (long p = 0; p < pieces; ++p) add(p, streams);
    });
#pragma omp critical(masslab_parallel_exact_sums)
    for (int k = 0; k < K; ++k) total[k].add(part[k]);
  }
  return total;
}

}  // namespace masslab::core
