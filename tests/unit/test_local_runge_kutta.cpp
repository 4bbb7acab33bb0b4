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
