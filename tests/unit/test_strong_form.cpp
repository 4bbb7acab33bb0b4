// Strong-form solver (fv/strong_solver.hpp): [strong] settings errors name file, key and value; linear
// stability limits of the differences against closed forms (reference/fv_1d.md section E) and brute-force
// scans; uniform states stay uniform; the conservative form conserves mass; cell averages of the point values
// are 4th-order accurate on any grid; walls, time-dependent fields and D = 2, 3 run.
#include <omp.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "compare/measure.hpp"
#include "core/butcher_tableau.hpp"
#include "core/case.hpp"
#include "core/grid_solver_state.hpp"
#include "core/quadrature.hpp"
#include "fv/strong_solver.hpp"
#include "fv/strong_stability.hpp"
#include "tests/case_path.hpp"

using namespace masslab;
using core::butcher_tableau;
using fv::StrongSolver;

namespace {

using tests::load_text;
using tests::write_case;

// A Gaussian of width w at the centre of the periodic unit box [0, 1]^D, carried by u = (1, ..., 1).
std::string gaussian_case(int dim, double width, double t_end) {
  auto list = [&](double v) {
    std::string s = "[";
    for (int a = 0; a < dim; ++a) s += (a ? ", " : "") + std::to_string(v);
    return s + "]";
  };
  return "name = \"strong_gaussian\"\ndim = " + std::to_string(dim) + "\nt_end = " + std::to_string(t_end) +
         "\n[domain]\nlo = " + list(0.0) + "\nhi = " + list(1.0) +
         "\nboundary = \"periodic\"\n[initial]\nprofile = \"gaussian\"\nparams = { center = " + list(0.5) +
         ", width = " + std::to_string(width) +
         " }\n[velocity]\nfield = \"uniform\"\nparams = { u = " + list(1.0) + " }\n";
}

// L1 = sum |rho_i - rho(x_i, t)| V_i / |Omega| at the solver's points.
template <int D>
double point_l1(const core::Solver<D>& s, const core::Case<D>& c) {
  const auto smp = s.samples();
  double e = 0, v = 0;
  for (std::size_t i = 0; i < smp.values.size(); ++i) {
    e += std::abs(smp.values[i] - c.exact(smp.positions[i], s.time())) * smp.volumes[i];
    v += smp.volumes[i];
  }
  return e / v;
}

template <int D>
double run_l1(const core::Case<D>& c, int n, std::optional<double> fixed_dt = std::nullopt) {
  core::SolverOptions o;
  o.resolution = n;
  o.fixed_dt = fixed_dt;
  StrongSolver<D> s(c, o);
  s.advance_to(c.t_end);
  return point_l1(s, c);
}

// The InputError a solver for (case, sets) throws.
core::InputError error_of(const std::vector<std::string>& sets, const core::SolverOptions& o = {}) {
  try {
    StrongSolver<1> s(tests::load("compressible_sine_1d", sets), o);
  } catch (const core::InputError& e) {
    return e;
  }
  FAIL("no InputError");
  throw std::logic_error("unreachable");
}

}  // namespace

