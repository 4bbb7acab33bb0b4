// The part of one particle's kernel inside an axis-aligned box, phi_j = integral over the box of W(x - x_j,
// h_j) dx, so that the SPH interpolant rho(x) = sum_j m_j W(x - x_j, h_j) holds M = sum_j m_j phi_j inside a
// box with open sides, with no grid: the projection on cells (sph/projection.*) summed over a grid that spans
// the box is the same integral up to its tensor rule's error (1.5e-7 of M on expansion_3d at 12^3, 1.3e-6 at
// 32^3), at a ninth of the cost (expansion_3d at 32^3 particles: 72 history rows in 3.1 s against 27 s).
//
// In units of h, with the box's faces at distances d_a along the axes (one face an axis within the support),
// the inside is {x_a < d_a} and, W being radial, phi is one integral over the radius,
//   phi = int_0^Q W(r) r^(D-1) S(-d / r) dr,
// S(c) the measure of the unit sphere's part {x_a > c_a}: two points or none (1D), an arc (2D), and in 3D the
// area by Gauss-Bonnet (circle x_a = c_a of geodesic curvature c_a / sqrt(1 - c_a^2); see sphere_beyond in
// the .cpp). An axis with both faces within the support (a box narrower than the kernel) is taken by
// inclusion-exclusion over the faces, phi = 1 - sum_f P(f) + sum_{f,g} P(f, g) - ..., P the same integral
// beyond the faces named (the regions beyond the two faces of one axis are disjoint). The radial integral is
// split at the kernel's knots and where S has a kink, and a piece near a point where S has a square-root end
// (a sphere touching a plane, a line or a corner of the planes) is mapped by r = s + (b - s) u^2 before
// Gauss-Legendre in u: 12 points a piece keep phi within 1e-11 of 48.
#pragma once

#include <array>

#include "sph/kernel.hpp"

namespace masslab::sph {

template <int D>
class KernelBoxFraction {
 public:
  explicit KernelBoxFraction(KernelKind kernel);

  // distance[a][side]: from the particle to the lower (side 0) or upper (side 1) face of axis a, in units of
  // its h, positive inside the box; +infinity where there is no face (a periodic axis). 0 for a particle
  // whose support lies wholly beyond a face, 1 for one whose support touches none.
  double operator()(const std::array<std::array<double, 2>, D>& distance) const;

 private:
  static constexpr int kPoints = 12;  // Gauss-Legendre points a piece
  KernelKind kernel_;
  // Gauss-Legendre on [0, 1]: int_a^b g = (b - a) sum_k weight_k g(a + (b - a) node_k) for a polynomial g.
  std::array<double, kPoints> node_{}, weight_{};
};

}  // namespace masslab::sph
