// A Cartesian decomposition of Grid<D> over the ranks of a communicator: dims[a] blocks along axis a (chosen
// by MPI_Dims_create among the axes with enough cells), block c of an axis of n cells holding cells floor(c n
// / p) .. floor((c + 1) n / p) - 1, and each rank's neighbours across its six (2D) faces: a rank, or kNoRank
// at a side of the box that is not periodic. A periodic axis on one rank has no exchange: GhostFill copies
// its ghosts as in one process.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "core/box.hpp"
#include "core/communicator.hpp"
#include "core/grid.hpp"

namespace masslab::core {

template <int D>
struct Decomposition {
  std::shared_ptr<const Communicator> comm;  // Cartesian, ranks as in the communicator it was made from
  Index<D> dims{}, coords{};
  std::array<std::array<int, 2>, D> neighbour{};  // [axis][side]: the rank across that face, or kNoRank
  Grid<D> block;                                  // this rank's cells, a block of the global grid

  // True where ghosts of `side` of `axis` come from another rank (a halo exchange), not from GhostFill.
  bool exchanged(int axis, int side) const {
    return dims[axis] > 1 && neighbour[axis][side] != Communicator::kNoRank;
  }
  bool distributed() const { return comm->size() > 1; }
  // The cells of block `c` of `p` along an axis of n cells: first and count.
  static std::pair<int, int> split(int n, int p, int c);
};

// Splits `global` (no ghosts) over the ranks of `world`. Axes with fewer than 2 min_cells cells stay whole;
// an axis that is split gets blocks of at least min_cells cells (the stencil reaches only into its
// neighbour). `dims` (empty: all chosen) fixes the ranks along an axis where nonzero. Throws
// std::invalid_argument naming the axis and counts when the ranks cannot be placed so.
template <int D>
Decomposition<D> decompose(const Communicator& world, const Grid<D>& global, const Box<D>& box, int min_cells,
                           const std::vector<int>& dims = {});

extern template struct Decomposition<1>;
extern template struct Decomposition<2>;
extern template struct Decomposition<3>;

}  // namespace masslab::core