TEST_CASE("Strong settings: unknown keys, names and CFL above the limit are InputErrors naming key and value",
          "[strong][unit]") {
  {
    const auto e = error_of({"strong.bogus=1"});
    CHECK(e.key() == "strong.bogus");
    CHECK(e.value() == "1");
    CHECK(std::string(e.what()).find("unknown key") != std::string::npos);
    CHECK(e.where().find("compressible_sine_1d.toml") != std::string::npos);
    CHECK(e.where().find("--set strong.bogus=1") != std::string::npos);
  }
  {
    const auto e = error_of({"strong.difference=upwind7"});
    CHECK(e.key() == "strong.difference");
    CHECK(e.value() == "\"upwind7\"");
    CHECK(std::string(e.what()).find("known: upwind1, upwind3, central2, central4") != std::string::npos);
  }
  {
    const auto e = error_of({"strong.form=skew"});
    CHECK(e.key() == "strong.form");
    CHECK(e.value() == "\"skew\"");
  }
  {
    const auto e = error_of({"strong.integrator=rk5"});
    CHECK(e.key() == "strong.integrator");
  }
  {
    const auto e = error_of({"strong.form=conservative", "strong.divergence=analytic"});
    CHECK(e.key() == "strong.divergence");
  }
  {
    const auto e = error_of({"strong.cfl=-1.0"});
    CHECK(e.key() == "strong.cfl");
  }
  {
    const auto e = error_of({"strong.arkode_table=ssprk3", "strong.integrator=arkode"});
    CHECK(e.key() == "strong.arkode_table");
    CHECK(std::string(e.what()).find("embedded") != std::string::npos);
  }
  // central2 + rk4: limit 2 sqrt(2) = 2.83; CFL 3 is above it.
  {
    const auto e = error_of({"strong.difference=central2", "strong.integrator=rk4", "strong.cfl=3.0"});
    CHECK(e.key() == "strong.cfl");
    CHECK(e.value() == "3");
    CHECK(e.where().find("--set strong.cfl=3.0") != std::string::npos);
    CHECK(std::string(e.what()).find("2.828") != std::string::npos);
  }
  // The default CFL 0.4 with central2 + forward Euler (unstable at every CFL): named though not written.
  {
    const auto e = error_of({"strong.difference=central2", "strong.integrator=euler"});
    CHECK(e.key() == "strong.cfl");
    CHECK(e.value() == "0.4");
    CHECK(e.where().find("default") != std::string::npos);
    CHECK(std::string(e.what()).find("unstable at every CFL number") != std::string::npos);
  }
  // Waivers: strong.allow_unstable, SolverOptions::allow_unstable, a fixed dt.
  const auto unstable =
      tests::load("compressible_sine_1d", {"strong.difference=central2", "strong.integrator=euler"});
  CHECK_NOTHROW(StrongSolver<1>(
      tests::load("compressible_sine_1d",
                  {"strong.difference=central2", "strong.integrator=euler", "strong.allow_unstable=true"})));
  core::SolverOptions waive;
  waive.allow_unstable = true;
  CHECK_NOTHROW(StrongSolver<1>(unstable, waive));
  core::SolverOptions fixed;
  fixed.fixed_dt = 1e-3;
  CHECK_NOTHROW(StrongSolver<1>(unstable, fixed));
  CHECK_THROWS_AS(fv::validate_strong_settings(unstable, core::SolverOptions{}), core::InputError);
  CHECK_NOTHROW(fv::validate_strong_settings(unstable));  // the CFL check belongs to the run

  // central4 spans 5 points: 4 on the flow axis is too few, and the error names strong.cells.
  {
    const auto e = error_of({"strong.difference=central4", "strong.cells=4"});
    CHECK(e.key() == "strong.cells");
    CHECK(e.value() == "4");
  }
  {
    core::SolverOptions coarse;
    coarse.resolution = 3;
    const auto e = error_of({"strong.difference=upwind3"}, coarse);
    CHECK(e.key() == "strong.cells");
  }
  // validate_strong_settings checks the same table without building a solver.
  CHECK_THROWS_AS(fv::validate_strong_settings(tests::load("compressible_sine_1d", {"strong.bogus=1"})),
                  core::InputError);
  CHECK_NOTHROW(
      fv::validate_strong_settings(tests::load("compressible_sine_1d", {"strong.difference=central4"})));
  // parse_strong_settings alone: [strong] from --set on a case file that has no [strong] table.
  const auto c =
      tests::load("compressible_sine_1d", {"strong.form=conservative", "strong.difference=central4"});
  core::CaseSource source = c.source;
  const auto s = fv::parse_strong_settings(c, source);
  CHECK(s.form == "conservative");
  CHECK(s.difference == "central4");
  CHECK(s.cells == std::vector<int>{128});  // the case's fv.cells
  CHECK(fv::parse_strong_settings(tests::load("compressible_sine_1d"), source).divergence == "analytic");
}

