// ExplicitRungeKutta::step_local against step(): for a right-hand side whose rates of each unknown depend on that
// unknown only, the block-by-block step must give the same bits (each unknown sees the same operations in the
// same order), for every tableau of the catalogue, blocks that do not divide the state, on 1 and 2 threads, with
// a change of the new values per block (`finish`) equal to the same change after the whole step.
#include <omp.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <vector>

#include "core/butcher_tableau.hpp"
#include "core/time_integrator.hpp"

using namespace masslab::core;

namespace {

double rate(double t, double y) { return std::sin(3 * y) * (1 + t) + 0.25; }

// y mod 1 in [0, 1): a change of the new values like a periodic wrap.
double wrap(double y) { return y - std::floor(y); }

}  // namespace

TEST_CASE("The block-by-block Runge-Kutta step of a local right-hand side gives step()'s bits",
          "[unit][runge_kutta]") {
  const int threads = omp_get_max_threads();
  for (const long n : {10007L, 40009L})  // below and above the size from which blocks run on threads
    for (const auto& name : butcher_tableau_names()) {
      INFO(name << ", " << n << " unknowns");
      const ButcherTableau& tableau = butcher_tableau(name);
      std::vector<double> y0(n);
      for (long m = 0; m < n; ++m) y0[m] = 0.3 + 0.7 * std::sin(0.01 * m);
      auto whole = [](double t, std::span<const double> y, std::span<double> dydt) {
        for (std::size_t m = 0; m < y.size(); ++m) dydt[m] = rate(t, y[m]);
      };
      auto local = [](double t, long, std::span<const double> y, std::span<double> dydt) {
        for (std::size_t m = 0; m < y.size(); ++m) dydt[m] = rate(t, y[m]);
      };
      ExplicitRungeKutta plain(tableau, whole, n);
      std::vector<double> a = y0;
      for (int step = 0; step < 5; ++step) {
        plain.step(a, 0.1 * step, 0.1);
        for (double& v : a) v = wrap(v);
      }
      for (const int t : {1, 2}) {
        omp_set_num_threads(t);
        ExplicitRungeKutta blocks(tableau, whole, n);
        std::vector<double> b = y0;
        for (int step = 0; step < 5; ++step)
          blocks.step_local(b, 0.1 * step, 0.1, local, 96, true, [](long, std::span<double> y) {
            for (double& v : y) v = wrap(v);
          });
        CHECK(std::memcmp(a.data(), b.data(), sizeof(double) * n) == 0);
        CHECK(blocks.carried_rounding() == plain.carried_rounding());
        CHECK(blocks.rhs_evaluations() == plain.rhs_evaluations());
      }
      omp_set_num_threads(threads);
    }
}

TEST_CASE("A local step of a leading part leaves the trailing unknowns of rate 0 as step() does",
          "[unit][runge_kutta]") {
  // 3000 unknowns with rates, then 500 that start at 0 with rate 0 (SPH's ln J under a volume-keeping field).
  constexpr long kMoving = 3000, kAll = 3500;
  auto whole = [](double t, std::span<const double> y, std::span<double> dydt) {
    for (std::size_t m = 0; m < y.size(); ++m) dydt[m] = m < kMoving ? rate(t, y[m]) : 0.0;
  };
  auto local = [](double t, long, std::span<const double> y, std::span<double> dydt) {
    for (std::size_t m = 0; m < y.size(); ++m) dydt[m] = rate(t, y[m]);
  };
  for (const auto& name : {"rk4", "ssprk3", "dormand-prince"}) {
    INFO(name);
    ExplicitRungeKutta plain(butcher_tableau(name), whole, kAll), part(butcher_tableau(name), whole, kAll);
    std::vector<double> a(kAll, 0.0);
    for (long m = 0; m < kMoving; ++m) a[m] = 0.5 + 0.4 * std::cos(0.02 * m);
    std::vector<double> b = a;
    for (int step = 0; step < 4; ++step) {
      plain.step(a, 0.2 * step, 0.2);
      part.step_local(std::span<double>(b).first(kMoving), 0.2 * step, 0.2, local, 128, false);
    }
    CHECK(std::memcmp(a.data(), b.data(), sizeof(double) * kAll) == 0);
    CHECK(part.carried_rounding() == plain.carried_rounding());
  }
}

