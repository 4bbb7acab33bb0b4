// Error norms and the mass scale with exact sums.
#include "compare/metrics.hpp"

#include <algorithm>
#include <array>
#include <limits>
#include <cmath>
#include <stdexcept>

#include "core/summation.hpp"

namespace masslab::compare {

ErrorNorms error_norms(std::span<const double> numeric, std::span<const double> exact, double cell_volume,
                       double domain_volume, const core::Communicator* comm) {
  if (numeric.size() != exact.size()) throw std::invalid_argument("error_norms: sizes differ");
  std::array<core::ExactSum, 4> sums;  // |e|, e^2, |x|, x^2
  std::array<double, 2> inf{};         // max |e|, max |x|
  bool finite = true;
  for (std::size_t i = 0; i < numeric.size(); ++i) {
    const double e = std::abs(numeric[i] - exact[i]), x = std::abs(exact[i]);
    sums[0].add(e);
    sums[1].add(e * e);
    sums[2].add(x);
    sums[3].add(x * x);
    inf[0] = std::max(inf[0], e);
    inf[1] = std::max(inf[1], x);
    finite = finite && std::isfinite(e);
  }
  if (!finite) inf[0] = std::numeric_limits<double>::infinity();  // NaN or inf: the largest error is not finite
  if (comm) {
    comm->sum(sums);
    comm->max(inf);
  }
  if (std::isinf(inf[0]) && std::isnan(sums[0].value())) inf[0] = std::numeric_limits<double>::quiet_NaN();
  const double w = cell_volume / domain_volume;
  ErrorNorms n;
  n.L1 = sums[0].value() * w;
  n.L2 = std::sqrt(sums[1].value() * w);
  n.Linf = inf[0];
  const double r1 = sums[2].value() * w, r2 = std::sqrt(sums[3].value() * w), xinf = inf[1];
  n.rel_L1 = r1 > 0 ? n.L1 / r1 : n.L1;
  n.rel_L2 = r2 > 0 ? n.L2 / r2 : n.L2;
  n.rel_Linf = xinf > 0 ? n.Linf / xinf : n.Linf;
  return n;
}

double mass_scale(std::span<const double> rho0, double cell_volume, const core::Communicator* comm) {
  std::array<core::ExactSum, 2> sums;  // rho0, |rho0|
  for (double r : rho0) {
    sums[0].add(r);
    sums[1].add(std::abs(r));
  }
  if (comm) comm->sum(sums);
  const double s = std::max(std::abs(sums[0].value()), sums[1].value()) * cell_volume;
  return s > 0 ? s : 1.0;
}

}  // namespace masslab::compare