TEST_CASE("Strong-form stability limits: closed forms and brute-force scans", "[strong][unit]") {
  // reference/fv_1d.md section E: RK3 sqrt(3), RK4 2 sqrt(2) on the imaginary axis; central2's symbol -i
  // sin(theta) reaches |lambda| = 1. Upwind1 + Euler is the CFL condition nu <= 1 (LeVeque 2002, ch. 4).
  CHECK(fv::strong_cfl_limit("advective", "upwind1", butcher_tableau("euler")) == Approx(1.0).epsilon(1e-9));
  CHECK(fv::strong_cfl_limit("advective", "central2", butcher_tableau("rk4")) ==
        Approx(2 * std::sqrt(2.0)).epsilon(1e-9));
  CHECK(fv::strong_cfl_limit("conservative", "central2", butcher_tableau("ssprk3")) ==
        Approx(std::sqrt(3.0)).epsilon(1e-9));
  CHECK(fv::strong_cfl_limit("advective", "central2", butcher_tableau("euler")) == 0.0);
  // central4: symbol -i (8 sin th - sin 2 th) / 6, largest at cos th = 1 - sqrt(6)/2: the imaginary-axis
  // limits divided by that maximum.
  const double c = 1 - std::sqrt(6.0) / 2, s = std::sqrt(1 - c * c);
  const double max4 = (8 * s - 2 * s * c) / 6;
  // (margin 1e-6, as for PPM's identical symbol in test_stability_limit.cpp: the scan meets the imaginary
  // axis tangentially, where |R| - 1 <= 1e-12 leaves the limit uncertain to about 1e-7)
  CHECK(fv::strong_cfl_limit("advective", "central4", butcher_tableau("rk4")) ==
        Approx(2 * std::sqrt(2.0) / max4).margin(1e-6));
  CHECK(fv::strong_cfl_limit("advective", "central4", butcher_tableau("ssprk3")) ==
        Approx(std::sqrt(3.0) / max4).margin(1e-6));
  // upwind3: brute-force scan of |R(nu lambda)| with the symbol of (f_{i-2} - 6 f_{i-1} + 3 f_i + 2 f_{i+1})
  // / 6 written out here: stable just below the limit, unstable just above.
  auto symbol = [](double th) {
    const std::complex<double> e = std::polar(1.0, th);
    return -(1.0 / (e * e) - 6.0 / e + 3.0 + 2.0 * e) / 6.0;
  };
  auto growth = [&](const core::ButcherTableau& t, double nu) {
    double worst = -1;
    for (int k = 0; k < 20000; ++k)
      worst = std::max(
          worst, std::abs(core::stability_function(t, nu * symbol(2 * std::numbers::pi * k / 20000))) - 1);
    return worst;
  };
  for (const char* name : {"ssprk3", "rk4"}) {
    INFO(name);
    const auto& t = butcher_tableau(name);
    const double limit = fv::strong_cfl_limit("advective", "upwind3", t);
    CHECK(limit > 1.0);
    CHECK(growth(t, limit * (1 - 1e-6)) <= 1e-12);
    CHECK(growth(t, limit * 0.5) <= 1e-12);
    CHECK(growth(t, limit * (1 + 1e-4)) > 1e-12);
  }
  CHECK_THROWS_AS(fv::strong_cfl_limit("skew", "upwind1", butcher_tableau("euler")), std::invalid_argument);
  CHECK_THROWS_AS(fv::strong_cfl_limit("advective", "upwind2", butcher_tableau("euler")),
                  std::invalid_argument);
}

TEST_CASE("Strong form: a uniform density in a uniform periodic flow stays uniform to round-off",
          "[strong][unit]") {
  for (const char* form : {"advective", "conservative"})
    for (const char* diff : {"upwind1", "upwind3", "central2", "central4"}) {
      INFO(form << " " << diff);
      const auto c = load_text<2>(
          gaussian_case(2, 0.1, 0.3),
          {"initial.params.amplitude=0.0", "initial.params.offset=1.5", std::string("strong.form=") + form,
           std::string("strong.difference=") + diff, "velocity.params.u=[1.0, -0.5]"});
      core::SolverOptions o;
      o.resolution = 12;
      StrongSolver<2> s(c, o);
      s.advance_to(c.t_end);
      double worst = 0;
      for (double v : s.density()) worst = std::max(worst, std::abs(v - 1.5));
      CHECK(worst <= 1e-13);  // round-off: about steps x eps
    }
}

