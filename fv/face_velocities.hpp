// Normal velocities u . n at the faces of a uniform grid: point values at face centres, or, for
// divergence-free fields, face averages from the stream function (2D: psi differences at the face's corners
// over the face length) or the vector potential (3D: the circulation of A around the face over its area,
// Stokes), so a uniform density stays uniform to round-off. Steady fields: computed once; separable fields u
// = g(t) u(x, 0): once, scaled by g(t); a uniform field (no walls on the axis): one number per axis. Walls:
// zero on their boundary faces.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <vector>

#include "core/box.hpp"
#include "core/grid.hpp"
#include "core/velocity.hpp"

namespace masslab::fv {

template <int D>
class FaceVelocities {
 public:
  // `ghosted`: the grid with its ghost layers (the interior sets the faces).
  FaceVelocities(const core::Grid<D>& ghosted, const core::Box<D>& box,
                 const core::VelocityField<D>& velocity);

  // The faces at time t (nothing to do for steady fields or the time of the last call).
  void update(double t);
  // sum over axes of max |u . n| / dx at time t.
  double signal_rate(double t);
  // The largest |u . n| over the faces of each axis at time t: signal_rate is sum_a max_a / dx_a.
  std::array<double, D> max_speeds(double t);

  bool active(int axis) const { return active_[axis]; }  // some face velocity of the axis is nonzero
  // A distributed block: the axis is active where it is on any rank (set after each update).
  void set_active(int axis, bool active) { active_[axis] = active; }
  bool uniform(int axis) const { return uniform_axis_[axis]; }
  double uniform_value(int axis) const { return uniform_u_[axis]; }
  // The velocities of the row of faces of `axis` starting at face f (x contiguous); only where
  // !uniform(axis).
  const double* row(int axis, const core::Index<D>& f) const {
    return face_u_[axis].data() + offset(axis, f);
  }
  // The normal velocity of face f of `axis` (face f lies on the low side of cell f).
  double at(int axis, const core::Index<D>& f) const {
    return uniform_axis_[axis] ? uniform_u_[axis] : face_u_[axis][offset(axis, f)];
  }

 private:
  void compute(int axis, double t, std::vector<double>& out) const;
  double uniform_velocity(int axis, double t) const;  // a uniform field's component along axis at time t
  std::size_t offset(int axis, const core::Index<D>& f) const {
    std::size_t o = 0;
    for (int b = 0; b < D; ++b) o += static_cast<std::size_t>(f[b]) * stride_[axis][b];
    return o;
  }

  core::Grid<D> grid_;
  core::Box<D> box_;
  core::VelocityField<D> velocity_;
  std::array<std::array<std::size_t, D>, D> stride_{};  // [axis][b]
  std::array<bool, D> active_{}, uniform_axis_{};
  std::array<double, D> uniform_u_{};
  std::array<std::vector<double>, D> face_u_, face_shape_;  // shape: separable fields at g = 1
  double time_;
  bool fixed_ = false;
  std::optional<std::array<double, D>> steady_max_;  // max_speeds of a steady field, once computed
  std::array<double, D> shape_max_{};                // separable fields: the largest |shape| of each axis
};

extern template class FaceVelocities<1>;
extern template class FaceVelocities<2>;
extern template class FaceVelocities<3>;

}  // namespace masslab::fv
