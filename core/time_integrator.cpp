// Native explicit Runge-Kutta stepping from a Butcher tableau.
#include "core/time_integrator.hpp"

#include <algorithm>
#include <stdexcept>

#include "core/parallel_for.hpp"
#include "core/summation.hpp"

namespace masslab::core {

long TimeIntegrator::evolve(std::span<double>, double, double) {
  throw std::logic_error(name() + " is a fixed-step integrator: call step()");
}

ExplicitRungeKutta::ExplicitRungeKutta(ButcherTableau tableau, RhsFunction rhs, std::size_t size)
    : tableau_(std::move(tableau)),
      rhs_(std::move(rhs)),
      k_(tableau_.stages(), std::vector<double>(size)),
      stage_(size),
      carry_(size, 0.0) {
  terms_.reserve(tableau_.stages());
  weights_.reserve(tableau_.stages());
}

void ExplicitRungeKutta::set_carried_rounding(std::span<const double> e) {
  if (e.size() != carry_.size()) throw std::invalid_argument("ExplicitRungeKutta: carried rounding of another size");
  std::copy(e.begin(), e.end(), carry_.begin());
}

void ExplicitRungeKutta::combine(const double* base, const auto& weight_of, int count, double dt, double* out,
                                 bool carry) {
  // out = base + dt sum_j w_j k_j in one fused, threaded pass: the increment is summed first, left to right,
  // and added to base once (one rounding at the size of y per stage keeps many-stage methods' mass drift at
  // round-off); the update of the step is compensated (core::add_compensated), so increments below half an ulp
  // of y are carried, not lost. The result does not depend on the thread count.
  terms_.clear();
  weights_.clear();
  for (int j = 0; j < count; ++j) {
    const double w = dt * weight_of(j);
    if (w == 0.0) continue;
    terms_.push_back(k_[j].data());
    weights_.push_back(w);
  }
  const long n = static_cast<long>(stage_.size());
  const int nt = static_cast<int>(terms_.size());
  const double* const* tk = terms_.data();
  const double* tw = weights_.data();
  double* e = carry ? carry_.data() : nullptr;
  parallel_for(n, n, [=](long m) {
    if (nt == 0) {
      out[m] = e ? add_compensated(base[m], 0.0, e[m]) : base[m];
      return;
    }
    double inc = tw[0] * tk[0][m];
    for (int j = 1; j < nt; ++j) inc += tw[j] * tk[j][m];
    out[m] = e ? add_compensated(base[m], inc, e[m]) : base[m] + inc;
  });
}

void ExplicitRungeKutta::step(std::span<double> y, double t, double dt) {
  const int s = tableau_.stages();
  for (int i = 0; i < s; ++i) {
    std::span<const double> input = y;
    if (i > 0) {
      combine(
          y.data(), [&](int j) { return tableau_.a(i, j); }, i, dt, stage_.data(), false);
      input = stage_;
    }
    rhs_(t + tableau_.c[i] * dt, input, k_[i]);
    ++evaluations_;
  }
  combine(
      y.data(), [&](int j) { return tableau_.b[j]; }, s, dt, y.data(), true);
}

}  // namespace masslab::core