TEST_CASE("Strong form: the conservative form conserves mass on a periodic compressible flow",
          "[strong][unit]") {
  for (const char* diff : {"central2", "upwind1", "upwind3", "central4"}) {
    INFO(diff);
    const auto c = tests::load("compressible_sine_1d",
                               {"strong.form=conservative", std::string("strong.difference=") + diff});
    StrongSolver<1> s(c);
    const double m0 = s.mass();
    s.advance_to(c.t_end);
    CHECK(std::abs(s.mass() - m0) / m0 <= 1e-13);  // [task] conservative central2 to 1e-13 (telescoping)
    CHECK(s.outflow() == 0.0);
  }
  // The advective form does not telescope: its mass moves (reference fv_1d.md D: +3.0e-3 at 1024 for upwind).
  const auto c = tests::load("compressible_sine_1d", {"strong.form=advective", "strong.difference=upwind1"});
  StrongSolver<1> s(c);
  const double m0 = s.mass();
  s.advance_to(c.t_end);
  CHECK(std::abs(s.mass() - m0) / m0 > 1e-3);
}

TEST_CASE("Strong form: walls keep the mass of the conservative form", "[strong][unit]") {
  // u = sin(pi x) vanishes at both walls of [0, 1]: mass stays in the box; mirror ghosts make the wall fluxes
  // zero.
  const std::string text = R"toml(name = "walls"
dim = 1
t_end = 0.3
[domain]
lo = [0.0]
hi = [1.0]
boundary = "wall"
[initial]
profile = "gaussian"
params = { center = [0.4], width = 0.15, offset = 0.5 }
[velocity]
expr = ["sin(_pi*x)"]
)toml";
  for (const char* diff : {"upwind1", "upwind3", "central2", "central4"}) {
    INFO(diff);
    const auto c = load_text<1>(text, {"strong.form=conservative", std::string("strong.difference=") + diff});
    core::SolverOptions o;
    o.resolution = 64;
    StrongSolver<1> s(c, o);
    const double m0 = s.mass();
    s.advance_to(c.t_end);
    CHECK(std::abs(s.mass() - m0) / m0 <= 1e-13);
    CHECK(std::abs(s.outflow()) <= 1e-14);
  }
  // A walled box is not open: the run line and summary.json report no outflow or mass balance for it (the run
  // line said "open boundary: outflow 0").
  auto c = load_text<1>(text, {"strong.form=conservative"});
  c.output.snapshots = {c.t_end};
  CHECK_FALSE(compare::run_solver("strong", c, false).open_domain);
  c.box.boundary[0][1] = core::Boundary::kOutflow;
  CHECK(compare::run_solver("strong", c, false).open_domain);
}

TEST_CASE("Strong form: walls in 2D (the swirl has no normal velocity on the unit square)",
          "[strong][unit]") {
  for (const char* form : {"advective", "conservative"}) {
    INFO(form);
    const auto c =
        tests::load<2>("swirl_2d", {"domain.boundary=wall", std::string("strong.form=") + form,
                                    "strong.difference=upwind3", "t_end=0.375", "output.snapshots=[0.0]"});
    const auto p =
        tests::load<2>("swirl_2d", {std::string("strong.form=") + form, "strong.difference=upwind3",
                                    "t_end=0.375", "output.snapshots=[0.0]"});
    core::SolverOptions o;
    o.resolution = 32;
    StrongSolver<2> walls(c, o), periodic(p, o);
    const double m0 = walls.mass();
    walls.advance_to(c.t_end);
    periodic.advance_to(p.t_end);
    if (std::string(form) == "conservative") CHECK(std::abs(walls.mass() - m0) / m0 <= 1e-13);
    // The bell stays far from the walls, where u . n = 0: the mirror ghosts change the solution by less than
    // 1e-6 (measured 1.0e-8 advective, 2.5e-7 conservative, from the small tails the upwind3 scheme spreads
    // there).
    double diff = 0;
    for (std::size_t i = 0; i < walls.density().size(); ++i)
      diff = std::max(diff, std::abs(walls.density()[i] - periodic.density()[i]));
    CHECK(diff <= 1e-6);
  }
}

