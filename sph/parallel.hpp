// When a particle loop is worth OpenMP threads: a parallel region costs microseconds (much more while another
// process holds the cores), far more than the work of a few thousand particles.
#pragma once

namespace masslab::sph {

inline constexpr long kParallelMinimum = 4096;
inline bool worth_threads(long n) { return n >= kParallelMinimum; }
// Loops of a few nanoseconds a particle (copies, wraps, a uniform velocity) fork threads only from this many
// particles: at 16^3 the rhs and wrap regions of an RK4 step cost more than their work (0.25 ms a step).
inline constexpr long kParallelMinimumLight = 32768;
inline bool worth_threads_light(long n) { return n >= kParallelMinimumLight; }

}  // namespace masslab::sph
