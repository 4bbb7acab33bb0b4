// GhostFill: periodic, wall, inflow and outflow ghosts (Lagrange extrapolation of the scheme's degree), with
// the sparse row mask of the ghost rows kept alongside.
#include "fv/ghost_fill.hpp"

#include <algorithm>
#include <array>
#include <cstring>

#include "core/parallel_for.hpp"

namespace masslab::fv {

using core::Boundary;
using core::Index;
using core::Vec;

namespace {

// An inflow-outflow side takes inflow where its boundary face's normal velocity u points into the box.
bool points_inwards(int side, double u) {
  return side == 0 ? u > 0 : u < 0;
}

}  // namespace

template <int D>
GhostFill<D>::GhostFill(const core::Grid<D>& ghosted, const core::Box<D>& box, const FaceVelocities<D>& faces,
                        const RowLayout<D>& rows, int extrapolation_degree, CellInflow<D> inflow)
    : grid_(ghosted), box_(box), faces_(faces), rows_(rows), inflow_(std::move(inflow)) {
  const int degree = extrapolation_degree;
  for (int k = 1; k <= kGhostLayers; ++k) {
    // Lagrange weights in the cell index: interior cell j (0 = next to the boundary) sits at s = j, ghost k
    // at -k.
    std::vector<double> w(degree + 1);
    for (int j = 0; j <= degree; ++j) {
      double l = 1.0;
      for (int m = 0; m <= degree; ++m)
        if (m != j) l *= static_cast<double>(-k - m) / (j - m);
      w[j] = l;
    }
    outflow_weights_.push_back(std::move(w));
  }
}

template <int D>
bool GhostFill<D>::needs_inflow(int a) const {
  bool inflow = false;
  for (int side = 0; side < 2; ++side)
    inflow |=
        box_.boundary[a][side] == Boundary::kInflow || box_.boundary[a][side] == Boundary::kInflowOutflow;
  return inflow;
}

template <int D>
Boundary GhostFill<D>::side_kind(int a, int side, Index<D> cell) const {
  const Boundary kind = box_.boundary[a][side];
  if (kind != Boundary::kInflowOutflow) return kind;
  cell[a] = side ? grid_.cells(a) : 0;
  const double u = faces_.at(a, cell);
  return points_inwards(side, u) ? Boundary::kInflow : Boundary::kOutflow;
}

template <int D>
double GhostFill<D>::ghost_value(int axis, Boundary kind, int side, int k, const double* p, std::ptrdiff_t s,
                                 int n, const Index<D>& ghost_cell, double t) const {
  switch (kind) {
    case Boundary::kPeriodic:
      return p[(side == 0 ? n - k : k - 1) * s];
    case Boundary::kWall:
      return p[(side == 0 ? k - 1 : n - k) * s];  // mirror
    case Boundary::kOutflow: {
      const auto& w = outflow_weights_[k - 1];
      double sum = 0.0;
      for (std::size_t j = 0; j < w.size(); ++j)
        sum += w[j] * p[(side == 0 ? static_cast<int>(j) : n - 1 - static_cast<int>(j)) * s];
      return sum;
    }
    case Boundary::kInflow: {
      if (axis == slab_axis_ && !slab_[side].empty())
        return slab_[side][slab_index(axis, side, k, ghost_cell)];
      const Vec<D> clo = grid_.cell_lo(ghost_cell);
      return inflow_(clo, clo + grid_.dx(), t);
    }
    case Boundary::kInflowOutflow:
      break;  // resolved by side_kind
  }
  return 0.0;
}

template <int D>
std::size_t GhostFill<D>::slab_index(int axis, int side, int k, const Index<D>& ghost_cell) const {
  // The slab of grid_.beside(axis, side, kGhostLayers): layer k from the boundary is slab index kGhostLayers
  // - k below, k - 1 above; the other axes' interior indices as they are.
  std::size_t o = 0, stride = 1;
  for (int b = 0; b < D; ++b) {
    const int j = b != axis ? ghost_cell[b] : side == 0 ? kGhostLayers - k : k - 1;
    o += static_cast<std::size_t>(j) * stride;
    stride *= static_cast<std::size_t>(b != axis ? grid_.cells(b) : kGhostLayers);
  }
  return o;
}

template <int D>
void GhostFill<D>::fill_x_row(long r, double t, double* q, unsigned char* row_nonzero) {
  const Index<D> first = rows_.row_start(r);
  const int n = grid_.cells(0);
  double* p = q + grid_.offset(first);
  if (box_.periodic(0)) {  // the common case, inline; zero rows keep stale ghosts that nothing reads (below)
    if (exchanged_[0][0]) return;  // split across ranks: both sides come from the halo exchange
    if (row_nonzero && !row_nonzero[rows_.row_index(first)]) return;
    for (int k = 1; k <= kGhostLayers; ++k) {
      p[-k] = p[n - k];
      p[n - 1 + k] = p[k - 1];
    }
    return;
  }
  const std::array<Boundary, 2> kind{side_kind(0, 0, first), side_kind(0, 1, first)};
  const bool inflow = kind[0] == Boundary::kInflow || kind[1] == Boundary::kInflow;
  // A row of zeros has zero periodic, mirrored and extrapolated ghosts, and the ghosts of a row whose x faces
  // are skipped are never read: only inflow data can make such a row nonzero.
  const std::size_t flag = row_nonzero ? rows_.row_index(first) : 0;
  if (row_nonzero && !row_nonzero[flag] && !inflow) return;
  bool ghosts_nonzero = false;
  for (int side = 0; side < 2; ++side)
    for (int k = 1; k <= kGhostLayers && !exchanged_[0][side]; ++k) {
      Index<D> cell = first;
      cell[0] = side == 0 ? -k : n - 1 + k;
      const double v = ghost_value(0, kind[side], side, k, p, 1, n, cell, t);
      p[cell[0]] = v;
      ghosts_nonzero |= v != 0.0;
    }
  // Written only where it changes: other threads' units read this flag (their face stencils) meanwhile.
  if (row_nonzero && ghosts_nonzero && !row_nonzero[flag]) row_nonzero[flag] = 1;
}

template <int D>
void GhostFill<D>::fill_row(int a, int side, int k, int other, double t, double* q,
                            unsigned char* row_nonzero) {
  if (exchanged_[a][side]) return;
  const int nx = grid_.cells(0), n = grid_.cells(a);
  const std::ptrdiff_t s = grid_.stride(a);
  Index<D> i{};
  if constexpr (D == 3) i[3 - a] = other;
  const double* p0 = q + grid_.offset(i);  // interior row 0 along a
  i[a] = side == 0 ? -k : n - 1 + k;
  double* dst = q + grid_.offset(i);
  const std::size_t dst_flag = row_nonzero ? rows_.row_index(i) : 0;
  const Boundary kind = box_.boundary[a][side];
  if (kind == Boundary::kPeriodic || kind == Boundary::kWall) {
    const int src = ((kind == Boundary::kPeriodic) == (side == 0)) ? n - k : k - 1;
    if (row_nonzero) {
      Index<D> j = i;
      j[a] = src;
      const unsigned char f = row_nonzero[rows_.row_index(j)];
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
      any = row_nonzero[rows_.row_index(j)];
    }
    if (!any) return;
  }
  // Outflow, inflow and inflow-outflow rows: ghost_value's values, a row at a time (a call per cell with its
  // choice of kind cost about 130 instructions a ghost cell, 30 % of a 32^3 expansion_3d run). The outflow
  // extrapolation of every cell first, its terms added in ghost_value's order to each cell (the same bits),
  // then the inflow cells, those whose boundary face carries flow inwards, overwritten with their inflow
  // averages.
  Index<D> cell = i;
  cell[0] = 0;
  if (kind == Boundary::kOutflow || kind == Boundary::kInflowOutflow) {
    const auto& w = outflow_weights_[k - 1];
    std::fill(dst, dst + nx, 0.0);
    for (std::size_t j = 0; j < w.size(); ++j) {
      const double* __restrict src = p0 + (side == 0 ? static_cast<int>(j) : n - 1 - static_cast<int>(j)) * s;
      double* __restrict out = dst;
      const double wj = w[j];
      for (int m = 0; m < nx; ++m) out[m] += wj * src[m];
    }
  }
  if (kind == Boundary::kInflow || kind == Boundary::kInflowOutflow) {
    Index<D> face = cell;
    face[a] = side ? n : 0;
    const double* u = kind == Boundary::kInflowOutflow && !faces_.uniform(a) ? faces_.row(a, face) : nullptr;
    const double u_all = faces_.uniform_value(a);
    const double* slab =
        a == slab_axis_ && !slab_[side].empty() ? slab_[side].data() + slab_index(a, side, k, cell) : nullptr;
    if (slab && (kind == Boundary::kInflow || (!u && points_inwards(side, u_all)))) {
      std::copy(slab, slab + nx, dst);
    } else if (slab && u) {
      for (int m = 0; m < nx; ++m) dst[m] = points_inwards(side, u[m]) ? slab[m] : dst[m];
    } else if (!slab) {
      for (int m = 0; m < nx; ++m) {
        if (kind == Boundary::kInflowOutflow && !points_inwards(side, u ? u[m] : u_all)) continue;
        cell[0] = m;
        dst[m] = ghost_value(a, Boundary::kInflow, side, k, p0 + m, s, n, cell, t);
      }
    }
  }
  if (row_nonzero) row_nonzero[dst_flag] = std::any_of(dst, dst + nx, [](double v) { return v != 0.0; });
}

template <int D>
void GhostFill<D>::fill_axis(int a, double t, double* q, unsigned char* row_nonzero) {
  // Where the source offers it, each inflow side's ghost slab in one call, read by ghost_value below.
  const bool inflow = needs_inflow(a);
  bool per_cell_inflow = false;  // an inflow side whose ghosts each take a quadrature of the inflow data
  slab_axis_ = -1;
  if (inflow) {
    slab_axis_ = a;
    for (int side = 0; side < 2; ++side) {
      const Boundary kind = box_.boundary[a][side];
      slab_[side].clear();
      if (exchanged_[a][side] || (kind != Boundary::kInflow && kind != Boundary::kInflowOutflow)) continue;
      if (slab_inflow_)
        if (auto v = slab_inflow_(grid_.beside(a, side, kGhostLayers), t)) slab_[side] = std::move(*v);
      per_cell_inflow |= slab_[side].empty();
    }
  }
  // Ghosts in parallel where there is work enough: a ghost cell whose inflow datum is a tensor quadrature of
  // the exact solution counts as kInflowCellWork (an expression profile's inflow at 32^3 was 99 % of the run,
  // on one thread). The inflow data must be safe to call from several threads (CellInflow).
  constexpr long kInflowCellWork = 64;
  const long ghost_cells = 2L * kGhostLayers * static_cast<long>(grid_.interior_size() / grid_.cells(a));
  const long work =
      per_cell_inflow ? ghost_cells * kInflowCellWork : static_cast<long>(grid_.interior_size());
  if (a == 0) {
    core::parallel_for(rows_.rows(), work, [&](long r) { fill_x_row(r, t, q, row_nonzero); });
  } else {
    const int other = D == 3 ? grid_.cells(3 - a) : 1;
    const long count = 2L * kGhostLayers * other;
    // Both sides in every thread's share of the rows: one side may be inflow (costly), the other outflow.
    core::parallel_for(count, work, [&](long u) {
      const int side = static_cast<int>(u % 2);
      const int k = 1 + static_cast<int>(u / 2) % kGhostLayers;
      fill_row(a, side, k, static_cast<int>(u / (2 * kGhostLayers)), t, q, row_nonzero);
    });
  }
  slab_axis_ = -1;
}

template class GhostFill<1>;
template class GhostFill<2>;
template class GhostFill<3>;

}  // namespace masslab::fv