TEST_CASE("Strong form: cell averages of the point values are 4th-order accurate on any grid",
          "[strong][unit]") {
  // A cubic is reproduced exactly by the piecewise-cubic interpolant, also one-sided near open boundaries.
  {
    const auto c = load_text<1>(R"toml(name = "cubic"
dim = 1
t_end = 1.0
[domain]
lo = [-1.0]
hi = [1.0]
boundary = "inflow-outflow"
[initial]
expr = "x^3 - 2*x^2 + x + 1"
[velocity]
field = "uniform"
params = { u = [1.0] }
)toml");
    for (int target : {7, 16, 40}) {
      core::SolverOptions o;
      o.resolution = 16;
      StrongSolver<1> s(c, o);
      const core::Grid<1> g(c.box.lo, c.box.hi, {target});
      const auto avg = s.cell_averages(g);
      const auto exact = core::cell_averages<1>(g, c.rho0.value, c.quadrature);
      for (std::size_t i = 0; i < avg.size(); ++i) CHECK(avg[i] == Approx(exact[i]).margin(1e-13));
    }
  }
  // Smooth periodic and open profiles: order 4 on the own grid and on a grid of 3/2 the points.
  struct Item {
    const char* name;
    std::vector<int> levels;
  };
  for (const Item& item : {Item{"compressible_sine_1d", {16, 32, 64}}, Item{"expansion_1d", {40, 80, 160}}}) {
    for (int factor : {2, 3}) {
      INFO(item.name << ", target grid " << factor << "/2 of the points");
      const auto c = tests::load(item.name);
      std::vector<double> errors;
      for (int n : item.levels) {
        core::SolverOptions o;
        o.resolution = n;
        StrongSolver<1> s(c, o);
        const core::Grid<1> g(c.box.lo, c.box.hi, {n * factor / 2});
        const auto avg = s.cell_averages(g);
        const auto exact = core::cell_averages<1>(g, c.rho0.value, c.quadrature);
        double e = 0;
        for (std::size_t i = 0; i < avg.size(); ++i) e += std::abs(avg[i] - exact[i]) * g.volume();
        errors.push_back(e);
      }
      for (std::size_t k = 1; k < errors.size(); ++k) {
        INFO("L1 " << errors[k - 1] << " -> " << errors[k]);
        CHECK(std::log2(errors[k - 1] / errors[k]) >= 3.8);
      }
    }
  }
  // 2D: on the own grid of a smooth periodic profile, 1 + 0.5 sin(pi (2 x + 4 y)), order 4 too. (Not a
  // Gaussian: its periodic extension has a kink at the boundary, which costs order.)
  {
    const auto c =
        load_text<2>(gaussian_case(2, 0.15, 0.1), {"initial.profile=sine",
                                                   "initial.params={ offset = 1.0, amplitude = 0.5, "
                                                   "wavenumber = [2.0, 4.0] }"});
    std::vector<double> errors;
    for (int n : {16, 32}) {
      core::SolverOptions o;
      o.resolution = n;
      StrongSolver<2> s(c, o);
      const auto avg = s.cell_averages(s.grid());
      const auto exact = core::cell_averages<2>(s.grid(), c.rho0.value, c.quadrature);
      double e = 0;
      for (std::size_t i = 0; i < avg.size(); ++i) e += std::abs(avg[i] - exact[i]) * s.grid().volume();
      errors.push_back(e);
    }
    CHECK(std::log2(errors[0] / errors[1]) >= 3.8);
  }
  StrongSolver<1> s(tests::load("compressible_sine_1d"));
  CHECK_THROWS_AS(s.cell_averages(core::Grid<1>(core::Vec<1>(0.0), core::Vec<1>(2.0), {10})),
                  std::invalid_argument);
}

