// A loop over the interior cells of a grid, x-rows in parallel (core::parallel_for): f(k, i) for cell index i
// at position k of the x-fastest order. For loops whose cells are independent (set-up values, samples), so
// that they run on every thread and first-touch their pages there.
#pragma once

#include "core/grid.hpp"
#include "core/parallel_for.hpp"

namespace masslab::core {

template <int D, class F>
void parallel_for_cells(const Grid<D>& grid, F&& f) {
  const long n = static_cast<long>(grid.interior_size()), nx = grid.cells(0);
  parallel_for(n / nx, n, [&](long r) {
    Index<D> i{};
    long rest = r;
    for (int a = 1; a < D; ++a) {
      i[a] = static_cast<int>(rest % grid.cells(a));
      rest /= grid.cells(a);
    }
    for (long x = 0; x < nx; ++x) {
      i[0] = static_cast<int>(x);
      f(r * nx + x, static_cast<const Index<D>&>(i));
    }
  });
}

}  // namespace masslab::core
