// Neighbour search for SPH: a cell list (cells no smaller than the search radius, so all neighbours of a particle
// lie in the 3^D cells around its own; periodic images by a shift per axis), a brute-force search with the
// minimum image as the test oracle, and Verlet neighbour lists with a skin, reused until some particle has moved
// more than half the skin. The standard of DualSPHysics, SWIFT and PySPH's linked list (reference/sph.md).
#pragma once

#include <array>
#include <cmath>
#include <memory>
#include <new>
#include <utility>
#include <span>
#include <vector>

#include "core/box.hpp"
#include "core/vec.hpp"

namespace masslab::sph {

using core::Vec;

// The one squared length every search uses, so the cell list and the oracle decide r < radius identically.
template <int D>
inline double squared_norm(const Vec<D>& d) {
  double s = d[0] * d[0];
  for (int a = 1; a < D; ++a) s += d[a] * d[a];
  return s;
}

// Particles binned into cells of size >= radius / R, sorted by cell (counting sort) with a wrapped copy of
// their positions in that order, so pair loops read memory in cell order; a particle's candidates are the (2R
// + 1)^D cells around its own. R = 2 (half-size cells) where every periodic axis has at least 5 of them: the
// searched volume is then (5/2)^D radius^D instead of 3^D radius^D, 1.7x fewer candidates in 3D; else R = 1.
// Periodic axes need 2R + 1 cells or more; with fewer than 3 (radius > L/3) that axis collapses to one cell
// searched with the minimum image, which is exact while radius <= L/2; beyond that a particle meets several
// images of one neighbour and the constructor throws. A search wider than `radius` for some particles
// (variable h: a few particles of large h among many of small h) searches ceil(r / cell size) cells on each
// side of those (reach_for(r), for_each_segment(k, reach, g)), up to `widest`; where a periodic axis has too
// few cells for that reach, the cells are sized by `widest`.
template <int D>
class CellList {
 public:
  CellList(const core::Box<D>& box, double radius, double widest = 0);

  // Bins the particles. Positions may lie outside the box on periodic axes (they are wrapped) and anywhere on
  // open axes (the cells then span the particles' extent).
  void build(std::span<const Vec<D>> x);

  double radius() const { return radius_; }
  std::size_t size() const { return order_.size(); }
  // order()[k]: the particle at sorted position k. Sorted positions are grouped by cell.
  std::span<const int> order() const { return order_; }
  // Coordinate a of the sorted positions, contiguous (structure of arrays, for vectorised pair loops).
  std::span<const double> sorted_axis(int a) const { return axis_[a]; }
  int cell_count() const { return static_cast<int>(start_.size()) - 1; }
  const core::Box<D>& box() const { return box_; }

  // Calls g(k2, d) for every particle k2 != k (sorted indices) in the cells around sorted particle k, with
  // d = x_k - x_k2 taken to the periodic image in the neighbouring cell. Candidates, not yet cut at the radius.
  template <class G>
  void for_each_candidate(int k, G&& g) const {
    Vec<D> xk;
    for (int a = 0; a < D; ++a) xk[a] = axis_[a][k];
    std::array<int, D> c;
    int rest = cell_[k];
    for (int a = 0; a < D; ++a) {
      c[a] = rest % n_[a];
      rest /= n_[a];
    }
    visit_axis<D - 1>(c, 0, Vec<D>::Zero(), xk, k, g);
  }

  int reach_cells() const { return reach_; }  // R: cells searched on each side
  // The cells to search on each side for neighbours within r (<= widest; after build): R up to the radius.
  int reach_for(double r) const {
    if (r <= radius_) return reach_;
    int cells = reach_;
    for (int a = 0; a < D; ++a) cells = std::max(cells, static_cast<int>(std::ceil(r / cell_size_[a])));
    return cells;
  }
  // Runs of consecutive sorted particles around sorted particle k: calls g(begin, end, shift) for every run of
  // neighbouring cells along x (up to 2R + 1 cells; split where the periodic wrap changes the image), each with its one
  // image shift, so that d = (x_k + shift) - x_k2. Particle k itself lies in one of the runs. Needs
  // segments_exact() (no axis searched by the minimum image).
  bool segments_exact() const { return !any_minimum_image_; }
  template <class G>
  void for_each_segment(int k, G&& g) const {
    for_each_cell_segment(cell_[k], reach_, g);
  }
  // The same over `reach` cells on each side (reach_for of the particle's radius).
  template <class G>
  void for_each_segment(int k, int reach, G&& g) const {
    for_each_cell_segment(cell_[k], reach, g);
  }
  // The same runs for every particle of cell `cell` (they depend on the cell alone).
  template <class G>
  void for_each_cell_segment(int cell, G&& g) const {
    for_each_cell_segment(cell, reach_, g);
  }
  template <class G>
  void for_each_cell_segment(int cell, int reach, G&& g) const {
    std::array<int, D> c;
    int rest = cell;
    for (int a = 0; a < D; ++a) {
      c[a] = rest % n_[a];
      rest /= n_[a];
    }
    rows<D - 1>(c, 0, Vec<D>::Zero(), reach, g);
  }
  // The particles of cell `cell` are the sorted positions [cell_begin(cell), cell_begin(cell + 1)).
  int cell_begin(int cell) const { return start_[cell]; }
  // cell_begin of every cell, in cell order (one past the last cell at cell_count()).
  const int* cell_begins() const { return start_.data(); }

