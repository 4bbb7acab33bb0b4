// Orders of accuracy and mass drift of the strong-form solver (fv/strong_solver.hpp) on the compressible sine
// flow of ../shared/reference/fv_1d.md section D (rho0 = 1 + 0.5 sin(2 pi x), u = 2 + sin(2 pi x), t = T =
// 1/sqrt(3) where rho(T) = rho0; SSPRK3, CFL 0.4 on max u = 3) and on the inflow/outflow expansion_1d.
// Errors are point-value L1 = sum |rho_i - rho(x_i, T)| V_i / |Omega|, computed here from samples().
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "core/case.hpp"
#include "fv/strong_solver.hpp"
#include "tests/case_path.hpp"

using namespace masslab;
using masslab::tests::load;

namespace {

struct Level {
  int n;
  double L1, drift, balance;  // drift (M(T) - M(0)) / M(0); balance (M(T) + outflow - M(0)) / M(0)
};

std::vector<Level> converge(const std::string& name, const std::vector<std::string>& sets,
                            const std::vector<int>& ns) {
  const auto c = load(name, sets);
  std::vector<Level> out;
  for (int n : ns) {
    core::SolverOptions o;
    o.resolution = n;
    fv::StrongSolver<1> s(c, o);
    const double m0 = s.mass();
    s.advance_to(c.t_end);
    const auto smp = s.samples();
    double e = 0, v = 0;
    for (std::size_t i = 0; i < smp.values.size(); ++i) {
      e += std::abs(smp.values[i] - c.exact(smp.positions[i], c.t_end)) * smp.volumes[i];
      v += smp.volumes[i];
    }
    out.push_back({n, e / v, (s.mass() - m0) / m0, (s.mass() + s.outflow() - m0) / m0});
  }
  return out;
}

double order(const Level& a, const Level& b) {
  return std::log(a.L1 / b.L1) / std::log(double(b.n) / a.n);
}
double last_order(const std::vector<Level>& t) {
  return order(t[t.size() - 2], t.back());
}

std::vector<std::string> sets(const std::string& form, const std::string& difference,
                              const std::vector<std::string>& more = {}) {
  std::vector<std::string> s{"strong.form=" + form, "strong.difference=" + difference};
  s.insert(s.end(), more.begin(), more.end());
  return s;
}

// [D] fv_1d.md section D, strong-form rows (an independent implementation): L1 at N = 32, 128, 1024, the last
// L1 order and mass(T) - mass(0) at 1024 (M(0) = 1). Tolerances: 3 % on errors and drift (the table's
// digits), 0.05 on orders (quoted to two decimals).
constexpr double kUpwindL1[3] = {3.93e-1, 1.54e-1, 2.48e-2}, kUpwindOrder = 0.94, kUpwindDrift = 3.0e-3;
constexpr double kCentral2L1[3] = {4.90e-1, 9.68e-3, 1.49e-4}, kCentral2Order = 2.00;
constexpr double kCentral2Drift = 1e-12;  // [D] -1.3e-13: round-off; ours is below 1e-12 at every level
constexpr double kErrorTolerance = 0.03, kOrderTolerance = 0.05;

}  // namespace

TEST_CASE("Strong form, advective u rho_x + rho u_x: reference table D (upwind and central-2 rows)",
          "[strong][verification]") {
  // Table D's strong form takes div u analytically (the default, strong.divergence = "analytic"): the
  // discrete divergence gives 4.25e-1 at N = 32 and a drift of +6.0e-3 at 1024 for upwind, 4.80e-1 at 32 for
  // central-2.
  const auto up = converge("compressible_sine_1d", sets("advective", "upwind1"), {32, 128, 512, 1024});
  CHECK(up[0].L1 == Approx(kUpwindL1[0]).epsilon(kErrorTolerance));
  CHECK(up[1].L1 == Approx(kUpwindL1[1]).epsilon(kErrorTolerance));
  CHECK(up[3].L1 == Approx(kUpwindL1[2]).epsilon(kErrorTolerance));
  CHECK(last_order(up) == Approx(kUpwindOrder).margin(kOrderTolerance));
  CHECK(up[3].drift == Approx(kUpwindDrift).epsilon(kErrorTolerance));  // mass grows by O(dx)

  const auto c2 = converge("compressible_sine_1d", sets("advective", "central2"), {32, 128, 512, 1024});
  CHECK(c2[0].L1 == Approx(kCentral2L1[0]).epsilon(kErrorTolerance));
  CHECK(c2[1].L1 == Approx(kCentral2L1[1]).epsilon(kErrorTolerance));
  CHECK(c2[3].L1 == Approx(kCentral2L1[2]).epsilon(kErrorTolerance));
  CHECK(last_order(c2) == Approx(kCentral2Order).margin(kOrderTolerance));
  CHECK(std::abs(c2[3].drift) <= kCentral2Drift);
}

