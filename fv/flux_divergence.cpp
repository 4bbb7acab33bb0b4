// FluxDivergence: the fused row sweep of the weak-form operator L = -div_h F over blocks of x-rows; face
// velocities (fv/face_velocities.*), ghosts (fv/ghost_fill.*) and the row layout and mask (fv/row_layout.hpp)
// are its parts.
#include "fv/flux_divergence.hpp"

#include <omp.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "core/parallel_for.hpp"
#include "core/prefetch.hpp"
#include "core/summation.hpp"

namespace masslab::fv {

using core::Boundary;
using core::Index;

namespace {

constexpr int kChunk = 16;        // most rows per block along y and along z
constexpr int kMinChunk = 4;      // fewest, when a small grid is split further
constexpr int kTargetUnits = 16;  // blocks enough for load balance on a few threads
// Threads pay off once a stage's work outweighs the cost of its parallel region: with passive waiting each
// sleep and wake-up of a thread costs some 10 to 30 us on this project's 2-vCPU VM, so a stage forks once and
// has no barrier inside where its ghosts are few (kSerialGhostCells). A cell's work grows with the stencil,
// so the threshold counts cells times (1 + 2 radius): donor runs threaded from 32^3 cells, PLM from 23^3, PPM
// and WENO5 from 19^3. Measured, 2 threads against 1, SSPRK3: donor 1.39 at 32^3 (0.97 when barriers guarded
// the ghost rows), WENO5-Z 1.46 at 20^3 and 1.57 at 24^3, PLM-MC 1.36 at 24^3; next to a busy process (bench
// --loaded, median of 5 rounds) 2 threads took 1.16 times as long as 1 for donor at 32^3, 1.05 for WENO5-Z at
// 24^3. That was one host: on another (AMD Zen 5, the same VM size) donor lost at 32^3 (0.75x) and broke even
// at 48^3. Between kThreadedWork and kTimedWork a stage forks or not as timed trials find faster
// (ForkChoice); above it forking wins everywhere measured (donor 1.25x at 64^3 on the slower-forking host).
constexpr long kThreadedWork = core::kParallelMinimumWork;
constexpr long kTimedWork = 64 * kThreadedWork;
// Sparse mode's span pass: most y and z ghost cells a stage fills on one thread before its parallel region (see
// sweep; otherwise each block fills the ghost rows beside it).
constexpr long kSerialGhostCells = 2 * 2 * kGhostLayers * 32 * 32;

// Segments of a 1D row of nx cells: a row of at least two segments' worth is cut (the split depends on the grid
// only); other dimensions sweep whole rows.
template <int D>
long x_segments(int nx) {
  return D == 1 && nx >= 2 * FluxDivergence<D>::kSegmentCells ? nx / FluxDivergence<D>::kSegmentCells : 1;
}

// Block starts along an axis of n cells: `count` near-equal blocks, bounds[0] = 0, bounds[count] = n.
std::vector<int> split(int n, long count) {
  std::vector<int> bounds(count + 1);
  for (long c = 0; c <= count; ++c) bounds[c] = static_cast<int>(c * n / count);
  return bounds;
}

}  // namespace

template <int D>
FluxDivergence<D>::FluxDivergence(const core::Grid<D>& grid, const core::Box<D>& box,
                                  const core::VelocityField<D>& velocity, const SchemeInfo& scheme,
                                  InflowData inflow, bool sparse, const core::Decomposition<D>* decomposition)
    : grid_(grid.with_ghost(kGhostLayers)),
      box_(box),
      scheme_(scheme),
      sparse_(sparse && x_segments<D>(grid.cells(0)) == 1),  // one mask flag per row: not for segments
      layout_(grid_),
      faces_(grid_, box_, velocity),
      ghosts_(grid_, box_, faces_, layout_, scheme.extrapolation_degree, std::move(inflow)),
      decomposition_(decomposition && decomposition->distributed() ? decomposition : nullptr),
      reduced_time_(std::numeric_limits<double>::quiet_NaN()) {
  for (int a = 0; a < D; ++a)
    for (int side = 0; side < 2; ++side) {
      const bool exchanged = decomposition_ && decomposition_->exchanged(a, side);
      if (exchanged) ghosts_.set_exchanged(a, side);
      (side ? open_hi_ : open_lo_)[a] = !box_.periodic(a) && !exchanged;
    }
  if (decomposition_) {
    halo_ = std::make_unique<HaloExchange<D>>(*decomposition_, grid_, layout_);
    update_faces(0.0);
  }
  x_inflow_ = ghosts_.needs_inflow(0);
  prefetch_ = core::worth_prefetching(grid_.padded_size() * sizeof(double));
  x_periodic_ = box_.periodic(0) &&
                !(decomposition_ && (decomposition_->exchanged(0, 0) || decomposition_->exchanged(0, 1)));
  // Blocks of at most kChunk rows along y and z; a small grid is split further (down to kMinChunk rows) until
  // there are kTargetUnits blocks. The split depends on the grid only, never on the thread count, so that the
  // per-block outflow sums, added in block order, are the same on any number of threads.
  const int ny = D >= 2 ? grid_.cells(std::min(1, D - 1)) : 1,
            nz = D >= 3 ? grid_.cells(std::min(2, D - 1)) : 1;
  // Block counts as long: a product of two int counts of a 2^24-cell axis overflows int (UBSan).
  long cy = (ny + kChunk - 1) / kChunk, cz = (nz + kChunk - 1) / kChunk;
  while (cy * cz < kTargetUnits) {
    const bool z_can = D >= 3 && nz / (cz + 1) >= kMinChunk, y_can = D >= 2 && ny / (cy + 1) >= kMinChunk;
    if (z_can && (!y_can || nz / cz >= ny / cy))
      ++cz;
    else if (y_can)
      ++cy;
    else
      break;
  }
  y_bounds_ = split(ny, cy);
  z_bounds_ = split(nz, cz);
  const int nx = grid_.cells(0);
  const long cx = x_segments<D>(nx);
  x_bounds_ = split(nx, cx);
  units_ = cx * cy * cz;
  zeros_.assign(nx + 1, 0.0);
  if (sparse_ && D >= 2) row_spans_.resize(layout_.flag_count());
  const long work = static_cast<long>(grid.interior_size()) * (1 + 2 * scheme.radius);
  using Mode = ForkChoice::Mode;
  // A distributed stage waits for its halo inside the region: its time says little of the fork, which it
  // keeps.
  fork_ = ForkChoice(units_ <= 1 || work < kThreadedWork || omp_get_max_threads() == 1 ? Mode::kNever
                     : halo_ || work >= kTimedWork                                     ? Mode::kAlways
                                                                                       : Mode::kTimed);
  tallies_.resize(units_);
  if (halo_) {
    // A face reads the cells from 3 below to 2 above it (kGhostLayers): a unit whose first row is at least that far
    // from an exchanged lower side, and whose last face that far from an exchanged upper side, needs no halo.
    const auto& d = *decomposition_;
    const long xchunks = static_cast<long>(x_bounds_.size()) - 1, ychunks = static_cast<long>(y_bounds_.size()) - 1;
    for (long u = 0; u < units_; ++u) {
      const long yz = u / xchunks;
      const int y0 = y_bounds_[yz % ychunks], y1 = y_bounds_[yz % ychunks + 1];
      const int z0 = z_bounds_[yz / ychunks], z1 = z_bounds_[yz / ychunks + 1];
      bool edge = d.exchanged(0, 0) || d.exchanged(0, 1);
      if constexpr (D >= 2)
        edge = edge || (d.exchanged(1, 0) && y0 < kGhostLayers) || (d.exchanged(1, 1) && y1 > ny - kGhostLayers);
      if constexpr (D >= 3)
        edge = edge || (d.exchanged(2, 0) && z0 < kGhostLayers) || (d.exchanged(2, 1) && z1 > nz - kGhostLayers);
      (edge ? edge_units_ : inner_units_).push_back(u);
    }
  }
}

namespace {

// L = -(hi_0 - lo_0) inv_0 - (hi_1 - lo_1) inv_1 - ... over one row, the N axes that carry flux in the order
// x, y, z, in one pass (one store of L per cell). A face row flagged zero is passed as the zero row, so the sparse
// path makes exactly the values of the dense one; an axis whose two face rows are both zero is left out.
template <int N>
void differences(double* __restrict L, const std::array<const double*, 3>& hi, const std::array<const double*, 3>& lo,
                 const std::array<double, 3>& inv, int n) {
  const double* __restrict h0 = hi[0];
  const double* __restrict l0 = lo[0];
  const double* __restrict h1 = hi[N > 1 ? 1 : 0];
  const double* __restrict l1 = lo[N > 1 ? 1 : 0];
  const double* __restrict h2 = hi[N > 2 ? 2 : 0];
  const double* __restrict l2 = lo[N > 2 ? 2 : 0];
  const double i0 = inv[0], i1 = inv[N > 1 ? 1 : 0], i2 = inv[N > 2 ? 2 : 0];
  for (int m = 0; m < n; ++m) {
    double t = -(h0[m] - l0[m]) * i0;
    if constexpr (N > 1) t -= (h1[m] - l1[m]) * i1;
    if constexpr (N > 2) t -= (h2[m] - l2[m]) * i2;
    L[m] = t;
  }
}

// F = u q_f set to 0 where |q_f| < floor, i.e. |F| < floor |u| (fv.zero_below): the same test in every mode and
// on every rank, so sparse and dense runs, and any decomposition, keep the same bits.
void zero_small_fluxes(double* F, int n, const double* u_face, double u_uniform, double floor) {
  if (!u_face) {
    const double limit = floor * std::abs(u_uniform);
    for (int m = 0; m < n; ++m) F[m] = std::abs(F[m]) < limit ? 0.0 : F[m];
  } else {
    for (int m = 0; m < n; ++m) F[m] = std::abs(F[m]) < floor * std::abs(u_face[m]) ? 0.0 : F[m];
  }
}

inline double row_sum(const double* F, int n) {
  double s = 0.0;
  for (int m = 0; m < n; ++m) s += F[m];
  return s;
}

// The first and last nonzero of the n values at p (lo > hi: none), eight values a test from each end.
std::pair<int, int> nonzero_span(const double* p, int n) {
  auto any8 = [](const double* v) {
    // The bits without the sign: nonzero for every value but +-0 (NaN included); integer ORs vectorise.
    std::uint64_t any = 0;
    for (int k = 0; k < 8; ++k) any |= std::bit_cast<std::uint64_t>(v[k]) << 1;
    return any != 0;
  };
  int lo = 0, hi = n;  // [lo, hi) still to look at
  while (lo + 8 <= hi && !any8(p + lo)) lo += 8;
  while (lo < hi && p[lo] == 0.0) ++lo;
  if (lo == hi) return {0, -1};
  while (hi - 8 > lo && !any8(p + hi - 8)) hi -= 8;
  while (p[hi - 1] == 0.0) --hi;
  return {lo, hi - 1};
}

}  // namespace

template <int D>
void FluxDivergence<D>::sweep_unit(long unit, double* q, unsigned char* row_nonzero, RowSink emit,
                                   UnitTally& tally) {
  const int nx = grid_.cells(0);
  const int ny = D >= 2 ? grid_.cells(1) : 1, nz = D >= 3 ? grid_.cells(2) : 1;
  const long xchunks = static_cast<long>(x_bounds_.size()) - 1, ychunks = static_cast<long>(y_bounds_.size()) - 1;
  const int x0 = x_bounds_[unit % xchunks], x1 = x_bounds_[unit % xchunks + 1], n = x1 - x0;
  const long yz = unit / xchunks;
  const int y0 = y_bounds_[yz % ychunks], y1 = y_bounds_[yz % ychunks + 1];
  const int z0 = z_bounds_[yz / ychunks], z1 = z_bounds_[yz / ychunks + 1];
  const bool whole_row = n == nx;
  const bool ax = faces_.active(0), ay = D >= 2 && faces_.active(std::min(1, D - 1)),
             az = D >= 3 && faces_.active(std::min(2, D - 1));
  const std::array<bool, 3>&open_lo = open_lo_, &open_hi = open_hi_;
  std::array<double, 3> inv_dx{};
  for (int a = 0; a < D; ++a) inv_dx[a] = 1.0 / grid_.dx()[a];

  RowScratch scratch;
  scratch.Fx = scratch_base_ + omp_get_thread_num() * scratch_stride_;
  scratch.Fy_lo = scratch.Fx + nx + 1;
  scratch.Fy_hi = scratch.Fy_lo + nx;
  scratch.L = scratch.Fy_hi + nx;
  scratch.Fz_lo = D == 3 ? scratch.L + nx : nullptr;  // 3D: kChunk rows, the z faces below the rows of the block
  scratch.Fz_hi = D == 3 ? scratch.Fz_lo + kChunk * nx : nullptr;
  double *Fx = scratch.Fx, *Fy_lo = scratch.Fy_lo, *Fy_hi = scratch.Fy_hi, *L = scratch.L, *Fz_lo = scratch.Fz_lo,
         *Fz_hi = scratch.Fz_hi;
  std::array<bool, kChunk> z_lo_nonzero{}, z_hi_nonzero{};

  auto cell = [](int x, int y, int z) {
    Index<D> i{};
    i[0] = x;
    if constexpr (D >= 2) i[1] = y;
    if constexpr (D >= 3) i[2] = z;
    return i;
  };
  // The y and z ghost rows beside this unit, before any face reads them (unit_ghosts_, sweep()): no inflow on
  // these axes, so the time is not used.
  for (int a = 1; a < D; ++a) {
    if (!unit_ghosts_[a]) continue;
    const int lo = a == 1 ? y0 : z0, hi = a == 1 ? y1 : z1, n_a = a == 1 ? ny : nz;
    const int other0 = a == 1 ? z0 : y0, other1 = a == 1 ? z1 : y1;
    for (int side = 0; side < 2; ++side) {
      if (side == 0 ? lo != 0 : hi != n_a) continue;
      for (int other = other0; other < other1; ++other)
        for (int k = 1; k <= kGhostLayers; ++k) ghosts_.fill_row(a, side, k, other, 0.0, q, row_nonzero);
    }
  }
  // The flags that decide which faces are computed: none where every row is flagged (dense_faces_, sweep()).
  const unsigned char* face_flags = dense_faces_ ? nullptr : row_nonzero;
  if (!face_flags && whole_row && zero_below_ <= 0) {
    sweep_rows_dense(y0, y1, z0, z1, q, row_nonzero, emit, tally, scratch);
    return;
  }
  // A quiet block (sparse mode): every row its faces read (its own rows, kGhostLayers more on each side along
  // y and along z) is flagged zero, so every face flux is +-0 and no row has a term: the rows are handed on
  // with no flux, without a face row's flag tests or an x ghost fill (their fluxes are not computed), and the
  // counts are those of every face row skipped. A bell filling 1 % of a 256^3 box leaves about 90 % of the
  // blocks quiet.
  const bool may_be_quiet = face_flags && whole_row && D >= 2 && !halo_;
  auto zero = [&](int y, int z) { return !face_flags[layout_.row_index(cell(0, y, z))]; };
  const int g = kGhostLayers;
  if (may_be_quiet) {
    bool quiet = true;
    for (int z = z0; z < z1 && quiet; ++z)
      for (int y = y0 - (ay ? g : 0); y < y1 + (ay ? g : 0) && quiet; ++y) quiet = zero(y, z);
    for (int side = 0; side < 2 && az; ++side)
      for (int z = side ? z1 : z0 - g; z < (side ? z1 + g : z0) && quiet; ++z)
        for (int y = y0; y < y1 && quiet; ++y) quiet = zero(y, z);
    if (quiet) {
      for (int z = z0; z < z1; ++z)
        for (int y = y0; y < y1; ++y) emit(y + static_cast<long>(ny) * z, x0, n, nullptr);
      const long rows = y1 - y0, planes = z1 - z0;
      if (ax) tally.skipped[0] += rows * planes;
      if (ay) tally.skipped[std::min(1, D - 1)] += (rows + 1) * planes;
      if (az) tally.skipped[std::min(2, D - 1)] += rows * (planes + 1);
      return;
    }
  }
  auto flagged = [&](int y, int z) { return !face_flags || face_flags[layout_.row_index(cell(0, y, z))]; };
  // The nonzero span of an x-row with its ghosts (index 0 is cell x0 - 3). On a periodic x axis it follows from
  // the row's own span: the ghosts below copy its last three cells, those above its first three.
  auto x_span = [&](const Index<D>& f) {
    const int y = f[std::min(1, D - 1)], z = f[std::min(2, D - 1)];
    if (spans_ && box_.periodic(0) && n == nx) {
      const auto [l, h] = row_spans_[layout_.row_index(cell(0, y, z))];
      if (l > h) return std::pair<int, int>(0, -1);
      return std::pair<int, int>(h >= nx - kGhostLayers ? 0 : l + kGhostLayers,
                                 l < kGhostLayers ? nx + 2 * kGhostLayers - 1 : h + kGhostLayers);
    }
    return nonzero_span(q + grid_.offset(cell(x0 - kGhostLayers, y, z)), n + 2 * kGhostLayers);
  };
  // Over the stencil rows of a y or z face row at f: the union of their nonzero x spans (row_spans_, made for
  // this stage by sweep()), relative to x0.
  auto stencil_span = [&](int axis, const Index<D>& f) {
    int lo = nx, hi = -1;
    for (int m = -kGhostLayers; m < kGhostLayers; ++m) {
      Index<D> k = f;
      k[axis] += m;
      const auto [l, h] = row_spans_[layout_.row_index(k)];
      if (l > h) continue;  // a zero row
      lo = std::min(lo, l);
      hi = std::max(hi, h);
    }
    return std::pair<int, int>(std::max(lo, x0) - x0, std::min(hi, x1 - 1) - x0);
  };
  // Face fluxes of a row of faces of `axis` starting at face f; false (nothing computed) where the stencil of
  // every face is exactly zero. Stencils reach 3 cells below and 2 above a y or z face.
  auto faces = [&](int axis, const Index<D>& f, int count, double* F) {
    if (face_flags) {
      bool any = false;
      if (axis == 0) any = flagged(D >= 2 ? f[std::min(1, D - 1)] : 0, D >= 3 ? f[std::min(2, D - 1)] : 0);
      for (int m = -kGhostLayers; axis > 0 && m < kGhostLayers && !any; ++m) {
        Index<D> k = f;
        k[axis] += m;
        any = face_flags[layout_.row_index(k)];
      }
      if (!any) {
        ++tally.skipped[axis];
        return false;
      }
    }
    const double* uf = faces_.uniform(axis) ? nullptr : faces_.row(axis, f);
    // Sparse mode: only the faces whose stencils reach a nonzero cell are computed; the others get the zero
    // flux, as a skipped face row does (the bell of blob_sparse_3d covers about a fifth of a row it crosses).
    int first = 0, last = count - 1;
    if (face_flags) {
      const auto [lo, hi] =
          axis == 0 ? x_span(f) : (spans_ ? stencil_span(axis, f) : std::pair<int, int>(0, count - 1));
      if (lo > hi) {
        ++tally.skipped[axis];
        return false;
      }
      // x faces: face m reads cells m - 3 .. m + 2 of the row (span indices m .. m + 5 with the ghosts);
      // y and z faces: face m reads cell m of each stencil row.
      first = std::max(0, axis == 0 ? lo - 2 * kGhostLayers + 1 : lo);
      last = std::min(count - 1, hi);
      std::fill(F, F + first, 0.0);
      std::fill(F + last + 1, F + count, 0.0);
    }
    const int computed = last - first + 1;
    scheme_.fluxes(q + grid_.offset(f) + static_cast<std::ptrdiff_t>(first), grid_.stride(axis), computed,
                   uf ? uf + first : nullptr, faces_.uniform_value(axis), F + first);
    if (zero_below_ > 0)
      zero_small_fluxes(F + first, computed, uf ? uf + first : nullptr, faces_.uniform_value(axis), zero_below_);
    ++tally.computed[axis];
    tally.faces[axis] += computed;
    return true;
  };

  if (az)
    for (int y = y0; y < y1; ++y) {
      double* F = Fz_lo + (y - y0) * nx;
      z_lo_nonzero[y - y0] = faces(std::min(2, D - 1), cell(x0, y, z0), n, F);
      if (open_lo[2] && z0 == 0 && z_lo_nonzero[y - y0]) tally.outflow[2] -= row_sum(F, n);
    }
  for (int z = z0; z < z1; ++z) {
    bool y_lo_nonzero = ay && faces(std::min(1, D - 1), cell(x0, y0, z), n, Fy_lo);
    if (open_lo[1] && y0 == 0 && y_lo_nonzero) tally.outflow[1] -= row_sum(Fy_lo, n);
    for (int y = y0; y < y1; ++y) {
      const long r = y + static_cast<long>(ny) * z;
      // A quiet row of a block that is not (the rows its faces read, 3 more each side along y and z, all
      // zero): no term, as for a quiet block; the next row's lower y faces and the next plane's lower z faces
      // are then zero rows too. About half the rows of the blocks a bell crosses.
      if (may_be_quiet) {
        bool quiet = zero(y, z);
        for (int k = 1; k <= g && quiet; ++k)
          quiet = (!ay || (zero(y - k, z) && zero(y + k, z))) && (!az || (zero(y, z - k) && zero(y, z + k)));
        if (quiet) {
          if (ax) ++tally.skipped[0];
          if (ay) ++tally.skipped[std::min(1, D - 1)];
          if (az) {
            ++tally.skipped[std::min(2, D - 1)];
            z_hi_nonzero[y - y0] = false;
          }
          emit(r, x0, n, nullptr);
          y_lo_nonzero = false;
          continue;
        }
      }
      // x ghosts: filled here while the row is in cache; a segmented row's before the sweep (sweep()).
      if (ax && !x_inflow_ && whole_row) ghosts_.fill_x_row(r, 0.0, q, row_nonzero);  // no inflow: t unused
      const bool x_nonzero = ax && faces(0, cell(x0, y, z), n + 1, Fx);
      if ((open_lo[0] || open_hi[0]) && x_nonzero) {
        if (whole_row)
          tally.outflow[0] += (open_hi[0] ? Fx[n] : 0.0) - (open_lo[0] ? Fx[0] : 0.0);
        else if (x0 == 0 && open_lo[0])
          tally.outflow[0] -= Fx[0];
        else if (x1 == nx && open_hi[0])
          tally.outflow[0] += Fx[n];
      }
      const bool y_hi_nonzero = ay && faces(std::min(1, D - 1), cell(x0, y + 1, z), n, Fy_hi);
      if (open_hi[1] && y + 1 == ny && y_hi_nonzero) tally.outflow[1] += row_sum(Fy_hi, n);
      double* fz_lo = az ? Fz_lo + (y - y0) * nx : nullptr;
      double* fz_hi = az ? Fz_hi + (y - y0) * nx : nullptr;
      if (az) {
        z_hi_nonzero[y - y0] = faces(std::min(2, D - 1), cell(x0, y, z + 1), n, fz_hi);
        if (open_hi[2] && z + 1 == nz && z_hi_nonzero[y - y0]) tally.outflow[2] += row_sum(fz_hi, n);
      }
      // The axes in order x, y, z, each added to the row once: the same sum as a sweep axis by axis.
      std::array<const double*, 3> hi{}, lo{};
      std::array<double, 3> inv{};
      int terms = 0;
      auto axis_term = [&](const double* l, bool l_nonzero, const double* h, bool h_nonzero, double i) {
        if (!l_nonzero && !h_nonzero) return;
        lo[terms] = l_nonzero ? l : zeros_.data();
        hi[terms] = h_nonzero ? h : zeros_.data();
        inv[terms++] = i;
      };
      axis_term(Fx, x_nonzero, Fx + 1, x_nonzero, inv_dx[0]);
      if (ay) axis_term(Fy_lo, y_lo_nonzero, Fy_hi, y_hi_nonzero, inv_dx[1]);
      if (az) axis_term(fz_lo, z_lo_nonzero[y - y0], fz_hi, z_hi_nonzero[y - y0], inv_dx[2]);
      if (terms == 1) differences<1>(L, hi, lo, inv, n);
      if (terms == 2) differences<2>(L, hi, lo, inv, n);
      if (terms == 3) differences<3>(L, hi, lo, inv, n);
      emit(r, x0, n, terms ? L : nullptr);
      std::swap(Fy_lo, Fy_hi);
      y_lo_nonzero = y_hi_nonzero;
    }
    std::swap(Fz_lo, Fz_hi);
    std::swap(z_lo_nonzero, z_hi_nonzero);
  }
}

// The common case of sweep_unit (a field without zero rows), the same fluxes and sums in the same order without
// the choices per face row: a 32-cell row spent more instructions on those than on its cells.
template <int D>
void FluxDivergence<D>::sweep_rows_dense(int y0, int y1, int z0, int z1, double* q, unsigned char* row_nonzero,
                                         RowSink emit, UnitTally& tally, const RowScratch& s) {
  constexpr int Y = std::min(1, D - 1), Z = std::min(2, D - 1);
  const int nx = grid_.cells(0), ny = D >= 2 ? grid_.cells(Y) : 1, nz = D >= 3 ? grid_.cells(Z) : 1;
  const bool ax = faces_.active(0), ay = D >= 2 && faces_.active(Y), az = D >= 3 && faces_.active(Z);
  const std::array<bool, 3>&open_lo = open_lo_, &open_hi = open_hi_;
  const std::ptrdiff_t sy = D >= 2 ? grid_.stride(Y) : 0, sz = D >= 3 ? grid_.stride(Z) : 0;
  const FaceRowFluxFn flux = scheme_.fluxes;
  auto cell = [](int y, int z) {
    Index<D> i{};
    if constexpr (D >= 2) i[1] = y;
    if constexpr (D >= 3) i[2] = z;
    return i;
  };
  // The face velocities of the face row at cell (0, y, z) of `axis`, or nullptr where the axis is uniform.
  auto u_row = [&](int axis, int y, int z) { return faces_.uniform(axis) ? nullptr : faces_.row(axis, cell(y, z)); };
  // The axes that carry flux, in the order x, y, z (the sum of differences()).
  std::array<const double*, 3> hi{}, lo{};
  std::array<double, 3> inv{};
  int terms = 0;
  const std::array<bool, 3> active{ax, ay, az};
  for (int a = 0; a < D; ++a)
    if (active[a]) inv[terms++] = 1.0 / grid_.dx()[a];
  double *Fy_lo = s.Fy_lo, *Fy_hi = s.Fy_hi, *Fz_lo = s.Fz_lo, *Fz_hi = s.Fz_hi;
  const double ux = faces_.uniform_value(0), uy = D >= 2 ? faces_.uniform_value(Y) : 0.0,
               uz = D >= 3 ? faces_.uniform_value(Z) : 0.0;
  const int rows = y1 - y0, planes = z1 - z0;
  // Two rows ahead, the row of cells its faces are the first to read (core/prefetch.hpp): in 3D the z
  // stencil's leading plane, `radius` above (the plane after the block's last row is followed by the next
  // plane's first), in 2D the y stencil's leading row. 1D rows are one stream. (Computed in the loop, not in
  // a function: GCC deletes a call whose only effect is a prefetch.)
  const int lead = scheme_.radius;
  // The outflow through open sides, summed in the order of sweep_unit's.
  if (az)
    for (int y = y0; y < y1; ++y) {
      double* F = Fz_lo + (y - y0) * nx;
      flux(q + grid_.offset(cell(y, z0)), sz, nx, u_row(Z, y, z0), uz, F);
      if (open_lo[Z] && z0 == 0) tally.outflow[Z] -= row_sum(F, nx);
    }
  for (int z = z0; z < z1; ++z) {
    double* row = q + grid_.offset(cell(y0, z));
    if (ay) {
      flux(row, sy, nx, u_row(Y, y0, z), uy, Fy_lo);
      if (open_lo[Y] && y0 == 0) tally.outflow[Y] -= row_sum(Fy_lo, nx);
    }
    for (int y = y0; y < y1; ++y, row += sy) {
      const long r = y + static_cast<long>(ny) * z;
      int t = 0;
      if (D >= 2 && prefetch_) {
        int ya = y + core::kPrefetchRowsAhead, za = z;
        if (D == 3 && ya >= y1) ya = y0 + (ya - y1), ++za;
        const Index<D> ahead = D == 3 ? cell(ya, std::min(za + lead, nz + kGhostLayers - 1))
                                      : cell(std::min(ya + lead, ny + kGhostLayers - 1), z);
        core::prefetch_row(q + grid_.offset(ahead) - kGhostLayers, nx + 2 * kGhostLayers);
      }
      if (ax) {
        if (x_periodic_) {  // GhostFill::fill_x_row's periodic copy, inline (every row here is flagged)
          for (int k = 1; k <= kGhostLayers; ++k) row[-k] = row[nx - k], row[nx - 1 + k] = row[k - 1];
        } else if (!x_inflow_) {
          ghosts_.fill_x_row(r, 0.0, q, row_nonzero);  // no inflow: t unused
        }
        flux(row, 1, nx + 1, u_row(0, y, z), ux, s.Fx);
        if (open_lo[0] || open_hi[0])
          tally.outflow[0] += (open_hi[0] ? s.Fx[nx] : 0.0) - (open_lo[0] ? s.Fx[0] : 0.0);
        lo[t] = s.Fx, hi[t++] = s.Fx + 1;
      }
      if (ay) {
        flux(row + sy, sy, nx, u_row(Y, y + 1, z), uy, Fy_hi);
        if (open_hi[Y] && y + 1 == ny) tally.outflow[Y] += row_sum(Fy_hi, nx);
        lo[t] = Fy_lo, hi[t++] = Fy_hi;
      }
      if (az) {
        double* fz_hi = Fz_hi + (y - y0) * nx;
        flux(row + sz, sz, nx, u_row(Z, y, z + 1), uz, fz_hi);
        if (open_hi[Z] && z + 1 == nz) tally.outflow[Z] += row_sum(fz_hi, nx);
        lo[t] = Fz_lo + (y - y0) * nx, hi[t++] = fz_hi;
      }
      if (terms == 1) differences<1>(s.L, hi, lo, inv, nx);
      if (terms == 2) differences<2>(s.L, hi, lo, inv, nx);
      if (terms == 3) differences<3>(s.L, hi, lo, inv, nx);
      emit(r, 0, nx, terms ? s.L : nullptr);
      std::swap(Fy_lo, Fy_hi);
    }
    std::swap(Fz_lo, Fz_hi);
  }
  // The counts of sweep_unit: every face row of the block computed once.
  auto count = [&](int axis, long face_rows, int faces_a_row) {
    tally.computed[axis] += face_rows;
    tally.faces[axis] += face_rows * faces_a_row;
  };
  if (ax) count(0, static_cast<long>(rows) * planes, nx + 1);
  if (ay) count(Y, static_cast<long>(rows + 1) * planes, nx);
  if (az) count(Z, static_cast<long>(rows) * (planes + 1), nx);
}

template <int D>
double FluxDivergence<D>::sweep(double t, double* q, unsigned char* row_nonzero, RowSink emit) {
  const bool counted = fork_.mode() == ForkChoice::Mode::kTimed, timed = fork_.timing();
  const auto start = timed ? std::chrono::steady_clock::now() : std::chrono::steady_clock::time_point{};
  const bool threaded = fork_.fork();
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
  update_faces(t);
  if (halo_) halo_->begin(q);  // in flight while the inner units are swept (stage below)
  // x ghosts are read only by the x faces of their own row: sweep_unit fills them just before, while the row
  // is in cache, except where inflow data may be needed. Inflow ghosts first (fill_axis, its own parallel
  // loop where they are many); the periodic, wall and outflow ghost rows of y and z below, so a stage forks
  // threads once.
  std::array<bool, D> inflow_ghosts{};
  for (int a = 0; a < D; ++a) inflow_ghosts[a] = ghosts_.needs_inflow(a);
  for (int a = 0; a < D; ++a)
    if (faces_.active(a) && inflow_ghosts[a]) ghosts_.fill_axis(a, t, q, row_nonzero);
  if (x_bounds_.size() > 2 && faces_.active(0) && !x_inflow_) ghosts_.fill_x_row(0, 0.0, q, row_nonzero);
  // Where most rows hold data (a smooth field), the spans of sparse mode are whole rows and their pass costs a
  // barrier for nothing: they are made when at most half the interior rows are flagged. Either way the same
  // faces are zero. Not in a distributed run: its exchanged ghost rows arrive after this pass, and its x ghosts
  // may come from another rank rather than from the row's own ends.
  // Where every interior row is flagged (a smooth field, no exact zeros) the faces are chosen as in dense mode,
  // without the flag lookups and x-span scans (15 % of a 32^3 donor step). The same bits: the faces a flagged
  // row would skip have all-zero stencils, whose fluxes are +-0, and a zero flux adds nothing to a cell.
  long rows = 0, zero_rows = 0;
  if (row_nonzero) {  // the interior rows' flags: nz runs of ny consecutive flags
    const int ny = D >= 2 ? grid_.cells(std::min(1, D - 1)) : 1, nz = D >= 3 ? grid_.cells(std::min(2, D - 1)) : 1;
    for (int z = 0; z < nz; ++z) {
      Index<D> i{};
      if constexpr (D >= 3) i[2] = z;
      const unsigned char* run = row_nonzero + layout_.row_index(i);
      zero_rows += std::count(run, run + ny, static_cast<unsigned char>(0));
      rows += ny;
    }
  }
  spans_ = row_nonzero && !row_spans_.empty() && !halo_ && 2 * zero_rows >= rows;
  dense_faces_ = row_nonzero && zero_rows == 0;
  // The periodic, wall and outflow ghost rows of y and z. A unit reads only the ghost rows beside it (the
  // stencils act axis by axis: no corner ghosts), made from interior rows of q, which no unit writes in a
  // stage: so each unit fills its own as it starts, in parallel and with no barrier (sweep_unit). Only the span
  // pass of sparse mode reads the ghost rows of all units before the sweep: then they are filled first, inside
  // the parallel region at the cost of a barrier (with passive waiting a sleep and a wake-up, tens of
  // microseconds on a VM), or by this thread before it where they are few (up to 32^3 cells).
  unit_ghosts_ = {};
  long ghost_cells = 0;
  for (int a = 1; a < D; ++a) {
    if (!faces_.active(a) || inflow_ghosts[a]) continue;
    if (!spans_)
      unit_ghosts_[a] = true;
    else
      ghost_cells += 2L * kGhostLayers * (D == 3 ? grid_.cells(3 - a) : 1) * nx;
  }
  const bool ghosts_in_region = threaded && ghost_cells > kSerialGhostCells;
  auto fill_ghosts = [&] {
    for (int a = 1; a < D; ++a) {
      if (!faces_.active(a) || inflow_ghosts[a] || unit_ghosts_[a]) continue;
      const int other = D == 3 ? grid_.cells(3 - a) : 1;
      const long count = 2L * kGhostLayers * other;
#pragma omp for schedule(static)
      for (long u = 0; u < count; ++u) {
        const int side = static_cast<int>(u / (kGhostLayers * other));
        const int k = 1 + static_cast<int>(u / other) % kGhostLayers;
        ghosts_.fill_row(a, side, k, static_cast<int>(u % other), t, q, row_nonzero);
      }  // implied barrier: the sweep reads these rows
    }
  };
  if (!ghosts_in_region) fill_ghosts();  // orphaned worksharing loops: this thread alone
  // Sparse mode: the nonzero x span of every flagged row (ghost rows included), once a stage; a y or z face
  // row reads six of them.
  auto find_spans = [&] {
    const long count = static_cast<long>(row_spans_.size());
    const int ny = D >= 2 ? grid_.padded(std::min(1, D - 1)) : 1;
#pragma omp for schedule(static)
    for (long k = 0; k < count; ++k) {
      if (!row_nonzero[k]) {
        row_spans_[k] = {0, -1};
        continue;
      }
      Index<D> i{};
      if constexpr (D >= 2) i[1] = static_cast<int>(k % ny) - kGhostLayers;
      if constexpr (D >= 3) i[2] = static_cast<int>(k / ny) - kGhostLayers;
      row_spans_[k] = nonzero_span(q + grid_.offset(i), nx);
    }  // implied barrier: the sweep reads them
  };
  const bool spans = spans_;
  if (spans && !ghosts_in_region) find_spans();
  auto stage = [&] {
    if (ghosts_in_region) fill_ghosts();
    if (spans && ghosts_in_region) find_spans();
    auto unit = [&](long u) {
      UnitTally tally;  // on this thread's stack: neighbouring units belong to other threads
      sweep_unit(u, q, row_nonzero, emit, tally);
      tallies_[u] = tally;
    };
    if (!halo_) {
      // No barrier of its own: the end of the parallel region is one (the fewer, the better with passive waiting).
#pragma omp for schedule(static) nowait
      for (long u = 0; u < units_; ++u) unit(u);
      return;
    }
    // Distributed: the inner units while the halo travels; this thread (the one MPI may be called from) then
    // waits for it and writes the ghosts, which nothing swept so far reads; the edge units after.
    const long inner = static_cast<long>(inner_units_.size()), edge = static_cast<long>(edge_units_.size());
#pragma omp for schedule(static) nowait
    for (long k = 0; k < inner; ++k) unit(inner_units_[k]);
#pragma omp master
    halo_->finish(q, row_nonzero);
#pragma omp barrier
#pragma omp for schedule(static) nowait
    for (long k = 0; k < edge; ++k) unit(edge_units_[k]);
  };
  if (threaded) {
#pragma omp parallel
    stage();
  } else {
    stage();  // orphaned worksharing loops run on this thread alone
  }
  if (counted)
    fork_.record(timed ? std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()
                       : 0.0);
  ++(threaded ? counters_.forked_stages : counters_.serial_stages);
  core::NeumaierSum outflow;
  for (int a = 0; a < D; ++a) {
    core::NeumaierSum axis;
    for (const auto& tally : tallies_) {
      axis.add(tally.outflow[a]);
      counters_.face_rows[a] += tally.computed[a];
      counters_.skipped_rows[a] += tally.skipped[a];
      counters_.faces[a] += tally.faces[a];
    }
    outflow.add(axis.value() * grid_.face_area(a));
  }
  return outflow.value();
}

template <int D>
void FluxDivergence<D>::update_faces(double t) {
  faces_.update(t);
  if (!decomposition_ || t == reduced_time_) return;
  // Every rank sweeps the same axes, as one process would.
  std::array<double, D> active{};
  for (int a = 0; a < D; ++a) active[a] = faces_.active(a) ? 1.0 : 0.0;
  decomposition_->comm->max(active);
  for (int a = 0; a < D; ++a) faces_.set_active(a, active[a] > 0);
  reduced_time_ = t;
}

template <int D>
double FluxDivergence<D>::signal_rate(double t) {
  if (!decomposition_) return faces_.signal_rate(t);
  update_faces(t);
  std::array<double, D> m = faces_.max_speeds(t);
  decomposition_->comm->max(m);
  double rate = 0.0;  // as FaceVelocities::signal_rate adds them
  for (int a = 0; a < D; ++a) rate += m[a] / grid_.dx()[a];
  return rate;
}

template <int D>
void FluxDivergence<D>::operator()(double t, std::span<const double> y, std::span<double> dydt) {
  const int nx = grid_.cells(0);
  if (q_.empty()) {
    q_.assign(grid_.padded_size(), 0.0);
    if (sparse_) row_nonzero_.assign(layout_.flag_count(), 0);
  }
  core::parallel_for(layout_.rows(), static_cast<long>(grid_.interior_size()), [&](long r) {
    const double* src = y.data() + r * nx;
    std::memcpy(q_.data() + row_offset(r), src, sizeof(double) * nx);
    if (sparse_) row_nonzero_[row_flag(r)] = std::any_of(src, src + nx, [](double v) { return v != 0.0; });
  });
  const double rate =
      sweep(t, q_.data(), sparse_ ? row_nonzero_.data() : nullptr, [&](long r, int x0, int n, const double* L) {
        double* d = dydt.data() + r * nx + x0;
        if (L)
          std::memcpy(d, L, sizeof(double) * n);
        else
          std::fill(d, d + n, 0.0);
      });
  if (decomposition_) {  // the total over the ranks, for the one entry rank 0 keeps (FvSolver, ARKODE)
    core::ExactSum total;
    total.add(rate);
    const double all = decomposition_->comm->exact_sum(total);
    if (dydt.size() > grid_.interior_size()) dydt[grid_.interior_size()] = all;
    return;
  }
  if (dydt.size() > grid_.interior_size()) dydt[grid_.interior_size()] = rate;
}

template class FluxDivergence<1>;
template class FluxDivergence<2>;
template class FluxDivergence<3>;

}  // namespace masslab::fv
