// Native explicit Runge-Kutta stepping from a Butcher tableau.
#include "core/time_integrator.hpp"

#include <stdexcept>

namespace masslab::core {

long TimeIntegrator::evolve(std::span<double>, double, double) {
  throw std::logic_error(name() + " is a fixed-step integrator: call step()");
}

ExplicitRungeKutta::ExplicitRungeKutta(ButcherTableau tableau, RhsFunction rhs, std::size_t size)
    : tableau_(std::move(tableau)), rhs_(std::move(rhs)),
      k_(tableau_.stages(), std::vector<double>(size)), stage_(size) {
  terms_.reserve(tableau_.stages());
  weights_.reserve(tableau_.stages());
}

void ExplicitRungeKutta::step(std::span<double> y, double t, double dt) {
  const int s = tableau_.stages();
  const long n = static_cast<long>(y.size());
  const bool parallel = n >= kParallelSize;
  // Each combination is one fused pass, threaded; the terms are added in the same order as a sequence of axpys,
  // so the result does not depend on the thread count.
  auto& terms = terms_;  // preallocated: no allocation per step
  auto& weights = weights_;
  auto gather = [&](auto weight_of, int count) {
    terms.clear();
    weights.clear();
    for (int j = 0; j < count; ++j) {
      const double w = dt * weight_of(j);
      if (w == 0.0) continue;
      terms.push_back(k_[j].data());
      weights.push_back(w);
    }
  };
  for (int i = 0; i < s; ++i) {
    std::span<const double> input = y;
    if (i > 0) {
      gather([&](int j) { return tableau_.a(i, j); }, i);
      double* st = stage_.data();
      const double* y0 = y.data();
      const int nt = static_cast<int>(terms.size());
      const double* const* tk = terms.data();
      const double* tw = weights.data();
#pragma omp parallel for schedule(static) if (parallel)
      for (long m = 0; m < n; ++m) {
        double v = y0[m];
        for (int j = 0; j < nt; ++j) v += tw[j] * tk[j][m];
        st[m] = v;
      }
      input = stage_;
    }
    rhs_(t + tableau_.c[i] * dt, input, k_[i]);
    ++evaluations_;
  }
  gather([&](int j) { return tableau_.b[j]; }, s);
  double* yy = y.data();
  const int nt = static_cast<int>(terms.size());
  const double* const* tk = terms.data();
  const double* tw = weights.data();
#pragma omp parallel for schedule(static) if (parallel)
  for (long m = 0; m < n; ++m) {
    double v = yy[m];
    for (int j = 0; j < nt; ++j) v += tw[j] * tk[j][m];
    yy[m] = v;
  }
}

}  // namespace masslab::core
