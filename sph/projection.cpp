// Particle-to-grid projection of the SPH interpolant, scattered per particle into the grids of a fixed number
// of particle chunks, added in chunk order: the chunks depend on the particle count only, so the result is
// the same to the last bit for any thread count (per-thread grids added in thread order differed by 1.4e-15
// between 1 and 2 threads).
#include "sph/projection.hpp"

#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/parallel_for.hpp"
#include "core/quadrature.hpp"
#include "sph/parallel.hpp"

namespace masslab::sph {
namespace {

// Doubles a line of nodes is padded to and cut at: a whole AVX-512 register (with 4, the lines' AVX2 tails
// cost 5 % of a 3D projection).
constexpr std::size_t kLane = 8;

template <class S, int D>
std::vector<double> project_impl(const core::Box<D>& box, const core::Grid<D>& grid,
                                 std::span<const Vec<D>> x, std::span<const double> m,
                                 std::span<const double> h, int points) {
  using K = Kernel<S, D>;  // support only: the shares need f(r/h), not sigma h^-D
  for (int a = 0; a < D; ++a)
    if (box.periodic(a) && (grid.lo()[a] != box.lo[a] || grid.hi()[a] != box.hi[a]))
      throw std::invalid_argument("project_to_grid: on a periodic axis the grid must span the box");
  // Gauss-Legendre rules by point count; the default (points <= 0) is 6 per knot interval in 1D (exact for
  // the polynomial kernels, degree <= 11) and about 6 nodes per h in 2D/3D (3 to 8 per cell).
  std::vector<core::GaussLegendre> rules;
  for (int p = 1; p <= std::max(points, 8); ++p) rules.emplace_back(p);
  const double dx_max = grid.dx().maxCoeff();
  auto points_for = [&](double hj) {
    if (points > 0) return points;
    if (D == 1) return 6;
    // Clamped in double before the conversion: a tiny h would overflow an int.
    return static_cast<int>(std::clamp(std::ceil(6.0 * dx_max / hj), 3.0, 8.0));
  };
  const int n = static_cast<int>(x.size());
  // A NaN position or h would pass the overlap test below and reach an int conversion; checked here, outside
  // the parallel region (an exception must not leave one). Particles without mass project nothing and are
  // skipped: with continuity density and variable h, those outside a square wave have rho = 0 and h = 0.
  for (int j = 0; j < n; ++j) {
    if (m[j] == 0) continue;
    const double hj = h.size() == 1 ? h[0] : h[j];
    if (!x[j].allFinite() || !(hj > 0) || !std::isfinite(hj)) {
      std::string why = "project_to_grid: particle ";
      why += std::to_string(j);
      why += " has a non-finite position or a smoothing length not positive and finite";
      throw std::invalid_argument(why);
    }
  }
  const std::size_t cells = grid.interior_size();
  std::array<long, D> grid_stride{};  // of the interior cells, x fastest
  for (int a = 0; a < D; ++a) grid_stride[a] = a == 0 ? 1 : grid_stride[a - 1] * grid.cells(a - 1);
  constexpr int kChunks = 8;  // at most this many threads share the work; memory: kChunks grids
  const int chunks = worth_threads(n) ? kChunks : 1;
  const int threads = std::min(chunks, std::max(1, omp_get_max_threads()));
  std::vector<std::vector<double>> part(chunks);
#pragma omp parallel num_threads(threads)
  {
    std::vector<int> first(D), count(D);
    // Per axis: the overlapped virtual cells and, for each, the nodes and weights inside the support.
    std::vector<std::vector<double>> node(D), weight(D);
    std::vector<std::vector<int>> cell_of(D);  // node -> virtual cell index along the axis
    std::vector<double> fraction, cuts, z2, w_last, lanes;
    std::vector<std::size_t> segment;
    std::array<std::vector<long>, D> offset_of;
#pragma omp for schedule(dynamic, 1)
    for (int chunk = 0; chunk < chunks; ++chunk) {
      auto& acc_grid = part[chunk];
      acc_grid.assign(cells, 0.0);
      const int j_end = static_cast<int>(static_cast<long>(n) * (chunk + 1) / chunks);
      for (int j = static_cast<int>(static_cast<long>(n) * chunk / chunks); j < j_end; ++j) {
        if (m[j] == 0) continue;  // adds exactly zero everywhere
        const double hj = h.size() == 1 ? h[0] : h[j];
        const double s = K::support(hj);
        const Vec<D> xj = box.wrap(x[j]);
        bool touches = true;  // a reservoir particle far outside an open side gives nothing
        for (int a = 0; a < D; ++a)
          if (xj[a] + s <= grid.lo()[a] || xj[a] - s >= grid.hi()[a]) touches = false;
        if (!touches) continue;
        int widest = 1;
        for (int a = 0; a < D; ++a) {
          const double lo = grid.lo()[a], dx = grid.dx()[a];
          first[a] = static_cast<int>(std::floor((xj[a] - s - lo) / dx));
          count[a] = static_cast<int>(std::floor((xj[a] + s - lo) / dx)) - first[a] + 1;
          widest = std::max(widest, count[a]);
        }
        // 3D: at most about 16 nodes per axis across the support (3 per cell at least), the cost per particle
        // being their cube.
        int p_j = points_for(hj);
        if (D == 3 && points <= 0) p_j = std::min(p_j, std::max(3, 16 / widest));
        const core::GaussLegendre& rule = rules[p_j - 1];
        for (int a = 0; a < D; ++a) {
          const double lo = grid.lo()[a], dx = grid.dx()[a];
          node[a].clear();
          weight[a].clear();
          cell_of[a].clear();
          for (int c = 0; c < count[a]; ++c) {
            const double c_lo = std::max(lo + (first[a] + c) * dx, xj[a] - s);
            const double c_hi = std::min(lo + (first[a] + c + 1) * dx, xj[a] + s);
            if (!(c_hi > c_lo)) continue;
            // 1D: split at the knots x_j + k h so every piece is one polynomial of the kernel.
            cuts.assign(1, c_lo);
            if constexpr (D == 1)
              for (int k = -static_cast<int>(S::kSupport); k <= static_cast<int>(S::kSupport); ++k) {
                const double knot = xj[a] + k * hj;
                if (knot > c_lo && knot < c_hi) cuts.push_back(knot);
              }
            cuts.push_back(c_hi);
            for (std::size_t p = 0; p + 1 < cuts.size(); ++p) {
              const double mid = 0.5 * (cuts[p] + cuts[p + 1]), half = 0.5 * (cuts[p + 1] - cuts[p]);
              for (std::size_t q = 0; q < rule.nodes.size(); ++q) {
                node[a].push_back(mid + half * rule.nodes[q] - xj[a]);
                weight[a].push_back(half * rule.weights[q]);
                cell_of[a].push_back(c);
              }
            }
          }
        }
        // Integrals of f(r/h) over each virtual cell (the constant sigma h^-D cancels in the shares): tensor
        // product of the per-axis nodes, the last axis innermost and vectorised. Each line of last-axis nodes
        // (one per outer node pair) is added, node by node, into a row of `lanes` that belongs to the outer
        // nodes' cell pair; the rows are summed into their cells at the end. Nodes past the support give f = 0
        // exactly, so a line is cut to the nodes that may lie inside only for speed, at whole SIMD widths.
        std::size_t virtual_cells = 1, last_stride = 1;
        for (int a = 0; a < D; ++a) virtual_cells *= static_cast<std::size_t>(count[a]);
        for (int a = 0; a + 1 < D; ++a) last_stride *= static_cast<std::size_t>(count[a]);
        const std::size_t nl = node[D - 1].size(), row = (nl + kLane - 1) / kLane * kLane;
        z2.assign(row, 0.0);
        w_last.assign(row, 0.0);  // padding: weight 0
        for (std::size_t i = 0; i < nl; ++i) {
          z2[i] = node[D - 1][i] * node[D - 1][i];
          w_last[i] = weight[D - 1][i];
        }
        lanes.assign(last_stride * row, 0.0);
        const double inv_h = 1.0 / hj;
        // Nodes at r^2 >= this lie past the support with a margin, where every kernel is exactly 0: they add
        // exactly nothing (a 3D tensor of nodes is about half outside the ball).
        const double s2_outside = (s * (1 + 1e-12)) * (s * (1 + 1e-12));
        const double* zl = node[D - 1].data();
        auto sweep = [&](double r2_outer, double w_outer, std::size_t vc_outer) {
          if (r2_outer >= s2_outside) return;
          // The nodes with z^2 < s2_outside - r2_outer, widened to whole lanes (the nodes ascend), searched a
          // lane at a time: lo starts the lane of the first node past -reach, hi ends the lane of the last
          // one before reach. (Node by node, the searches' exits were a third of a projection's time.)
          const double reach = std::sqrt(s2_outside - r2_outer) * (1 + 1e-12);
          std::size_t lo = 0, hi = row;
          while (lo + kLane < nl && zl[lo + kLane - 1] <= -reach) lo += kLane;
          while (hi > lo + kLane && zl[hi - kLane] >= reach) hi -= kLane;
          const double* __restrict zz = z2.data();
          const double* __restrict wl = w_last.data();
          double* __restrict acc = lanes.data() + vc_outer * row;
#pragma omp simd
          for (std::size_t i = lo; i < hi; ++i)
            acc[i] += w_outer * (wl[i] * S::template f<D>(std::sqrt(r2_outer + zz[i]) * inv_h));
        };
        if constexpr (D == 1) {
          sweep(0.0, 1.0, 0);
        } else if constexpr (D == 2) {
          for (std::size_t i0 = 0; i0 < node[0].size(); ++i0)
            sweep(node[0][i0] * node[0][i0], weight[0][i0], static_cast<std::size_t>(cell_of[0][i0]));
        } else {
          for (std::size_t i0 = 0; i0 < node[0].size(); ++i0)
            for (std::size_t i1 = 0; i1 < node[1].size(); ++i1)
              sweep(node[0][i0] * node[0][i0] + node[1][i1] * node[1][i1], weight[0][i0] * weight[1][i1],
                    static_cast<std::size_t>(cell_of[0][i0]) +
                        static_cast<std::size_t>(count[0]) * static_cast<std::size_t>(cell_of[1][i1]));
        }
        // The last axis's nodes of one cell are consecutive: each line's nodes are summed cell by cell in a
        // register, node by node in order (the sums of adding them one at a time into the cells' entries).
        fraction.assign(virtual_cells, 0.0);
        segment.clear();  // first node of each cell along the last axis, then nl
        for (std::size_t i = 0; i < nl; ++i)
          if (i == 0 || cell_of[D - 1][i] != cell_of[D - 1][i - 1]) segment.push_back(i);
        segment.push_back(nl);
        for (std::size_t vc_outer = 0; vc_outer < last_stride; ++vc_outer) {
          const double* acc = lanes.data() + vc_outer * row;
          for (std::size_t g = 0; g + 1 < segment.size(); ++g) {
            double sum = 0.0;
            for (std::size_t i = segment[g]; i < segment[g + 1]; ++i) sum += acc[i];
            fraction[vc_outer + last_stride * static_cast<std::size_t>(cell_of[D - 1][segment[g]])] = sum;
          }
        }
        double total = 0;
        for (double f : fraction) total += f;
        if (!(total > 0)) continue;
        const double share = m[j] / total;
        // Per axis, the grid offset of each virtual cell (-1: off an open side), then the cells in x-fastest
        // order with an index counter.
        for (int a = 0; a < D; ++a) {
          const int nc = grid.cells(a);
          offset_of[a].resize(static_cast<std::size_t>(count[a]));
          for (int k = 0; k < count[a]; ++k) {
            int c = first[a] + k;
            if (box.periodic(a))
              c = ((c % nc) + nc) % nc;
            else if (c < 0 || c >= nc)
              c = -1;
            offset_of[a][static_cast<std::size_t>(k)] = c < 0 ? -1 : static_cast<long>(c) * grid_stride[a];
          }
        }
        std::array<int, D> k{};
        for (std::size_t vc = 0; vc < virtual_cells; ++vc) {
          if (fraction[vc] != 0) {
            long offset = 0;
            bool in = true;
            for (int a = 0; a < D; ++a) {
              const long o = offset_of[a][static_cast<std::size_t>(k[a])];
              in = in && o >= 0;
              offset += o;
            }
            if (in) acc_grid[static_cast<std::size_t>(offset)] += share * fraction[vc];
          }
          for (int a = 0; a < D && ++k[a] == count[a]; ++a) k[a] = 0;
        }
      }
    }
  }
  // The chunks' grids added in chunk order, then scaled, cell by cell: blocks of cells on every thread
  // (serial, eight 256^3 grids took about half a second), each cell's sum in the same order.
  std::vector<double> out(cells, 0.0);
  const double inv_volume = 1.0 / grid.volume();
  constexpr long kBlock = 4096;
  const long blocks = (static_cast<long>(cells) + kBlock - 1) / kBlock;
  core::parallel_for(blocks, static_cast<long>(cells), [&](long b) {
    const std::size_t c0 = static_cast<std::size_t>(b * kBlock),
                      c1 = std::min(cells, static_cast<std::size_t>((b + 1) * kBlock));
    for (const auto& p : part)
      if (!p.empty())
        for (std::size_t c = c0; c < c1; ++c) out[c] += p[c];
    for (std::size_t c = c0; c < c1; ++c) out[c] *= inv_volume;
  });
  return out;
}

}  // namespace

template <int D>
std::vector<double> project_to_grid(KernelKind kernel, const core::Box<D>& box, const core::Grid<D>& grid,
                                    std::span<const Vec<D>> x, std::span<const double> m,
                                    std::span<const double> h, int points) {
  return with_kernel(kernel,
                     [&](auto s) { return project_impl<decltype(s), D>(box, grid, x, m, h, points); });
}

template std::vector<double> project_to_grid<1>(KernelKind, const core::Box<1>&, const core::Grid<1>&,
                                                std::span<const Vec<1>>, std::span<const double>,
                                                std::span<const double>, int);
template std::vector<double> project_to_grid<2>(KernelKind, const core::Box<2>&, const core::Grid<2>&,
                                                std::span<const Vec<2>>, std::span<const double>,
                                                std::span<const double>, int);
template std::vector<double> project_to_grid<3>(KernelKind, const core::Box<3>&, const core::Grid<3>&,
                                                std::span<const Vec<3>>, std::span<const double>,
                                                std::span<const double>, int);

}  // namespace masslab::sph
