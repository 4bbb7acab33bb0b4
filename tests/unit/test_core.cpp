// Core types: grid geometry and storage offsets, periodic wrap, compensated sums, quadrature exactness, and
// cell averages of a user expression computed in parallel, and an exception inside a parallel loop reaching
// the caller.
#include <omp.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/box.hpp"
#include "core/cell_field.hpp"
#include "core/expression.hpp"
#include "core/first_exception.hpp"
#include "core/grid.hpp"
#include "core/quadrature.hpp"
#include "core/summation.hpp"

using namespace masslab::core;

TEMPLATE_TEST_CASE_SIG("Grid geometry and ghost-aware offsets in every dimension", "[unit][grid]", ((int D), D), 1, 2,
                       3) {
  Index<D> n;
  for (int a = 0; a < D; ++a) n[a] = 4 + a;
  const Grid<D> g(Vec<D>::Zero(), Vec<D>::Ones(), n, 2);
  std::size_t cells = 1;
  for (int a = 0; a < D; ++a) cells *= n[a];
  CHECK(g.interior_size() == cells);
  CHECK(g.volume() * cells == Approx(1.0).epsilon(1e-15));
  // Every interior cell has a distinct offset, inside the padded storage, x fastest.
  std::vector<int> seen(g.padded_size(), 0);
  std::ptrdiff_t previous = -1;
  bool increasing = true;
  g.for_each_cell([&](const Index<D>& i) {
    const auto o = g.offset(i);
    REQUIRE(o >= 0);
    REQUIRE(static_cast<std::size_t>(o) < g.padded_size());
    ++seen[o];
    increasing = increasing && o > previous;
    previous = o;
  });
  CHECK(increasing);
  CHECK(std::count(seen.begin(), seen.end(), 1) == static_cast<long>(cells));
  CellField<D> f(g, 0.0);
  std::vector<double> values(cells);
  for (std::size_t k = 0; k < cells; ++k) values[k] = static_cast<double>(k);
  f.set_interior(values);
  CHECK(f.interior() == values);
}

TEST_CASE("A grid whose padded counts or cell total overflow is refused, not wrapped", "[unit][grid]") {
  // 3e6^3 = 2.7e19 cells exceeds a ptrdiff_t (9.2e18); 2^31 - 1 cells plus two ghosts exceeds an int.
  CHECK_THROWS_AS(Grid<3>(Vec<3>::Zero(), Vec<3>::Ones(), Index<3>{3000000, 3000000, 3000000}),
                  std::invalid_argument);
  CHECK_THROWS_AS(Grid<1>(Vec<1>::Zero(), Vec<1>::Ones(), Index<1>{2147483647}, 1), std::invalid_argument);
  CHECK_THROWS_AS(Grid<2>(Vec<2>::Zero(), Vec<2>::Ones(), Index<2>{4, 4}, 1100000000), std::invalid_argument);
  // The largest that fits is accepted: the check is no blanket limit.
  const Grid<3> big(Vec<3>::Zero(), Vec<3>::Ones(), Index<3>{2000000, 2000000, 2000000});
  CHECK(big.stride(2) == 4000000000000L);
  CHECK(big.padded_size() == 8000000000000000000UL);
}

TEST_CASE("Periodic wrap and minimum image", "[unit][box]") {
  Box<2> b;
  b.lo = Vec<2>(-1, 0);
  b.hi = Vec<2>(1, 1);
  b.boundary = {{{Boundary::kPeriodic, Boundary::kPeriodic}, {Boundary::kOutflow, Boundary::kOutflow}}};
  const Vec<2> w = b.wrap(Vec<2>(3.25, 5.0));
  CHECK(w[0] == Approx(-0.75));
  CHECK(w[1] == 5.0);  // not periodic: untouched
  CHECK(b.minimum_image(Vec<2>(1.5, 0.5))[0] == Approx(-0.5));
}

