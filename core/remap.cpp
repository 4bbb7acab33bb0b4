// Tensor-product overlap remap, one axis at a time.
#include "core/remap.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace masslab::core {

namespace {

struct Overlap {
  int source;     // source cell index along the axis
  double weight;  // |overlap| / |target cell|
};

// For every target cell along one axis, the source cells it overlaps and their weights.
std::vector<std::vector<Overlap>> overlaps(double lo, double hi, int n_from, int n_to) {
  std::vector<std::vector<Overlap>> w(n_to);
  const double dx_from = (hi - lo) / n_from, dx_to = (hi - lo) / n_to;
  for (int j = 0; j < n_to; ++j) {
    const double a = lo + j * dx_to, b = j + 1 == n_to ? hi : lo + (j + 1) * dx_to;
    const int first = std::clamp(static_cast<int>(std::floor((a - lo) / dx_from)), 0, n_from - 1);
    for (int i = first; i < n_from; ++i) {
      const double ca = lo + i * dx_from, cb = i + 1 == n_from ? hi : lo + (i + 1) * dx_from;
      if (ca >= b) break;
      const double len = std::min(b, cb) - std::max(a, ca);
      if (len > 0) w[j].push_back({i, len / (b - a)});
    }
  }
  return w;
}

}  // namespace

template <int D>
std::vector<double> remap_cell_averages(const Grid<D>& from, std::span<const double> values,
                                        const Grid<D>& to) {
  if (values.size() != from.interior_size())
    throw std::invalid_argument("remap_cell_averages: size mismatch");
  for (int a = 0; a < D; ++a)
    if (from.lo()[a] != to.lo()[a] || from.hi()[a] != to.hi()[a])
      throw std::invalid_argument("remap_cell_averages: the grids span different boxes");
  bool same = true;
  for (int a = 0; a < D; ++a) same = same && from.cells(a) == to.cells(a);
  if (same) return std::vector<double>(values.begin(), values.end());

  // Remap axis by axis: after axis a, axes < a+1 have the target counts.
  std::vector<double> cur(values.begin(), values.end());
  std::array<int, 3> n{1, 1, 1};
  for (int a = 0; a < D; ++a) n[a] = from.cells(a);
  for (int a = 0; a < D; ++a) {
    const auto w = overlaps(from.lo()[a], from.hi()[a], from.cells(a), to.cells(a));
    std::array<int, 3> m = n;
    m[a] = to.cells(a);
    std::vector<double> next(static_cast<std::size_t>(m[0]) * m[1] * m[2], 0.0);
    const std::array<std::size_t, 3> sn{1, static_cast<std::size_t>(n[0]),
                                        static_cast<std::size_t>(n[0]) * n[1]};
    const std::array<std::size_t, 3> sm{1, static_cast<std::size_t>(m[0]),
                                        static_cast<std::size_t>(m[0]) * m[1]};
    for (int k = 0; k < m[2]; ++k)
      for (int j = 0; j < m[1]; ++j)
        for (int i = 0; i < m[0]; ++i) {
          std::array<int, 3> idx{i, j, k};
          double s = 0;
          for (const Overlap& o : w[idx[a]]) {
            std::array<int, 3> src = idx;
            src[a] = o.source;
            s += o.weight * cur[src[0] * sn[0] + src[1] * sn[1] + src[2] * sn[2]];
          }
          next[i * sm[0] + j * sm[1] + k * sm[2]] = s;
        }
    cur = std::move(next);
    n = m;
  }
  return cur;
}

template std::vector<double> remap_cell_averages<1>(const Grid<1>&, std::span<const double>, const Grid<1>&);
template std::vector<double> remap_cell_averages<2>(const Grid<2>&, std::span<const double>, const Grid<2>&);
template std::vector<double> remap_cell_averages<3>(const Grid<3>&, std::span<const double>, const Grid<3>&);

}  // namespace masslab::core
