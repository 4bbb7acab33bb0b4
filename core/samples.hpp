// The shared mesh-and-field interface (DESIGN.md section 3): what every solver exposes to compare/ -
// sample positions (cell centres or particles), the density there, and the volume each sample stands for.
#pragma once

#include <span>
#include <vector>

#include "core/grid.hpp"
#include "core/parallel_cells.hpp"
#include "core/vec.hpp"

namespace masslab::core {

template <int D>
struct Samples {
  std::vector<Vec<D>> positions;
  std::vector<double> values;
  std::vector<double> volumes;
};

// The interior cells of `grid` as samples, x fastest: centres, `values` (one per cell) and the cell volume.
// Filled by x-rows in parallel, so the pages of a large grid's arrays are first touched by every thread (a
// serial fill of 256^3 centres spent most of its second zeroing fresh pages).
template <int D>
Samples<D> cell_samples(const Grid<D>& grid, std::span<const double> values) {
  Samples<D> s;
  const std::size_t n = grid.interior_size();
  s.positions.resize(n);  // Eigen vectors: not initialised, so resize touches no page
  s.values.resize(n);
  s.volumes.resize(n);
  const double volume = grid.volume();
  parallel_for_cells(grid, [&](long k, const Index<D>& i) {
    s.positions[k] = grid.center(i);
    s.values[k] = values[k];
    s.volumes[k] = volume;
  });
  return s;
}

}  // namespace masslab::core
