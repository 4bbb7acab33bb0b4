// The fused Runge-Kutta step (stage combination folded into the flux sweep) against the plain method of
// lines, core::ExplicitRungeKutta on FluxDivergence::operator(): the same terms added in the same order must
// give the same bits, for every Butcher-form tableau, dense and sparse, periodic, inflow/outflow and wall
// boundaries, in 1D, 2D and 3D. SSPRK2 and SSPRK3 step in their two-register Shu-Osher form: the same method,
// other rounding.
#include <omp.h>

#include <catch2/catch.hpp>
#include <cmath>

#include "core/butcher_tableau.hpp"
#include "core/exact_sum.hpp"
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
    for (int a = 0; a < D; ++a)
      u[a] = (a == 1 ? -1.0 : 1.0) * (1.5 + std::sin(2 * M_PI * x[(a + 1) % D]) + t);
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
          fv::FluxDivergence<D> op_fused(grid, box, compressible_field<D>(), fv::scheme_info(scheme), inflow,
                                         sparse);
          fv::FluxDivergence<D> op_lines(grid, box, compressible_field<D>(), fv::scheme_info(scheme), inflow,
                                         sparse);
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
          double largest = 0, scale = 0;
          for (std::size_t k = 0; k < out.size(); ++k) {
            differing += out[k] != y[k];
            largest = std::max(largest, std::abs(out[k] - y[k]));
            scale = std::max(scale, std::abs(y[k]));
          }
          if (tableau.shu_osher_alpha.empty()) {
            CHECK(differing == 0);
            CHECK(fused.outflow() == y.back());
          } else {
            // Three steps of rounding: a few ulps of the largest value (measured: at most 4.8e-16 relative).
            CHECK(largest <= 8 * 2.2e-16 * scale);
            CHECK(std::abs(fused.outflow() - y.back()) <= 8 * 2.2e-16 * std::max(1.0, std::abs(y.back())));
          }
          CHECK(fused.finite());
          CHECK(fused.rhs_evaluations() == lines.rhs_evaluations());
        }
  }
}

TEST_CASE("The Shu-Osher forms of SSPRK2 and SSPRK3 are their Butcher tableaux", "[unit][fused]") {
  // Y_{i+1} = alpha_i y + beta_i (Y_i + dt k_i) gives A_{i+1, j} = beta_i (A_{i, j} + delta_ij), b = A_{s+1}.
  for (const auto& name : {"ssprk2", "ssprk3"}) {
    INFO(name);
    const auto& t = core::butcher_tableau(name);
    const int s = t.stages();
    REQUIRE(static_cast<int>(t.shu_osher_alpha.size()) == s);
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(s + 1, s);
    for (int i = 0; i < s; ++i) {
      CHECK(t.shu_osher_alpha[i] + t.shu_osher_beta[i] == Approx(1.0).margin(1e-15));
      for (int j = 0; j < s; ++j) A(i + 1, j) = t.shu_osher_beta[i] * (A(i, j) + (i == j ? 1.0 : 0.0));
    }
    for (int i = 0; i < s; ++i)
      for (int j = 0; j < s; ++j) CHECK(std::abs(A(i, j) - (i < s ? t.a(i, j) : 0.0)) <= 1e-15);
    for (int j = 0; j < s; ++j) CHECK(std::abs(A(s, j) - t.b[j]) <= 1e-15);
  }
}

TEST_CASE("The fused integrator's interior sum is the exact sum of its cells, on any number of threads",
          "[unit][fused]") {
  // 40^3 cells: above the size from which the sum is split over threads.
  core::Index<3> n;
  n.fill(40);
  const core::Grid<3> grid(Vec<3>::Zero(), Vec<3>::Ones(), n);
  core::Box<3> box;
  for (int a = 0; a < 3; ++a) box.boundary[a] = {Boundary::kPeriodic, Boundary::kPeriodic};
  // Sparse mode skips the rows it knows are zero (most of the bump's).
  for (const bool sparse : {false, true}) {
    fv::FluxDivergence<3> op(grid, box, compressible_field<3>(), fv::scheme_info("weno5z"), {}, sparse);
    fv::FusedRungeKutta<3> fused(core::butcher_tableau("ssprk3"), op);
    fused.load(bump(grid), 0.0);
    fused.step(0.0, 1e-3);
    std::vector<double> cells(grid.interior_size());
    fused.store(cells);
    core::ExactSum copied;
    for (double v : cells) copied.add(v);
    const int threads = omp_get_max_threads();
    for (const int t : {1, 2}) {
      INFO((sparse ? "sparse, " : "") << t << " threads");
      omp_set_num_threads(t);
      CHECK(fused.interior_sum().words() == copied.words());
    }
    omp_set_num_threads(threads);
  }
}
