// masslab stability, measured against theory: the largest CFL number at which the FV solver's own step keeps
// the L2 norm of random data from growing lies within 5% of the von Neumann limit of the linear scheme; the
// limited schemes make no new extrema up to their TVD bound c_SSP / (1 + phi_max / 2) (Harten 1983; Gottlieb,
// Shu & Tadmor 2001) and do make some above it, within the scanned range; the command writes its files and
// refuses bad options with one line and exit 2.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "compare/gnuplot.hpp"
#include "compare/stability.hpp"
#include "core/butcher_tableau.hpp"
#include "fv/lax_wendroff.hpp"
#include "fv/stability_limit.hpp"
#include "tests/case_path.hpp"
#include "tests/masslab_command.hpp"

using namespace masslab;

namespace {

compare::FvStabilityRow study_row(const std::string& scheme, const std::string& integrator) {
  compare::StabilityOptions o;
  o.schemes = {scheme};
  o.integrators = {integrator};
  const auto s = compare::stability_study("test", o);
  REQUIRE(s.fv.size() == 1);
  return s.fv.front();
}


}  // namespace

TEST_CASE("Measured L2 stability limits of the linear schemes lie within 5% of the von Neumann limits",
          "[verification][stability]") {
  struct Pair {
    const char* scheme;
    const char* integrator;
  };
  // PPM: nonlinear, but its limit is its donor fallback's with RK4 and SSPRK3 (fv::scheme_linear_cfl_limit).
  for (const Pair p : {Pair{"donor", "euler"}, Pair{"plm-fromm", "ssprk2"}, Pair{"upwind5", "ssprk3"},
                       Pair{"upwind5", "rk4"}, Pair{"ppm", "ssprk3"}, Pair{"ppm", "rk4"}}) {
    INFO(p.scheme << " + " << p.integrator);
    const auto r = study_row(p.scheme, p.integrator);
    REQUIRE(r.linear_limit > 0.5);
    REQUIRE(r.l2_random.limit);
    REQUIRE_FALSE(r.l2_random.above_range);
    INFO("theory " << r.linear_limit << ", measured " << *r.l2_random.limit);
    CHECK(std::abs(*r.l2_random.limit / r.linear_limit - 1) < 0.05);
  }
}

TEST_CASE("Random data grows just above the linear limit and not just below it",
          "[verification][stability]") {
  const double nu = fv::linear_cfl_limit(fv::linear_counterpart("upwind5"), core::butcher_tableau("rk4"));
  CHECK(compare::l2_growth_per_step("upwind5", "rk4", 0.97 * nu, 200, 64, compare::InitialData::kRandom) <=
        compare::kGrowthTolerance);
  CHECK(compare::l2_growth_per_step("upwind5", "rk4", 1.05 * nu, 200, 64, compare::InitialData::kRandom) >
        compare::kGrowthTolerance);
}

TEST_CASE("Lax-Wendroff: the limit 1 from its amplification factor, measured within 5 percent, second order",
          "[verification][stability]") {
  // |G|^2 = 1 - nu^2 (1 - nu^2) (1 - cos theta)^2 (Lax & Wendroff 1960): stable exactly up to nu = 1.
  CHECK(std::abs(fv::lax_wendroff_cfl_limit() - 1.0) < 1e-5);
  compare::StabilityOptions o;
  o.schemes = {"donor"};
  o.integrators = {"euler"};
  const auto s = compare::stability_study("test", o);
  REQUIRE(s.one_step.size() == 1);
  const auto& lw = s.one_step.front();
  CHECK(lw.scheme == "lax-wendroff");
  REQUIRE(lw.l2_random.limit);
  INFO("measured " << *lw.l2_random.limit);
  CHECK(std::abs(*lw.l2_random.limit - 1.0) < 0.05);
  CHECK(compare::lax_wendroff_l2_growth_per_step(1.05, 200, 64, compare::InitialData::kRandom) >
        compare::kGrowthTolerance);
  // The step itself: one period of a sine at nu = 0.5 on 32 and 64 cells, the error falls by 4 (order 2).
  auto period_error = [](int cells) {
    std::vector<double> q(cells), flux;
    for (int i = 0; i < cells; ++i) q[i] = std::sin(2 * M_PI * (i + 0.5) / cells);
    for (int n = 0; n < 2 * cells; ++n) fv::lax_wendroff_step(q, 0.5, flux);
    double e = 0;
    for (int i = 0; i < cells; ++i) e = std::max(e, std::abs(q[i] - std::sin(2 * M_PI * (i + 0.5) / cells)));
    return e;
  };
  const double order = std::log2(period_error(32) / period_error(64));
  INFO("order " << order);
  CHECK(std::abs(order - 2.0) < 0.1);
}

