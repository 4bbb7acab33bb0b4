// Exact solutions of fields given only as expressions: backward characteristics in batches, 1D face preimages,
// the numerical divergence, the up-front refusal of a field that cannot be traced, and the error-controlled
// quadrature that finds the cells a jump of an expression profile cuts. The closed forms are the reference.
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "core/case.hpp"
#include "core/errors.hpp"
#include "core/expression.hpp"
#include "core/quadrature.hpp"
#include "tests/case_path.hpp"

using namespace masslab;
using core::Vec;

namespace {

using tests::grid_of;
using tests::write_case;

std::string case_1d(const std::string& velocity, const std::string& initial, double lo, double hi, double t_end) {
  std::string s = "name = \"t\"\ndim = 1\n";
  s.append("t_end = " + std::to_string(t_end) + "\n[domain]\nlo = [" + std::to_string(lo) + "]\nhi = [");
  s.append(std::to_string(hi) + "]\nboundary = \"periodic\"\n[initial]\n" + initial + "\n[velocity]\n");
  s.append(velocity + "\n");
  return s;
}

template <int D>
double largest_difference(const std::vector<double>& a, const std::vector<double>& b) {
  REQUIRE(a.size() == b.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) worst = std::max(worst, std::abs(a[k] - b[k]));
  return worst;
}

double largest(const std::vector<double>& a) {
  double m = 0.0;
  for (double v : a) m = std::max(m, std::abs(v));
  return m;
}

}  // namespace

TEST_CASE("Every catalogue field traced along characteristics gives the closed-form cell averages within 1e-10",
          "[unit][exact]") {
  for (const auto& entry : std::filesystem::directory_iterator(MASSLAB_CASES_DIR)) {
    if (entry.path().extension() != ".toml") continue;
    const std::string path = entry.path().string();
    std::visit(
        [&](const auto& closed) {
          constexpr int D = std::decay_t<decltype(closed)>::kDim;
          if (!closed.exact.closed_form()) return;
          // One rule for both in 2D and 3D (every traced node is an ODE solve); 1D traces faces, not nodes.
          const std::vector<std::string> rule = D == 1 ? std::vector<std::string>{} : std::vector<std::string>{"exact.quadrature=3"};
          auto traced_sets = rule;
          traced_sets.push_back("exact.method=characteristics");
          const auto any = core::load_case(path, traced_sets);
          const auto& traced = std::get<core::Case<D>>(any);
          REQUIRE_FALSE(traced.exact.closed_form());
          const auto reference_case = std::get<core::Case<D>>(core::load_case(path, rule));
          const auto grid = grid_of<D>(closed, D == 1 ? 64 : (D == 2 ? 12 : 5));
          const auto want = reference_case.exact.cell_averages(grid, closed.t_end, reference_case.quadrature);
          const auto got = traced.exact.cell_averages(grid, closed.t_end, traced.quadrature);
          INFO(entry.path().filename().string() << ": largest difference "
                                                << largest_difference<D>(want, got) << " of " << largest(want));
          CHECK(largest_difference<D>(want, got) <= 1e-10 * largest(want));
        },
        core::load_case(path, {"exact.quadrature=3"}));
  }
}

TEST_CASE("The sine field given as an expression on [0, 1] has the closed form's exact averages at N = 400",
          "[unit][exact]") {
  // The issue's field: u = 1 + 0.5 sin(2 pi x) through x = 0, where muparser's relative derivative step broke down.
  const std::string initial = "profile = \"sine\"\nparams = { offset = 1.0, amplitude = 0.5, wavenumber = 2.0 }";
  const auto expr = std::get<core::Case<1>>(
      core::load_case(write_case(case_1d("expr = [\"1 + 0.5*sin(2*_pi*x)\"]", initial, 0.0, 1.0, 0.5))));
  const auto sine = std::get<core::Case<1>>(core::load_case(write_case(
      case_1d("field = \"sine\"\nparams = { a = 1.0, b = 0.5, wavenumber = 2.0 }", initial, 0.0, 1.0, 0.5))));
  REQUIRE_FALSE(expr.exact.closed_form());
  REQUIRE(sine.exact.closed_form());
  const auto grid = grid_of<1>(sine, 400);
  const auto start = std::chrono::steady_clock::now();
  const auto got = expr.exact.cell_averages(grid, 0.5, expr.quadrature);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const auto want = sine.exact.cell_averages(grid, 0.5, sine.quadrature);
  CHECK(largest_difference<1>(want, got) <= 1e-10);
  WARN("400 exact averages of the expression field in " << seconds << " s");
  // The point values (the strong form's and SPH's exact samples) go through the numerical divergence.
  for (double x : {0.0, 1e-8, 1e-6, 0.25, 0.5, 0.999}) {
    const Vec<1> p(x);
    CHECK(std::abs(expr.exact(p, 0.5) - sine.exact(p, 0.5)) <= 1e-9);
  }
}