  // Rows of cells along x: row r is the cells r n_x ... (r + 1) n_x - 1.
  int cells_along_x() const { return n_[0]; }
  int row_count() const { return cell_count() / n_[0]; }
  bool periodic_x() const { return periodic_[0]; }
  // The rows next to row `row` (offsets -R..R on every axis but x, the last axis outermost; none past an open
  // side): g(first cell of that row, shift), shift the image offset of its particles (x component 0), as in
  // for_each_segment: d = (x_k - x_k2) + shift.
  template <class G>
  void for_each_neighbour_row(int row, G&& g) const {
    std::array<int, D> c{};
    int rest = row;
    for (int a = 1; a < D; ++a) {
      c[a] = rest % n_[a];
      rest /= n_[a];
    }
    neighbour_rows<D - 1>(c, 0, Vec<D>::Zero(), g);
  }

  // Calls g(k2, d, r2) for every neighbour within the radius (r2 < radius^2).
  template <class G>
  void for_each_neighbour(int k, G&& g) const {
    const double r2max = radius_ * radius_;
    for_each_candidate(k, [&](int k2, const Vec<D>& d) {
      const double r2 = squared_norm<D>(d);
      if (r2 < r2max) g(k2, d, r2);
    });
  }

 private:
  template <int A, class G>
  void neighbour_rows(const std::array<int, D>& c, int cell, const Vec<D>& shift, G& g) const {
    if constexpr (A == 0) {
      g(cell, static_cast<const Vec<D>&>(shift));
    } else {
      for (int o = -reach_; o <= reach_; ++o) {
        int cn;
        Vec<D> s = shift;
        if (neighbour_cell(A, c[A] + o, cn, s[A])) neighbour_rows<A - 1>(c, cell + cn * stride_[A], s, g);
      }
    }
  }

  template <int A, class G>
  void rows(const std::array<int, D>& c, int cell, Vec<D> shift, int R, G& g) const {
    if constexpr (A == 0) {
      const int n = n_[0], cx = c[0];
      auto run = [&](int c_lo, int c_hi, double sx) {
        Vec<D> s = shift;
        s[0] += sx;
        g(start_[cell + c_lo], start_[cell + c_hi + 1], static_cast<const Vec<D>&>(s));
      };
      if (!periodic_[0]) {
        run(std::max(cx - R, 0), std::min(cx + R, n - 1), 0.0);
      } else if (cx - R < 0) {
        run(n + cx - R, n - 1, box_.length(0));  // the image below the box: x_k2 - L, so x_k + L - x_k2
        run(0, cx + R, 0.0);
      } else if (cx + R > n - 1) {
        run(cx - R, n - 1, 0.0);
        run(0, cx + R - n, -box_.length(0));
      } else {
        run(cx - R, cx + R, 0.0);
      }
    } else {
      for (int o = -R; o <= R; ++o) {
        int cn;
        Vec<D> s = shift;
        if (neighbour_cell(A, c[A] + o, cn, s[A])) rows<A - 1>(c, cell + cn * stride_[A], s, R, g);
      }
    }
  }

  // Cell index c along axis a, possibly R past either end: false beyond an open side; else its index in the box
  // and, added to shift, the image offset of x_k - x_k2 (+L for a cell wrapped from below, -L from above).
  bool neighbour_cell(int a, int c, int& cn, double& shift) const {
    cn = c;
    if (c >= 0 && c < n_[a]) return true;
    if (!periodic_[a]) return false;
    cn = c < 0 ? c + n_[a] : c - n_[a];
    shift += c < 0 ? box_.length(a) : -box_.length(a);
    return true;
  }

  template <int A, class G>
  void visit_axis(const std::array<int, D>& c, int cell, Vec<D> shift, const Vec<D>& xk, int k, G& g) const {
    const int n = n_[A];
    const bool search = n >= 3 || !periodic_[A];  // periodic axes of 1 cell: that cell, by the minimum image
    const int lo = search ? -reach_ : 0, hi = search ? reach_ : 0;
    for (int o = lo; o <= hi; ++o) {
      int cn;
      Vec<D> s = shift;
      if (!neighbour_cell(A, c[A] + o, cn, s[A])) continue;
      const int id = cell + cn * stride_[A];
      if constexpr (A > 0) {
        visit_axis<A - 1>(c, id, s, xk, k, g);
      } else {
        for (int k2 = start_[id]; k2 < start_[id + 1]; ++k2) {
          if (k2 == k) continue;
          Vec<D> d;
          for (int a = 0; a < D; ++a) d[a] = xk[a] - axis_[a][k2];
          d += s;
          if (any_minimum_image_) {
            for (int a = 0; a < D; ++a)
              if (minimum_image_[a]) d[a] -= box_.length(a) * std::round(d[a] / box_.length(a));
          }
          g(k2, d);
        }
      }
    }
  }