TEST_CASE("A wrapped coordinate stays inside the box where the sums of the wrap round past either end",
          "[unit][box]") {
  // On [-0.3, 0.7): hi itself, one period outside it and one ulp below lo give (lo + d) - l = -0.3 - 5.6e-17
  // before the clamp, outside the box; on [0, 1): 1 - 1e-17 rounds to 1.
  for (const auto& [lo, hi] : {std::pair{-0.3, 0.7}, {0.0, 1.0}, {2.5, 3.1}, {-7.0, -6.9}}) {
    Box<1> b;
    b.lo[0] = lo;
    b.hi[0] = hi;
    const double l = hi - lo, inf = std::numeric_limits<double>::infinity();
    for (const double x : {hi, hi + l, lo - l, std::nextafter(lo, -inf), std::nextafter(hi, inf), lo - 1e-17,
                           hi - 1e-17, lo + 3 * l, lo - 5 * l, std::nextafter(lo + 2 * l, -inf)}) {
      const double w = b.wrap_coordinate(0, x);
      INFO("[" << lo << ", " << hi << "): x = " << x << " -> " << w);
      CHECK((w >= lo && w < hi));
    }
  }
}

TEST_CASE("wrap() of a point inside skips the division and gives the formula's bits", "[unit][box]") {
  // wrap_coordinate takes lo + (x - lo) for 0 <= x - lo < L, where floor((x - lo) / L) is 0 after rounding: the
  // same bits as the whole formula, for points inside, at the ends, outside and not finite, in boxes whose lo is
  // 0, positive, negative and whose length is or is not a power of two.
  auto formula = [](double lo, double hi, double x) {
    const double l = hi - lo;
    double w = lo + (x - lo) - l * std::floor((x - lo) / l);
    if (w >= hi) w -= l;
    return w < lo ? lo : w;
  };
  std::uint64_t state = 12345;
  auto uniform = [&] {  // a 64-bit LCG: the same numbers on every platform
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  };
  const double boxes[][2] = {{0.0, 1.0}, {0.1, 0.7}, {-3.7, 2.2}, {2.0, 4.0}, {-1.0, 0.5}, {1e6, 1e6 + 1.5}};
  for (const auto& [lo, hi] : boxes) {
    Box<1> b;
    b.lo[0] = lo;
    b.hi[0] = hi;
    const double l = hi - lo;
    std::vector<double> xs = {lo, hi, std::nextafter(hi, lo), std::nextafter(lo, hi), std::nextafter(lo, lo - 1),
                              -0.0, 0.0, hi + l, lo - l, lo - 0.5 * l, hi + 1e-17, INFINITY, -INFINITY, NAN};
    for (int k = 0; k < 20000; ++k) xs.push_back(lo + (3 * uniform() - 1) * l);  // a third inside
    for (int k = 0; k < 2000; ++k) xs.push_back(std::nextafter(hi, lo) - uniform() * 1e-12 * l);  // just below hi
    long differ = 0;
    for (double x : xs) {
      const double want = formula(lo, hi, x), got = b.wrap_coordinate(0, x);
      differ += std::memcmp(&want, &got, sizeof want) != 0;
    }
    INFO("box [" << lo << ", " << hi << ")");
    CHECK(differ == 0);
  }
}

TEST_CASE("Neumaier summation recovers what naive summation loses", "[unit][summation]") {
  const std::vector<double> xs{1.0, 1e100, 1.0, -1e100};
  double naive = 0;
  for (double x : xs) naive += x;
  CHECK(naive == 0.0);
  CHECK(neumaier_sum(xs) == 2.0);
}

