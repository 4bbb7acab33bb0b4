// KernelBoxFraction: the part of a kernel inside a box as one radial integral of W(r) r^(D-1) times the
// measure of the sphere of radius r inside the box (Gauss-Bonnet in 3D), or by inclusion-exclusion where an
// axis has both its faces within the support; see the header for the formulas.
#include "sph/kernel_box_fraction.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <utility>

#include "core/quadrature.hpp"

namespace masslab::sph {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kNone = -std::numeric_limits<double>::infinity();  // no plane on this axis

// The split points of the radial integral: knots and kinks. A point where the integrand has a square-root end
// (a sphere touching a plane, a line or a point where planes meet) is marked: pieces near it are mapped.
// Points past the interval are kept: a square-root point just beyond it is still near.
struct Cuts {
  std::array<double, 16> at{};
  std::array<bool, 16> root{};
  int n = 0;
  void add(double x, bool square_root) {
    if (n == static_cast<int>(at.size())) throw std::logic_error("KernelBoxFraction: too many split points");
    root[n] = square_root;
    at[n++] = x;
  }
};

// Gauss-Legendre on each piece of [0, hi] between the cuts. A square-root point s near a piece [a, b] (at an
// end, or closer to it than its length: nearby, it still slows Gauss-Legendre to algebraic convergence)
// anchors the map x = s + (b - s) u^2, u from sqrt((a - s) / (b - s)) to 1 (s below; mirrored for s above),
// which makes sqrt(x - s) smooth and keeps a polynomial one of twice the degree; a piece with such points on
// both sides is halved.
template <std::size_t N, class G>
double integrate_pieces(const std::array<double, N>& node, const std::array<double, N>& weight, G&& g,
                        double hi, Cuts cuts) {
  std::array<int, 16> order{};
  for (int i = 0; i < cuts.n; ++i) order[i] = i;
  std::sort(order.begin(), order.begin() + cuts.n, [&](int i, int j) { return cuts.at[i] < cuts.at[j]; });
  // Points a few rounding errors apart (planes at the same distance, seen through different products) are
  // one: a piece between them would be empty to the map.
  for (int i = 1; i < cuts.n; ++i)
    if (cuts.at[order[i]] - cuts.at[order[i - 1]] < 1e-13) cuts.at[order[i]] = cuts.at[order[i - 1]];
  auto plain = [&](double a, double b) {
    double s = 0.0;
    for (std::size_t k = 0; k < N; ++k) s += weight[k] * g(a + (b - a) * node[k]);
    return (b - a) * s;
  };
  // int over [from, to] (either order) with a square-root point at `root`, not inside it, nearer `from`.
  auto anchored = [&](double root, double from, double to) {
    const double span = to - root, u0 = std::sqrt((from - root) / span), du = 1.0 - u0;
    double s = 0.0;
    for (std::size_t k = 0; k < N; ++k) {
      const double u = u0 + du * node[k];
      s += weight[k] * 2.0 * u * g(root + span * u * u);
    }
    return span * du * s;
  };
  // The nearest and second nearest square-root points at or below a and at or above b.
  struct Near {
    double below = -std::numeric_limits<double>::infinity(),
           below2 = -std::numeric_limits<double>::infinity();
    double above = std::numeric_limits<double>::infinity(), above2 = std::numeric_limits<double>::infinity();
  };
  auto near = [&](double a, double b) {
    Near p;
    for (int i = 0; i < cuts.n; ++i) {
      if (!cuts.root[i]) continue;
      const double c = cuts.at[i];
      if (c <= a && c > p.below)
        p.below2 = std::exchange(p.below, c);
      else if (c < p.below && c > p.below2)
        p.below2 = c;  // a point twice (planes at the same distance) is one
      if (c >= b && c < p.above)
        p.above2 = std::exchange(p.above, c);
      else if (c > p.above && c < p.above2)
        p.above2 = c;
    }
    return p;
  };
  // Two square-root points close together on one side (a circle meeting a plane just where the planes' corner
  // is): the map clears the nearer, and the piece is cut in a geometric series (ratio 3) away from them so
  // that the other is never much nearer than a part is long.
  auto piece = [&](auto&& self, double a, double b) -> double {
    const Near p = near(a, b);
    const double length = b - a;
    if (a - p.below2 < 0.25 * length) {
      const double cut = a + 2.0 * (a - p.below2);
      return self(self, a, cut) + self(self, cut, b);
    }
    if (p.above2 - b < 0.25 * length) {
      const double cut = b - 2.0 * (p.above2 - b);
      return self(self, a, cut) + self(self, cut, b);
    }
    const bool near_below = a - p.below < length, near_above = p.above - b < length;
    const double mid = 0.5 * (a + b);
    if (near_below && near_above) return anchored(p.below, a, mid) - anchored(p.above, b, mid);
    if (near_below) return anchored(p.below, a, b);
    if (near_above) return -anchored(p.above, b, a);
    return plain(a, b);
  };
  double sum = 0.0, a = 0.0;
  for (int i = 0; i < cuts.n; ++i) {
    const double c = cuts.at[order[i]];
    if (c <= a || c >= hi) continue;
    sum += piece(piece, a, c);
    a = c;
  }
  return sum + piece(piece, a, hi);
}

// Half the angle of the arc of a unit circle where cos t > p: pi for p <= -1, 0 for p >= 1.
double half_arc(double p) {
  return p <= -1.0 ? kPi : p >= 1.0 ? 0.0 : std::acos(p);
}

// The unit circle's part {cos t > p, sin t > q}: the overlap of the arcs (-alpha, alpha), (pi/2 - beta, pi/2
// + beta).
double circle_beyond(double p, double q) {
  const double alpha = half_arc(p), beta = half_arc(q);
  if (alpha == 0.0 || beta == 0.0) return 0.0;
  if (alpha == kPi) return 2.0 * beta;
  if (beta == kPi) return 2.0 * alpha;
  double s = 0.0;
  for (int k = -1; k <= 1; ++k)
    s += std::max(0.0, std::min(alpha, 0.5 * kPi + beta + 2.0 * kPi * k) -
                           std::max(-alpha, 0.5 * kPi - beta + 2.0 * kPi * k));
  return s;
}

// The unit sphere's part {x_a > c_a, a = 0, 1, 2} (c_a = kNone: no plane) where that part is connected, by
// Gauss-Bonnet, area = 2 pi chi - sum_a c_a theta_a - sum_v (pi - alpha_v): the circle x_a = c_a has radius
// rho_a = sqrt(1 - c_a^2) and geodesic curvature c_a / rho_a, so its boundary arcs of total angle theta_a
// (about the axis a) add c_a theta_a; where the circles of a and b meet, the interior angle is alpha =
// acos(c_a c_b / (rho_a rho_b)); and chi = 2 - (the boundary cycles), traced through the vertices (labelled
// by the third axis and the sign of that coordinate). The part is connected where a plane is missing or some
// c_a >= 0 (it is then a graph over a convex set of the other two coordinates).
double connected_sphere_beyond(const std::array<double, 3>& c) {
  std::array<double, 3> rho{};
  std::array<bool, 3> circle{};
  bool any = false;
  for (int a = 0; a < 3; ++a) {
    if (c[a] >= 1.0) return 0.0;
    circle[a] = c[a] > -1.0;
    rho[a] = circle[a] ? std::sqrt(1.0 - c[a] * c[a]) : 0.0;
    any = any || circle[a];
  }
  if (!any) return 4.0 * kPi;
  std::array<int, 6> parent{0, 1, 2, 3, 4, 5};
  std::array<bool, 6> vertex{};
  auto root = [&](int v) {
    while (parent[v] != v) v = parent[v];
    return v;
  };
  auto arc = [&](int v, int w) {  // a boundary arc from vertex v to vertex w
    vertex[v] = vertex[w] = true;
    parent[root(v)] = root(w);
  };
  auto label = [](int third, bool positive) { return 2 * third + (positive ? 1 : 0); };
  int full_circles = 0;
  double curvature = 0.0;
  for (int i = 0; i < 3; ++i) {
    if (!circle[i]) continue;
    // On circle i, t about axis i: x_j = rho_i cos t, x_k = rho_i sin t.
    const int j = (i + 1) % 3, k = (i + 2) % 3;
    const double alpha = circle[j] ? half_arc(c[j] / rho[i]) : kPi,
                 beta = circle[k] ? half_arc(c[k] / rho[i]) : kPi;
    if (alpha == 0.0 || beta == 0.0) continue;
    double theta = 0.0;
    if (alpha == kPi && beta == kPi) {
      ++full_circles;
      theta = 2.0 * kPi;
    } else if (alpha == kPi) {  // the plane of k alone: from its vertex at x_j > 0 to the one at x_j < 0
      theta = 2.0 * beta;
      arc(label(j, true), label(j, false));
    } else if (beta == kPi) {
      theta = 2.0 * alpha;
      arc(label(k, false), label(k, true));
    } else {
      for (int s = -1; s <= 1; ++s) {
        const double lo_k = 0.5 * kPi - beta + 2.0 * kPi * s, hi_k = 0.5 * kPi + beta + 2.0 * kPi * s;
        const double lo = std::max(-alpha, lo_k), hi = std::min(alpha, hi_k);
        if (!(hi > lo)) continue;
        theta += hi - lo;
        // An end on the plane of j is a vertex with circle j (third axis k, sign of sin t); on that of k,
        // with circle k (third axis j, sign of cos t).
        arc(-alpha >= lo_k ? label(k, false) : label(j, true),
            alpha <= hi_k ? label(k, true) : label(j, false));
      }
    }
    curvature += c[i] * theta;
  }
  int cycles = full_circles;
  double exterior = 0.0;
  for (int v = 0; v < 6; ++v) {
    if (!vertex[v]) continue;
    if (root(v) == v) ++cycles;
    const int a = (v / 2 + 1) % 3, b = (v / 2 + 2) % 3;
    exterior += kPi - std::acos(std::clamp(c[a] * c[b] / (rho[a] * rho[b]), -1.0, 1.0));
  }
  if (cycles == 0) return 0.0;  // a plane cuts the sphere and nothing of it bounds the region: empty
  return std::max(0.0, 2.0 * kPi * (2 - cycles) - curvature - exterior);
}

// Two planes, {x > a, y > b} (most particles near the box's edges), in closed form: Gauss-Bonnet over the
// lens between the circles where they meet (a^2 + b^2 < 1), else a cap, nothing, or the sphere less two caps.
double lens_beyond(double a, double b) {
  auto cap = [](double c) { return c <= -1.0 ? 4.0 * kPi : 2.0 * kPi * (1.0 - c); };
  if (a >= 1.0 || b >= 1.0) return 0.0;
  if (a <= -1.0) return cap(b);
  if (b <= -1.0) return cap(a);
  if (a * a + b * b >= 1.0) {
    if (a >= 0.0 && b >= 0.0) return 0.0;
    if (a < 0.0 && b < 0.0) return -2.0 * kPi * (a + b);
    return cap(std::max(a, b));  // the cap of the positive one lies beyond the other plane
  }
  const double rho_a = std::sqrt(1.0 - a * a), rho_b = std::sqrt(1.0 - b * b);
  return std::max(0.0, 2.0 * std::acos(std::clamp(a * b / (rho_a * rho_b), -1.0, 1.0)) -
                           2.0 * a * std::acos(std::clamp(b / rho_a, -1.0, 1.0)) -
                           2.0 * b * std::acos(std::clamp(a / rho_b, -1.0, 1.0)));
}

// Any part {x_a > c_a}. With every c_a in (-1, 0), the complement's caps x_a < c_a overlapping pairwise
// (c_a^2 + c_b^2 < 1) and |c| > 1 (so that c / |c| lies in the part), the part is in two: a small triangle
// left between the three caps. It is then taken through its complement, whose planes -c_a are positive, by
// inclusion-exclusion, area(c) = 4 pi - area(-c) - sum_a cap(c_a) + sum_{a<b} area(c_a, c_b).
double sphere_beyond(const std::array<double, 3>& c) {
  bool split = c[0] * c[0] + c[1] * c[1] + c[2] * c[2] > 1.0;
  for (int a = 0; a < 3; ++a)
    split = split && c[a] > -1.0 && c[a] < 0.0 && c[a] * c[a] + c[(a + 1) % 3] * c[(a + 1) % 3] < 1.0;
  if (!split) return connected_sphere_beyond(c);
  double area = 4.0 * kPi - connected_sphere_beyond({-c[0], -c[1], -c[2]});
  for (int a = 0; a < 3; ++a) {
    area -= 2.0 * kPi * (1.0 - c[a]);
    std::array<double, 3> pair = c;
    pair[a] = kNone;
    area += connected_sphere_beyond(pair);
  }
  return std::max(0.0, area);
}

template <class S, int D>
struct RadialMass {
  static constexpr double kQ = S::kSupport;
  static double w(double q) { return S::template sigma<D>() * S::template f<D>(q); }

