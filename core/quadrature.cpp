// Gauss-Legendre tensor rules and GSL adaptive quadrature for cell averages.
#include "core/quadrature.hpp"

#include <exception>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_integration.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace masslab::core {

GaussLegendre::GaussLegendre(int points) : nodes(points), weights(points) {
  if (points < 1) throw std::invalid_argument("GaussLegendre: need at least one point");
  std::unique_ptr<gsl_integration_glfixed_table, decltype(&gsl_integration_glfixed_table_free)> table(
      gsl_integration_glfixed_table_alloc(points), &gsl_integration_glfixed_table_free);
  for (int k = 0; k < points; ++k) gsl_integration_glfixed_point(-1.0, 1.0, k, &nodes[k], &weights[k], table.get());
}

template <int D>
double cell_average(const std::function<double(const Vec<D>&)>& f, const Vec<D>& lo, const Vec<D>& hi,
                    const GaussLegendre& rule) {
  const int n = static_cast<int>(rule.nodes.size());
  const Vec<D> mid = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
  Index<D> k{};
  double sum = 0.0;
  for (;;) {
    Vec<D> x;
    double w = 1.0;
    for (int a = 0; a < D; ++a) {
      x[a] = mid[a] + half[a] * rule.nodes[k[a]];
      w *= rule.weights[k[a]];
    }
    sum += w * f(x);
    int a = 0;
    while (a < D && ++k[a] == n) k[a++] = 0;
    if (a == D) break;
  }
  return sum / (1 << D);  // weights on [-1, 1]^D sum to 2^D
}

double adaptive_average_1d(const std::function<double(double)>& f, double a, double b, double tolerance) {
  constexpr std::size_t kLimit = 2000;
  std::unique_ptr<gsl_integration_workspace, decltype(&gsl_integration_workspace_free)> ws(
      gsl_integration_workspace_alloc(kLimit), &gsl_integration_workspace_free);
  gsl_function g;
  g.function = [](double x, void* p) { return (*static_cast<const std::function<double(double)>*>(p))(x); };
  g.params = const_cast<std::function<double(double)>*>(&f);
  double result = 0, error = 0;
  gsl_error_handler_t* old = gsl_set_error_handler_off();
  const int status = gsl_integration_qag(&g, a, b, tolerance, tolerance, kLimit, GSL_INTEG_GAUSS21, ws.get(),
                                         &result, &error);
  gsl_set_error_handler(old);
  // Round-off limits (GSL_EROUND) on a jump are expected at this tolerance; anything else is a failure.
  if (status != GSL_SUCCESS && status != GSL_EROUND && status != GSL_EMAXITER)
    throw std::runtime_error(std::string("adaptive quadrature failed: ") + gsl_strerror(status));
  return result / (b - a);
}

template <int D>
std::vector<double> cell_averages(const Grid<D>& grid, const std::function<double(const Vec<D>&)>& f,
                                  const QuadratureSpec& spec) {
  const long n = static_cast<long>(grid.interior_size());
  std::vector<double> out(n);
  const GaussLegendre rule(spec.points);
  // Over cells in parallel (f must be safe to call from several OpenMP threads: profiles, exact solutions and
  // expressions are); the 1D adaptive rule switches GSL's global error handler, so it stays serial.
  const bool adaptive = D == 1 && spec.adaptive;
  std::exception_ptr error;
#pragma omp parallel for schedule(static) if (!adaptive && n >= 4096)
  for (long k = 0; k < n; ++k) {
    Index<D> i;
    long r = k;
    for (int a = 0; a < D; ++a) {
      i[a] = static_cast<int>(r % grid.cells(a));
      r /= grid.cells(a);
    }
    const Vec<D> lo = grid.cell_lo(i), hi = lo + grid.dx();
    try {
      if constexpr (D == 1) {
        if (adaptive) {
          out[k] = adaptive_average_1d([&](double x) { return f(Vec<1>(x)); }, lo[0], hi[0], spec.tolerance);
          continue;
        }
      }
      out[k] = cell_average<D>(f, lo, hi, rule);
    } catch (...) {
#pragma omp critical(masslab_cell_averages)
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
  return out;
}

template double cell_average<1>(const std::function<double(const Vec<1>&)>&, const Vec<1>&, const Vec<1>&,
                                const GaussLegendre&);
template double cell_average<2>(const std::function<double(const Vec<2>&)>&, const Vec<2>&, const Vec<2>&,
                                const GaussLegendre&);
template double cell_average<3>(const std::function<double(const Vec<3>&)>&, const Vec<3>&, const Vec<3>&,
                                const GaussLegendre&);
template std::vector<double> cell_averages<1>(const Grid<1>&, const std::function<double(const Vec<1>&)>&,
                                              const QuadratureSpec&);
template std::vector<double> cell_averages<2>(const Grid<2>&, const std::function<double(const Vec<2>&)>&,
                                              const QuadratureSpec&);
template std::vector<double> cell_averages<3>(const Grid<3>&, const std::function<double(const Vec<3>&)>&,
                                              const QuadratureSpec&);

}  // namespace masslab::core
