// ExactSolution: closed-form characteristics or backward integration with GSL odeiv2.
#include "core/exact_solution.hpp"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>

#include <cmath>
#include <memory>
#include <stdexcept>

namespace masslab::core {

template <int D>
ExactSolution<D>::ExactSolution(Box<D> box, Profile<D> rho0, VelocityField<D> u, Path path)
    : box_(std::move(box)), rho0_(std::move(rho0)), u_(std::move(u)),
      use_closed_form_(path == Path::kClosedFormIfKnown && static_cast<bool>(u_.characteristic)) {}

template <int D>
std::pair<Vec<D>, double> ExactSolution<D>::characteristic(const Vec<D>& x, double t) const {
  if (t == 0.0) return {x, 1.0};
  if (use_closed_form_)
    if (auto closed = u_.characteristic(x, t)) return *closed;
  return integrate_backwards(x, t);
}

template <int D>
double ExactSolution<D>::operator()(const Vec<D>& x, double t) const {
  const auto [foot, factor] = characteristic(x, t);
  return rho0_.value(box_.wrap(foot)) * factor;
}

template <int D>
std::pair<Vec<D>, double> ExactSolution<D>::integrate_backwards(const Vec<D>& x, double t) const {
  // State y = (X, L) with dX/ds = u(X, s), dL/ds = div u(X, s), from s = t (X = x, L = 0) down to s = 0;
  // then L(0) = -integral_0^t div u ds and the factor is exp(L(0)).
  struct Context {
    const VelocityField<D>* u;
  } ctx{&u_};
  auto rhs = [](double s, const double y[], double f[], void* params) -> int {
    const auto* c = static_cast<const Context*>(params);
    Vec<D> X;
    for (int a = 0; a < D; ++a) X[a] = y[a];
    const Vec<D> v = c->u->u(X, s);
    for (int a = 0; a < D; ++a) f[a] = v[a];
    f[D] = c->u->div(X, s);
    return std::isfinite(f[D]) ? GSL_SUCCESS : GSL_EBADFUNC;
  };
  gsl_odeiv2_system sys{rhs, nullptr, static_cast<size_t>(D + 1), &ctx};
  std::unique_ptr<gsl_odeiv2_driver, decltype(&gsl_odeiv2_driver_free)> driver(
      gsl_odeiv2_driver_alloc_y_new(&sys, gsl_odeiv2_step_rk8pd, -1e-3 * t, 1e-13, 1e-13), &gsl_odeiv2_driver_free);
  double y[D + 1];
  for (int a = 0; a < D; ++a) y[a] = x[a];
  y[D] = 0.0;
  double s = t;
  const int status = gsl_odeiv2_driver_apply(driver.get(), &s, 0.0, y);
  if (status != GSL_SUCCESS)
    throw std::runtime_error(std::string("exact solution: backward characteristic failed: ") + gsl_strerror(status));
  Vec<D> foot;
  for (int a = 0; a < D; ++a) foot[a] = y[a];
  return {foot, std::exp(y[D])};
}

template class ExactSolution<1>;
template class ExactSolution<2>;
template class ExactSolution<3>;

}  // namespace masslab::core
