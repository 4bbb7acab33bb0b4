// Cell list (counting sort by cell), brute-force oracle and Verlet lists; OpenMP over particles in cell order.
#include "sph/neighbours.hpp"
#include "sph/cell_sort.hpp"
#include "sph/parallel.hpp"

#include <omp.h>

#include <algorithm>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace masslab::sph {
namespace {

// Cells per axis at most, 2^24 cells in all (64 MB of cell starts), so that a vanishing radius neither
// overflows an int nor exhausts memory. The cap binds only for a radius below L / 2^(24/D) (a 3D lattice of
// 1e9 particles with h/dx = 1 reaches it); capped cells are larger than the radius, and the search stays exact.
template <int D>
constexpr double kMaxCellsPerAxis = D == 1 ? 16777216.0 : (D == 2 ? 4096.0 : 256.0);

// floor(v) as a cell count or index in [lo, hi]; the clamp happens in double, before the conversion, so that a
// tiny cell size, a huge extent, an infinity or a NaN (which goes to lo) never converts out of int's range.
int clamped_floor(double v, int lo, int hi) {
  const double f = std::floor(v);
  if (!(f >= lo)) return lo;
  if (f >= hi) return hi;
  return static_cast<int>(f);
}

}  // namespace

template <int D>
CellList<D>::CellList(const core::Box<D>& box, double radius, double widest) : box_(box), radius_(radius) {
  if (!(radius > 0) || !std::isfinite(radius) || !(widest <= radius || std::isfinite(widest)))
    throw std::invalid_argument("CellList: the search radius must be positive and finite, got " +
                                std::to_string(radius) + " (widest " + std::to_string(widest) + ")");
  size_periodic_cells(radius);
  if (widest <= radius) return;
  // A periodic axis needs 2 reach_for(widest) + 1 cells, else one cell would be visited twice: cells for
  // widest.
  for (int a = 0; a < D; ++a)
    if (periodic_[a] && n_[a] < 2 * static_cast<int>(std::ceil(widest / cell_size_[a])) + 1) {
      radius_ = widest;
      size_periodic_cells(widest);
      return;
    }
}

template <int D>
void CellList<D>::size_periodic_cells(double radius) {
  const core::Box<D>& box = box_;
  for (int a = 0; a < D; ++a) {
    periodic_[a] = box.periodic(a);
    if (periodic_[a] && radius > 0.5 * box.length(a))
      throw std::invalid_argument("CellList: search radius " + std::to_string(radius) + " exceeds half the periodic length " +
                                  std::to_string(box.length(a)) + " of axis " + std::to_string(a) +
                                  ": a particle would meet several images of one neighbour (use more particles per "
                                  "axis or a smaller h)");
  }
  // Half-size cells where every periodic axis holds 5 of them (else a cell would be searched twice).
  reach_ = 2;
  for (int a = 0; a < D; ++a)
    if (periodic_[a] && clamped_floor(box.length(a) / (radius / 2), 1, static_cast<int>(kMaxCellsPerAxis<D>)) < 5)
      reach_ = 1;
  for (int a = 0; a < D; ++a) {
    if (!periodic_[a]) continue;
    const double l = box.length(a);
    // Cells of size l / n_ >= radius / R: fewer cells than R l / radius (the cap) only makes them larger.
    n_[a] = clamped_floor(l / (radius / reach_), 1, static_cast<int>(kMaxCellsPerAxis<D>));
    // Fewer than 3 cells would visit one cell twice through the images: collapse to one cell, minimum image.
    if (n_[a] < 3) {
      n_[a] = 1;
      minimum_image_[a] = true;
      any_minimum_image_ = true;
    }
    origin_[a] = box.lo[a];
    cell_size_[a] = l / n_[a];
  }
}

