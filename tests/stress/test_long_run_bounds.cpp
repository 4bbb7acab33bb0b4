// Long runs of the FV solver (issue 9, item 5): the TVD schemes below their TVD bound c_SSP / (1 + phi_max/2)
// (Harten 1983; Gottlieb, Shu & Tadmor 2001) make no new extrema beyond 1e-12 over 100 periods of square_1d
// and jiang_shu_1d and 10 revolutions of zalesak_2d, checked after every step; PPM and WENO, which promise no
// such bound, overshoot by a finite amount, held below the measured figure with a margin; and every scheme is
// still finite after 1e5 steps on a small grid.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "core/case.hpp"
#include "fv/fv_solver.hpp"
#include "fv/stability_limit.hpp"
#include "tests/case_path.hpp"

using namespace masslab;

namespace {

constexpr double kNewExtremum = 1e-12;

struct Bounds {
  double overshoot = 0;   // largest max q^n - max q^0 over all steps
  double undershoot = 0;  // largest min q^0 - min q^n over all steps
  long steps = 0;
  bool finite = true;
};

template <int D>
Bounds run_bounds(const std::string& name, const std::vector<std::string>& sets) {
  const auto c = tests::load<D>(name, sets);
  fv::FvSolver<D>* solver = nullptr;
  Bounds b;
  double hi = 0, lo = 0;
  fv::FvRunOptions options;
  options.on_step = [&](double) {
    for (double v : solver->density()) {
      b.finite = b.finite && std::isfinite(v);
      b.overshoot = std::max(b.overshoot, v - hi);
      b.undershoot = std::max(b.undershoot, lo - v);
    }
  };
  fv::FvSolver<D> s(c, options);
  solver = &s;
  const auto q0 = s.density();
  hi = *std::max_element(q0.begin(), q0.end());
  lo = *std::min_element(q0.begin(), q0.end());
  s.advance_to(c.t_end);
  b.steps = s.steps();
  return b;
}

const char* const kTvdSchemes[] = {"plm-minmod", "plm-mc", "plm-vanleer", "plm-superbee"};

}  // namespace

TEST_CASE("TVD schemes below their TVD bound make no new extrema over 100 periods in 1D",
          "[stress][bounds]") {
  // square_1d and jiang_shu_1d: period 2 on [-1, 1] at u = 1, 100 cells, CFL 0.45 (below 1/2 for SSPRK3).
  for (const char* c : {"square_1d", "jiang_shu_1d"})
    for (const char* scheme : kTvdSchemes) {
      INFO(c << " " << scheme);
      const double cfl = 0.45;
      REQUIRE(cfl <= fv::tvd_cfl_limit(scheme, core::butcher_tableau("ssprk3")));
      const auto b = run_bounds<1>(c, {"fv.cells=[100]", std::string("fv.scheme=\"") + scheme + "\"",
                                       "fv.integrator=\"ssprk3\"", "fv.cfl=0.45", "t_end=200"});
      INFO("steps " << b.steps << ", overshoot " << b.overshoot << ", undershoot " << b.undershoot);
      CHECK(b.steps >= 200 / (0.45 * 0.02) * (1 - 1e-9));  // t_end / dt, dx = 2 / 100
      CHECK(b.finite);
      CHECK(b.overshoot <= kNewExtremum);
      CHECK(b.undershoot <= kNewExtremum);
    }
}

TEST_CASE("TVD schemes below their TVD bound make no new extrema over 10 revolutions of Zalesak's disk",
          "[stress][bounds]") {
  for (const char* scheme : kTvdSchemes) {
    INFO(scheme);
    const auto b = run_bounds<2>(
        "zalesak_2d", {"fv.cells=[32,32]", std::string("fv.scheme=\"") + scheme + "\"",
                       "fv.integrator=\"ssprk3\"", "fv.cfl=0.45", "t_end=10", "output.snapshots=[0.0]"});
    INFO("steps " << b.steps << ", overshoot " << b.overshoot << ", undershoot " << b.undershoot);
    CHECK(b.finite);
    CHECK(b.overshoot <= kNewExtremum);
    CHECK(b.undershoot <= kNewExtremum);
  }
}

TEST_CASE("Schemes without a bound overshoot by a bounded amount over 100 periods in 1D",
          "[stress][bounds]") {
  // PPM, WENO and the linear schemes promise no bound: the overshoot and undershoot measured on 2026-12-16
  // (100 cells, SSPRK3, CFL 0.4, 100 periods), held here below 1.5 times that; all must be finite.
  // PPM's extremum test on square_1d's plateaus turns on the last bits of the data: its overshoot or
  // undershoot was 2e-12 or 1e-5 to 2.7e-5 depending on the square's height (0.7, 0.9, 1, 1.3) and on whether
  // the update is compensated, so its row holds the largest of those eight runs.
  struct Row {
    const char* c;
    const char* scheme;
    double measured_over, measured_under;
  };
  for (const Row row :
       {Row{"square_1d", "ppm", 2.73e-5, 2.73e-5}, Row{"square_1d", "weno5js", 9.13e-4, 9.13e-4},
        Row{"square_1d", "weno5z", 4.16e-8, 4.16e-8}, Row{"square_1d", "plm-fromm", 0.216, 0.216},
        Row{"square_1d", "upwind5", 0.173, 0.173}, Row{"jiang_shu_1d", "ppm", 0.0121, 4.84e-4},
        Row{"jiang_shu_1d", "weno5js", 0.0432, 0.0421}, Row{"jiang_shu_1d", "weno5z", 0.0792, 0.0836},
        Row{"jiang_shu_1d", "plm-fromm", 0.109, 0.203}, Row{"jiang_shu_1d", "upwind5", 0.173, 0.173}}) {
    INFO(row.c << " " << row.scheme);
    const auto b = run_bounds<1>(row.c, {"fv.cells=[100]", std::string("fv.scheme=\"") + row.scheme + "\"",
                                         "fv.integrator=\"ssprk3\"", "fv.cfl=0.4", "t_end=200"});
    INFO("overshoot " << b.overshoot << ", undershoot " << b.undershoot);
    CHECK(b.finite);
    CHECK(std::isfinite(b.overshoot));
    CHECK(std::isfinite(b.undershoot));
    CHECK(b.overshoot <= 1.5 * row.measured_over + kNewExtremum);
    CHECK(b.undershoot <= 1.5 * row.measured_under + kNewExtremum);
  }
}

TEST_CASE("Every scheme is finite and conserves mass after 1e5 steps on a 16-cell grid", "[stress][bounds]") {
  // square_1d on 16 cells: dx = 1/8, CFL 0.4 with SSPRK3, dt = 0.05, t_end = 5000: 1e5 steps.
  for (const auto& scheme : fv::scheme_names()) {
    INFO(scheme);
    const auto c = tests::load<1>("square_1d", {"fv.cells=[16]", "fv.scheme=\"" + scheme + "\"",
                                                "fv.integrator=\"ssprk3\"", "fv.cfl=0.4", "t_end=5000"});
    fv::FvSolver<1> s(c);
    const double m0 = s.mass();
    s.advance_to(c.t_end);
    CHECK(s.steps() >= 100000);
    for (double v : s.density()) CHECK(std::isfinite(v));
    CHECK(std::abs(s.mass() - m0) <= 1e-11 * std::abs(m0));
  }
}