TEST_CASE("Several local steps in one pass give the bits of one local step at a time",
          "[unit][runge_kutta]") {
  // Blocks that take every step of a pass before the next block starts: steps of unequal sizes (a plan's
  // shorter last step), a wrap after each, on 1 and 2 threads; rates that ignore y (LocalRates::kNoState: no
  // stage states are formed) and rates that are the same in every block (kSameEveryBlock: one evaluation and
  // one increment for all blocks; period 3, which divides the block of 96; n leaves a short last block)
  // against step() of the same rates.
  const int threads = omp_get_max_threads();
  constexpr long n = 40009;
  std::vector<double> y0(n);
  for (long m = 0; m < n; ++m) y0[m] = 0.3 + 0.7 * std::sin(0.01 * m);
  const std::vector<LocalStep> pass{{0.0, 0.1}, {0.1, 0.1}, {0.2, 0.1}, {0.3, 0.1}, {0.4, 0.03}, {0.43, 0.1}};
  auto local = [](double t, long, std::span<const double> y, std::span<double> dydt) {
    for (std::size_t m = 0; m < y.size(); ++m) dydt[m] = rate(t, y[m]);
  };
  auto unwrapped = [](long, std::span<double> y) {
    for (double& v : y) v = wrap(v);
  };
  auto steady = [](double t, long lo, std::span<const double> y, std::span<double> dydt) {
    for (std::size_t m = 0; m < y.size(); ++m)
      dydt[m] = std::cos(5 * t) + 0.001 * static_cast<double>((lo + m) % 7);
  };
  auto steady_whole = [](double t, std::span<const double> y, std::span<double> dydt) {
    for (std::size_t m = 0; m < y.size(); ++m) dydt[m] = std::cos(5 * t) + 0.001 * static_cast<double>(m % 7);
  };
  auto uniform = [](double t, long, std::span<const double> y, std::span<double> dydt) {
    for (std::size_t m = 0; m < y.size(); ++m)
      dydt[m] = std::cos(5 * t) * (1.0 + 0.25 * static_cast<double>(m % 3));
  };
  auto uniform_whole = [](double t, std::span<const double> y, std::span<double> dydt) {
    for (std::size_t m = 0; m < y.size(); ++m)
      dydt[m] = std::cos(5 * t) * (1.0 + 0.25 * static_cast<double>(m % 3));
  };
  for (const auto& name : butcher_tableau_names()) {
    INFO(name);
    const ButcherTableau& tableau = butcher_tableau(name);
    ExplicitRungeKutta one(tableau, steady_whole, n), plain(tableau, steady_whole, n);
    std::vector<double> a = y0, c = y0;
    for (const auto& [t, dt] : pass) {
      one.step_local(a, t, dt, local, 96, true, unwrapped);
      plain.step(c, t, dt);
    }
    for (const int th : {1, 2}) {
      omp_set_num_threads(th);
      ExplicitRungeKutta passes(tableau, steady_whole, n), light(tableau, steady_whole, n);
      std::vector<double> b = y0, d = y0;
      passes.steps_local(b, std::span<const LocalStep>(pass).first(2), local, 96, true, unwrapped);
      passes.steps_local(b, std::span<const LocalStep>(pass).subspan(2), local, 96, true, unwrapped);
      CHECK(std::memcmp(a.data(), b.data(), sizeof(double) * n) == 0);
      CHECK(passes.carried_rounding() == one.carried_rounding());
      CHECK(passes.rhs_evaluations() == one.rhs_evaluations());
      light.steps_local(d, pass, steady, 96, true, {}, LocalRates::kNoState);
      CHECK(std::memcmp(c.data(), d.data(), sizeof(double) * n) == 0);
      CHECK(light.carried_rounding() == plain.carried_rounding());
      ExplicitRungeKutta whole(tableau, uniform_whole, n), shared(tableau, uniform_whole, n);
      std::vector<double> e = y0, f = y0;
      for (const auto& [t, dt] : pass) {
        whole.step(e, t, dt);
        for (double& v : e) v = wrap(v);
      }
      shared.steps_local(f, std::span<const LocalStep>(pass).first(3), uniform, 96, true, unwrapped,
                         LocalRates::kSameEveryBlock);
      shared.steps_local(f, std::span<const LocalStep>(pass).subspan(3), uniform, 96, true, unwrapped,
                         LocalRates::kSameEveryBlock);
      CHECK(std::memcmp(e.data(), f.data(), sizeof(double) * n) == 0);
      CHECK(shared.carried_rounding() == whole.carried_rounding());
      CHECK(shared.rhs_evaluations() == whole.rhs_evaluations());
    }
    omp_set_num_threads(threads);
  }
}