template <int D>
void CellList<D>::build(std::span<const Vec<D>> x) {
  const int n = static_cast<int>(x.size());
  // Open axes: cells of size >= radius over the particles' extent, at most about 4 cells per particle in all.
  Vec<D> lo = Vec<D>::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  bool any_open = false;
  for (int a = 0; a < D; ++a) any_open = any_open || !periodic_[a];
  if (any_open)
    for (const auto& p : x) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  if (any_open) {
    double periodic_cells = 1;
    int open_axes = 0;
    for (int a = 0; a < D; ++a) {
      if (periodic_[a]) periodic_cells *= n_[a];
      else ++open_axes;
    }
    double size = radius_ / reach_;
    auto open_cells = [&](double s) {
      double c = 1;
      for (int a = 0; a < D; ++a)
        if (!periodic_[a]) c *= std::max(1.0, std::floor((n ? hi[a] - lo[a] : 0.0) / s));
      return c;
    };
    const double limit = 4.0 * std::max(n, 1) + 64.0;
    if (open_cells(size) * periodic_cells > limit)
      size *= std::pow(open_cells(size) * periodic_cells / limit, 1.0 / open_axes);
    for (int a = 0; a < D; ++a) {
      if (periodic_[a]) continue;
      const double extent = n ? hi[a] - lo[a] : 0.0;
      n_[a] = clamped_floor(extent / size, 1, static_cast<int>(kMaxCellsPerAxis<D>));
      origin_[a] = n ? lo[a] : 0.0;
      cell_size_[a] = extent > 0 ? std::max(extent / n_[a], radius_ / reach_) : radius_ / reach_;
    }
  }
  int total = 1;
  for (int a = 0; a < D; ++a) {
    stride_[a] = total;
    total *= n_[a];
  }
  std::vector<int> cell_of(n);
#pragma omp parallel for schedule(static) if (worth_threads(n))
  for (int i = 0; i < n; ++i) {
    const Vec<D> p = box_.wrap(x[i]);
    int id = 0;
    for (int a = 0; a < D; ++a) {
      id += clamped_floor((p[a] - origin_[a]) / cell_size_[a], 0, n_[a] - 1) * stride_[a];
    }
    cell_of[i] = id;
  }
  counting_sort(cell_of, total, start_, order_);
  cell_.resize(n);
  for (int a = 0; a < D; ++a) axis_[a].resize(n);
  // The wrap is recomputed here (the same value) rather than kept in a second array of positions.
#pragma omp parallel for schedule(static) if (worth_threads(n))
  for (int k = 0; k < n; ++k) {
    const int i = order_[k];
    cell_[k] = cell_of[i];
    const Vec<D> p = box_.wrap(x[i]);
    for (int a = 0; a < D; ++a) axis_[a][k] = p[a];
  }
}

template <int D>
std::vector<std::vector<int>> brute_force_neighbours(const core::Box<D>& box, std::span<const Vec<D>> x,
                                                     double radius) {
  const int n = static_cast<int>(x.size());
  std::vector<std::vector<int>> out(n);
  const double r2max = radius * radius;
  std::vector<Vec<D>> w(n);
  for (int i = 0; i < n; ++i) w[i] = box.wrap(x[i]);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      Vec<D> d = w[i] - w[j];
      for (int a = 0; a < D; ++a)
        if (box.periodic(a)) d[a] -= box.length(a) * std::round(d[a] / box.length(a));
      if (squared_norm<D>(d) < r2max) out[i].push_back(j);
    }
  return out;
}

template <int D>
std::vector<std::vector<int>> cell_list_neighbours(const CellList<D>& cells) {
  std::vector<std::vector<int>> out(cells.size());
  const auto order = cells.order();
  for (int k = 0; k < static_cast<int>(cells.size()); ++k) {
    auto& set = out[order[k]];
    cells.for_each_neighbour(k, [&](int k2, const Vec<D>&, double) { set.push_back(order[k2]); });
    std::sort(set.begin(), set.end());
  }
  return out;
}

template <int D>
NeighbourList<D>::NeighbourList(const core::Box<D>& box, double radius) : box_(box), radius_(radius) {}

template <int D>
void NeighbourList<D>::build(std::span<const Vec<D>> x) {
  radii_.clear();
  build_lists<false>(x);
}

template <int D>
template <bool kPerParticle>
void NeighbourList<D>::build_lists(std::span<const Vec<D>> x) {
  double cell_radius = radius_;
  if constexpr (kPerParticle) {
    // Cells for the median radius; the widest particles search further.
    std::vector<double> r(radii_);
    std::nth_element(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2), r.end());
    cell_radius = r.empty() ? radius_ : r[r.size() / 2];
  }
  CellList<D> cells(box_, cell_radius, radius_);
  cells.build(x);
  const int n = static_cast<int>(x.size());
  order_.assign(cells.order().begin(), cells.order().end());
  reference_.assign(x.begin(), x.end());
  row_.resize(n);
  count_.resize(n);
  // Each thread lists a contiguous block of sorted particles into its own buffer, so the result does not depend
  // on scheduling.
  const int threads = worth_threads(n) ? std::max(1, omp_get_max_threads()) : 1;
  if (static_cast<int>(parts_.size()) < threads) parts_.resize(threads);
  std::size_t pairs = 0;
