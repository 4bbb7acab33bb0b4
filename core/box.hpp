// The computational domain: an axis-aligned box with a boundary kind on each side of each axis.
// wrap() maps a point into a periodic box; minimum_image() gives the shortest periodic separation.
#pragma once

#include <array>
#include <cmath>
#include <string>

#include "core/vec.hpp"

namespace masslab::core {

// inflow_outflow picks inflow or outflow per side from the sign of the boundary face velocity.
enum class Boundary { kPeriodic, kInflow, kOutflow, kInflowOutflow, kWall };

std::string to_string(Boundary b);

template <int D>
struct Box {
  Vec<D> lo = Vec<D>::Zero();
  Vec<D> hi = Vec<D>::Ones();
  std::array<std::array<Boundary, 2>, D> boundary{};  // [axis][0 = lo side, 1 = hi side]

  double length(int axis) const { return hi[axis] - lo[axis]; }
  double volume() const { return (hi - lo).prod(); }
  bool periodic(int axis) const { return boundary[axis][0] == Boundary::kPeriodic; }
  bool all_periodic() const {
    for (int a = 0; a < D; ++a)
      if (!periodic(a)) return false;
    return true;
  }
  // Whether mass can cross a side: some side is neither periodic nor a wall.
  bool has_open_side() const {
    for (int a = 0; a < D; ++a)
      for (Boundary b : boundary[a])
        if (b != Boundary::kPeriodic && b != Boundary::kWall) return true;
    return false;
  }

  Vec<D> wrap(Vec<D> x) const {
    for (int a = 0; a < D; ++a)
      if (periodic(a)) x[a] = wrap_coordinate(a, x[a]);
    return x;
  }

  // lo + d - l floor(d / l) with d = x - lo, brought below hi and not below lo. A point already inside (0 <=
  // d < l, where the quotient stays below 1 after rounding, so the floor is 0) skips the division: the same
  // bits. The sum can round up to hi, and a difference down below lo where lo != 0 (x = hi = 0.7 on [-0.3,
  // 0.7): (lo + d) - l = 0.7 - 1 = -0.3 - 5.6e-17): the exact wrap is within that rounding of lo then.
  double wrap_coordinate(int a, double x) const {
    const double l = length(a), d = x - lo[a];
    double w = d >= 0 && d < l ? lo[a] + d : lo[a] + d - l * std::floor(d / l);
    if (w >= hi[a]) w -= l;
    return w < lo[a] ? lo[a] : w;
  }

  Vec<D> minimum_image(Vec<D> d) const {
    for (int a = 0; a < D; ++a) {
      if (!periodic(a)) continue;
      const double l = length(a);
      d[a] -= l * std::round(d[a] / l);
    }
    return d;
  }
};

}  // namespace masslab::core
