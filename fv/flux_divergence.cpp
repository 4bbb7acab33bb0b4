// FluxDivergence: face velocities (point, stream function or vector potential), ghost filling and the row sweeps.
#include "fv/flux_divergence.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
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
constexpr int kChunk = 16;       // most rows per block along y and along z
constexpr int kMinChunk = 4;     // fewest, when a small grid is split further
constexpr int kTargetUnits = 16;  // blocks enough for load balance on a few threads

// Block starts along an axis of n cells: `count` near-equal blocks, bounds[0] = 0, bounds[count] = n.
std::vector<int> split(int n, int count) {
  std::vector<int> bounds(count + 1);
  for (int c = 0; c <= count; ++c) bounds[c] = static_cast<int>(static_cast<long>(c) * n / count);
  return bounds;
}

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
  for (int side = 0; side < 2; ++side)
    x_inflow_ |= box_.boundary[0][side] == Boundary::kInflow || box_.boundary[0][side] == Boundary::kInflowOutflow;
  rows_ = static_cast<long>(grid_.interior_size() / grid_.cells(0));
  for (long r = 0; r < rows_; ++r) {
    row_offsets_.push_back(grid_.offset(row_start(r)));
    row_flags_.push_back(row_index(row_start(r)));
  }
  for (int b = 1; b < D; ++b) padded_rows_ *= static_cast<std::size_t>(grid_.padded(b));
  // Blocks of at most kChunk rows along y and z; a small grid is split further (down to kMinChunk rows) until
  // there are kTargetUnits blocks. The split depends on the grid only, never on the thread count, so that the
  // per-block outflow sums, added in block order, are the same on any number of threads.
  const int ny = D >= 2 ? grid_.cells(std::min(1, D - 1)) : 1, nz = D >= 3 ? grid_.cells(std::min(2, D - 1)) : 1;
  int cy = (ny + kChunk - 1) / kChunk, cz = (nz + kChunk - 1) / kChunk;
  while (cy * cz < kTargetUnits) {
    const bool z_can = D >= 3 && nz / (cz + 1) >= kMinChunk, y_can = D >= 2 && ny / (cy + 1) >= kMinChunk;
    if (z_can && (!y_can || nz / cz >= ny / cy)) ++cz;
    else if (y_can) ++cy;
    else break;
  }
  y_bounds_ = split(ny, cy);
  z_bounds_ = split(nz, cz);
  units_ = static_cast<long>(cy) * cz;
  tallies_.resize(units_);
  if (velocity_.time_factor) {
    // Separable field: the shape once, at t = 0 where g = 1.
    for (int a = 0; a < D; ++a)
      if (!uniform_axis_[a]) compute_faces(a, 0.0, face_shape_[a]);
  }
  update_face_velocities(0.0);
  faces_fixed_ = velocity_.steady;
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
Boundary FluxDivergence<D>::side_kind(int a, int side, Index<D> cell) const {
  const Boundary kind = box_.boundary[a][side];
  if (kind != Boundary::kInflowOutflow) return kind;
  cell[a] = side ? grid_.cells(a) : 0;
  const double u = uniform_axis_[a] ? uniform_u_[a] : face_u_[a][face_offset(a, cell)];
  return (side == 0 ? u > 0 : u < 0) ? Boundary::kInflow : Boundary::kOutflow;
}

template <int D>
double FluxDivergence<D>::ghost_value(Boundary kind, int side, int k, const double* p, std::ptrdiff_t s, int n,
                                      const Index<D>& ghost_cell, double t) const {
  switch (kind) {
    case Boundary::kPeriodic: return p[(side == 0 ? n - k : k - 1) * s];
    case Boundary::kWall: return p[(side == 0 ? k - 1 : n - k) * s];  // mirror
    case Boundary::kOutflow: {
      const auto& w = outflow_weights_[k - 1];
      double sum = 0.0;
      for (std::size_t j = 0; j < w.size(); ++j)
        sum += w[j] * p[(side == 0 ? static_cast<int>(j) : n - 1 - static_cast<int>(j)) * s];
      return sum;
    }
    case Boundary::kInflow: {
      const Vec<D> clo = grid_.cell_lo(ghost_cell);
      return inflow_(clo, clo + grid_.dx(), t);
    }
    case Boundary::kInflowOutflow: break;  // resolved by side_kind
  }
  return 0.0;
}

