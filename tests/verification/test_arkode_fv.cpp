// ARKODE on the finite-volume system itself (issue 2, acceptance 6): every tableau handed to ARKStep takes the same
// fixed steps as the native Runge-Kutta to 1e-13, and adaptive ARKODE at rtol 1e-10 agrees with a small-dt SSPRK3.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "compare/measure.hpp"
#include "fv/fv_solver.hpp"
#include "core/arkode_integrator.hpp"
#include "core/quadrature.hpp"
#include "fv/flux_divergence.hpp"
#include "tests/case_path.hpp"

using namespace masslab;

namespace {

double max_difference(const std::vector<double>& a, std::span<const double> b) {
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

}  // namespace

TEST_CASE("Each tableau given to ARKODE matches the native RK to 1e-13 on WENO5-Z fixed steps", "[verification][arkode]") {
  // The compressible case: variable velocity, so a stage at the wrong time or with a wrong weight shows.
  const auto c = tests::load("compressible_sine_1d", {"fv.cells=64"});
  const core::Grid<1> grid(c.box.lo, c.box.hi, {64});
  fv::FluxDivergence<1> rhs(grid, c.box, c.velocity, fv::scheme_info("weno5z"), {});
  auto f = [&](double t, std::span<const double> y, std::span<double> d) { rhs(t, y, d); };
  const auto y0 = core::cell_averages<1>(grid, c.rho0.value, c.quadrature);
  const double dt = 0.3 * grid.dx()[0] / 3.0;
  for (const auto& name : core::butcher_tableau_names()) {
    INFO(name);
    const auto& tableau = core::butcher_tableau(name);
    core::ExplicitRungeKutta native(tableau, f, y0.size());
    auto ark = core::ArkodeIntegrator::fixed_step(tableau, f, y0.size());
    std::vector<double> a = y0, b = y0;
    double t = 0;
    for (int k = 0; k < 20; ++k) {
      const double h = k < 10 ? dt : 0.7 * dt;  // a change of step size on the way
      native.step(a, t, h);
      ark->step(b, t, h);
      t += h;
    }
    CHECK(max_difference(a, b) <= 1e-13);
  }
}

TEST_CASE("Adaptive ARKODE at rtol 1e-10 agrees with a small-step SSPRK3 answer", "[verification][arkode]") {
  const auto adaptive = tests::load("compressible_sine_1d", {"fv.cells=64", "fv.scheme=weno5z",
                                                             "fv.integrator=arkode", "fv.rtol=1e-10", "fv.atol=1e-12",
                                                             "fv.arkode_table=dormand-prince"});
  // SSPRK3 at CFL 0.005: time error ~ (dt u / dx)^3 relative, about 1e-7 * 1e-6 of the profile: far below 1e-10.
  const auto reference = tests::load("compressible_sine_1d", {"fv.cells=64", "fv.scheme=weno5z", "fv.cfl=0.005"});
  fv::FvSolver<1> a(adaptive), r(reference);
  a.advance_to(adaptive.t_end);
  r.advance_to(reference.t_end);
  const std::vector<double> ref(r.density().begin(), r.density().end());
  const double diff = max_difference(ref, a.density());
  // The local tolerance bounds each step's error; the global error after a few hundred steps may exceed it by a
  // modest factor, so the bound is 100 rtol |rho|max (|rho| <= 1.5).
  CHECK(diff <= 100 * 1e-10 * 1.5);
  CHECK(a.steps() > 0);
}
