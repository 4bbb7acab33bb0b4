// Profiles that equal a constant outside a bounded region (cosine bell, sphere, Zalesak's disk) and their cheap
// cell averages. Under a fixed rule, every cell whose nodes all give that constant c has the same average, the
// rule's sum of w_k c over 2^D; it is computed once, and such cells are never evaluated node by node. A bell of
// radius 0.1 in a 256^3 box (cases/blob_sparse_3d.toml) leaves 99 % of the cells so. The test is made on a
// cell's closed box, so corner and face check points of the error-controlled rule are covered too; it keeps a
// margin of 1e-10 of the coordinates, far above the rounding of a node's position or of a periodic wrap, so a
// cell is skipped only where every one of its values is exactly c.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>

#include "core/box.hpp"
#include "core/vec.hpp"

namespace masslab::core {

// The cells a function is known to be constant on: constant_on(lo, hi) true means f(x) == value exactly for
// every x of the closed box [lo, hi]. False promises nothing.
template <int D>
struct ConstantRegion {
  std::function<bool(const Vec<D>& lo, const Vec<D>& hi)> constant_on;
  double value = 0.0;
};

// A profile's value that also knows the box outside which it is `outside`. The call is the profile's own
// formula; cell_averages finds the region through std::function::target (as for SeparableFunction).
template <int D>
struct CompactFunction {
  std::function<double(const Vec<D>&)> pointwise;
  Vec<D> lo, hi;  // f(x) == outside for every x off this box
  double outside = 0.0;
  double operator()(const Vec<D>& x) const { return pointwise(x); }
};

// The margin kept on axis a around [lo, hi]: 1e-10 of the coordinates' size.
inline double support_margin(double lo, double hi) {
  return 1e-10 * (std::max(std::abs(lo), std::abs(hi)) + (hi - lo) + 1.0);
}

// The closed intervals [a, b] and [lo - m, hi + m] are disjoint.
inline bool disjoint_with_margin(double a, double b, double lo, double hi) {
  const double m = support_margin(lo, hi);
  return b < lo - m || a > hi + m;
}

// The region of f; an empty one (no constant_on) when f is not a CompactFunction.
template <int D>
ConstantRegion<D> constant_region(const std::function<double(const Vec<D>&)>& f) {
  const auto* c = f.template target<CompactFunction<D>>();
  if (!c) return {};
  return {[lo = c->lo, hi = c->hi](const Vec<D>& a, const Vec<D>& b) {
            for (int k = 0; k < D; ++k)
              if (disjoint_with_margin(a[k], b[k], lo[k], hi[k])) return true;
            return false;
          },
          c->outside};
}

// The region of x -> f(box.wrap(x - shift)) (a uniform translation by shift = U t, exact solution with factor
// 1): on a periodic axis the cell's feet [a, b] - shift, brought into one period, and their image one period
// lower must both miss the support (the wrapped feet lie in one of them).
template <int D>
ConstantRegion<D> translated_region(const std::function<double(const Vec<D>&)>& f, const Box<D>& box,
                                    const Vec<D>& shift) {
  const auto* c = f.template target<CompactFunction<D>>();
  if (!c) return {};
  return {[lo = c->lo, hi = c->hi, box, shift](const Vec<D>& a, const Vec<D>& b) {
            for (int k = 0; k < D; ++k) {
              double fa = a[k] - shift[k], fb = b[k] - shift[k];
              // The translation's rounding, beside the node's: a margin of 1e-10 of the shift and the box.
              const double m = 1e-10 * (std::abs(shift[k]) + box.length(k) + std::abs(box.lo[k]));
              fa -= m;
              fb += m;
              if (!box.periodic(k)) {
                if (disjoint_with_margin(fa, fb, lo[k], hi[k])) return true;
                continue;
              }
              const double l = box.length(k);
              if (!(fb - fa < l)) continue;  // a cell wider than the period covers it all
              const double periods = std::floor((fa - box.lo[k]) / l);
              fa -= periods * l;
              fb -= periods * l;
              if (disjoint_with_margin(fa, fb, lo[k], hi[k]) && disjoint_with_margin(fa - l, fb - l, lo[k], hi[k]) &&
                  disjoint_with_margin(fa + l, fb + l, lo[k], hi[k]))
                return true;
            }
            return false;
          },
          c->outside};
}

}  // namespace masslab::core