template <int D>
void FluxDivergence<D>::fill_x_ghosts(long r, double t, double* q, unsigned char* row_nonzero) {
  const Index<D> first = row_start(r);
  const int n = grid_.cells(0);
  double* p = q + grid_.offset(first);
  if (box_.periodic(0)) {  // the common case, inline; zero rows keep stale ghosts that nothing reads (below)
    if (row_nonzero && !row_nonzero[row_index(first)]) return;
    for (int k = 1; k <= kGhost; ++k) {
      p[-k] = p[n - k];
      p[n - 1 + k] = p[k - 1];
    }
    return;
  }
  const std::array<Boundary, 2> kind{side_kind(0, 0, first), side_kind(0, 1, first)};
  const bool inflow = kind[0] == Boundary::kInflow || kind[1] == Boundary::kInflow;
  // A row of zeros has zero periodic, mirrored and extrapolated ghosts, and the ghosts of a row whose x faces are
  // skipped are never read: only inflow data can make such a row nonzero.
  const std::size_t flag = row_nonzero ? row_index(first) : 0;
  if (row_nonzero && !row_nonzero[flag] && !inflow) return;
  bool ghosts_nonzero = false;
  for (int side = 0; side < 2; ++side)
    for (int k = 1; k <= kGhost; ++k) {
      Index<D> cell = first;
      cell[0] = side == 0 ? -k : n - 1 + k;
      const double v = ghost_value(kind[side], side, k, p, 1, n, cell, t);
      p[cell[0]] = v;
      ghosts_nonzero |= v != 0.0;
    }
  if (row_nonzero && ghosts_nonzero) row_nonzero[flag] = 1;
}

template <int D>
void FluxDivergence<D>::fill_ghost_row(int a, int side, int k, int other, double t, double* q,
                                       unsigned char* row_nonzero) {
  const int nx = grid_.cells(0), n = grid_.cells(a);
  const std::ptrdiff_t s = grid_.stride(a);
  Index<D> i{};
  if constexpr (D == 3) i[3 - a] = other;
  const double* p0 = q + grid_.offset(i);  // interior row 0 along a
  i[a] = side == 0 ? -k : n - 1 + k;
  double* dst = q + grid_.offset(i);
  const std::size_t dst_flag = row_nonzero ? row_index(i) : 0;
  const Boundary kind = box_.boundary[a][side];
  if (kind == Boundary::kPeriodic || kind == Boundary::kWall) {
    const int src = ((kind == Boundary::kPeriodic) == (side == 0)) ? n - k : k - 1;
    if (row_nonzero) {
      Index<D> j = i;
      j[a] = src;
      const unsigned char f = row_nonzero[row_index(j)];
      if (!f && !row_nonzero[dst_flag]) return;  // zeros onto zeros
      row_nonzero[dst_flag] = f;
    }
    std::memcpy(dst, p0 + src * s, sizeof(double) * nx);
    return;
  }
  if (kind == Boundary::kOutflow && row_nonzero) {
    bool any = row_nonzero[dst_flag];
    Index<D> j = i;
    for (int m = 0; m < static_cast<int>(outflow_weights_[k - 1].size()) && !any; ++m) {
      j[a] = side ? n - 1 - m : m;
      any = row_nonzero[row_index(j)];
    }
    if (!any) return;
  }
  bool nonzero = false;
  Index<D> cell = i;
  for (int m = 0; m < nx; ++m) {
    cell[0] = m;
    const double v = ghost_value(side_kind(a, side, cell), side, k, p0 + m, s, n, cell, t);
    dst[m] = v;
    nonzero |= v != 0.0;
  }
  if (row_nonzero) row_nonzero[dst_flag] = nonzero;
}

