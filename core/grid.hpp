// Uniform Cartesian grid of D dimensions with a ghost layer: counts, spacing, centres, volumes, face areas.
// It holds no data; storage is CellField<D>, laid out x fastest with `ghost` extra cells on every side.
// A grid may be a block of a larger one (one MPI rank's part, core/decomposition.hpp): cells first() ..
// first() + cells() - 1 of global_cells() on the same box lo() .. hi(), with the global spacing and the
// global cell positions bit for bit (a position is computed from the global index), so that a distributed run
// evaluates every profile, velocity and quadrature node exactly where one process does.
#pragma once

#include <array>
#include <cstddef>
#include <utility>

#include "core/box.hpp"
#include "core/vec.hpp"

namespace masslab::core {

template <int D>
class Grid {
 public:
  Grid(const Vec<D>& lo, const Vec<D>& hi, const Index<D>& cells, int ghost = 0);
  // Cells first .. first + cells - 1 (each axis) of the grid of global_cells on lo .. hi.
  static Grid block(const Vec<D>& lo, const Vec<D>& hi, const Index<D>& global_cells, const Index<D>& first,
                    const Index<D>& cells, int ghost = 0);

  const Vec<D>& lo() const { return lo_; }
  const Vec<D>& hi() const { return hi_; }
  const Vec<D>& dx() const { return dx_; }
  int cells(int axis) const { return n_[axis]; }
  const Index<D>& cells() const { return n_; }
  // Global index of local cell 0, and the global grid's cells per axis (zeros and cells() for a whole grid).
  const Index<D>& first() const { return first_; }
  const Index<D>& global_cells() const { return global_; }
  bool is_block() const { return first_ != Index<D>{} || global_ != n_; }
  // Position of the cell face (node) k along `axis`, k a local index (0 .. cells(axis)).
  double node(int axis, int k) const { return lo_[axis] + (first_[axis] + k) * dx_[axis]; }
  int ghost() const { return ghost_; }
  std::size_t interior_size() const;
  std::size_t padded_size() const;
  int padded(int axis) const { return n_[axis] + 2 * ghost_; }
  // Distance in storage between neighbours along `axis`.
  std::ptrdiff_t stride(int axis) const { return stride_[axis]; }
  // Storage offset of cell i (interior cells are 0..n-1 on each axis; ghosts are -ghost..-1 and
  // n..n+ghost-1).
  std::ptrdiff_t offset(const Index<D>& i) const {
    std::ptrdiff_t o = 0;
    for (int a = 0; a < D; ++a) o += static_cast<std::ptrdiff_t>(i[a] + ghost_) * stride_[a];
    return o;
  }
  Vec<D> center(const Index<D>& i) const {
    Vec<D> x;
    for (int a = 0; a < D; ++a) x[a] = lo_[a] + (first_[a] + i[a] + 0.5) * dx_[a];
    return x;
  }
  Vec<D> cell_lo(const Index<D>& i) const {
    Vec<D> x;
    for (int a = 0; a < D; ++a) x[a] = lo_[a] + (first_[a] + i[a]) * dx_[a];
    return x;
  }
  // Products in sorted order: the same cell volume and face areas however the axes are permuted, so that a
  // profile along x or along z gives bit-identical masses.
  double volume() const { return sorted_product(-1); }
  double face_area(int axis) const { return sorted_product(axis); }
  double domain_volume() const { return (hi_ - lo_).prod(); }
  // The same geometry with another ghost width.
  Grid with_ghost(int ghost) const { return block(lo_, hi_, global_, first_, n_, ghost); }
  // The `layers` cells beside `side` of `axis` (the ghost cells there) as a grid of their own, without
  // ghosts: the other axes' cells as here, every position from the global index as here, bit for bit (inflow
  // data of a side in one call, fv/ghost_fill.hpp).
  Grid beside(int axis, int side, int layers) const;
  // The same box, cells, block and ghost width.
  bool operator==(const Grid& o) const {
    return lo_ == o.lo_ && hi_ == o.hi_ && n_ == o.n_ && first_ == o.first_ && global_ == o.global_ &&
           ghost_ == o.ghost_;
  }

  // Calls f(Index<D>) for every interior cell, x fastest.
  template <class F>
  void for_each_cell(F&& f) const {
    Index<D> i{};
    for_each_rec<D - 1>(i, f);
  }

 private:
  void set_strides();  // stride_ from n_ and ghost_ (x fastest)
  double sorted_product(int skip) const {
    std::array<double, D> f{};
    int m = 0;
    for (int a = 0; a < D; ++a)
      if (a != skip) f[m++] = dx_[a];
    for (int i = 1; i < m; ++i)  // insertion sort: at most three entries
      for (int k = i; k > 0 && f[k] < f[k - 1]; --k) std::swap(f[k], f[k - 1]);
    double p = 1.0;
    for (int k = 0; k < m; ++k) p *= f[k];
    return p;
  }

  template <int A, class F>
  void for_each_rec(Index<D>& i, F& f) const {
    for (i[A] = 0; i[A] < n_[A]; ++i[A]) {
      if constexpr (A == 0)
        f(static_cast<const Index<D>&>(i));
      else
        for_each_rec<A - 1>(i, f);
    }
  }

  Vec<D> lo_, hi_, dx_;
  Index<D> n_, first_{}, global_;
  int ghost_;
  std::array<std::ptrdiff_t, D> stride_;
};

extern template class Grid<1>;
extern template class Grid<2>;
extern template class Grid<3>;

}  // namespace masslab::core
