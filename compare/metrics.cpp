// Error norms with compensated sums.
#include "compare/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/summation.hpp"

namespace masslab::compare {

ErrorNorms error_norms(std::span<const double> numeric, std::span<const double> exact, double cell_volume,
                       double domain_volume) {
  if (numeric.size() != exact.size()) throw std::invalid_argument("error_norms: sizes differ");
  std::vector<double> e1(numeric.size()), e2(numeric.size()), x1(numeric.size()), x2(numeric.size());
  double einf = 0, xinf = 0;
  for (std::size_t i = 0; i < numeric.size(); ++i) {
    const double e = std::abs(numeric[i] - exact[i]), x = std::abs(exact[i]);
    e1[i] = e;
    e2[i] = e * e;
    x1[i] = x;
    x2[i] = x * x;
    einf = std::max(einf, e);
    xinf = std::max(xinf, x);
    if (!std::isfinite(e)) einf = e;
  }
  // Order-independent sums: a field and its transpose (the same profile along another axis) give the same bits.
  const double w = cell_volume / domain_volume;
  ErrorNorms n;
  n.L1 = core::order_independent_sum(std::move(e1)) * w;
  n.L2 = std::sqrt(core::order_independent_sum(std::move(e2)) * w);
  n.Linf = einf;
  const double r1 = core::order_independent_sum(std::move(x1)) * w;
  const double r2 = std::sqrt(core::order_independent_sum(std::move(x2)) * w);
  n.rel_L1 = r1 > 0 ? n.L1 / r1 : n.L1;
  n.rel_L2 = r2 > 0 ? n.L2 / r2 : n.L2;
  n.rel_Linf = xinf > 0 ? n.Linf / xinf : n.Linf;
  return n;
}

double mass_scale(std::span<const double> rho0, double cell_volume) {
  std::vector<double> m(rho0.begin(), rho0.end()), a(rho0.size());
  for (std::size_t i = 0; i < m.size(); ++i) a[i] = std::abs(m[i]);
  const double s =
      std::max(std::abs(core::order_independent_sum(std::move(m))), core::order_independent_sum(std::move(a))) *
      cell_volume;
  return s > 0 ? s : 1.0;
}

}  // namespace masslab::compare