TEST_CASE("The numerical divergence of an expression field is accurate to 1e-10 near x = 0 and away from it",
          "[unit][exact]") {
  const auto c = std::get<core::Case<2>>(core::load_case(write_case(R"toml(name = "t"
dim = 2
t_end = 1.0
[domain]
lo = [-1.0, -1.0]
hi = [1.0, 1.0]
boundary = "periodic"
[initial]
profile = "gaussian"
params = { center = [0.1, 0.2], width = 0.3 }
[velocity]
expr = ["1 + 0.5*sin(_pi*x)*cos(_pi*y)", "0.3*sin(_pi*y)*(1 + t)"]
)toml")));
  REQUIRE(c.velocity.numerical_divergence);
  const double pi = std::numbers::pi;
  for (double x : {0.0, 1e-12, 1e-8, 1e-6, 0.3, -0.77}) {
    for (double t : {0.0, 0.6}) {
      const double y = 0.25;
      const double want = 0.5 * pi * std::cos(pi * x) * std::cos(pi * y) + 0.3 * pi * std::cos(pi * y) * (1 + t);
      CHECK(std::abs(c.velocity.div(Vec<2>(x, y), t) - want) <= 1e-10 * pi);
    }
  }
}

TEST_CASE("A time-dependent uniform expression field is traced exactly (its divergence is zero)", "[unit][exact]") {
  // u = 1 + 0.5 sin(t): the foot is x - (t + 0.5 (1 - cos t)); the issue's case failed in the exact solution.
  const std::string initial = "profile = \"sine\"\nparams = { offset = 1.0, amplitude = 0.5, wavenumber = 2.0 }";
  const auto c = std::get<core::Case<1>>(
      core::load_case(write_case(case_1d("expr = [\"1 + 0.5*sin(t)\"]", initial, 0.0, 1.0, 2.0))));
  const double t = 2.0, shift = t + 0.5 * (1 - std::cos(t));
  for (double x : {0.0, 0.1, 0.5, 0.9}) {
    const double want = c.rho0.value(c.box.wrap(Vec<1>(x - shift)));
    CHECK(std::abs(c.exact(Vec<1>(x), t) - want) <= 1e-11);
  }
  const auto grid = grid_of<1>(c, 50);
  const auto averages = c.exact.cell_averages(grid, t, c.quadrature);
  for (int i = 0; i < 50; i += 7) {
    const double a = grid.cell_lo({i})[0] - shift, b = a + grid.dx()[0];
    const double k = 2 * std::numbers::pi;  // average of 1 + 0.5 sin(k x) over [a, b]
    const double want = 1.0 + 0.5 * (std::cos(k * a) - std::cos(k * b)) / (k * (b - a));
    CHECK(std::abs(averages[i] - want) <= 1e-11);
  }
}

TEST_CASE("A field whose characteristics run to infinity is refused up front, naming velocity.expr",
          "[unit][exact]") {
  // u = -x^2 on [1, 2]: the characteristic through x at t is X(s) = 1 / (1/x - (t - s)), infinite once t >= 1/x.
  const std::string text = case_1d("expr = [\"-x^2\"]", "profile = \"gaussian\"\nparams = { center = [1.5], width = 0.1 }", 1.0, 2.0, 1.0);
  const auto start = std::chrono::steady_clock::now();
  try {
    (void)core::load_case(write_case(text));
    FAIL("loaded");
  } catch (const core::InputError& e) {
    const std::string what = e.what();
    INFO(what);
    CHECK(what.find("velocity.expr") != std::string::npos);
    CHECK(what.find("cannot be traced back") != std::string::npos);
  }
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < 10.0);
}

TEST_CASE("velocity.div replaces the numerical divergence and must be the divergence of velocity.expr",
          "[unit][exact]") {
  const std::string initial = "profile = \"sine\"\nparams = { offset = 1.0, amplitude = 0.5, wavenumber = 2.0 }";
  const auto good = std::get<core::Case<1>>(core::load_case(write_case(case_1d(
      "expr = [\"1 + 0.5*sin(2*_pi*x)\"]\ndiv = \"_pi*cos(2*_pi*x)\"", initial, 0.0, 1.0, 0.5))));
  CHECK_FALSE(good.velocity.numerical_divergence);
  INFO("div at 0: " << good.velocity.div(Vec<1>(0.0), 0.0));
  CHECK(std::abs(good.velocity.div(Vec<1>(0.0), 0.0) - std::numbers::pi) <= 1e-14);
  try {
    (void)core::load_case(
        write_case(case_1d("expr = [\"1 + 0.5*sin(2*_pi*x)\"]\ndiv = \"cos(2*_pi*x)\"", initial, 0.0, 1.0, 0.5)));
    FAIL("a wrong divergence was accepted");
  } catch (const core::InputError& e) {
    CHECK(std::string(e.what()).find("velocity.div") != std::string::npos);
  }
}

TEST_CASE("Error-controlled quadrature of a jumping expression profile matches adaptive quadrature at N = 97",
          "[unit][quadrature]") {
  // A Gaussian plus a square: jumps at x = -0.5 and 0.5 + eps fall inside cells of a 97-cell grid on [-1, 1].
  const std::string profile = "expr = \"exp(-100*(x+0.3)^2) + (abs(x - 0.2) < 0.3 ? 1 : 0)\"";
  const auto c = std::get<core::Case<1>>(
      core::load_case(write_case(case_1d("expr = [\"1\"]", profile, -1.0, 1.0, 0.6))));
  REQUIRE(c.quadrature.error_controlled);
  const auto grid = grid_of<1>(c, 97);
  core::QuadratureSpec adaptive = c.quadrature;
  adaptive.adaptive = true;
  core::QuadratureSpec plain = c.quadrature;
  plain.error_controlled = false;
  for (double t : {0.0, 0.6}) {
    const auto want = c.exact.cell_averages(grid, t, adaptive);
    const auto got = c.exact.cell_averages(grid, t, c.quadrature);
    const auto fixed = c.exact.cell_averages(grid, t, plain);
    CHECK(largest_difference<1>(want, got) <= 1e-12);
    CHECK(largest_difference<1>(want, fixed) > 1e-3);  // the fixed rule is what the check guards against
  }
}

TEST_CASE("Error-controlled quadrature finds the cells a disk's edge cuts in 2D and 3D", "[unit][quadrature]") {
  // The indicator of a disk / ball of radius r: the averages sum to its area / volume.
  const double r = 0.3137;
  const core::Expression disk("(x-0.5)^2 + (y-0.47)^2 + (z-0.52)^2 < 0.3137^2 ? 1 : 0");
  auto area = [&](auto dim, int n, bool controlled) {
    constexpr int D = decltype(dim)::value;
    core::Index<D> cells;
    cells.fill(n);
    const core::Grid<D> g(Vec<D>::Zero(), Vec<D>::Ones(), cells);
    core::QuadratureSpec spec;
    spec.points = 4;
    spec.error_controlled = controlled;
    const auto avg = core::cell_averages<D>(
        g, [&](const Vec<D>& x) { return disk(x[0], x[1], D == 3 ? x[2] : 0.52, 0.0); }, spec);
    double sum = 0.0;
    for (double a : avg) sum += a;
    return sum * g.dx().prod();
  };
  const double pi = std::numbers::pi;
  const double exact2 = pi * r * r, exact3 = 4.0 / 3.0 * pi * r * r * r;
  const double e2 = std::abs(area(std::integral_constant<int, 2>{}, 24, true) - exact2) / exact2;
  const double f2 = std::abs(area(std::integral_constant<int, 2>{}, 24, false) - exact2) / exact2;
  const double e3 = std::abs(area(std::integral_constant<int, 3>{}, 10, true) - exact3) / exact3;
  const double f3 = std::abs(area(std::integral_constant<int, 3>{}, 10, false) - exact3) / exact3;
  INFO("2D relative area error " << e2 << " (fixed rule " << f2 << "), 3D " << e3 << " (fixed " << f3 << ")");
  CHECK(e2 <= 2e-5);
  CHECK(e3 <= 2e-3);
  CHECK(e2 < f2 / 10);
  CHECK(e3 < f3 / 3);
}

TEST_CASE("Expressions know pi and e to double precision", "[unit][exact]") {
  // Debian's muparser 2.3.3 has _pi = 3.141592653589: sin(2*_pi*x) was then 5e-12 off periodic at x = 1.
  CHECK(core::Expression("_pi")(0, 0, 0, 0) == std::numbers::pi);
  CHECK(core::Expression("_e")(0, 0, 0, 0) == std::numbers::e);
  CHECK(std::abs(core::Expression("sin(2*_pi*x)")(1.0, 0, 0, 0)) <= 3e-16);
}

TEST_CASE("An expression profile under an expression field takes the traced rule as it is, in 2D and 3D",
          "[unit][exact][quadrature]") {
  // The profile's error control (its rule against one of two fewer points, to 1e-10) cannot pass with the
  // traced 3 points: it bisected every cell down to 1/64 (4096 sub-cells of traced nodes; a 32^2 compare ran
  // for over 10 minutes). The averages are the 3-point rule's, bit for bit, and accurate to that rule.
  const auto check = [](const auto& expr_case, const auto& fixed_case, const auto& closed_case, int n) {
    constexpr int D = std::decay_t<decltype(expr_case)>::kDim;
    REQUIRE(expr_case.quadrature.error_controlled);
    REQUIRE_FALSE(expr_case.exact.closed_form());
    const auto grid = grid_of<D>(expr_case, n);
    const auto got = expr_case.exact.cell_averages(grid, expr_case.t_end, expr_case.quadrature);
    const auto rule = fixed_case.exact.cell_averages(grid, fixed_case.t_end, fixed_case.quadrature);
    CHECK(largest_difference<D>(got, rule) == 0.0);
    core::QuadratureSpec fine;
    fine.points = 8;
    const auto want = closed_case.exact.cell_averages(grid, closed_case.t_end, fine);
    INFO(D << "D: largest difference from the closed form " << largest_difference<D>(got, want));
    CHECK(largest_difference<D>(got, want) <= 1e-6 * largest(want));
  };
  const std::string head2 =
      "name = \"t\"\ndim = 2\nt_end = 0.3\n[domain]\nlo = [0.0, 0.0]\nhi = [1.0, 1.0]\n"
      "boundary = \"periodic\"\n[initial]\n";
  const std::string bell2 = "expr = \"1 + 0.5*sin(2*_pi*x)*sin(2*_pi*y)\"\n";
  const std::string u2 = "[velocity]\nexpr = [\"1\", \"0.5\"]\n";
  const std::string closed_u2 = "[velocity]\nfield = \"uniform\"\nparams = { u = [1.0, 0.5] }\n";
  const auto a2 = std::get<core::Case<2>>(core::load_case(write_case(head2 + bell2 + u2)));
  const auto f2 =
      std::get<core::Case<2>>(core::load_case(write_case(head2 + bell2 + u2), {"exact.quadrature=3"}));
  const auto c2 = std::get<core::Case<2>>(core::load_case(write_case(head2 + bell2 + closed_u2)));
  check(a2, f2, c2, 8);
  const std::string head3 =
      "name = \"t\"\ndim = 3\nt_end = 0.3\n[domain]\nlo = [0.0, 0.0, 0.0]\n"
      "hi = [1.0, 1.0, 1.0]\nboundary = \"periodic\"\n[initial]\n";
  const std::string bell3 = "expr = \"1 + 0.5*sin(2*_pi*x)*sin(2*_pi*y)*cos(2*_pi*z)\"\n";
  const std::string u3 = "[velocity]\nexpr = [\"1\", \"0.5\", \"0.25\"]\n";
  const std::string closed_u3 = "[velocity]\nfield = \"uniform\"\nparams = { u = [1.0, 0.5, 0.25] }\n";
  const auto a3 = std::get<core::Case<3>>(core::load_case(write_case(head3 + bell3 + u3)));
  const auto f3 =
      std::get<core::Case<3>>(core::load_case(write_case(head3 + bell3 + u3), {"exact.quadrature=3"}));
  const auto c3 = std::get<core::Case<3>>(core::load_case(write_case(head3 + bell3 + closed_u3)));
  check(a3, f3, c3, 6);
}