TEST_CASE("Strong form: design orders of every difference, advective and conservative",
          "[strong][verification]") {
  // Design orders, in the smooth range where they are asymptotic (measured last orders: upwind1 0.94 and
  // 0.97, upwind3 3.00, central2 2.00, central4 3.99; SSPRK3 at CFL 0.4, whose time error stays below the
  // space error of central4 up to N = 512).
  struct Row {
    const char* difference;
    std::vector<int> levels;
    double min_order;
  };
  for (const char* form : {"advective", "conservative"})
    for (const Row& row : {Row{"upwind1", {512, 1024, 2048}, 0.9}, Row{"upwind3", {128, 256, 512}, 2.8},
                           Row{"central2", {128, 256, 512}, 1.9}, Row{"central4", {128, 256, 512}, 3.8}}) {
      INFO(form << " " << row.difference);
      const auto t = converge("compressible_sine_1d", sets(form, row.difference), row.levels);
      for (std::size_t k = 1; k < t.size(); ++k) {
        INFO("N = " << t[k].n << ", L1 = " << t[k].L1);
        CHECK(order(t[k - 1], t[k]) >= row.min_order);
        CHECK(order(t[k - 1], t[k]) <= row.min_order + 0.4);  // not suspiciously better either
      }
      // [task] conservative form: telescoping fluxes, mass to round-off on the periodic grid.
      if (std::string(form) == "conservative")
        for (const auto& l : t) CHECK(std::abs(l.drift) <= 1e-12);
    }
}

TEST_CASE(
    "Strong form: the advective upwind mass drift is O(dx), the conservative and product-rule forms keep "
    "mass",
    "[strong][verification]") {
  // [task] |M(T) - M(0)| / M(0) >= 1e-4 at N = 128 and falling at order about 1 (measured 2.41e-2, 1.20e-2,
  // 5.98e-3: order 1.00).
  const auto up = converge("compressible_sine_1d", sets("advective", "upwind1"), {128, 256, 512});
  CHECK(std::abs(up[0].drift) >= 1e-4);
  for (std::size_t k = 1; k < up.size(); ++k) {
    const double p = std::log2(up[k - 1].drift / up[k].drift);
    INFO("drift " << up[k - 1].drift << " -> " << up[k].drift);
    CHECK(p >= 0.8);
    CHECK(p <= 1.2);
  }
  // Conservative central-2: the flux differences telescope (measured |drift| <= 2.2e-16).
  for (const auto& l : converge("compressible_sine_1d", sets("conservative", "central2"), {128, 256, 512}))
    CHECK(std::abs(l.drift) <= 1e-12);
  // Advective central-2 with div u by the same difference: u_i (rho_{i+1} - rho_{i-1}) + rho_i (u_{i+1} -
  // u_{i-1}) sums to zero over a periodic grid (the discrete product rule telescopes); with upwinding it does
  // not.
  for (const auto& l : converge("compressible_sine_1d",
                                sets("advective", "central2", {"strong.divergence=discrete"}), {128, 256}))
    CHECK(std::abs(l.drift) <= 1e-12);
  const auto up_discrete =
      converge("compressible_sine_1d", sets("advective", "upwind1", {"strong.divergence=discrete"}), {512});
  CHECK(up_discrete[0].drift >= 1e-3);  // measured 1.20e-2: twice the analytic-divergence drift
}

TEST_CASE("Strong form with exact inflow and extrapolated outflow keeps the design orders (expansion_1d)",
          "[strong][verification]") {
  // Design orders (no published table for this case); measured last orders 0.96, 3.00, 2.00, 4.00 (central4
  // with RK4: SSPRK3's time error shows at N = 800, order 3.77).
  struct Row {
    const char* difference;
    std::vector<int> levels;
    double min_order;
    const char* integrator;
  };
  for (const char* form : {"advective", "conservative"})
    for (const Row& row :
         {Row{"upwind1", {400, 800}, 0.9, "ssprk3"}, Row{"upwind3", {200, 400}, 2.8, "ssprk3"},
          Row{"central2", {200, 400}, 1.9, "ssprk3"}, Row{"central4", {200, 400}, 3.8, "rk4"}}) {
      INFO(form << " " << row.difference);
      const auto t = converge(
          "expansion_1d", sets(form, row.difference, {std::string("strong.integrator=") + row.integrator}),
          row.levels);
      CHECK(last_order(t) >= row.min_order);
      // Conservative form: what left through the boundary plus what stayed is the initial mass (round-off);
      // a third of the mass leaves by t = 0.5.
      if (std::string(form) == "conservative")
        for (const auto& l : t) {
          CHECK(std::abs(l.balance) <= 1e-13);
          CHECK(l.drift < -0.2);
        }
    }
}