template <int D>
void FluxDivergence<D>::fill_ghosts(int a, double t, double* q, unsigned char* row_nonzero) {
  // Inflow data come from the exact solution, whose evaluation is not known to be thread-safe: serial there.
  bool serial = false;
  for (int side = 0; side < 2; ++side) {
    const Boundary kind = box_.boundary[a][side];
    serial |= kind == Boundary::kInflow || kind == Boundary::kInflowOutflow;
  }
  const long work = serial ? 0 : static_cast<long>(grid_.interior_size());
  if (a == 0) {
    core::parallel_for(rows_, work, [&](long r) { fill_x_ghosts(r, t, q, row_nonzero); });
    return;
  }
  const int other = D == 3 ? grid_.cells(3 - a) : 1;
  const long count = 2L * kGhost * other;
  core::parallel_for(count, work, [&](long u) {
    const int side = static_cast<int>(u / (kGhost * other));
    const int k = 1 + static_cast<int>(u / other) % kGhost;
    fill_ghost_row(a, side, k, static_cast<int>(u % other), t, q, row_nonzero);
  });
}

namespace {

// L (=|+=) -(hi - lo) inv_dx over one row, where a face row flagged zero is read as zeros (never filled): the
// sparse path then makes exactly the values of the dense one.
inline void add_difference(double* L, bool& assigned, const double* lo, bool lo_nonzero, const double* hi,
                           bool hi_nonzero, double inv_dx, int n) {
  if (!lo_nonzero && !hi_nonzero) return;
  if (!assigned) {
    if (lo_nonzero && hi_nonzero)
      for (int m = 0; m < n; ++m) L[m] = -(hi[m] - lo[m]) * inv_dx;
    else if (hi_nonzero)
      for (int m = 0; m < n; ++m) L[m] = -(hi[m] - 0.0) * inv_dx;
    else
      for (int m = 0; m < n; ++m) L[m] = -(0.0 - lo[m]) * inv_dx;
    assigned = true;
    return;
  }
  if (lo_nonzero && hi_nonzero)
    for (int m = 0; m < n; ++m) L[m] -= (hi[m] - lo[m]) * inv_dx;
  else if (hi_nonzero)
    for (int m = 0; m < n; ++m) L[m] -= (hi[m] - 0.0) * inv_dx;
  else
    for (int m = 0; m < n; ++m) L[m] -= (0.0 - lo[m]) * inv_dx;
}

inline double row_sum(const double* F, int n) {
  double s = 0.0;
  for (int m = 0; m < n; ++m) s += F[m];
  return s;
}

}  // namespace

