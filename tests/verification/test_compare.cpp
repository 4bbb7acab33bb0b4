// The comparison layer (issue 8, acceptance 1): masslab compare on compressible_sine_1d writes one
// summary.json with fv, strong and sph entries; the weak form conserves mass to round-off, the advective
// strong form with upwinding drifts at O(dx), the conservative strong form telescopes.
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "compare/gnuplot.hpp"
#include "compare/measure.hpp"
#include "tests/case_path.hpp"

using namespace masslab;

namespace {

double drift(const std::string& solver, const std::vector<std::string>& sets) {
  return compare::run_solver(solver, tests::load<1>("compressible_sine_1d", sets)).mass_drift;
}

}  // namespace

TEST_CASE("compare on compressible_sine_1d writes fv, strong and sph side by side, with the pictures",
          "[verification][compare]") {
  const auto dir = std::filesystem::temp_directory_path() / ("masslab_compare_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const std::string cmd = std::string(MASSLAB_EXECUTABLE) + " compare " +
                          tests::case_path("compressible_sine_1d") + " --out " + dir.string() +
                          " > /dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);
  std::ifstream in(dir / "summary.json");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string json = ss.str();
  for (const char* key : {"\"fv\":", "\"strong\":", "\"sph\":", "\"reference\":", "\"native\":",
                          "\"mass_drift\":", "\"history_s\":"})
    CHECK_THAT(json, Catch::Contains(key));
  std::ifstream mass(dir / "mass.csv");
  int rows = 0;
  for (std::string line; std::getline(mass, line);) rows += line.rfind("0", 0) == 0 || std::isdigit(line[0]);
  CHECK(rows >= 3 * 200);  // a history per solver, not only the snapshot times
  if (compare::gnuplot_available())
    for (const char* picture : {"profiles.svg", "mass_drift.svg"}) CHECK(std::filesystem::exists(dir / picture));
  std::filesystem::remove_all(dir);
}

TEST_CASE(
    "The weak form and the conservative strong form keep mass, the advective upwind strong form loses it at "
    "O(dx)",
    "[verification][compare][strong]") {
  // Issue 8 acceptance 1; reference: an independent implementation gives +3.0e-3 at N = 1024 for the upwind
  // advective form, -1.6e-13 for the flux form.
  CHECK(std::abs(drift("fv", {})) <= 1e-12);
  CHECK(std::abs(drift("strong", {"strong.form=conservative", "strong.difference=central2"})) <= 1e-12);
  // The conservative form in flux form (F_{j+1/2} - F_{j-1/2}) telescopes for every difference. With the
  // derivative weights applied to the point fluxes upwind3 drifted 3.0e-14 at N = 1024 (weights summing to
  // -5.6e-17 in double); in flux form it is 2.2e-16.
  for (const char* d : {"upwind1", "upwind3", "central2", "central4"}) {
    INFO(d);
    CHECK(std::abs(drift("strong", {"strong.form=conservative", std::string("strong.difference=") + d,
                                    "strong.cells=1024"})) <= 5e-15);
  }
  const double d128 = drift("strong", {"strong.cells=128"}), d256 = drift("strong", {"strong.cells=256"}),
               d512 = drift("strong", {"strong.cells=512"});
  CHECK(std::abs(d128) >= 1e-4);
  const double p1 = std::log2(std::abs(d128 / d256)), p2 = std::log2(std::abs(d256 / d512));
  INFO("drifts " << d128 << " " << d256 << " " << d512 << ", orders " << p1 << " " << p2);
  CHECK(p1 > 0.8);
  CHECK(p1 < 1.2);
  CHECK(p2 > 0.8);
  CHECK(p2 < 1.2);
}

TEST_CASE("run and compare in 2D write mid-plane slices, VTK per solver and the mass plot", "[verification][compare]") {
  const auto dir = std::filesystem::temp_directory_path() / ("masslab_compare2d_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const std::string common = tests::case_path("swirl_2d") + " --set fv.cells=32 --set sph.particles=32 --set t_end=0.2 --set output.snapshots=[0.0,0.2] ";
  for (const std::string& cmd : {"run " + common + "--out " + (dir / "run").string(),
                                "compare " + common + "--out " + (dir / "compare").string()}) {
    const int status = std::system((std::string(MASSLAB_EXECUTABLE) + " " + cmd + " > /dev/null 2>&1").c_str());
    REQUIRE(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 0);
  }
  CHECK(std::filesystem::exists(dir / "run" / "fv.pvd"));
  for (const char* s : {"fv.pvd", "strong.pvd", "sph.pvd"}) CHECK(std::filesystem::exists(dir / "compare" / s));
  if (compare::gnuplot_available())
    for (const char* picture : {"run/slices.svg", "run/mass_drift.svg", "compare/slices.svg", "compare/mass_drift.svg"})
      CHECK(std::filesystem::exists(dir / picture));
  std::filesystem::remove_all(dir);
}

TEST_CASE("converge across solvers on compressible_sine_1d: FV WENO5-Z 5, strong upwind3 3 and central4 4, SPH 2",
          "[verification][compare][converge]") {
  // Issue 8 acceptance 3, through the generic driver the command uses. Native errors: FV cell averages, strong-form
  // point values, SPH particles. Measured: fv 5.01, upwind3 3.00, central4 3.99, sph 2.00 at the
  // last pair of levels.
  const auto last_order = [](const compare::ConvergenceTable& t) { return *t.levels.back().order_L1; };
  const auto c = [](const std::vector<std::string>& sets) { return tests::load<1>("compressible_sine_1d", sets); };
  const auto fv = compare::converge(compare::solver_entry("fv"), c({"fv.scheme=weno5z"}), {64, 128, 256}, 5.0 / 3);
  CHECK(last_order(fv) > 4.7);
  const auto up3 = compare::converge(compare::solver_entry("strong"), c({"strong.difference=upwind3"}), {128, 256, 512});
  CHECK(last_order(up3) > 2.8);
  const auto c4 = compare::converge(compare::solver_entry("strong"), c({"strong.difference=central4"}), {128, 256, 512});
  CHECK(last_order(c4) > 3.8);
  const auto sph = compare::converge(compare::solver_entry("sph"), c({}), {128, 256, 512});
  CHECK(last_order(sph) > 1.8);
  CHECK(last_order(sph) < 2.2);
}