#pragma omp parallel num_threads(threads) reduction(+ : pairs)
  {
    const int t = omp_get_thread_num(), nt = omp_get_num_threads();
    const int begin = static_cast<int>(static_cast<long>(n) * t / nt);
    const int end = static_cast<int>(static_cast<long>(n) * (t + 1) / nt);
    auto& buf = parts_[t];
    std::vector<std::size_t> start(end - begin);
    std::size_t used = 0;
    auto room = [&](std::size_t extra) {
      if (buf.size() < used + extra) buf.resize(2 * (used + extra) + 64);
    };
    if (cells.segments_exact()) {
      // Branch-free compaction: every candidate is written, the count advances only for neighbours.
      std::array<const double*, D> axis;
      for (int a = 0; a < D; ++a) axis[a] = cells.sorted_axis(a).data();
      double r2max = radius_ * radius_;
      int reach = cells.reach_cells();
      for (int k = begin; k < end; ++k) {
        start[k - begin] = used;
        if constexpr (kPerParticle) {
          const double r = radii_[order_[k]];
          r2max = r * r;
          reach = cells.reach_for(r);
        }
        cells.for_each_segment(k, reach, [&](int b, int e, const Vec<D>& shift) {
          room(static_cast<std::size_t>(e - b));
          int* out = buf.data() + used;
          std::size_t count = 0;
          for (int k2 = b; k2 < e; ++k2) {
            double r2 = 0;
            for (int a = 0; a < D; ++a) {
              const double d = (axis[a][k] - axis[a][k2]) + shift[a];
              r2 += d * d;
            }
            out[count] = k2;
            count += (r2 < r2max) & (k2 != k);
          }
          used += count;
        });
        count_[k] = static_cast<int>(used - start[k - begin]);
      }
    } else {
      for (int k = begin; k < end; ++k) {
        start[k - begin] = used;
        // Cells for the widest radius here (CellList: minimum image); cut at the particle's own.
        const double r = kPerParticle ? radii_[order_[k]] : radius_;
        cells.for_each_neighbour(k, [&](int k2, const Vec<D>&, double r2) {
          if (!(r2 < r * r)) return;
          room(1);
          buf[used++] = k2;
        });
        count_[k] = static_cast<int>(used - start[k - begin]);
      }
    }
    for (int k = begin; k < end; ++k) row_[k] = buf.data() + start[k - begin];
    pairs += used;
  }
  pairs_ = pairs;
  ++builds_;
}

template <int D>
double NeighbourList<D>::displacement(std::span<const Vec<D>> x) const {
  if (x.size() != reference_.size()) return std::numeric_limits<double>::infinity();
  double d2max = 0;
  const int n = static_cast<int>(x.size());
#pragma omp parallel for schedule(static) reduction(max : d2max) if (worth_threads(n))
  for (int i = 0; i < n; ++i) d2max = std::max(d2max, squared_norm<D>(box_.minimum_image(x[i] - reference_[i])));
  return std::sqrt(d2max);
}

template <int D>
bool NeighbourList<D>::stale(std::span<const Vec<D>> x, double reach) const {
  if (!radii_.empty()) return true;  // built with radii per particle
  return 2.0 * displacement(x) + reach > radius_;
}

template <int D>
bool NeighbourList<D>::update(std::span<const Vec<D>> x, double reach, double skin) {
  if (builds_ > 0 && !stale(x, reach)) return false;
  radius_ = std::max(radius_, reach + skin);
  for (int a = 0; a < D; ++a)
    if (box_.periodic(a)) radius_ = std::min(radius_, std::max(reach, 0.5 * box_.length(a)));
  build(x);
  return true;
}

template <int D>
bool NeighbourList<D>::stale(std::span<const Vec<D>> x, std::span<const double> reach) const {
  if (radii_.size() != x.size() || reach.size() != x.size()) return true;
  const double moved = 2.0 * displacement(x);
  const int n = static_cast<int>(x.size());
  bool missing = false;
#pragma omp parallel for schedule(static) reduction(|| : missing) if (worth_threads(n))
  for (int i = 0; i < n; ++i) missing = missing || moved + reach[i] > radii_[i];
  return missing;
}

template <int D>
bool NeighbourList<D>::update(std::span<const Vec<D>> x, std::span<const double> reach, double skin) {
  if (reach.size() != x.size())
    throw std::invalid_argument("NeighbourList: " + std::to_string(reach.size()) + " radii for " +
                                std::to_string(x.size()) + " particles");
  if (builds_ > 0 && !stale(x, reach)) return false;
  double half_period = std::numeric_limits<double>::infinity();
  for (int a = 0; a < D; ++a)
    if (box_.periodic(a)) half_period = std::min(half_period, 0.5 * box_.length(a));
  radii_.resize(x.size());
  radius_ = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(reach[i] > 0) || !std::isfinite(reach[i]))
      throw std::invalid_argument("NeighbourList: the reach of particle " + std::to_string(i) +
                                  " must be positive and finite, got " + std::to_string(reach[i]));
    radii_[i] = std::min(reach[i] + skin, std::max(reach[i], half_period));
    radius_ = std::max(radius_, radii_[i]);
  }
  build_lists<true>(x);
  return true;
}

template class CellList<1>;
template class CellList<2>;
template class CellList<3>;
template class NeighbourList<1>;
template class NeighbourList<2>;
template class NeighbourList<3>;
template std::vector<std::vector<int>> brute_force_neighbours<1>(const core::Box<1>&, std::span<const Vec<1>>, double);
template std::vector<std::vector<int>> brute_force_neighbours<2>(const core::Box<2>&, std::span<const Vec<2>>, double);
template std::vector<std::vector<int>> brute_force_neighbours<3>(const core::Box<3>&, std::span<const Vec<3>>, double);
template std::vector<std::vector<int>> cell_list_neighbours<1>(const CellList<1>&);
template std::vector<std::vector<int>> cell_list_neighbours<2>(const CellList<2>&);
template std::vector<std::vector<int>> cell_list_neighbours<3>(const CellList<3>&);

}  // namespace masslab::sph
