// Conservative remap of cell averages between two uniform grids on the same box: the target average is the
// overlap-weighted mean of the source's piecewise-constant field, q_J = sum_i q_i |C_i cap C_J| / |C_J|, done
// as a tensor product of 1D overlap matrices (Dukowicz & Kodis 1987, SIAM J. Sci. Stat. Comput. 8:305, for
// the idea). The integral of the field over the box is kept to round-off; on the same grid the result is an
// exact copy.
#pragma once

#include <span>
#include <vector>

#include "core/grid.hpp"

namespace masslab::core {

// Interior averages of `from` (x fastest) remapped onto the interior cells of `to` (x fastest). Both grids
// must span the same box (std::invalid_argument otherwise).
template <int D>
std::vector<double> remap_cell_averages(const Grid<D>& from, std::span<const double> values,
                                        const Grid<D>& to);

}  // namespace masslab::core