  // The measure of the sphere of radius r beyond every plane x_a = c_a, divided by r^(D-1).
  static double sphere(const std::array<double, D>& c, double r) {
    if constexpr (D == 1) {
      return (r > c[0] ? 1.0 : 0.0) + (-r > c[0] ? 1.0 : 0.0);
    } else if constexpr (D == 2) {
      return circle_beyond(c[0] / r, c[1] / r);
    } else {
      const int planes = (c[0] != kNone) + (c[1] != kNone) + (c[2] != kNone);
      if (planes == 1) {  // a cap (Archimedes: 2 pi times its height), most particles near the box's sides
        const double e = std::max({c[0], c[1], c[2]}) / r;
        return 2.0 * kPi * (1.0 - std::clamp(e, -1.0, 1.0));
      }
      if (planes == 2) {
        const int missing = c[0] == kNone ? 0 : c[1] == kNone ? 1 : 2;
        return lens_beyond(c[(missing + 1) % 3] / r, c[(missing + 2) % 3] / r);
      }
      return sphere_beyond({c[0] / r, c[1] / r, c[2] / r});
    }
  }

  // int_0^Q W(r) r^(D-1) sphere(c, r) dr: the kernel's mass in {x_a > c_a for every a}.
  template <std::size_t N>
  static double beyond(const std::array<double, N>& node, const std::array<double, N>& weight,
                       const std::array<double, D>& c) {
    Cuts cuts;
    for (int k = 1; k < static_cast<int>(kQ); ++k) cuts.add(k, false);
    for (int a = 0; a < D; ++a) {
      if (c[a] == kNone) continue;
      cuts.add(std::abs(c[a]), D > 1);
      // c_a / r also branches at r = -|c_a|: outside the interval, but near its start where |c_a| is small.
      if (D > 1) cuts.add(-std::abs(c[a]), true);
      for (int b = a + 1; b < D; ++b)
        if (c[b] != kNone) cuts.add(std::hypot(c[a], c[b]), true);
    }
    if (D == 3 && c[0] != kNone && c[1] != kNone && c[2] != kNone)
      cuts.add(std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]), true);
    return integrate_pieces<N>(
        node, weight,
        [&](double r) {
          double area = sphere(c, r);
          for (int p = 1; p < D; ++p) area *= r;
          return w(r) * area;
        },
        kQ, cuts);
  }
};

}  // namespace

