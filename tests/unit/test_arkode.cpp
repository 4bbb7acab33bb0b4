// The ARKODE adapter against the native Runge-Kutta step (DESIGN.md section 10: the same tableau must give
// the same step to rounding), adaptive ARKODE against a converged native answer, and make_time_integrator's
// names. Test system: periodic first-order upwind advection with speed u(t) = 1 + 0.5 sin t plus a logistic
// term.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/arkode_integrator.hpp"
#include "core/butcher_tableau.hpp"
#include "core/make_time_integrator.hpp"
#include "core/time_integrator.hpp"

namespace {

using masslab::core::ArkodeIntegrator;
using masslab::core::butcher_tableau;
using masslab::core::ExplicitRungeKutta;
using masslab::core::RhsFunction;

constexpr std::size_t kCells = 50;

// dy_i/dt = -u(t) (y_i - y_{i-1}) / dx + 0.5 y_i (1 - y_i): nonlinear and non-autonomous, so a wrong stage
// time or a wrongly reused stage shows up.
void advection_rhs(double t, std::span<const double> y, std::span<double> dydt) {
  const std::size_t n = y.size();
  const double dx = 1.0 / static_cast<double>(n);
  const double u = 1.0 + 0.5 * std::sin(t);
  for (std::size_t i = 0; i < n; ++i) {
    const double left = y[(i + n - 1) % n];
    dydt[i] = -u * (y[i] - left) / dx + 0.5 * y[i] * (1.0 - y[i]);
  }
}

std::vector<double> initial_state() {
  std::vector<double> y(kCells);
  for (std::size_t i = 0; i < kCells; ++i) {
    const double x = (static_cast<double>(i) + 0.5) / static_cast<double>(kCells);
    y[i] = 0.5 + 0.3 * std::sin(2 * std::numbers::pi * x) + 0.1 * std::cos(4 * std::numbers::pi * x);
  }
  return y;
}

double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

double max_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

std::vector<double> native_solution(const std::string& tableau, double t0, double t1, long steps) {
  ExplicitRungeKutta rk(butcher_tableau(tableau), advection_rhs, kCells);
  std::vector<double> y = initial_state();
  const double dt = (t1 - t0) / static_cast<double>(steps);
  for (long n = 0; n < steps; ++n) rk.step(y, t0 + static_cast<double>(n) * dt, dt);
  return y;
}

}  // namespace

TEST_CASE("Every tableau given to ARKODE matches the native Runge-Kutta step to 1e-13", "[arkode]") {
  for (const std::string& name : masslab::core::butcher_tableau_names()) {
    const auto& tableau = butcher_tableau(name);
    ExplicitRungeKutta native(tableau, advection_rhs, kCells);
    auto arkode = ArkodeIntegrator::fixed_step(tableau, advection_rhs, kCells);
    std::vector<double> y_native = initial_state(), y_arkode = initial_state();
    // Start away from t = 0 and change dt twice (up, then down), at CFL u dt / dx <= 0.53.
    // Halfway, the caller changes y between steps (as a filter would): ARKODE must restart from the new
    // state.
    double t = 0.3;
    for (int n = 0; n < 20; ++n) {
      const double dt = n < 8 ? 0.004 : (n < 14 ? 0.007 : 0.005);
      if (n == 10)
        for (std::size_t i = 0; i < kCells; ++i) y_native[i] = y_arkode[i] = 0.999 * y_native[i];
      native.step(y_native, t, dt);
      arkode->step(y_arkode, t, dt);
      t += dt;
    }
    const double difference = max_difference(y_native, y_arkode);
    const double scale = max_abs(y_native);
    CAPTURE(name, difference, scale, native.rhs_evaluations(), arkode->rhs_evaluations());
    REQUIRE(scale > 0.5);
    REQUIRE(scale < 1.5);
    // Same tableau, same arithmetic up to the order of summation: rounding only (~1e-16 per step).
    CHECK(difference <= 1e-13 * scale);
    // One f per stage, as the native step, plus one f(t, y) that ARKStep 6.4.1 spends at each (re)start
    // (ARKStepReset: here at the first step and after the change of y) without reusing it as the first stage.
    CHECK(arkode->rhs_evaluations() == native.rhs_evaluations() + 2);
  }
}

TEST_CASE("Adaptive ARKODE at rtol 1e-10 agrees with a small-step native SSPRK3 answer", "[arkode]") {
  // Reference: SSPRK3 with dt = 1e-5. Doubling dt changes it by 5.6e-13 (measured), so for a third-order
  // method its own error is about 5.6e-13 / (2^3 - 1) ~ 1e-13, a thousandth of the tolerance tested below.
  const std::vector<double> reference = native_solution("ssprk3", 0.0, 1.0, 100000);
  const std::vector<double> coarse = native_solution("ssprk3", 0.0, 1.0, 50000);
  const double self_convergence = max_difference(reference, coarse);
  CAPTURE(self_convergence);
  REQUIRE(self_convergence < 1e-12);
  const double scale = max_abs(reference);

  const double rtol = 1e-10, atol = 1e-12;
  for (const std::string table : {"bogacki-shampine", "dormand-prince"}) {
    auto arkode = ArkodeIntegrator::adaptive_step(butcher_tableau(table), advection_rhs, kCells, rtol, atol);
    REQUIRE(arkode->adaptive());
    std::vector<double> y = initial_state();
    const long steps = arkode->evolve(y, 0.0, 1.0);
    const double difference = max_difference(y, reference);
    CAPTURE(table, steps, arkode->rhs_evaluations(), difference, scale);
    CHECK(steps > 0);
    // rtol bounds the local error per step, not the global error, which accumulates over the steps; measured
    // here: 4.1 rtol max|y| for Bogacki-Shampine (6303 steps), 0.45 for Dormand-Prince (321 steps). 10 rtol
    // max|y| leaves a margin of 2.4 over the worse of the two.
    CHECK(difference <= 10 * rtol * scale);

    // A second run from the same start on the same integrator repeats the first one exactly.
    std::vector<double> y_again = initial_state();
    CHECK(arkode->evolve(y_again, 0.0, 1.0) == steps);
    CHECK(max_difference(y_again, y) == 0.0);

    // Two calls that continue each other reach the same answer to the same tolerance.
    std::vector<double> y_split = initial_state();
    const long first = arkode->evolve(y_split, 0.0, 0.5);
    const long second = arkode->evolve(y_split, 0.5, 1.0);
    CAPTURE(first, second, max_difference(y_split, reference));
    CHECK(max_difference(y_split, reference) <= 10 * rtol * scale);
  }
}

