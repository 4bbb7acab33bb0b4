// inflow_rule_points: the sample of inflow ghost cells and the comparison of rules (fv/inflow_rule.hpp).
#include "fv/inflow_rule.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "core/quadrature.hpp"
#include "fv/ghost_fill.hpp"

namespace masslab::fv {

using core::Index;
using core::Vec;

template <int D>
int inflow_rule_points(const core::Case<D>& c, const core::Grid<D>& global, int points) {
  std::vector<core::Vec<D>> lo;  // the sampled ghost cells' lower corners
  for (int a = 0; a < D; ++a)
    for (int side = 0; side < 2; ++side) {
      const core::Boundary kind = c.box.boundary[a][side];
      if (kind != core::Boundary::kInflow && kind != core::Boundary::kInflowOutflow) continue;
      const core::Grid<D> slab = global.beside(a, side, kGhostLayers);
      if (c.exact.separable_averages(slab, 0.0, points)) return points;  // the slab path: no per-cell rule
      Index<D> i{};
      for (;;) {
        bool sampled = true;
        for (int b = 0; b < D; ++b) sampled = sampled && (b == a || i[b] % 4 == 0);
        if (sampled) lo.push_back(slab.cell_lo(i));
        int b = 0;
        while (b < D && ++i[b] == slab.cells(b)) i[b++] = 0;
        if (b == D) break;
      }
    }
  if (lo.empty() || points <= 2) return points;
  const std::array<double, 3> times{0.0, 0.5 * c.t_end, c.t_end};
  // The sample's averages at each time by `rule`, in parallel (the exact solution may be called from
  // threads).
  auto averages = [&](const core::GaussLegendre& rule) {
    std::vector<double> v(times.size() * lo.size());
    const long n = static_cast<long>(v.size());
#pragma omp parallel for schedule(dynamic, 16) if (n * static_cast <long>(rule.nodes.size()) >= 4096)
    for (long j = 0; j < n; ++j) {
      const double t = times[static_cast<std::size_t>(j) / lo.size()];
      const Vec<D>& l = lo[static_cast<std::size_t>(j) % lo.size()];
      v[j] = core::cell_average<D>([&](const Vec<D>& x) { return c.exact(x, t); }, l, l + global.dx(), rule);
    }
    return v;
  };
  const std::vector<double> want = averages(core::GaussLegendre(points));
  double scale = 0.0;
  for (double w : want) scale = std::max(scale, std::abs(w));
  for (int p = 2; p < points; p += 2) {
    const std::vector<double> got = averages(core::GaussLegendre(p));
    double worst = 0.0;
    for (std::size_t k = 0; k < got.size(); ++k) worst = std::max(worst, std::abs(got[k] - want[k]));
    if (std::isfinite(worst) && worst <= kInflowRuleAgreement * scale) return p;
  }
  return points;
}

template int inflow_rule_points<1>(const core::Case<1>&, const core::Grid<1>&, int);
template int inflow_rule_points<2>(const core::Case<2>&, const core::Grid<2>&, int);
template int inflow_rule_points<3>(const core::Case<3>&, const core::Grid<3>&, int);

}  // namespace masslab::fv
