// FaceVelocities: normal face velocities from point values, the stream function (2D) or the vector potential
// (3D, Stokes: circulation of A around the face), recomputed, rescaled by g(t) or kept, per the field's
// flags.
#include "fv/face_velocities.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/quadrature.hpp"

namespace masslab::fv {

using core::Boundary;
using core::Index;
using core::Vec;

namespace {

// Calls f(Index) for every index with lo[b] <= i[b] < hi[b], x fastest.
template <int D, class F>
void for_each_index(const Index<D>& lo, const Index<D>& hi, F&& f) {
  for (int b = 0; b < D; ++b)
    if (hi[b] <= lo[b]) return;
  Index<D> i = lo;
  for (;;) {
    f(static_cast<const Index<D>&>(i));
    int b = 0;
    while (b < D && ++i[b] == hi[b]) {
      i[b] = lo[b];
      ++b;
    }
    if (b == D) return;
  }
}

// The same, over OpenMP threads when there are many indices (f must be safe to call concurrently and write
// only its own index's entries; the results do not depend on the thread count).
template <int D, class F>
void for_each_index_parallel(const Index<D>& lo, const Index<D>& hi, F&& f) {
  long total = 1;
  for (int b = 0; b < D; ++b) {
    if (hi[b] <= lo[b]) return;
    total *= hi[b] - lo[b];
  }
#pragma omp parallel for schedule(static) if (total >= 4096)
  for (long k = 0; k < total; ++k) {
    Index<D> i;
    long r = k;
    for (int b = 0; b < D; ++b) {
      i[b] = lo[b] + static_cast<int>(r % (hi[b] - lo[b]));
      r /= hi[b] - lo[b];
    }
    f(static_cast<const Index<D>&>(i));
  }
}

}  // namespace

template <int D>
FaceVelocities<D>::FaceVelocities(const core::Grid<D>& ghosted, const core::Box<D>& box,
                                  const core::VelocityField<D>& velocity)
    : grid_(ghosted), box_(box), velocity_(velocity), time_(std::numeric_limits<double>::quiet_NaN()) {
  for (int a = 0; a < D; ++a) {
    std::size_t fs = 1;
    for (int b = 0; b < D; ++b) {
      stride_[a][b] = fs;
      fs *= static_cast<std::size_t>(grid_.cells(b) + (b == a));
    }
    const bool wall = box_.boundary[a][0] == Boundary::kWall || box_.boundary[a][1] == Boundary::kWall;
    uniform_axis_[a] = velocity_.uniform && !wall;
    if (!uniform_axis_[a]) face_u_[a].assign(fs, 0.0);
  }
  if (velocity_.time_factor) {
    // Separable field: the shape once, at t = 0 where g = 1.
    for (int a = 0; a < D; ++a) {
      if (uniform_axis_[a]) continue;
      compute(a, 0.0, face_shape_[a]);
      for (double u : face_shape_[a]) shape_max_[a] = std::max(shape_max_[a], std::abs(u));
    }
  }
  update(0.0);
  fixed_ = velocity_.steady;
}

template <int D>
void FaceVelocities<D>::compute(int a, double t, std::vector<double>& out) const {
  Index<D> lo{}, hi;
  for (int b = 0; b < D; ++b) hi[b] = grid_.cells(b) + (b == a);
  out.assign(offset(a, hi) + 1, 0.0);  // over-allocates a little; indices stay below
  const Vec<D>& dx = grid_.dx();
  auto node = [&](int b, int k) { return grid_.node(b, k); };  // one formula: shared edges agree bitwise
  const core::GaussLegendre rule(4);
  bool from_potential = false;
  if constexpr (D == 3) {
    if (velocity_.vector_potential) {
      from_potential = true;
      // 3D: Stokes - the flux through the face is the circulation of A around it over its area, edge
      // integrals by 4-point Gauss-Legendre with end points computed from node indices, so that neighbouring
      // faces share them exactly. Plane by plane of faces, each edge of the plane is integrated once for its
      // two faces (into two small arrays), of A's one component along it: a quarter of the potential's
      // evaluations of four whole vectors per face, the same bits.
      const int b = (a + 1) % 3, c = (a + 2) % 3, nb = grid_.cells(b), nc = grid_.cells(c);
      auto potential = [&](int e, const Vec<D>& x) {
        return velocity_.potential_component ? velocity_.potential_component(e, x, t)
                                             : velocity_.vector_potential(x, t)[e];
      };
      auto edge = [&](int e, const Index<D>& start) {
        Vec<D> x0;
        for (int d = 0; d < 3; ++d) x0[d] = node(d, start[d]);
        double sum = 0;
        for (std::size_t k = 0; k < rule.nodes.size(); ++k) {
          Vec<D> x = x0;
          x[e] += 0.5 * dx[e] * (1 + rule.nodes[k]);
          sum += rule.weights[k] * potential(e, x);
        }
        return 0.5 * dx[e] * sum;
      };
      const long faces = static_cast<long>(hi[a]) * nb * nc;
#pragma omp parallel for schedule(static) if (faces >= 4096)
      for (int plane = 0; plane < hi[a]; ++plane) {
        // along_b[j + nb l]: the b edge from node (j, l) of the plane; along_c[j + (nb + 1) l]: the c edge.
        std::vector<double> along_b(static_cast<std::size_t>(nb) * (nc + 1)),
            along_c(static_cast<std::size_t>(nb + 1) * nc);
        Index<D> f{};
        f[a] = plane;
        for (int l = 0; l <= nc; ++l)
          for (int j = 0; j <= nb; ++j) {
            f[b] = j;
            f[c] = l;
            if (j < nb) along_b[j + static_cast<std::size_t>(nb) * l] = edge(b, f);
            if (l < nc) along_c[j + static_cast<std::size_t>(nb + 1) * l] = edge(c, f);
          }
        for (int l = 0; l < nc; ++l)
          for (int j = 0; j < nb; ++j) {
            f[b] = j;
            f[c] = l;
            // edge(b, f) + edge(c, f + e_b) - edge(b, f + e_c) - edge(c, f), as the circulation's sense.
            const double circulation = along_b[j + static_cast<std::size_t>(nb) * l] +
                                       along_c[j + 1 + static_cast<std::size_t>(nb + 1) * l] -
                                       along_b[j + static_cast<std::size_t>(nb) * (l + 1)] -
                                       along_c[j + static_cast<std::size_t>(nb + 1) * l];
            out[offset(a, f)] = circulation / (dx[b] * dx[c]);
          }
      }
    }
  }
  // Faces in parallel: a time-dependent expression field recomputes them every stage.
  if (!from_potential)
    for_each_index_parallel<D>(lo, hi, [&](const Index<D>& f) {
      double u;
      if constexpr (D == 2) {
        if (velocity_.stream_function) {
          // 2D: the face average of u . n is the difference of psi between the face's corners over its
          // length.
          const int b = 1 - a;
          Vec<D> p0, p1;
          p0[a] = p1[a] = node(a, f[a]);
          p0[b] = node(b, f[b]);
          p1[b] = node(b, f[b] + 1);
          const double dpsi = velocity_.stream_function(p1, t) - velocity_.stream_function(p0, t);
          u = (a == 0 ? dpsi : -dpsi) / dx[b];
          out[offset(a, f)] = u;
          return;
        }
      }
      Vec<D> x;
      for (int b = 0; b < D; ++b)
        x[b] = b == a ? node(b, f[b]) : grid_.lo()[b] + (grid_.first()[b] + f[b] + 0.5) * dx[b];
      out[offset(a, f)] = velocity_.component ? velocity_.component(a, x, t) : velocity_.u(x, t)[a];
    });
  // Walls: no flux through the boundary face.
  for (int side = 0; side < 2; ++side) {
    if (box_.boundary[a][side] != Boundary::kWall) continue;
    Index<D> wl = lo, wh = hi;
    wl[a] = side ? grid_.cells(a) : 0;
    wh[a] = wl[a] + 1;
    for_each_index<D>(wl, wh, [&](const Index<D>& f) { out[offset(a, f)] = 0.0; });
  }
}

template <int D>
double FaceVelocities<D>::uniform_velocity(int a, double t) const {
  return velocity_.u(0.5 * (box_.lo + box_.hi), t)[a];  // the same everywhere: at the box's centre
}

template <int D>
void FaceVelocities<D>::update(double t) {
  if (fixed_ || t == time_) return;
  time_ = t;
  const double g = velocity_.time_factor ? velocity_.time_factor(t) : 1.0;
  for (int a = 0; a < D; ++a) {
    if (uniform_axis_[a]) {
      uniform_u_[a] = uniform_velocity(a, t);
      active_[a] = uniform_u_[a] != 0.0;
      continue;
    }
    if (velocity_.time_factor) {
      const auto& shape = face_shape_[a];
      auto& f = face_u_[a];
      for (std::size_t k = 0; k < f.size(); ++k) f[k] = g * shape[k];
    } else {
      compute(a, t, face_u_[a]);
    }
    active_[a] = std::any_of(face_u_[a].begin(), face_u_[a].end(), [](double u) { return u != 0.0; });
  }
}

template <int D>
std::array<double, D> FaceVelocities<D>::max_speeds(double t) {
  // A steady field's speeds are those of its first call: the solvers ask every step (the CFL number used),
  // and a pass over every face velocity was a serial O(cells) pass a step.
  if (fixed_ && steady_max_) return *steady_max_;
  std::array<double, D> m{};
  // A separable field's faces are g(t) times the shape: max |g u_k| = |g| max |u_k| to the bit (rounding is
  // monotone), so no pass over the faces, and the faces are left at the time of the last sweep (the CFL
  // step asks at three to five probe times a step; each cost a scaling pass and a serial max pass over every
  // face: 29 % of a 24^3 deformation_3d run).
  if (velocity_.time_factor && !fixed_) {
    const double g = velocity_.time_factor(t);
    if (!std::isnan(g)) {
      for (int a = 0; a < D; ++a)
        m[a] = std::abs(uniform_axis_[a] ? uniform_velocity(a, t) : g * shape_max_[a]);
      return m;
    }
  }
  update(t);
  for (int a = 0; a < D; ++a) {
    if (uniform_axis_[a])
      m[a] = std::abs(uniform_u_[a]);
    else
      for (double u : face_u_[a]) m[a] = std::max(m[a], std::abs(u));
  }
  if (fixed_) steady_max_ = m;
  return m;
}

template <int D>
double FaceVelocities<D>::signal_rate(double t) {
  const std::array<double, D> m = max_speeds(t);
  double rate = 0.0;
  for (int a = 0; a < D; ++a) rate += m[a] / grid_.dx()[a];
  return rate;
}

template class FaceVelocities<1>;
template class FaceVelocities<2>;
template class FaceVelocities<3>;

}  // namespace masslab::fv
