// FluxDivergence: face velocities (point, stream function or vector potential), ghost filling and the row sweeps.
#include "fv/flux_divergence.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/parallel_for.hpp"
#include "core/quadrature.hpp"
#include "core/summation.hpp"

namespace masslab::fv {

using core::Boundary;
using core::Index;
using core::Vec;

namespace {

// All stencils read at most three cells beyond a face, so every scheme gets three ghost layers in memory;
// the scheme's own radius only decides the fewest cells it accepts.
constexpr int kGhost = 3;
constexpr int kChunk = 16;  // cells per work unit along a transverse sweep axis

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

}  // namespace

template <int D>
FluxDivergence<D>::FluxDivergence(const core::Grid<D>& grid, const core::Box<D>& box,
                                  const core::VelocityField<D>& velocity, const SchemeInfo& scheme, InflowData inflow,
                                  bool sparse)
    : grid_(grid.with_ghost(kGhost)), box_(box), velocity_(velocity), scheme_(scheme), inflow_(std::move(inflow)),
      sparse_(sparse), face_time_(std::numeric_limits<double>::quiet_NaN()) {
  std::ptrdiff_t s = 1;
  for (int a = 0; a < D; ++a) {
    interior_stride_[a] = s;
    s *= grid_.cells(a);
  }
  for (int a = 0; a < D; ++a) {
    std::size_t fs = 1;
    for (int b = 0; b < D; ++b) {
      face_stride_[a][b] = fs;
      fs *= static_cast<std::size_t>(grid_.cells(b) + (b == a));
    }
    const bool wall = box_.boundary[a][0] == Boundary::kWall || box_.boundary[a][1] == Boundary::kWall;
    uniform_axis_[a] = velocity_.uniform && !wall;
    if (!uniform_axis_[a]) face_u_[a].assign(fs, 0.0);
  }
  const int degree = scheme.radius == 0 ? 0 : (scheme.radius == 1 ? 1 : 4);
  for (int k = 1; k <= kGhost; ++k) {
    // Lagrange weights in the cell index: interior cell j (0 = next to the boundary) sits at s = j, ghost k at -k.
    std::vector<double> w(degree + 1);
    for (int j = 0; j <= degree; ++j) {
      double l = 1.0;
      for (int m = 0; m <= degree; ++m)
        if (m != j) l *= static_cast<double>(-k - m) / (j - m);
      w[j] = l;
    }
    outflow_weights_.push_back(std::move(w));
  }
  q_.assign(grid_.padded_size(), 0.0);
  std::size_t padded_rows = 1;
  for (int b = 1; b < D; ++b) padded_rows *= static_cast<std::size_t>(grid_.padded(b));
  if (sparse_) row_nonzero_.assign(padded_rows, 1);
  outflow_parts_.assign(padded_rows, 0.0);
  if (velocity_.time_factor) {
    // Separable field: the shape once, at t = 0 where g = 1.
    for (int a = 0; a < D; ++a)
      if (!uniform_axis_[a]) compute_faces(a, 0.0, face_shape_[a]);
  }
  update_face_velocities(0.0);
  faces_fixed_ = velocity_.steady;
}

template <int D>
std::ptrdiff_t FluxDivergence<D>::interior_offset(const Index<D>& i) const {
  std::ptrdiff_t o = 0;
  for (int a = 0; a < D; ++a) o += i[a] * interior_stride_[a];
  return o;
}

template <int D>
Index<D> FluxDivergence<D>::row_start(long r) const {
  Index<D> i{};
  for (int b = 1; b < D; ++b) {
    i[b] = static_cast<int>(r % grid_.cells(b));
    r /= grid_.cells(b);
  }
  return i;
}

template <int D>
std::size_t FluxDivergence<D>::face_offset(int axis, const Index<D>& i) const {
  std::size_t o = 0;
  for (int b = 0; b < D; ++b) o += static_cast<std::size_t>(i[b]) * face_stride_[axis][b];
  return o;
}

template <int D>
std::size_t FluxDivergence<D>::row_index(const Index<D>& i) const {
  std::size_t r = 0, s = 1;
  for (int b = 1; b < D; ++b) {
    r += static_cast<std::size_t>(i[b] + kGhost) * s;
    s *= static_cast<std::size_t>(grid_.padded(b));
  }
  return r;
}

template <int D>
void FluxDivergence<D>::compute_faces(int a, double t, std::vector<double>& out) const {
  Index<D> lo{}, hi;
  for (int b = 0; b < D; ++b) hi[b] = grid_.cells(b) + (b == a);
  out.assign(face_offset(a, hi) + 1, 0.0);  // over-allocates a little; indices stay below
  const Vec<D>& dx = grid_.dx();
  auto node = [&](int b, int k) { return grid_.lo()[b] + k * dx[b]; };  // one formula: shared edges agree bitwise
  const core::GaussLegendre rule(4);
  for_each_index<D>(lo, hi, [&](const Index<D>& f) {
    double u;
    if constexpr (D == 2) {
      if (velocity_.stream_function) {
        // 2D: the face average of u . n is the difference of psi between the face's corners over its length.
        const int b = 1 - a;
        Vec<D> p0, p1;
        p0[a] = p1[a] = node(a, f[a]);
        p0[b] = node(b, f[b]);
        p1[b] = node(b, f[b] + 1);
        const double dpsi = velocity_.stream_function(p1, t) - velocity_.stream_function(p0, t);
        u = (a == 0 ? dpsi : -dpsi) / dx[b];
        out[face_offset(a, f)] = u;
        return;
      }
    }
    if constexpr (D == 3) {
      if (velocity_.vector_potential) {
        // 3D: Stokes - the flux through the face is the circulation of A around it, edge integrals by 4-point
        // Gauss-Legendre with edge end points computed from node indices, so neighbouring faces share them exactly.
        const int b = (a + 1) % 3, c = (a + 2) % 3;
        auto edge = [&](int e, Index<D> start) {
          Vec<D> x0;
          for (int d = 0; d < 3; ++d) x0[d] = node(d, start[d]);
          double sum = 0;
          for (std::size_t k = 0; k < rule.nodes.size(); ++k) {
            Vec<D> x = x0;
            x[e] += 0.5 * dx[e] * (1 + rule.nodes[k]);
            sum += rule.weights[k] * velocity_.vector_potential(x, t)[e];
          }
          return 0.5 * dx[e] * sum;
        };
        Index<D> pb = f, pc = f;
        ++pb[b];
        ++pc[c];
        const double circulation = edge(b, f) + edge(c, pb) - edge(b, pc) - edge(c, f);
        out[face_offset(a, f)] = circulation / (dx[b] * dx[c]);
        return;
      }
    }
    Vec<D> x;
    for (int b = 0; b < D; ++b) x[b] = b == a ? node(b, f[b]) : grid_.lo()[b] + (f[b] + 0.5) * dx[b];
    out[face_offset(a, f)] = velocity_.u(x, t)[a];
  });
  // Walls: no flux through the boundary face.
  for (int side = 0; side < 2; ++side) {
    if (box_.boundary[a][side] != Boundary::kWall) continue;
    Index<D> wl = lo, wh = hi;
    wl[a] = side ? grid_.cells(a) : 0;
    wh[a] = wl[a] + 1;
    for_each_index<D>(wl, wh, [&](const Index<D>& f) { out[face_offset(a, f)] = 0.0; });
  }
}

template <int D>
void FluxDivergence<D>::update_face_velocities(double t) {
  if (faces_fixed_ || t == face_time_) return;
  face_time_ = t;
  const Vec<D> probe = 0.5 * (box_.lo + box_.hi);
  const double g = velocity_.time_factor ? velocity_.time_factor(t) : 1.0;
  for (int a = 0; a < D; ++a) {
    if (uniform_axis_[a]) {
      uniform_u_[a] = velocity_.u(probe, t)[a];
      active_[a] = uniform_u_[a] != 0.0;
      continue;
    }
    if (velocity_.time_factor) {
      const auto& shape = face_shape_[a];
      auto& f = face_u_[a];
      for (std::size_t k = 0; k < f.size(); ++k) f[k] = g * shape[k];
    } else {
      compute_faces(a, t, face_u_[a]);
    }
    active_[a] = std::any_of(face_u_[a].begin(), face_u_[a].end(), [](double u) { return u != 0.0; });
  }
}

template <int D>
double FluxDivergence<D>::signal_rate(double t) {
  update_face_velocities(t);
  double rate = 0.0;
  for (int a = 0; a < D; ++a) {
    double m = 0.0;
    if (uniform_axis_[a]) m = std::abs(uniform_u_[a]);
    else
      for (double u : face_u_[a]) m = std::max(m, std::abs(u));
    rate += m / grid_.dx()[a];
  }
  return rate;
}

template <int D>
void FluxDivergence<D>::fill_ghosts(int a, double t) {
  const int n = grid_.cells(a);
  const std::ptrdiff_t s = grid_.stride(a);
  Index<D> lo{}, hi;
  for (int b = 0; b < D; ++b) hi[b] = b == a ? 1 : grid_.cells(b);
  for_each_index<D>(lo, hi, [&](const Index<D>& first) {
    double* q = q_.data() + grid_.offset(first);
    for (int side = 0; side < 2; ++side) {
      Boundary kind = box_.boundary[a][side];
      if (kind == Boundary::kInflowOutflow) {
        Index<D> f = first;
        f[a] = side ? n : 0;
        const double u = uniform_axis_[a] ? uniform_u_[a] : face_u_[a][face_offset(a, f)];
        kind = (side == 0 ? u > 0 : u < 0) ? Boundary::kInflow : Boundary::kOutflow;
      }
      for (int k = 1; k <= kGhost; ++k) {
        const int ghost = side == 0 ? -k : n - 1 + k;
        double& v = q[ghost * s];
        switch (kind) {
          case Boundary::kPeriodic: v = q[(side == 0 ? n - k : k - 1) * s]; break;
          case Boundary::kWall: v = q[(side == 0 ? k - 1 : n - k) * s]; break;  // mirror
          case Boundary::kOutflow: {
            const auto& w = outflow_weights_[k - 1];
            double sum = 0.0;
            for (std::size_t j = 0; j < w.size(); ++j)
              sum += w[j] * q[(side == 0 ? static_cast<int>(j) : n - 1 - static_cast<int>(j)) * s];
            v = sum;
            break;
          }
          case Boundary::kInflow: {
            Index<D> cell = first;
            cell[a] = ghost;
            const Vec<D> clo = grid_.cell_lo(cell);
            v = inflow_(clo, clo + grid_.dx(), t);
            break;
          }
          case Boundary::kInflowOutflow: break;  // resolved above
        }
      }
    }
  });
  if (sparse_ && a > 0) {
    // Flags of the ghost rows just filled.
    const int nx = grid_.cells(0);
    for (int side = 0; side < 2; ++side) {
      Index<D> rlo{}, rhi;
      for (int b = 0; b < D; ++b) rhi[b] = b == 0 ? 1 : grid_.cells(b);
      rlo[a] = side ? n : -kGhost;
      rhi[a] = side ? n + kGhost : 0;
      for_each_index<D>(rlo, rhi, [&](const Index<D>& i) {
        const double* row = q_.data() + grid_.offset(i);
        row_nonzero_[row_index(i)] = std::any_of(row, row + nx, [](double v) { return v != 0.0; });
      });
    }
  }
}

template <int D>
void FluxDivergence<D>::sweep_x(bool first, double* dydt) {
  const int n = grid_.cells(0);
  const long rows = static_cast<long>(grid_.interior_size() / n);
  const double inv_dx = 1.0 / grid_.dx()[0], area = grid_.face_area(0);
  const bool open = !box_.periodic(0);
  long skipped = 0;
  core::parallel_for(rows, static_cast<long>(grid_.interior_size()), [&](long r) {
    const Index<D> i = row_start(r);
    const double* p = q_.data() + grid_.offset(i);
    double* d = dydt + interior_offset(i);
    if (sparse_ && !row_nonzero_[row_index(i)] &&
        std::all_of(p - kGhost, p, [](double v) { return v == 0.0; }) &&
        std::all_of(p + n, p + n + kGhost, [](double v) { return v == 0.0; })) {
      if (first) std::fill(d, d + n, 0.0);
      if (open) outflow_parts_[r] = 0.0;
#pragma omp atomic
      ++skipped;
      return;
    }
    double* F = scratch_[omp_get_thread_num()].data();
    const double* uf = uniform_axis_[0] ? nullptr : face_u_[0].data() + face_offset(0, i);
    scheme_.fluxes(p, 1, n + 1, uf, uniform_u_[0], F);
    if (first) {
      for (int m = 0; m < n; ++m) d[m] = -(F[m + 1] - F[m]) * inv_dx;
    } else {
      for (int m = 0; m < n; ++m) d[m] -= (F[m + 1] - F[m]) * inv_dx;
    }
    if (open) outflow_parts_[r] = (F[n] - F[0]) * area;
  });
  counters_.face_rows[0] += rows - skipped;
  counters_.skipped_rows[0] += skipped;
}

template <int D>
void FluxDivergence<D>::sweep_transverse(int a, bool first, double* dydt) {
  const int nx = grid_.cells(0), na = grid_.cells(a);
  const std::ptrdiff_t s = grid_.stride(a);
  const int other = D == 3 ? 3 - a : -1;  // the remaining transverse axis in 3D
  const int outer = other >= 0 ? grid_.cells(other) : 1;
  const int chunks = (na + kChunk - 1) / kChunk;
  const long units = static_cast<long>(outer) * chunks;
  const double inv_dx = 1.0 / grid_.dx()[a], area = grid_.face_area(a);
  const bool open = !box_.periodic(a);
  long computed = 0, skipped = 0;
  core::parallel_for(units, static_cast<long>(grid_.interior_size()), [&](long unit) {
    const int o = static_cast<int>(unit / chunks), c = static_cast<int>(unit % chunks);
    const int j0 = c * kChunk, j1 = std::min(na, j0 + kChunk);
    Index<D> i{};
    if (other >= 0) i[other] = o;
    double* F_prev = scratch_[omp_get_thread_num()].data();
    double* F_cur = F_prev + nx;
    // Fluxes of the faces jf (between cells jf - 1 and jf along a); returns false for an exactly zero row.
    auto face_row = [&](int jf, double* F) {
      i[a] = jf;
      if (sparse_) {
        bool any = false;
        Index<D> k = i;
        for (int m = -kGhost; m < kGhost && !any; ++m) {
          k[a] = jf + m;
          any = row_nonzero_[row_index(k)];
        }
        if (!any) {
          std::fill(F, F + nx, 0.0);
#pragma omp atomic
          ++skipped;
          return false;
        }
      }
      const double* uf = uniform_axis_[a] ? nullptr : face_u_[a].data() + face_offset(a, i);
      scheme_.fluxes(q_.data() + grid_.offset(i), s, nx, uf, uniform_u_[a], F);
#pragma omp atomic
      ++computed;
      return true;
    };
    double boundary_flux = 0.0;
    bool prev = face_row(j0, F_prev);
    if (open && j0 == 0)
      for (int m = 0; m < nx; ++m) boundary_flux -= F_prev[m];
    for (int jf = j0 + 1; jf <= j1; ++jf) {
      const bool cur = face_row(jf, F_cur);
      i[a] = jf - 1;
      double* d = dydt + interior_offset(i);
      if (first) {
        for (int m = 0; m < nx; ++m) d[m] = -(F_cur[m] - F_prev[m]) * inv_dx;
      } else if (prev || cur) {
        for (int m = 0; m < nx; ++m) d[m] -= (F_cur[m] - F_prev[m]) * inv_dx;
      }
      std::swap(F_prev, F_cur);
      prev = cur;
    }
    if (open && j1 == na)
      for (int m = 0; m < nx; ++m) boundary_flux += F_prev[m];
    if (open) outflow_parts_[unit] = boundary_flux * area;
  });
  counters_.face_rows[a] += computed;
  counters_.skipped_rows[a] += skipped;
}

template <int D>
void FluxDivergence<D>::operator()(double t, std::span<const double> y, std::span<double> dydt) {
  const int nx = grid_.cells(0);
  const long rows = static_cast<long>(grid_.interior_size() / nx);
  int longest = 0;
  for (int a = 0; a < D; ++a) longest = std::max(longest, grid_.cells(a));
  if (scratch_.size() < static_cast<std::size_t>(omp_get_max_threads()))
    scratch_.assign(omp_get_max_threads(), std::vector<double>(2 * (longest + 1)));

  core::parallel_for(rows, static_cast<long>(grid_.interior_size()), [&](long r) {
    const Index<D> i = row_start(r);
    const double* src = y.data() + interior_offset(i);
    std::memcpy(q_.data() + grid_.offset(i), src, sizeof(double) * nx);
    if (sparse_) row_nonzero_[row_index(i)] = std::any_of(src, src + nx, [](double v) { return v != 0.0; });
  });
  update_face_velocities(t);

  const bool track_outflow = dydt.size() > grid_.interior_size();
  core::NeumaierSum outflow;
  bool first = true;
  for (int a = 0; a < D; ++a) {
    if (!active_[a]) continue;
    fill_ghosts(a, t);
    std::fill(outflow_parts_.begin(), outflow_parts_.end(), 0.0);
    if (a == 0) sweep_x(first, dydt.data());
    else sweep_transverse(a, first, dydt.data());
    first = false;
    if (track_outflow && !box_.periodic(a))
      for (double v : outflow_parts_) outflow.add(v);  // a fixed order: the same sum for any thread count
  }
  if (first) std::fill(dydt.begin(), dydt.begin() + static_cast<std::ptrdiff_t>(grid_.interior_size()), 0.0);
  if (track_outflow) dydt[grid_.interior_size()] = outflow.value();
}

template class FluxDivergence<1>;
template class FluxDivergence<2>;
template class FluxDivergence<3>;

}  // namespace masslab::fv