  void size_periodic_cells(double radius);

  core::Box<D> box_;
  double radius_;
  int reach_ = 1;
  std::array<int, D> n_{}, stride_{};
  std::array<bool, D> periodic_{}, minimum_image_{};
  bool any_minimum_image_ = false;
  Vec<D> origin_, cell_size_;
  std::vector<int> start_, cell_, order_;  // start_: per cell, into the sorted arrays; cell_: per sorted particle
  std::array<std::vector<double>, D> axis_;
};

// Every pair closer than `radius` by the minimum image, O(N^2): the oracle the cell list is tested against.
// Sets exclude the particle itself and are sorted.
template <int D>
std::vector<std::vector<int>> brute_force_neighbours(const core::Box<D>& box, std::span<const Vec<D>> x,
                                                     double radius);

// The sets the cell list finds within its radius, in the oracle's format (particle indices, sorted).
template <int D>
std::vector<std::vector<int>> cell_list_neighbours(const CellList<D>& cells);

// Verlet lists: for every particle the neighbours within radius = reach + skin at the time of the build. The
// lists stay complete for pairs closer than `reach_now` while 2 max|x - x_build| + reach_now <= radius, since
// two particles can close their distance by at most twice the largest displacement. Or a radius per particle
// (variable h, a gather sum over the neighbours within particle i's support): particle i's list holds the
// neighbours within radius_i = reach_i + skin. Cells are sized by the median radius and a particle of larger
// radius searches more of them (CellList::reach_for), so that a few particles of large h do not make every
// particle search their volume.
template <int D>
class NeighbourList {
 public:
  NeighbourList(const core::Box<D>& box, double radius);

  void build(std::span<const Vec<D>> x);
  // True when the lists no longer hold every pair within `reach` of the positions x.
  bool stale(std::span<const Vec<D>> x, double reach) const;
  // Rebuilds (with a larger radius if reach + skin needs it) when stale; returns whether it rebuilt.
  bool update(std::span<const Vec<D>> x, double reach, double skin);
  // Radii per particle (particle order): stale when some particle's list misses a pair within its reach_i;
  // a rebuild gives particle i the radius reach_i + skin (at most half a periodic length).
  bool stale(std::span<const Vec<D>> x, std::span<const double> reach) const;
  bool update(std::span<const Vec<D>> x, std::span<const double> reach, double skin);

  double radius() const { return radius_; }  // the largest radius of any particle's list
  long builds() const { return builds_; }
  std::size_t size() const { return order_.size(); }
  std::span<const int> order() const { return order_; }
  // Neighbours of sorted particle k as sorted indices.
  std::span<const int> neighbours(int k) const { return std::span<const int>(row_[k], count_[k]); }
  std::size_t pair_count() const { return pairs_; }
  const core::Box<D>& box() const { return box_; }

 private:
  double displacement(
      std::span<const Vec<D>> x) const;  // max |x - x_build|; infinity where the count changed
  template <bool kPerParticle>
  void build_lists(std::span<const Vec<D>> x);

  core::Box<D> box_;
  double radius_;
  std::vector<double> radii_;  // per particle (particle order), or empty: radius_ for all
  long builds_ = 0;
  std::vector<int> order_;
  // Lists of contiguous blocks of sorted particles, one block per thread, kept between builds so a rebuild reuses
  // their memory (no zero fill, no new pages).
  template <class T>
  struct DefaultInit : std::allocator<T> {
    template <class U>
    struct rebind {
      using other = DefaultInit<U>;
    };
    DefaultInit() = default;
    template <class U>
    DefaultInit(const DefaultInit<U>&) noexcept {}
    template <class U>
    void construct(U* p) noexcept {
      ::new (static_cast<void*>(p)) U;
    }
    template <class U, class... A>
    void construct(U* p, A&&... a) {
      ::new (static_cast<void*>(p)) U(std::forward<A>(a)...);
    }
  };
  std::vector<std::vector<int, DefaultInit<int>>> parts_;
  std::vector<const int*> row_;
  std::vector<int> count_;
  std::size_t pairs_ = 0;
  std::vector<Vec<D>> reference_;  // positions at the build, in particle order
};

extern template class CellList<1>;
extern template class CellList<2>;
extern template class CellList<3>;
extern template class NeighbourList<1>;
extern template class NeighbourList<2>;
extern template class NeighbourList<3>;

}  // namespace masslab::sph
