// A loop that forks OpenMP threads only when there is enough work: a parallel region costs microseconds even
// with an if(false) clause (GOMP still builds a team of one), which dominates small 1D runs of thousands of steps.
#pragma once

namespace masslab::core {

inline constexpr long kParallelMinimumWork = 32768;

template <class F>
void parallel_for(long n, long work, F&& body) {
  if (work >= kParallelMinimumWork) {
#pragma omp parallel for schedule(static)
    for (long i = 0; i < n; ++i) body(i);
  } else {
    for (long i = 0; i < n; ++i) body(i);
  }
}

}  // namespace masslab::core
