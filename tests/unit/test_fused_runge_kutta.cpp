// The fused Runge-Kutta step (stage combination folded into the flux sweep) against the plain method of lines,
// core::ExplicitRungeKutta on FluxDivergence::operator(): the same terms added in the same order must give the
// same bits, for every tableau, dense and sparse, periodic, inflow/outflow and wall boundaries, in 1D, 2D and 3D.
#include <catch2/catch.hpp>

#include <cmath>

#include "core/butcher_tableau.hpp"
#include "core/time_integrator.hpp"
#include "fv/flux_divergence.hpp"
#include "fv/fused_runge_kutta.hpp"
#include "fv/scheme.hpp"

using namespace masslab;
using core::Boundary;
using core::Vec;

namespace {

template <int D>
core::VelocityField<D> compressible_field() {
  core::VelocityField<D> v;
  v.u = [](const Vec<D>& x, double t) {
    Vec<D> u;
    for (int a = 0; a < D; ++a) u[a] = (a == 1 ? -1.0 : 1.0) * (1.5 + std::sin(2 * M_PI * x[(a + 1) % D]) + t);
    u[0] = 2 + std::sin(2 * M_PI * x[0]) * (1 + t);
    return u;
  };
  v.div = [](const Vec<D>&, double) { return 0.0; };
  v.steady = false;
  return v;
}

// A compact bump: most rows are exactly zero, so the sparse path skips.
template <int D>
std::vector<double> bump(const core::Grid<D>& g) {
  std::vector<double> q;
  g.for_each_cell([&](const core::Index<D>& i) {
    const double r = (g.center(i) - Vec<D>::Constant(0.4)).norm();
    q.push_back(r < 0.25 ? std::pow(std::cos(M_PI * r / 0.5), 2) : 0.0);
  });
  return q;
}

}  // namespace

TEMPLATE_TEST_CASE_SIG("The fused Runge-Kutta step gives the bits of the method of lines", "[unit][fused]",
                       ((int D), D), 1, 2, 3) {
  core::Index<D> n;
  n.fill(12);
  n[0] = 16;
  const core::Grid<D> grid(Vec<D>::Zero(), Vec<D>::Ones(), n);
  const auto q0 = bump(grid);
  const double dt = 0.15 / (16 * 4.0 * D);
  for (const bool open : {false, true}) {
    core::Box<D> box;
    for (int a = 0; a < D; ++a) box.boundary[a] = {Boundary::kPeriodic, Boundary::kPeriodic};
    if (open) {
      box.boundary[0] = {Boundary::kInflow, Boundary::kOutflow};
      if (D >= 2) box.boundary[D >= 2 ? 1 : 0] = {Boundary::kWall, Boundary::kInflowOutflow};
    }
    auto inflow = [](const Vec<D>&, const Vec<D>&, double t) { return 0.25 + t; };
    for (const auto& scheme : {"donor", "plm-mc", "weno5z"})
      for (const auto& name : core::butcher_tableau_names())
        for (const bool sparse : {false, true}) {
          INFO(scheme << " " << name << (sparse ? " sparse" : " dense") << (open ? " open" : " periodic"));
          const auto& tableau = core::butcher_tableau(name);
          fv::FluxDivergence<D> op_fused(grid, box, compressible_field<D>(), fv::scheme_info(scheme), inflow, sparse);
          fv::FluxDivergence<D> op_lines(grid, box, compressible_field<D>(), fv::scheme_info(scheme), inflow, sparse);
          fv::FusedRungeKutta<D> fused(tableau, op_fused);
          core::ExplicitRungeKutta lines(
              tableau, [&](double t, std::span<const double> y, std::span<double> d) { op_lines(t, y, d); },
              q0.size() + 1);
          std::vector<double> y = q0, out(q0.size());
          y.push_back(0.0);
          fused.load(q0, 0.0);
          for (int step = 0; step < 3; ++step) {
            fused.step(step * dt, dt);
            lines.step(y, step * dt, dt);
          }
          fused.store(out);
          long differing = 0;
          for (std::size_t k = 0; k < out.size(); ++k) differing += out[k] != y[k];
          CHECK(differing == 0);
          CHECK(fused.outflow() == y.back());
          CHECK(fused.finite());
          CHECK(fused.rhs_evaluations() == lines.rhs_evaluations());
        }
  }
}