TEST_CASE("Gauss-Legendre with n points integrates degree 2n-1 exactly, and adaptive quadrature handles a jump",
          "[unit][quadrature]") {
  for (int n : {1, 2, 4, 8}) {
    const GaussLegendre rule(n);
    const int degree = 2 * n - 1;
    auto f = [degree](const Vec<1>& x) { return std::pow(x[0], degree) + 1.0; };
    // Average over [0, 1] of x^p + 1 is 1/(p+1) + 1.
    CHECK(cell_average<1>(f, Vec<1>(0.0), Vec<1>(1.0), rule) == Approx(1.0 / (degree + 1) + 1).epsilon(1e-14));
  }
  auto g = [](const Vec<3>& x) { return x[0] * x[0] * x[1] * x[2] * x[2] * x[2]; };
  CHECK(cell_average<3>(g, Vec<3>::Zero(), Vec<3>::Ones(), GaussLegendre(3)) == Approx(1.0 / 24).epsilon(1e-14));
  // A step at x = 1/3: the average over [0, 1] of H(x - 1/3) is 2/3.
  const double a = adaptive_average_1d([](double x) { return x < 1.0 / 3 ? 0.0 : 1.0; }, 0.0, 1.0, 1e-13);
  CHECK(a == Approx(2.0 / 3).margin(1e-12));
}

TEST_CASE("Cell averages of an expression are the same on one thread and on several", "[unit][quadrature]") {
  // muparser evaluates in place: each OpenMP thread has its own parser, else threads overwrite each other's x.
  const Expression e("exp(-20*((x-0.5)^2 + (y-0.3)^2)) * (1 + z)");
  const Grid<3> g(Vec<3>::Zero(), Vec<3>::Ones(), {24, 20, 18});  // 8640 cells: the parallel path
  auto f = [&](const Vec<3>& x) { return e(x[0], x[1], x[2], 0.0); };
  const QuadratureSpec spec{3};
  const int before = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto serial = cell_averages<3>(g, f, spec);
  omp_set_num_threads(4);  // more threads than cores: the shared last slot as well
  const auto parallel = cell_averages<3>(g, f, spec);
  omp_set_num_threads(before);
  REQUIRE(serial.size() == parallel.size());
  long differing = 0;
  for (std::size_t k = 0; k < serial.size(); ++k) differing += serial[k] != parallel[k];
  CHECK(differing == 0);
  // And a cell's entry is its average (an 8-point rule agrees with the 3-point one to 1e-9 on this smooth function).
  const Index<3> i{5, 7, 2};
  const std::size_t k = 5 + 24 * (7 + 20 * 2);
  CHECK(parallel[k] == Approx(cell_average<3>(f, g.cell_lo(i), g.cell_lo(i) + g.dx(), GaussLegendre(8))).epsilon(1e-9));
}

TEST_CASE("An exception thrown inside a parallel loop reaches the caller after the loop",
          "[unit][quadrature]") {
  // core::FirstException directly: the other iterations still run, and one of the thrown exceptions comes
  // out.
  const int before = omp_get_max_threads();
  omp_set_num_threads(4);
  std::vector<int> ran(1000, 0);
  FirstException error;
#pragma omp parallel for schedule(dynamic, 16)
  for (long i = 0; i < 1000; ++i)
    error.capture([&] {
      ran[i] = 1;
      if (i >= 500 && i < 600) throw std::runtime_error("iteration " + std::to_string(i));
    });
  long done = 0;
  for (int r : ran) done += r;
  CHECK(done == 1000);
  CHECK_THROWS_WITH(error.rethrow(), Catch::Matchers::StartsWith("iteration 5"));
  FirstException none;
  CHECK_NOTHROW(none.rethrow());
  // Through cell averages on the parallel path: a function that fails on part of the box.
  const Grid<3> g(Vec<3>::Zero(), Vec<3>::Ones(), {24, 20, 18});
  auto f = [](const Vec<3>& x) {
    if (x[0] > 0.9) throw std::runtime_error("no value at x > 0.9");
    return 1.0;
  };
  CHECK_THROWS_WITH(cell_averages<3>(g, f, QuadratureSpec{3}), "no value at x > 0.9");
  omp_set_num_threads(before);
}
