// The weak-form right-hand side d(rho_bar_i)/dt = -(1/V_i) sum_faces F_f A_f on a uniform grid (DESIGN.md section 1),
// dimension by dimension: x faces row by row, y and z faces as rows of x-contiguous faces, each face flux once,
// OpenMP over rows, no allocation per call. Face velocities: normal components at face centres, or, for
// divergence-free fields, face averages from the stream function (2D: psi differences at the face's corners) or
// the vector potential (3D: circulation of A around the face, Stokes), so a uniform density stays uniform to
// round-off. Steady fields: face velocities once; separable fields u = g(t) u(x, 0): once, scaled by g(t).
// Axes with zero velocity are skipped; a uniform velocity is a number. Sparse mode skips rows whose cells and
// stencil neighbours are all exactly zero (bit-identical to the dense sweep). Outflow ghosts extrapolate the
// interior cell averages with a polynomial of the reconstruction's degree (constant for donor, linear for PLM,
// quartic for PPM and WENO5), so an outflow boundary does not cost order.
#pragma once

#include <array>
#include <functional>
#include <span>
#include <vector>

#include "core/box.hpp"
#include "core/grid.hpp"
#include "core/velocity.hpp"
#include "fv/scheme.hpp"

namespace masslab::fv {

struct SweepCounters {
  std::array<long, 3> face_rows{};     // face rows computed per axis
  std::array<long, 3> skipped_rows{};  // face rows skipped as exactly zero (sparse mode)
};

template <int D>
class FluxDivergence {
 public:
  // Cell average of the inflow density over the cell [lo, hi] at time t.
  using InflowData = std::function<double(const core::Vec<D>& lo, const core::Vec<D>& hi, double t)>;

  FluxDivergence(const core::Grid<D>& grid, const core::Box<D>& box, const core::VelocityField<D>& velocity,
                 const SchemeInfo& scheme, InflowData inflow, bool sparse = false);

  // dydt = -div_h(F(y)) at time t; y and dydt hold the interior cells, x fastest. If dydt has one entry more,
  // it receives the net outflow rate through the domain boundary, sum over boundary faces of F A (outward), so
  // that the time integral B of that entry keeps mass + B constant to round-off on open domains as well.
  void operator()(double t, std::span<const double> y, std::span<double> dydt);
  // sum over axes of max |u . n| / dx at time t: the CFL number is dt times this.
  double signal_rate(double t);
  bool axis_active(int axis) const { return active_[axis]; }
  const core::Grid<D>& grid() const { return grid_; }
  const SweepCounters& counters() const { return counters_; }

 private:
  void update_face_velocities(double t);
  void compute_faces(int axis, double t, std::vector<double>& out) const;
  void fill_ghosts(int axis, double t);
  void sweep_x(bool first, double* dydt);
  void sweep_transverse(int axis, bool first, double* dydt);
  // Row flags: index of the x-row through padded cell i (i[0] ignored).
  std::size_t row_index(const core::Index<D>& i) const;
  std::ptrdiff_t interior_offset(const core::Index<D>& i) const;
  // First cell of interior x-row number r (rows numbered over y, then z).
  core::Index<D> row_start(long r) const;
  std::size_t face_offset(int axis, const core::Index<D>& i) const;

  core::Grid<D> grid_;  // with the scheme's ghost layer
  core::Box<D> box_;
  core::VelocityField<D> velocity_;
  SchemeInfo scheme_;
  InflowData inflow_;
  bool sparse_;
  std::array<std::ptrdiff_t, D> interior_stride_{};
  std::array<std::array<std::size_t, D>, D> face_stride_{};  // [axis][b]
  std::array<bool, D> active_{}, uniform_axis_{};
  std::array<double, D> uniform_u_{};
  std::array<std::vector<double>, D> face_u_, face_shape_;  // shape: separable fields at g = 1
  std::vector<std::vector<double>> outflow_weights_;        // [ghost layer - 1][interior cell from the boundary]
  double face_time_;
  bool faces_fixed_ = false;
  std::vector<double> q_;
  std::vector<unsigned char> row_nonzero_;                 // per padded x-row, sparse mode only
  std::vector<std::vector<double>> scratch_;               // per thread: two face rows
  std::vector<double> outflow_parts_;                      // per row unit, summed in a fixed order
  SweepCounters counters_;
};

extern template class FluxDivergence<1>;
extern template class FluxDivergence<2>;
extern template class FluxDivergence<3>;

}  // namespace masslab::fv
