// Native explicit Runge-Kutta stepping from a Butcher tableau.
#include "core/time_integrator.hpp"

#include <stdexcept>

namespace masslab::core {

long TimeIntegrator::evolve(std::span<double>, double, double) {
  throw std::logic_error(name() + " is a fixed-step integrator: call step()");
}

ExplicitRungeKutta::ExplicitRungeKutta(ButcherTableau tableau, RhsFunction rhs, std::size_t size)
    : tableau_(std::move(tableau)), rhs_(std::move(rhs)),
      k_(tableau_.stages(), std::vector<double>(size)), stage_(size) {}

void ExplicitRungeKutta::step(std::span<double> y, double t, double dt) {
  const int s = tableau_.stages();
  const std::size_t n = y.size();
  for (int i = 0; i < s; ++i) {
    std::span<const double> input = y;
    if (i > 0) {
      double* st = stage_.data();
      const double* y0 = y.data();
      for (std::size_t m = 0; m < n; ++m) st[m] = y0[m];
      for (int j = 0; j < i; ++j) {
        const double w = dt * tableau_.a(i, j);
        if (w == 0.0) continue;
        const double* kj = k_[j].data();
        for (std::size_t m = 0; m < n; ++m) st[m] += w * kj[m];
      }
      input = stage_;
    }
    rhs_(t + tableau_.c[i] * dt, input, k_[i]);
    ++evaluations_;
  }
  for (int i = 0; i < s; ++i) {
    const double w = dt * tableau_.b[i];
    if (w == 0.0) continue;
    const double* ki = k_[i].data();
    double* yy = y.data();
    for (std::size_t m = 0; m < n; ++m) yy[m] += w * ki[m];
  }
}

}  // namespace masslab::core
