// Exact solutions: every closed-form characteristic agrees with the general backward integration (GSL odeiv2) of
// dX/ds = u(X, s) and of the divergence integral, and the sine field returns to rho0 after its period.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

#include "core/exact_solution.hpp"
#include "core/profile.hpp"
#include "core/velocity.hpp"

using namespace masslab::core;

namespace {

template <int D>
Box<D> box(double lo, double hi, Boundary b) {
  Box<D> x;
  x.lo.setConstant(lo);
  x.hi.setConstant(hi);
  for (int a = 0; a < D; ++a) x.boundary[a] = {b, b};
  return x;
}

Params params(std::initializer_list<std::pair<std::string, Params::Value>> items) {
  Params p("velocity.params.", "test");
  for (const auto& [k, v] : items) p.set(k, {v, "test", ""});
  return p;
}

}  // namespace

TEST_CASE("Closed-form characteristics agree with backward integration to 1e-9", "[unit][exact]") {
  Params gp = params({{"center", std::vector<double>{0.3}}, {"width", 0.1}, {"offset", 0.5}});
  const auto rho0 = make_profile<1>("gaussian", gp, "test");
  struct Field {
    std::string name;
    Params p;
  };
  std::vector<Field> fields = {
      {"uniform", params({{"u", std::vector<double>{0.7}}})},
      {"sine", params({{"a", 2.0}, {"b", 1.0}, {"wavenumber", 2.0}})},
      {"sine", params({{"a", -1.5}, {"b", 0.9}, {"wavenumber", 2.0}})},
      {"linear", params({{"a", std::vector<double>{0.8}}, {"x0", std::vector<double>{-0.2}}})},
  };
  for (auto& f : fields) {
    INFO(f.name);
    const auto u = make_velocity<1>(f.name, f.p, "test");
    REQUIRE(u.characteristic);
    const auto b = box<1>(0.0, 1.0, f.name == "linear" ? Boundary::kOutflow : Boundary::kPeriodic);
    const ExactSolution<1> closed(b, rho0, u), general(b, rho0, u, ExactSolution<1>::Path::kCharacteristics);
    REQUIRE(closed.closed_form());
    REQUIRE_FALSE(general.closed_form());
    for (double t : {0.1, 0.37, 1.3}) {
      for (double x : {0.05, 0.31, 0.5, 0.77, 0.99}) {
        const auto [fc, gc] = closed.characteristic(Vec<1>(x), t);
        const auto [fg, gg] = general.characteristic(Vec<1>(x), t);
        CHECK(fc[0] == Approx(fg[0]).margin(1e-9));
        CHECK(gc == Approx(gg).epsilon(1e-9));
        CHECK(closed(Vec<1>(x), t) == Approx(general(Vec<1>(x), t)).epsilon(1e-9));
      }
    }
  }
}

TEST_CASE("The sine field u = 2 + sin(2 pi x) returns every point after T = 1/sqrt(3)", "[unit][exact]") {
  Params p = params({{"a", 2.0}, {"b", 1.0}, {"wavenumber", 2.0}});
  const auto u = make_velocity<1>("sine", p, "test");
  const double T = 1.0 / std::sqrt(3.0);  // integral of dx / (2 + sin 2 pi x) over one period (reference table D)
  for (double x : {0.0, 0.2, 0.5, 0.9}) {
    const auto [foot, factor] = *u.characteristic(Vec<1>(x), T);
    CHECK(foot[0] == Approx(x - 1.0).margin(1e-12));  // one full period back
    CHECK(factor == Approx(1.0).margin(1e-12));
  }
  const double kappa = 2 * std::numbers::pi;
  CHECK(sine_velocity_travel_time(2.0, 1.0, kappa, 1.0) - sine_velocity_travel_time(2.0, 1.0, kappa, 0.0) ==
        Approx(T).epsilon(1e-14));
}

TEST_CASE("Linear expansion conserves mass: the exact density integrates to the swept initial mass", "[unit][exact]") {
  // rho(x, t) = e^{-a t} rho0(x0 + (x - x0) e^{-a t}); over the image of [l, r] the mass is that of rho0 on [l, r].
  Params p = params({{"a", std::vector<double>{1.0}}, {"x0", std::vector<double>{0.0}}});
  Params gp = params({{"center", std::vector<double>{0.1}}, {"width", 0.2}});
  const auto u = make_velocity<1>("linear", p, "test");
  const auto rho0 = make_profile<1>("gaussian", gp, "test");
  const ExactSolution<1> e(box<1>(-5, 5, Boundary::kOutflow), rho0, u);
  const double t = 0.6, s = std::exp(t);
  double m0 = 0, m1 = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    const double x = -1 + (i + 0.5) * 2.0 / n, y = x * s;
    m0 += rho0.value(Vec<1>(x)) * 2.0 / n;
    m1 += e(Vec<1>(y), t) * 2.0 * s / n;
  }
  CHECK(m1 == Approx(m0).epsilon(1e-12));
}