TEST_CASE("Limited schemes make no new extrema below their TVD bound and some above it",
          "[verification][stability]") {
  for (const char* scheme : {"plm-minmod", "plm-mc", "plm-vanleer", "plm-superbee"})
    for (const char* integrator : {"euler", "ssprk2", "ssprk3"}) {
      INFO(scheme << " + " << integrator);
      const auto r = study_row(scheme, integrator);
      REQUIRE(r.tvd_bound > 0);
      REQUIRE(r.no_new_extrema);
      REQUIRE(r.no_new_extrema->limit);
      INFO("TVD bound " << r.tvd_bound << ", measured " << *r.no_new_extrema->limit);
      // The bisection brackets the limit to 1%: nothing new at the bound itself, the bracket ends above it.
      CHECK(*r.no_new_extrema->limit >= r.tvd_bound * (1 - compare::kBisectionTolerance));
      for (const auto data : {compare::InitialData::kSquare, compare::InitialData::kRandomPositive})
        CHECK_FALSE(compare::makes_new_extrema(scheme, integrator, r.tvd_bound, 200, 64, data));
      REQUIRE(r.no_new_extrema->first_failure.has_value());
      CHECK(*r.no_new_extrema->first_failure > r.tvd_bound);
    }
}

TEST_CASE("masslab stability prints the table, writes stability.md, .json and .png, refuses bad options",
          "[verification][stability]") {
  const auto dir =
      std::filesystem::temp_directory_path() / ("masslab_stability_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const auto out = dir / "out";
  const auto r = tests::masslab_command("stability " + tests::case_path("square_1d") +
                                 " --schemes donor,plm-mc --integrators euler" + " --out " + out.string(),
                             dir);
  INFO(r.out << r.err);
  REQUIRE(r.code == 0);
  // Donor with Euler: linear limit 1, measured 1 (bracket [1, 1.0063]); MC with Euler: TVD bound 1/2, extrema
  // kept up to it.
  CHECK(r.out.find("| donor | euler | 1.0000 | 1.0000 |") != std::string::npos);
  CHECK(r.out.find("| plm-mc | euler | 0.0000 |") != std::string::npos);
  CHECK(r.out.find("| 0.5000 | 0.5000 |") != std::string::npos);
  CHECK(std::filesystem::exists(out / "stability.md"));
  CHECK(std::filesystem::exists(out / "stability.json"));
  if (masslab::compare::gnuplot_available()) CHECK(std::filesystem::exists(out / "stability.png"));
  for (const char* bad :
       {"--cfl 2:1:0.1", "--cfl 0.1:1", "--steps 2", "--schemes nope", "--integrators nope"}) {
    INFO(bad);
    const auto b = tests::masslab_command(
        "stability " + tests::case_path("square_1d") + " " + bad + " --out " + (dir / "bad").string(), dir);
    CHECK(b.code == 2);
    CHECK(std::count(b.err.begin(), b.err.end(), '\n') == 1);
    CHECK(b.err.find(std::string(bad).substr(0, std::string(bad).find(' '))) != std::string::npos);
    CHECK_FALSE(std::filesystem::exists(dir / "bad"));
  }
  std::filesystem::remove_all(dir);
}