TEST_CASE("Strong form in 2D and 3D: a Gaussian in uniform periodic flow gives the 1D orders",
          "[strong][unit]") {
  // A product Gaussian under u = (1, ..., 1) is a product of 1D solutions: the per-axis order is the 1D one.
  for (const char* diff : {"upwind3", "central2"}) {
    INFO(diff);
    const std::string d = std::string("strong.difference=") + diff;
    auto order = [&](auto dim_tag, int n0, int n1) {
      constexpr int D = decltype(dim_tag)::value;
      const auto c = load_text<D>(gaussian_case(D, 0.12, 0.2), {d});
      return std::log2(run_l1<D>(c, n0) / run_l1<D>(c, n1));
    };
    const double o1 = order(std::integral_constant<int, 1>{}, 24, 48);
    const double o2 = order(std::integral_constant<int, 2>{}, 24, 48);
    const double o3 = order(std::integral_constant<int, 3>{}, 24, 48);
    INFO("orders 1D " << o1 << ", 2D " << o2 << ", 3D " << o3);
    CHECK(o2 == Approx(o1).margin(0.1));
    CHECK(o3 == Approx(o1).margin(0.1));
    CHECK(o1 >= (std::string(diff) == "upwind3" ? 2.5 : 1.8));
  }
}

TEST_CASE("Strong form: time-dependent and separable fields, ARKODE, work and settings", "[strong][unit]") {
  // u = 1 + 0.5 cos(2 pi t) everywhere: a general field (no time factor), evaluated at each stage time.
  // Exact: rho0(x - t - sin(2 pi t) / (4 pi)), written out here (the case's exact solution would integrate
  // backwards through the numerical divergence of the expression).
  const auto c = load_text<1>(R"toml(name = "pulsing"
dim = 1
t_end = 0.5
[domain]
lo = [0.0]
hi = [1.0]
boundary = "periodic"
[initial]
profile = "sine"
params = { offset = 1.0, amplitude = 0.5, wavenumber = 2.0 }
[velocity]
expr = ["1 + 0.5*cos(2*_pi*t)"]
)toml",
                              {"strong.difference=central2"});
  REQUIRE(!c.velocity.steady);
  auto pulsing_l1 = [&](int n) {
    core::SolverOptions o;
    o.resolution = n;
    StrongSolver<1> s(c, o);
    s.advance_to(c.t_end);
    const double shift = c.t_end + std::sin(2 * std::numbers::pi * c.t_end) / (4 * std::numbers::pi);
    const auto smp = s.samples();
    double e = 0;
    for (std::size_t i = 0; i < smp.values.size(); ++i)
      e += std::abs(smp.values[i] - c.rho0.value(c.box.wrap(smp.positions[i] - core::Vec<1>(shift)))) / n;
    return e;
  };
  CHECK(std::log2(pulsing_l1(32) / pulsing_l1(64)) >= 1.9);

  // The swirl (separable: u(x, 0) scaled by cos(pi t / T)) returns to its initial state at T; the
  // conservative form keeps the mass and the error falls with the resolution.
  {
    const auto swirl = tests::load<2>("swirl_2d", {"strong.form=conservative", "strong.difference=upwind3"});
    REQUIRE(swirl.velocity.time_factor);
    std::vector<double> errors;
    for (int n : {32, 64}) {
      core::SolverOptions o;
      o.resolution = n;
      StrongSolver<2> s(swirl, o);
      const double m0 = s.mass();
      s.advance_to(swirl.t_end);
      CHECK(std::abs(s.mass() - m0) / m0 <= 1e-13);
      double e = 0;
      const auto smp = s.samples();
      for (std::size_t i = 0; i < smp.values.size(); ++i)
        e += std::abs(smp.values[i] - swirl.rho0.value(smp.positions[i])) * smp.volumes[i];
      errors.push_back(e);
    }
    CHECK(errors[1] < 0.5 * errors[0]);
  }

  const auto a = tests::load(
      "compressible_sine_1d",
      {"strong.difference=central2", "strong.integrator=arkode", "strong.rtol=1e-9", "strong.atol=1e-12"});
  core::SolverOptions o;
  o.resolution = 64;
  StrongSolver<1> s(a, o);
  s.advance_to(a.t_end);
  CHECK(point_l1(s, a) ==
        Approx(run_l1<1>(tests::load("compressible_sine_1d", {"strong.difference=central2"}), 64))
            .epsilon(0.01));  // the space error dominates at N = 64
  CHECK(s.settings() == "strong advective central2, arkode bogacki-shampine rtol 1e-09 atol 1e-12");
  CHECK(s.work() == 64.0 * s.stage_evaluations());
  CHECK(s.work_unit() == "point-stage updates");
  CHECK(s.sample_kind() == core::SampleKind::kPointValues);

  StrongSolver<1> native(tests::load("compressible_sine_1d"));
  CHECK(native.settings() == "strong advective upwind1, ssprk3, CFL 0.4");
  native.advance_to(0.1);
  const auto extras = native.extras();
  REQUIRE(extras.size() == 2);
  CHECK(extras[0].key == "cfl_used");
  CHECK(extras[0].value == Approx(0.4).epsilon(0.01));
  CHECK(extras[1].key == "cfl_stability_limit");
  CHECK(extras[1].value == Approx(fv::strong_cfl_limit("advective", "upwind1", butcher_tableau("ssprk3"))));
  CHECK(native.samples().positions.size() == 128);
  CHECK(native.time() == 0.1);
}

