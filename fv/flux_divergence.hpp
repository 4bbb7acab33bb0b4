// The weak-form right-hand side d(rho_bar_i)/dt = -(1/V_i) sum_faces F_f A_f on a uniform grid (DESIGN.md section 1),
// applied axis by axis over pencils of cells: ghost cells from the boundary conditions, face velocities u . n at
// face centres (computed once for steady fields, at every stage time otherwise), one upwind flux per face.
// Axes whose velocity is identically zero are skipped; a uniform velocity is a number, not an array.
// Outflow ghosts extrapolate the interior cell averages with a polynomial of the reconstruction's degree
// (constant for donor, linear for PLM, quartic for PPM and WENO5), so an outflow boundary does not cost order.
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

template <int D>
class FluxDivergence {
 public:
  // Cell average of the inflow density over the cell [lo, hi] at time t.
  using InflowData = std::function<double(const core::Vec<D>& lo, const core::Vec<D>& hi, double t)>;

  FluxDivergence(const core::Grid<D>& grid, const core::Box<D>& box, const core::VelocityField<D>& velocity,
                 const SchemeInfo& scheme, InflowData inflow);

  // dydt = -div_h(F(y)) at time t; y and dydt hold the interior cells, x fastest. If dydt has one entry more,
  // it receives the net outflow rate through the domain boundary, sum over boundary faces of F A (outward), so
  // that the time integral B of that entry keeps mass + B constant to round-off on open domains as well.
  void operator()(double t, std::span<const double> y, std::span<double> dydt);
  // sum over axes of max |u . n| / dx at time t: the CFL number is dt times this.
  double signal_rate(double t);
  bool axis_active(int axis) const { return active_[axis]; }
  const core::Grid<D>& grid() const { return grid_; }

 private:
  void update_face_velocities(double t);
  void fill_ghosts(int axis, double t);
  // Calls f(pencil number, first interior cell) for every pencil along `axis`.
  template <class F>
  void for_each_pencil(int axis, F&& f) const;
  std::ptrdiff_t interior_offset(const core::Index<D>& i) const;

  core::Grid<D> grid_;  // with the scheme's ghost layer
  core::Box<D> box_;
  core::VelocityField<D> velocity_;
  SchemeInfo scheme_;
  InflowData inflow_;
  std::array<std::ptrdiff_t, D> interior_stride_;
  std::array<int, D> pencils_;
  std::array<bool, D> active_{}, uniform_axis_{};
  std::array<double, D> uniform_u_{};
  std::array<std::vector<double>, D> face_u_;  // per axis: pencil-major, n + 1 faces per pencil
  // Outflow ghosts: polynomial extrapolation of the cell averages (exact for polynomials of degree
  // outflow_degree), so the upwind face value at an outflow boundary keeps the scheme's order.
  // outflow_weights_[k - 1][j]: weight of the j-th interior cell from the boundary for ghost layer k.
  std::vector<std::vector<double>> outflow_weights_;
  double face_time_;
  bool faces_fixed_ = false;
  std::vector<double> q_, pencil_, flux_;
};

extern template class FluxDivergence<1>;
extern template class FluxDivergence<2>;
extern template class FluxDivergence<3>;

}  // namespace masslab::fv
