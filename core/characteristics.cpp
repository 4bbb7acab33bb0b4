// CharacteristicTracer: one GSL odeiv2 system per batch of points, state (X_1, L_1, X_2, L_2, ...).
#include "core/characteristics.hpp"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include <fmt/format.h>

namespace masslab::core {

namespace {

template <int D>
struct System {
  const VelocityField<D>* u;
  std::size_t points;
  bool with_factor;
  int stride() const { return with_factor ? D + 1 : D; }
};

template <int D>
int right_hand_side(double s, const double y[], double f[], void* params) {
  const auto* sys = static_cast<const System<D>*>(params);
  const int stride = sys->stride();
  // A separable field: g(s) once for the batch, then u = shape(X) g(s), the bits of u(X, s).
  const bool separable = sys->u->shape && sys->u->time_factor;
  const double g = separable ? sys->u->time_factor(s) : 0.0;
  for (std::size_t p = 0; p < sys->points; ++p) {
    const double* yp = y + p * stride;
    double* fp = f + p * stride;
    Vec<D> X;
    for (int a = 0; a < D; ++a) X[a] = yp[a];
    const Vec<D> v = separable ? Vec<D>(sys->u->shape(X) * g) : sys->u->u(X, s);
    for (int a = 0; a < D; ++a) fp[a] = v[a];
    if (!v.allFinite()) return GSL_EBADFUNC;
    if (sys->with_factor) {
      fp[D] = sys->u->div(X, s);
      if (!std::isfinite(fp[D])) return GSL_EBADFUNC;
    }
  }
  return GSL_SUCCESS;
}

template <int D>
std::string point_text(const Vec<D>& x) {
  std::string s = "(";
  for (int a = 0; a < D; ++a) {
    if (a) s.append(", ");
    s.append(fmt::format("{:g}", x[a]));
  }
  s.push_back(')');
  return s;
}

}  // namespace

template <int D>
CharacteristicTracer<D>::CharacteristicTracer(const VelocityField<D>& u, const Box<D>& box, TraceTolerance tolerance)
    : u_(&u), length_scale_(1.0), tolerance_(tolerance) {
  double l = 0.0;
  for (int a = 0; a < D; ++a) l = std::max(l, box.length(a));
  if (std::isfinite(l) && l > 0) length_scale_ = l;
}

template <int D>
void CharacteristicTracer<D>::trace(std::span<const Vec<D>> x, double t, std::span<Vec<D>> feet,
                                    std::span<double> factors) const {
  const std::size_t n = x.size();
  if (n == 0) return;
  if (t == 0.0) {
    for (std::size_t p = 0; p < n; ++p) feet[p] = x[p];
    for (double& f : factors) f = 1.0;
    return;
  }
  System<D> sys{u_, n, !factors.empty()};
  const int stride = sys.stride();
  TraceTolerance tol = tolerance_;
  if (sys.with_factor && u_->numerical_divergence) {
    tol.log_factor = std::max(tol.log_factor, tol.numerical_log_factor);
    tol.position = std::max(tol.position, tol.numerical_log_factor);
  }
  std::vector<double> y(n * stride), scale(n * stride);
  for (std::size_t p = 0; p < n; ++p) {
    for (int a = 0; a < D; ++a) {
      y[p * stride + a] = x[p][a];
      scale[p * stride + a] = length_scale_;
    }
    if (sys.with_factor) {
      y[p * stride + D] = 0.0;
      scale[p * stride + D] = tol.log_factor / tol.position;
    }
  }
  gsl_odeiv2_system ode{&right_hand_side<D>, nullptr, y.size(), &sys};
  // D_i = position * scale_i + position * |y_i|: absolute in box units on X, absolute on L.
  std::unique_ptr<gsl_odeiv2_driver, decltype(&gsl_odeiv2_driver_free)> driver(
      gsl_odeiv2_driver_alloc_scaled_new(&ode, gsl_odeiv2_step_rk8pd, -1e-3 * t, tol.position, tol.position, 1.0,
                                         0.0, scale.data()),
      &gsl_odeiv2_driver_free);
  gsl_odeiv2_driver_set_nmax(driver.get(), static_cast<unsigned long>(tol.max_steps));
  double s = t;
  const int status = gsl_odeiv2_driver_apply(driver.get(), &s, 0.0, y.data());
  if (status != GSL_SUCCESS) {
    const char* why = status == GSL_EBADFUNC  ? "the velocity or its divergence is not finite there"
                      : status == GSL_EMAXITER ? "the step budget ran out (a field too stiff or singular to trace)"
                                               : gsl_strerror(status);
    throw TraceError(fmt::format("the characteristic through x = {} at t = {:g} cannot be traced back to t = 0: "
                                 "stopped at s = {:g}, {}",
                                 point_text<D>(x[0]), t, s, why));
  }
  for (std::size_t p = 0; p < n; ++p) {
    for (int a = 0; a < D; ++a) feet[p][a] = y[p * stride + a];
    if (sys.with_factor) factors[p] = std::exp(y[p * stride + D]);
  }
}

template class CharacteristicTracer<1>;
template class CharacteristicTracer<2>;
template class CharacteristicTracer<3>;

}  // namespace masslab::core