TEST_CASE("Strong form: a non-finite density is a NumericalError naming step, time and point",
          "[strong][unit]") {
  // central2 + Euler grows every mode: run it unstable until it overflows.
  auto c =
      tests::load("compressible_sine_1d", {"strong.difference=central2", "strong.integrator=euler",
                                           "strong.allow_unstable=true", "strong.cfl=0.9", "t_end=1000.0"});
  StrongSolver<1> s(c);
  try {
    s.advance_to(c.t_end);
    FAIL("no NumericalError");
  } catch (const core::NumericalError& e) {
    CHECK(e.step() > 0);
    CHECK(std::string(e.what()).find("point") != std::string::npos);
    CHECK(std::string(e.what()).find("non-finite") != std::string::npos);
  }
}

TEST_CASE("Strong form: a non-finite point far along a long row is found and named", "[strong][unit]") {
  // 20000 points: the finiteness check runs over blocks of 4096 (on every thread); a NaN put into the state
  // at point 15000 lies in the fourth block. The case's difference reaches a few points upstream, so after
  // one step of three stages the first non-finite point lies a few points before 15000.
  const auto c = tests::load("compressible_sine_1d", {"strong.cells=[20000]"});
  StrongSolver<1> s(c);
  std::stringstream saved;
  s.save_state(saved);
  core::SegmentPlan segment;
  auto state = core::GridSolverState::load(saved, "strong", 20001, "points", segment);
  state.y[15000] = std::numeric_limits<double>::quiet_NaN();
  std::stringstream changed;
  state.save(changed, "strong", segment);
  s.load_state(changed);
  try {
    s.advance_to(1e-4);
    FAIL("no NumericalError");
  } catch (const core::NumericalError& e) {
    const std::string what = e.what();
    INFO(what);
    const auto at = what.find("point ");
    REQUIRE(at != std::string::npos);
    const long point = std::stol(what.substr(at + 6));
    CHECK(point >= 14990);
    CHECK(point <= 15000);
  }
}

TEST_CASE("Strong form: results do not depend on the number of OpenMP threads", "[strong][unit]") {
  // 40^3 points: above core::kParallelMinimumWork, so the pencil sweeps run in parallel.
  for (const char* form : {"advective", "conservative"}) {
    INFO(form);
    const auto c = load_text<3>(gaussian_case(3, 0.12, 0.05),
                                {std::string("strong.form=") + form, "strong.difference=upwind3",
                                 "velocity.params.u=[1.0, -0.5, 0.25]"});
    core::SolverOptions o;
    o.resolution = 40;
    auto run = [&](int threads) {
      const int before = omp_get_max_threads();
      omp_set_num_threads(threads);
      StrongSolver<3> s(c, o);
      s.advance_to(c.t_end);
      // And the cell averages of the points on another grid (rows of cells in parallel).
      auto values = std::vector<double>(s.density().begin(), s.density().end());
      const auto averages = s.cell_averages(core::Grid<3>(c.box.lo, c.box.hi, core::Index<3>{36, 44, 40}));
      values.insert(values.end(), averages.begin(), averages.end());
      omp_set_num_threads(before);
      return values;
    };
    const auto one = run(1), four = run(4);
    CHECK(one.size() == 40 * 40 * 40 + 36 * 44 * 40);
    CHECK(one == four);  // bit-identical
  }
}

