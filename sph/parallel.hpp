// When a particle loop is worth OpenMP threads: a parallel region costs microseconds (much more while another
// process holds the cores), far more than the work of a few thousand particles.
#pragma once

namespace masslab::sph {

inline constexpr long kParallelMinimum = 4096;
inline bool worth_threads(long n) { return n >= kParallelMinimum; }

}  // namespace masslab::sph
