// Backward characteristics of many points at once, for the exact solution of rho_t + div(rho u) = 0:
//   dX/ds = u(X, s),  dL/ds = div u(X, s),  from s = t (X = x, L = 0) down to s = 0,
// so that rho(x, t) = rho0(X(0)) * exp(L(0)) (DESIGN.md section 3). The points of a batch (a cell row's quadrature
// nodes) form one ODE system for GSL's odeiv2 Runge-Kutta-Prince-Dormand 8(9), with one step-size control.
#pragma once

#include <span>
#include <stdexcept>

#include "core/box.hpp"
#include "core/velocity.hpp"

namespace masslab::core {

// Tolerances on X (absolute, in units of the box size, and relative) and on L (absolute: the relative error of
// the factor exp(L)). 1e-12 keeps the exact cell averages 1e-10 or better below every scheme's error, and is
// two orders above what a step of RK8PD can resolve in double, so the step size never collapses.
struct TraceTolerance {
  double position = 1e-12;
  double log_factor = 1e-12;
  // A numerical divergence (VelocityField::numerical_divergence) is noisy at ~1e-11: a tolerance below that
  // makes the step size collapse (2133 right-hand sides for one point of a swirl to t = 0.75 at 1e-12, 326 at
  // 1e-10), so L, and X with it (1e-10 of the box moves rho0 by less than that relatively), are then held to this.
  double numerical_log_factor = 1e-10;
  long max_steps = 100000;  // per batch: a field that cannot be traced fails in seconds, not minutes
};

// Thrown when a characteristic cannot be followed back to t = 0 (non-finite velocity or divergence, the step
// budget exhausted): the message names the point and the time where it stopped.
struct TraceError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

template <int D>
class CharacteristicTracer {
 public:
  CharacteristicTracer(const VelocityField<D>& u, const Box<D>& box, TraceTolerance tolerance = {});

  // Feet (at time 0) of the characteristics through the points x at time t, and, when `factors` is not empty,
  // the factors exp(-integral_0^t div u ds) along them. Throws TraceError.
  void trace(std::span<const Vec<D>> x, double t, std::span<Vec<D>> feet, std::span<double> factors) const;

 private:
  const VelocityField<D>* u_;
  double length_scale_;
  TraceTolerance tolerance_;
};

extern template class CharacteristicTracer<1>;
extern template class CharacteristicTracer<2>;
extern template class CharacteristicTracer<3>;

}  // namespace masslab::core