TEST_CASE("Strong form: a 3D flow along one axis gives the 1D solution in every pencil, bit for bit",
          "[strong][unit]") {
  // rho0 = 2 + sin(pi x_a), u = c e_a: every pencil along axis a is the 1D problem. The x pencils are
  // differenced one by one, the y and z ones row by row (whole rows of memory at each stencil offset, ghost
  // rows of the open sides made apart): the same arithmetic point by point, so the same bits, for every
  // boundary kind, both flow directions (inflow and outflow sides swap), both forms (the advective one with
  // the discrete divergence too, which reads u at the ghosts), and differences of reach 2 (two ghost layers,
  // the outflow extrapolation of degree 3). The outflow through the open sides: the pencils' sum, to
  // rounding.
  auto text = [](int dim, int axis, double c, const std::string& boundary) {
    auto list = [&](double along, double other) {
      std::string s = "[";
      for (int a = 0; a < dim; ++a) s += (a ? ", " : "") + std::to_string(a == axis ? along : other);
      return s + "]";
    };
    return "name = \"strong_pencils\"\ndim = " + std::to_string(dim) +
           "\nt_end = 0.15\n[domain]\nlo = " + list(0.0, 0.0) + "\nhi = " + list(1.0, 1.0) +
           "\nboundary = \"" + boundary +
           "\"\n[initial]\nprofile = \"sine\"\nparams = { offset = 2.0, amplitude = 1.0, wavenumber = " +
           list(1.0, 0.0) + " }\n[velocity]\nfield = \"uniform\"\nparams = { u = " + list(c, 0.0) + " }\n";
  };
  const int n = 24, m = 4;  // points along the flow, and across it
  for (const char* boundary : {"inflow-outflow", "periodic", "wall"})
    for (double c : {1.0, -1.0})
      for (const char* difference : {"upwind1", "upwind3", "central4"})
        for (const char* form : {"advective", "discrete", "conservative"}) {
          std::vector<std::string> sets{std::string("strong.difference=") + difference,
                                        "strong.allow_unstable=true"};
          sets.push_back(std::string("strong.form=") +
                         (form == std::string("discrete") ? "advective" : form));
          if (form == std::string("discrete")) sets.push_back("strong.divergence=discrete");
          auto line_sets = sets;
          line_sets.push_back("strong.cells=[" + std::to_string(n) + "]");
          StrongSolver<1> one(load_text<1>(text(1, 0, c, boundary), line_sets), {});
          one.advance_to(0.15);
          const auto reference = one.density();
          for (int axis = 0; axis < 3; ++axis) {
            INFO(boundary << ", u = " << c << ", " << difference << ", " << form << ", axis " << axis);
            std::string cells = "strong.cells=[";
            for (int a = 0; a < 3; ++a) cells += (a ? ", " : "") + std::to_string(a == axis ? n : m);
            auto box_sets = sets;
            box_sets.push_back(cells + "]");
            StrongSolver<3> three(load_text<3>(text(3, axis, c, boundary), box_sets), {});
            three.advance_to(0.15);
            CHECK(three.steps() == one.steps());
            const auto rho = three.density();
            long mismatches = 0;
            for (std::size_t i = 0; i < rho.size(); ++i) {
              std::size_t along = i;  // the index along `axis`, x fastest
              for (int a = 0; a < axis; ++a) along /= m;
              along %= n;
              mismatches += rho[i] != reference[along];
            }
            CHECK(mismatches == 0);
            CHECK(three.outflow() == Approx(one.outflow()).epsilon(0).margin(1e-13));
            if (boundary == std::string("inflow-outflow")) CHECK(std::abs(one.outflow()) > 0.05);
          }
        }
}