template <int D>
void FluxDivergence<D>::sweep_unit(long unit, double* q, unsigned char* row_nonzero, RowSink emit,
                                   UnitTally& tally) {
  const int nx = grid_.cells(0);
  const int ny = D >= 2 ? grid_.cells(1) : 1, nz = D >= 3 ? grid_.cells(2) : 1;
  const long ychunks = static_cast<long>(y_bounds_.size()) - 1;
  const int y0 = y_bounds_[unit % ychunks], y1 = y_bounds_[unit % ychunks + 1];
  const int z0 = z_bounds_[unit / ychunks], z1 = z_bounds_[unit / ychunks + 1];
  const bool ax = active_[0], ay = D >= 2 && active_[1], az = D >= 3 && active_[2];
  const std::array<bool, 3> open{!box_.periodic(0), D >= 2 && !box_.periodic(std::min(1, D - 1)),
                                 D >= 3 && !box_.periodic(std::min(2, D - 1))};
  std::array<double, 3> inv_dx{};
  for (int a = 0; a < D; ++a) inv_dx[a] = 1.0 / grid_.dx()[a];

  double* Fx = scratch_base_ + omp_get_thread_num() * scratch_stride_;
  double* Fy_lo = Fx + nx + 1;
  double* Fy_hi = Fy_lo + nx;
  double* L = Fy_hi + nx;
  double* Fz_lo = D == 3 ? L + nx : nullptr;  // 3D: kChunk rows, the z faces below the rows of the block
  double* Fz_hi = D == 3 ? Fz_lo + kChunk * nx : nullptr;
  std::array<bool, kChunk> z_lo_nonzero{}, z_hi_nonzero{};

  auto cell = [](int x, int y, int z) {
    Index<D> i{};
    i[0] = x;
    if constexpr (D >= 2) i[1] = y;
    if constexpr (D >= 3) i[2] = z;
    return i;
  };
  auto flagged = [&](int y, int z) { return !row_nonzero || row_nonzero[row_index(cell(0, y, z))]; };
  // Face fluxes of a row of faces of `axis` starting at face f; false (nothing computed) where the stencil of
  // every face is exactly zero. Stencils reach 3 cells below and 2 above a y or z face.
  auto faces = [&](int axis, const Index<D>& f, int count, double* F) {
    if (row_nonzero) {
      bool any = false;
      if (axis == 0) any = flagged(D >= 2 ? f[std::min(1, D - 1)] : 0, D >= 3 ? f[std::min(2, D - 1)] : 0);
      for (int m = -kGhost; axis > 0 && m < kGhost && !any; ++m) {
        Index<D> k = f;
        k[axis] += m;
        any = row_nonzero[row_index(k)];
      }
      if (!any) {
        ++tally.skipped[axis];
        return false;
      }
    }
    const double* uf = uniform_axis_[axis] ? nullptr : face_u_[axis].data() + face_offset(axis, f);
    scheme_.fluxes(q + grid_.offset(f), grid_.stride(axis), count, uf, uniform_u_[axis], F);
    ++tally.computed[axis];
    return true;
  };

  if (az)
    for (int y = y0; y < y1; ++y) {
      double* F = Fz_lo + (y - y0) * nx;
      z_lo_nonzero[y - y0] = faces(std::min(2, D - 1), cell(0, y, z0), nx, F);
      if (open[2] && z0 == 0 && z_lo_nonzero[y - y0]) tally.outflow[2] -= row_sum(F, nx);
    }
  for (int z = z0; z < z1; ++z) {
    bool y_lo_nonzero = ay && faces(std::min(1, D - 1), cell(0, y0, z), nx, Fy_lo);
    if (open[1] && y0 == 0 && y_lo_nonzero) tally.outflow[1] -= row_sum(Fy_lo, nx);
    for (int y = y0; y < y1; ++y) {
      const long r = y + static_cast<long>(ny) * z;
      if (ax && !x_inflow_) fill_x_ghosts(r, 0.0, q, row_nonzero);  // no inflow: t unused
      const bool x_nonzero = ax && faces(0, cell(0, y, z), nx + 1, Fx);
      if (open[0] && x_nonzero) tally.outflow[0] += Fx[nx] - Fx[0];
      const bool y_hi_nonzero = ay && faces(std::min(1, D - 1), cell(0, y + 1, z), nx, Fy_hi);
      if (open[1] && y + 1 == ny && y_hi_nonzero) tally.outflow[1] += row_sum(Fy_hi, nx);
      double* fz_lo = az ? Fz_lo + (y - y0) * nx : nullptr;
      double* fz_hi = az ? Fz_hi + (y - y0) * nx : nullptr;
      if (az) {
        z_hi_nonzero[y - y0] = faces(std::min(2, D - 1), cell(0, y, z + 1), nx, fz_hi);
        if (open[2] && z + 1 == nz && z_hi_nonzero[y - y0]) tally.outflow[2] += row_sum(fz_hi, nx);
      }
      // The axes in order x, y, z, each added to the row once: the same sum as a sweep axis by axis.
      bool assigned = false;
      add_difference(L, assigned, Fx, x_nonzero, Fx + 1, x_nonzero, inv_dx[0], nx);
      if (ay) add_difference(L, assigned, Fy_lo, y_lo_nonzero, Fy_hi, y_hi_nonzero, inv_dx[1], nx);
      if (az)
        add_difference(L, assigned, fz_lo, z_lo_nonzero[y - y0], fz_hi, z_hi_nonzero[y - y0], inv_dx[2], nx);
      emit(r, assigned ? L : nullptr);
      std::swap(Fy_lo, Fy_hi);
      y_lo_nonzero = y_hi_nonzero;
    }
    std::swap(Fz_lo, Fz_hi);
    std::swap(z_lo_nonzero, z_hi_nonzero);
  }
}

