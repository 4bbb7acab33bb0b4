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
  core::NeumaierSum e1, e2, x1, x2;
  double einf = 0, xinf = 0;
  for (std::size_t i = 0; i < numeric.size(); ++i) {
    const double e = std::abs(numeric[i] - exact[i]), x = std::abs(exact[i]);
    e1.add(e);
    e2.add(e * e);
    x1.add(x);
    x2.add(x * x);
    einf = std::max(einf, e);
    xinf = std::max(xinf, x);
    if (!std::isfinite(e)) einf = e;
  }
  const double w = cell_volume / domain_volume;
  ErrorNorms n;
  n.L1 = e1.value() * w;
  n.L2 = std::sqrt(e2.value() * w);
  n.Linf = einf;
  const double r1 = x1.value() * w, r2 = std::sqrt(x2.value() * w);
  n.rel_L1 = r1 > 0 ? n.L1 / r1 : n.L1;
  n.rel_L2 = r2 > 0 ? n.L2 / r2 : n.L2;
  n.rel_Linf = xinf > 0 ? n.Linf / xinf : n.Linf;
  return n;
}

double mass_scale(std::span<const double> rho0, double cell_volume) {
  core::NeumaierSum m, a;
  for (double r : rho0) {
    m.add(r * cell_volume);
    a.add(std::abs(r) * cell_volume);
  }
  const double s = std::max(std::abs(m.value()), a.value());
  return s > 0 ? s : 1.0;
}

}  // namespace masslab::compare