TEST_CASE("ARKODE reports misuse and passes an exception from the right-hand side through unchanged",
          "[arkode]") {
  auto fixed = ArkodeIntegrator::fixed_step(butcher_tableau("rk4"), advection_rhs, kCells);
  auto adaptive =
      ArkodeIntegrator::adaptive_step(butcher_tableau("dormand-prince"), advection_rhs, kCells, 1e-8, 1e-12);
  std::vector<double> y = initial_state();
  CHECK_FALSE(fixed->adaptive());
  CHECK_THROWS_AS(fixed->evolve(y, 0.0, 1.0), std::logic_error);
  CHECK_THROWS_AS(adaptive->step(y, 0.0, 0.01), std::logic_error);
  std::vector<double> wrong_size(kCells + 1, 0.0);
  CHECK_THROWS_AS(fixed->step(wrong_size, 0.0, 0.01), std::invalid_argument);
  CHECK_THROWS_AS(ArkodeIntegrator::adaptive_step(butcher_tableau("rk4"), advection_rhs, kCells, 1e-6, 1e-10),
                  std::invalid_argument);

  struct RhsFailure : std::runtime_error {
    using std::runtime_error::runtime_error;
  };
  const RhsFunction failing = [](double t, std::span<const double> yy, std::span<double> dydt) {
    if (t > 0.05) throw RhsFailure("rhs failed on purpose");
    advection_rhs(t, yy, dydt);
  };
  auto doomed =
      ArkodeIntegrator::adaptive_step(butcher_tableau("bogacki-shampine"), failing, kCells, 1e-8, 1e-12);
  CHECK_THROWS_AS(doomed->evolve(y, 0.0, 1.0), RhsFailure);
  // A failure inside SUNDIALS becomes an exception naming the function and the flag. A right-hand side that
  // is NaN past t = 0.05 once made ARKODE 6.4.1 creep up to t = 0.05 and then take steps with t + h == t
  // until the step limit (minutes); the adapter stops at the first such warning.
  const RhsFunction blows_up = [](double t, std::span<const double> yy, std::span<double> dydt) {
    advection_rhs(t, yy, dydt);
    if (t > 0.05) dydt[0] = std::nan("");
  };
  auto failing_arkode =
      ArkodeIntegrator::adaptive_step(butcher_tableau("bogacki-shampine"), blows_up, kCells, 1e-8, 1e-12);
  std::vector<double> y3 = initial_state();
  CHECK_THROWS_WITH(failing_arkode->evolve(y3, 0.0, 1.0),
                    Catch::Contains("ARKStepEvolve failed with flag") && Catch::Contains("t = 0.05"));
  CHECK(failing_arkode->rhs_evaluations() < 100000);

  // The integrator stays usable after the failure.
  std::vector<double> y2 = initial_state();
  auto fine = ArkodeIntegrator::fixed_step(butcher_tableau("ssprk3"), failing, kCells);
  CHECK_NOTHROW(fine->step(y2, 0.0, 0.01));
  CHECK_THROWS_AS(fine->step(y2, 0.06, 0.01), RhsFailure);
  CHECK_NOTHROW(fine->step(y2, 0.0, 0.01));
}

TEST_CASE("make_time_integrator rejects an unknown name and a non-embedded arkode table", "[arkode]") {
  using masslab::core::IntegratorOptions;
  using masslab::core::make_time_integrator;
  for (const std::string name : {"euler", "ssprk2", "ssprk3", "rk4"}) {
    auto integrator = make_time_integrator(name, advection_rhs, kCells, {});
    CHECK_FALSE(integrator->adaptive());
    CHECK(integrator->name() == name);
  }
  auto arkode = make_time_integrator("arkode", advection_rhs, kCells, {});
  CHECK(arkode->adaptive());
  CHECK(arkode->name() == "arkode(bogacki-shampine)");

  CHECK_THROWS_WITH(make_time_integrator("rk45", advection_rhs, kCells, {}),
                    Catch::Contains("rk45") && Catch::Contains("euler, ssprk2, ssprk3, rk4, arkode"));
  CHECK_THROWS_AS(make_time_integrator("rk45", advection_rhs, kCells, {}), std::invalid_argument);

  IntegratorOptions no_embedding;
  no_embedding.arkode_table = "ssprk3";
  CHECK_THROWS_AS(make_time_integrator("arkode", advection_rhs, kCells, no_embedding), std::invalid_argument);
  CHECK_THROWS_WITH(make_time_integrator("arkode", advection_rhs, kCells, no_embedding),
                    Catch::Contains("ssprk3"));

  IntegratorOptions unknown_table;
  unknown_table.arkode_table = "verner";
  CHECK_THROWS_AS(make_time_integrator("arkode", advection_rhs, kCells, unknown_table),
                  std::invalid_argument);
}
