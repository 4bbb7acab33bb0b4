// Grid<D> construction and sizes; explicitly instantiated for D = 1, 2, 3.
#include "core/grid.hpp"

#include <stdexcept>

namespace masslab::core {

template <int D>
Grid<D>::Grid(const Vec<D>& lo, const Vec<D>& hi, const Index<D>& cells, int ghost)
    : lo_(lo), hi_(hi), n_(cells), global_(cells), ghost_(ghost) {
  if (ghost < 0) throw std::invalid_argument("Grid: negative ghost width");
  std::ptrdiff_t s = 1;
  for (int a = 0; a < D; ++a) {
    if (n_[a] < 1) throw std::invalid_argument("Grid: fewer than one cell on an axis");
    if (!(hi_[a] > lo_[a])) throw std::invalid_argument("Grid: empty extent on an axis");
    // padded(a) is an int and the stride product a ptrdiff_t: both are checked, not left to overflow.
    int padded = 0;
    if (__builtin_mul_overflow(ghost_, 2, &padded) || __builtin_add_overflow(n_[a], padded, &padded))
      throw std::invalid_argument("Grid: cells plus ghost layers on an axis overflow an int");
    dx_[a] = (hi_[a] - lo_[a]) / n_[a];
    stride_[a] = s;
    if (__builtin_mul_overflow(s, static_cast<std::ptrdiff_t>(padded), &s))
      throw std::invalid_argument("Grid: the number of cells overflows the storage index");
  }
}

template <int D>
Grid<D> Grid<D>::block(const Vec<D>& lo, const Vec<D>& hi, const Index<D>& global_cells,
                       const Index<D>& first, const Index<D>& cells, int ghost) {
  Grid g(lo, hi, global_cells, ghost);  // the global spacing, and the checks of the global counts
  for (int a = 0; a < D; ++a)
    if (first[a] < 0 || cells[a] < 1 || first[a] > global_cells[a] - cells[a])
      throw std::invalid_argument("Grid::block: the block is not inside the global grid");
  g.n_ = cells;
  g.first_ = first;
  g.set_strides();
  return g;
}

template <int D>
Grid<D> Grid<D>::beside(int axis, int side, int layers) const {
  Grid g = *this;
  g.ghost_ = 0;
  g.n_[axis] = layers;
  g.first_[axis] = side ? first_[axis] + n_[axis] : first_[axis] - layers;
  g.set_strides();
  return g;
}

template <int D>
void Grid<D>::set_strides() {
  std::ptrdiff_t s = 1;
  for (int a = 0; a < D; ++a) {
    stride_[a] = s;
    s *= static_cast<std::ptrdiff_t>(n_[a] + 2 * ghost_);
  }
}

template <int D>
std::size_t Grid<D>::interior_size() const {
  std::size_t s = 1;
  for (int a = 0; a < D; ++a) s *= static_cast<std::size_t>(n_[a]);
  return s;
}

template <int D>
std::size_t Grid<D>::padded_size() const {
  std::size_t s = 1;
  for (int a = 0; a < D; ++a) s *= static_cast<std::size_t>(n_[a] + 2 * ghost_);
  return s;
}

template class Grid<1>;
template class Grid<2>;
template class Grid<3>;

}  // namespace masslab::core
