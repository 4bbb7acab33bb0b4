// decompose(): MPI_Dims_create over the axes that can be split, then blocks of near-equal size.
#include "core/decomposition.hpp"

#include <fmt/format.h>

#include <stdexcept>
#include <vector>

namespace masslab::core {

template <int D>
std::pair<int, int> Decomposition<D>::split(int n, int p, int c) {
  const auto first = [&](int k) { return static_cast<int>(static_cast<long>(k) * n / p); };
  return {first(c), first(c + 1) - first(c)};
}

template <int D>
Decomposition<D> decompose(const Communicator& world, const Grid<D>& global, const Box<D>& box, int min_cells,
                           const std::vector<int>& fixed) {
  std::vector<int> dims(D, 0);
  std::vector<bool> periodic(D);
  for (int a = 0; a < D; ++a) {
    periodic[a] = box.periodic(a);
    if (global.cells(a) < 2 * min_cells) dims[a] = 1;  // too short to split: one block
    if (a < static_cast<int>(fixed.size()) && fixed[a] > 0) dims[a] = fixed[a];
  }
  if (world.size() > 1) {
    long splittable = 1;
    for (int a = 0; a < D; ++a) splittable *= dims[a] == 1 ? 1 : global.cells(a) / min_cells;
    if (splittable < world.size())
      throw std::invalid_argument(
          fmt::format("{} ranks cannot share a grid of {} cells: every block needs at least {} cells along "
                      "each axis it is "
                      "split on; use fewer ranks or more cells",
                      world.size(), fmt::join(global.cells(), " x "), min_cells));
  }
  auto comm = world.cartesian(dims, periodic);
  Decomposition<D> d{comm, {}, {}, {}, global};
  const std::vector<int> coords = comm->coords();
  Index<D> first, cells;
  for (int a = 0; a < D; ++a) {
    d.dims[a] = dims[a];
    d.coords[a] = coords[a];
    const auto [f, n] = Decomposition<D>::split(global.cells(a), dims[a], coords[a]);
    if (dims[a] > 1 && n < min_cells)
      throw std::invalid_argument(
          fmt::format("{} ranks along axis {} leave blocks of {} cells, fewer than the {} the stencil needs; "
                      "use fewer ranks or "
                      "more cells",
                      dims[a], a, n, min_cells));
    first[a] = f;
    cells[a] = n;
    d.neighbour[a] = {comm->shift(a, -1), comm->shift(a, +1)};
  }
  d.block = Grid<D>::block(global.lo(), global.hi(), global.cells(), first, cells, global.ghost());
  return d;
}

template struct Decomposition<1>;
template struct Decomposition<2>;
template struct Decomposition<3>;
template Decomposition<1> decompose<1>(const Communicator&, const Grid<1>&, const Box<1>&, int,
                                       const std::vector<int>&);
template Decomposition<2> decompose<2>(const Communicator&, const Grid<2>&, const Box<2>&, int,
                                       const std::vector<int>&);
template Decomposition<3> decompose<3>(const Communicator&, const Grid<3>&, const Box<3>&, int,
                                       const std::vector<int>&);

}  // namespace masslab::core
