// Error norms and the mass scale with exact sums.
#include "compare/metrics.hpp"

#include <algorithm>
#include <array>
#include <limits>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "core/exact_sum.hpp"
#include "core/parallel_exact_sum.hpp"
#include "core/summation.hpp"

namespace masslab::compare {

namespace {

// Exact sums of K terms per cell over n cells (terms(first, count, out) writes out[k][0 .. count)), with their
// maxima: the cells in pieces of kPiece (core::parallel_exact_sums), the maxima kept per piece and taken at the
// end. Neither depends on the order: the same bits on any thread count.
template <int K, class Terms>
void sums_and_maxima(std::size_t n, const Terms& terms, std::array<core::ExactSum, K>& sums,
                     std::array<double, K>& maxima) {
  constexpr std::size_t kPiece = 2048;
  const long pieces = static_cast<long>((n + kPiece - 1) / kPiece);
  std::vector<std::array<double, K>> piece_max(static_cast<std::size_t>(pieces));
  sums = core::parallel_exact_sums<K>(pieces, static_cast<long>(n), [&](long p, const auto& streams) {
    std::array<std::array<double, kPiece>, K> buffer;  // this call's terms, on its thread's stack
    const std::size_t first = static_cast<std::size_t>(p) * kPiece, count = std::min(kPiece, n - first);
    std::array<double*, K> out;
    for (int k = 0; k < K; ++k) out[k] = buffer[k].data();
    terms(first, count, out);
    for (int k = 0; k < K; ++k) {
      streams[k]->add(std::span<const double>(out[k], count));
      double m = 0.0;
      for (std::size_t i = 0; i < count; ++i) m = std::max(m, out[k][i]);
      piece_max[static_cast<std::size_t>(p)][k] = m;
    }
  });
  maxima.fill(0.0);
  for (const auto& m : piece_max)
    for (int k = 0; k < K; ++k) maxima[k] = std::max(maxima[k], m[k]);
}

}  // namespace

ErrorNorms error_norms(std::span<const double> numeric, std::span<const double> exact, double cell_volume,
                       double domain_volume, const core::Communicator* comm) {
  if (numeric.size() != exact.size()) throw std::invalid_argument("error_norms: sizes differ");
  std::array<core::ExactSum, 4> sums;  // |e|, e^2, |x|, x^2
  std::array<double, 4> top{};         // their maxima: max |e| and max |x| are the first and the third
  sums_and_maxima<4>(
      numeric.size(),
      [&](std::size_t first, std::size_t count, const std::array<double*, 4>& out) {
        for (std::size_t i = 0; i < count; ++i) {
          const double e = std::abs(numeric[first + i] - exact[first + i]), x = std::abs(exact[first + i]);
          out[0][i] = e;
          out[1][i] = e * e;
          out[2][i] = x;
          out[3][i] = x * x;
        }
      },
      sums, top);
  const bool finite = sums[0].terms_finite();  // every |e| finite
  std::array<double, 2> inf{top[0], top[2]};  // max |e|, max |x|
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
  std::array<double, 2> unused{};
  sums_and_maxima<2>(
      rho0.size(),
      [&](std::size_t first, std::size_t count, const std::array<double*, 2>& out) {
        for (std::size_t i = 0; i < count; ++i) {
          out[0][i] = rho0[first + i];
          out[1][i] = std::abs(rho0[first + i]);
        }
      },
      sums, unused);
  if (comm) comm->sum(sums);
  const double s = std::max(std::abs(sums[0].value()), sums[1].value()) * cell_volume;
  return s > 0 ? s : 1.0;
}

}  // namespace masslab::compare