template <int D>
double FluxDivergence<D>::sweep(double t, double* q, unsigned char* row_nonzero, RowSink emit) {
  const int nx = grid_.cells(0);
  // Fx (nx + 1), two y face rows, L, and in 3D two blocks of z face rows.
  const std::size_t scratch = static_cast<std::size_t>(nx + 1 + 3 * nx + (D == 3 ? 2 * kChunk * nx : 0));
  if (scratch_threads_ < omp_get_max_threads()) {
    // One block, each thread's part starting on its own cache line with a spare line between: threads writing
    // neighbouring scratch rows would otherwise share a line and pass it back and forth on every row.
    constexpr std::size_t kLine = 64 / sizeof(double);
    scratch_threads_ = omp_get_max_threads();
    scratch_stride_ = (scratch + kLine - 1) / kLine * kLine + kLine;
    scratch_.assign(scratch_threads_ * scratch_stride_ + kLine, 0.0);
    const auto address = reinterpret_cast<std::uintptr_t>(scratch_.data());
    scratch_base_ = scratch_.data() + (kLine - (address / sizeof(double)) % kLine) % kLine;
  }
  update_face_velocities(t);
  // x ghosts are read only by the x faces of their own row: sweep_unit fills them just before, while the row is
  // in cache, except where inflow data (serial) may be needed.
  // Inflow ghosts (serial) first; the periodic, wall and outflow ghost rows of y and z are filled inside the
  // sweep's parallel region, so a stage forks threads once.
  bool serial_ghosts[3] = {x_inflow_, false, false};
  for (int a = 1; a < D; ++a)
    for (int side = 0; side < 2; ++side)
      serial_ghosts[a] |= box_.boundary[a][side] == Boundary::kInflow ||
                          box_.boundary[a][side] == Boundary::kInflowOutflow;
  for (int a = 0; a < D; ++a)
    if (active_[a] && serial_ghosts[a]) fill_ghosts(a, t, q, row_nonzero);
  auto stage = [&] {
    for (int a = 1; a < D; ++a) {
      if (!active_[a] || serial_ghosts[a]) continue;
      const int other = D == 3 ? grid_.cells(3 - a) : 1;
      const long count = 2L * kGhost * other;
#pragma omp for schedule(static)
      for (long u = 0; u < count; ++u) {
        const int side = static_cast<int>(u / (kGhost * other));
        const int k = 1 + static_cast<int>(u / other) % kGhost;
        fill_ghost_row(a, side, k, static_cast<int>(u % other), t, q, row_nonzero);
      }  // implied barrier: the sweep reads these rows
    }
#pragma omp for schedule(static)
    for (long u = 0; u < units_; ++u) {
      UnitTally tally;  // on this thread's stack: neighbouring units belong to other threads
      sweep_unit(u, q, row_nonzero, emit, tally);
      tallies_[u] = tally;
    }
  };
  if (static_cast<long>(grid_.interior_size()) >= core::kParallelMinimumWork) {
#pragma omp parallel
    stage();
  } else {
    stage();  // orphaned worksharing loops run on this thread alone
  }
  core::NeumaierSum outflow;
  for (int a = 0; a < D; ++a) {
    core::NeumaierSum axis;
    for (const auto& tally : tallies_) {
      axis.add(tally.outflow[a]);
      counters_.face_rows[a] += tally.computed[a];
      counters_.skipped_rows[a] += tally.skipped[a];
    }
    outflow.add(axis.value() * grid_.face_area(a));
  }
  return outflow.value();
}

template <int D>
void FluxDivergence<D>::operator()(double t, std::span<const double> y, std::span<double> dydt) {
  const int nx = grid_.cells(0);
  if (q_.empty()) {
    q_.assign(grid_.padded_size(), 0.0);
    if (sparse_) row_nonzero_.assign(padded_rows_, 0);
  }
  core::parallel_for(rows_, static_cast<long>(grid_.interior_size()), [&](long r) {
    const double* src = y.data() + r * nx;
    std::memcpy(q_.data() + row_offset(r), src, sizeof(double) * nx);
    if (sparse_) row_nonzero_[row_flag(r)] = std::any_of(src, src + nx, [](double v) { return v != 0.0; });
  });
  const double rate = sweep(t, q_.data(), sparse_ ? row_nonzero_.data() : nullptr, [&](long r, const double* L) {
    double* d = dydt.data() + r * nx;
    if (L) std::memcpy(d, L, sizeof(double) * nx);
    else std::fill(d, d + nx, 0.0);
  });
  if (dydt.size() > grid_.interior_size()) dydt[grid_.interior_size()] = rate;
}

template class FluxDivergence<1>;
template class FluxDivergence<2>;
template class FluxDivergence<3>;

}  // namespace masslab::fv