template <int D>
KernelBoxFraction<D>::KernelBoxFraction(KernelKind kernel) : kernel_(kernel) {
  const core::GaussLegendre gl(kPoints);
  for (int k = 0; k < kPoints; ++k) {
    node_[k] = 0.5 * (1.0 + gl.nodes[k]);
    weight_[k] = 0.5 * gl.weights[k];
  }
}

template <int D>
double KernelBoxFraction<D>::operator()(const std::array<std::array<double, 2>, D>& distance) const {
  return with_kernel(kernel_, [&](auto shape) {
    using R = RadialMass<decltype(shape), D>;
    // The faces the support crosses.
    std::array<int, 2 * D> axis{};
    std::array<double, 2 * D> d{};
    int n = 0;
    bool both_sides = false;
    for (int a = 0; a < D; ++a) {
      int crossed = 0;
      for (int side = 0; side < 2; ++side) {
        const double e = distance[a][side];
        if (e <= -R::kQ) return 0.0;  // the whole support beyond this face
        if (e < R::kQ) {
          axis[n] = a;
          d[n++] = e;
          ++crossed;
        }
      }
      both_sides = both_sides || crossed == 2;
    }
    if (n == 0) return 1.0;
    double phi = 0.0;
    if (!both_sides) {
      // Inside is x_a < d_a along each face's outward normal, i.e. -x_a > -d_a: the kernel is symmetric.
      std::array<double, D> c;
      c.fill(kNone);
      for (int f = 0; f < n; ++f) c[axis[f]] = -d[f];
      phi = R::beyond(node_, weight_, c);
    } else {
      // 1 - sum_f P(f) + sum_{f, g} P(f, g) - ...: the mass beyond each set of faces of distinct axes (the
      // regions beyond the two faces of one axis are disjoint).
      for (unsigned set = 0; set < (1u << n); ++set) {
        std::array<double, D> c;
        c.fill(kNone);
        bool distinct = true;
        int size = 0;
        for (int f = 0; f < n; ++f)
          if (set >> f & 1u) {
            distinct = distinct && c[axis[f]] == kNone;
            c[axis[f]] = d[f];
            ++size;
          }
        if (!distinct) continue;
        phi += (size % 2 ? -1.0 : 1.0) * (size == 0 ? 1.0 : R::beyond(node_, weight_, c));
      }
    }
    return std::clamp(phi, 0.0, 1.0);
  });
}

template class KernelBoxFraction<1>;
template class KernelBoxFraction<2>;
template class KernelBoxFraction<3>;

}  // namespace masslab::sph
