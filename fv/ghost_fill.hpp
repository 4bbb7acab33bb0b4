// Ghost cells of the weak-form storage, kGhostLayers deep on each side of each axis: periodic copies, wall
// mirrors, inflow cell averages of the exact solution, and outflow extrapolation of the interior averages
// with the Lagrange polynomial of the scheme's extrapolation degree (constant for donor, linear for PLM,
// quartic for PPM and the fifth-order schemes: fv/reconstruction.hpp), so an outflow boundary does not cost
// order. Sparse mode keeps the row mask of the ghost rows: a row of zeros stays unwritten where its ghosts
// are zeros too.
#pragma once

#include <array>
#include <functional>
#include <optional>
#include <vector>

#include "core/box.hpp"
#include "core/grid.hpp"
#include "fv/face_velocities.hpp"
#include "fv/row_layout.hpp"

namespace masslab::fv {

// Cell average of the inflow density over the cell [lo, hi] at time t. Called from several OpenMP threads at
// once (fill_axis), as the exact solution may be.
template <int D>
using CellInflow = std::function<double(const core::Vec<D>& lo, const core::Vec<D>& hi, double t)>;

// Cell averages of the inflow density over every cell of `slab` (x fastest) at time t, or nullopt where the
// source has no faster way than CellInflow per cell.
template <int D>
using SlabInflow = std::function<std::optional<std::vector<double>>(const core::Grid<D>& slab, double t)>;

template <int D>
class GhostFill {
 public:
  // The references must outlive the filler (FluxDivergence owns all four).
  GhostFill(const core::Grid<D>& ghosted, const core::Box<D>& box, const FaceVelocities<D>& faces,
            const RowLayout<D>& rows, int extrapolation_degree, CellInflow<D> inflow);

  // Every ghost of `axis`, in parallel where the work is enough (inflow data by quadrature weigh more). Not
  // from inside a parallel region. row_nonzero: the row mask (sparse mode) or nullptr.
  void fill_axis(int axis, double t, double* q, unsigned char* row_nonzero);
  // The x ghosts of interior row r, both sides.
  void fill_x_row(long r, double t, double* q, unsigned char* row_nonzero);
  // Ghost row k (1 = next to the boundary) on `side` of y or z (axis 1 or 2), `other` the index along the
  // third axis (3D), x contiguous.
  void fill_row(int axis, int side, int k, int other, double t, double* q, unsigned char* row_nonzero);
  // True where a side of `axis` may take inflow data: those ghosts are filled by fill_axis, before a sweep.
  bool needs_inflow(int axis) const;
  // A distributed block: the ghosts of `side` of `axis` come from a neighbouring rank (fv/halo_exchange.hpp)
  // and are left alone here.
  void set_exchanged(int axis, int side) { exchanged_[axis][side] = true; }
  // Inflow data of a whole side's ghost cells in one call where the source offers it (the exact solution's
  // separable form: one-dimensional rows instead of a tensor quadrature per ghost cell); fill_axis asks it.
  void set_slab_inflow(SlabInflow<D> slab) { slab_inflow_ = std::move(slab); }

 private:
  // The box's boundary kind on `side` of `axis`, with inflow_outflow resolved by the boundary face of `cell`.
  core::Boundary side_kind(int axis, int side, core::Index<D> cell) const;
  // Ghost k of the line of n cells p[0], p[s], .., p[(n - 1) s].
  double ghost_value(int axis, core::Boundary kind, int side, int k, const double* p, std::ptrdiff_t s, int n,
                     const core::Index<D>& ghost_cell, double t) const;
  // Where ghost cell ghost_cell, layer k of `side` of `axis`, lies in that side's slab of inflow averages.
  std::size_t slab_index(int axis, int side, int k, const core::Index<D>& ghost_cell) const;

  const core::Grid<D>& grid_;
  const core::Box<D>& box_;
  const FaceVelocities<D>& faces_;
  const RowLayout<D>& rows_;
  CellInflow<D> inflow_;
  SlabInflow<D> slab_inflow_;
  // During fill_axis: the inflow averages of each side's ghost slab of slab_axis_ (empty: per cell).
  int slab_axis_ = -1;
  std::array<std::vector<double>, 2> slab_;
  std::array<std::array<bool, 2>, D> exchanged_{};
  std::vector<std::vector<double>> outflow_weights_;  // [ghost layer - 1][interior cell from the boundary]
};

extern template class GhostFill<1>;
extern template class GhostFill<2>;
extern template class GhostFill<3>;

}  // namespace masslab::fv
