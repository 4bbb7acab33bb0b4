// Particles' positions brought into a periodic box: core::Box::wrap of every whole particle of a span of
// interleaved coordinates (x_0, y_0, z_0, x_1, ...), the same bits, in a loop that vectorises. The SPH steps
// wrap every block of particles after each step while it is in cache.
#pragma once

#include <array>
#include <cstddef>
#include <span>

#include "core/box.hpp"

namespace masslab::sph {

template <int D>
class PeriodicWrap {
 public:
  static constexpr std::size_t kParticles = 64;  // the particles of one vectorised chunk
  explicit PeriodicWrap(const core::Box<D>& box);
  // Every periodic coordinate x of `positions` (whole particles) becomes box.wrap_coordinate(axis, x); the
  // others are left as they are.
  void operator()(std::span<double> positions) const;

 private:
  // Per coordinate of a chunk (axis j % D): the box's lo, length, hi, and 1 where the axis is periodic.
  std::array<std::array<double, kParticles * D>, 4> pattern_{};
};

}  // namespace masslab::sph
