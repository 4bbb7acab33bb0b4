// Orders of accuracy and reference errors of the 1D weak-form FV solver, against ../shared/reference/fv_1d.md.
#include <catch2/catch.hpp>

#include "compare/measure.hpp"
#include "fv/fv_solver.hpp"
#include "tests/case_path.hpp"
#include "tests/thresholds.hpp"

using namespace masslab;
using masslab::tests::load;

namespace {

const compare::Level& last(const compare::ConvergenceTable& t) { return t.levels.back(); }

compare::ConvergenceTable converge(const std::string& name, const std::vector<std::string>& sets,
                                   const std::vector<int>& levels, std::optional<double> dt_power = std::nullopt) {
  return compare::converge(compare::solver_entry("fv"), load(name, sets), levels, dt_power);
}

}  // namespace

TEST_CASE("WENO5-Z and WENO5-JS are fifth order on sin(pi x) and match reference table B", "[verification][weno]") {
  const std::vector<int> levels{20, 40, 80, 160, 320};
  struct Row {
    const char* scheme;
    double reference_L1;
  };
  for (const Row& row : {Row{"weno5z", tests::kWeno5zL1At320}, Row{"weno5js", tests::kWeno5jsL1At320}}) {
    INFO(row.scheme);
    const auto t = converge("sine_1d", {std::string("fv.scheme=") + row.scheme, "fv.cfl=0.1"}, levels, 1.6667);
    REQUIRE(last(t).N == 320);
    CHECK(*last(t).order_L1 >= tests::kWenoMinOrderL1);
    CHECK(last(t).L1 <= tests::kWenoL1Factor * row.reference_L1);
    // Not suspiciously better either: a much smaller error would mean the measurement changed, not the scheme.
    CHECK(last(t).L1 >= row.reference_L1 / tests::kWenoL1Factor);
  }
}

TEST_CASE("Second-order limiters on sin(2 pi x) reproduce reference table C per norm", "[verification][limiters]") {
  for (const auto& row : tests::kLimiterTable) {
    INFO(row.scheme);
    const auto t = converge("sine2pi_1d", {std::string("fv.scheme=") + row.scheme, "fv.integrator=ssprk2", "fv.cfl=0.4"},
                            {512, 1024});
    const auto& l = last(t);
    CHECK(*l.order_L1 == Approx(row.order_L1).margin(tests::kLimiterOrderTolerance));
    CHECK(*l.order_L2 == Approx(row.order_L2).margin(tests::kLimiterOrderTolerance));
    CHECK(*l.order_Linf == Approx(row.order_Linf).margin(tests::kLimiterOrderTolerance));
    CHECK(l.L1 == Approx(row.L1_at_1024).epsilon(tests::kLimiterErrorTolerance));
    CHECK(l.Linf == Approx(row.Linf_at_1024).epsilon(tests::kLimiterErrorTolerance));
  }
}

TEST_CASE("PLM-MC with SSPRK2 clips extrema: L1 order near 2, Linf near 1.3 (issue 2 thresholds)", "[verification][limiters]") {
  const auto mc = converge("sine2pi_1d", {"fv.scheme=plm-mc", "fv.integrator=ssprk2", "fv.cfl=0.4"},
                           {128, 256, 512, 1024});
  CHECK(*last(mc).order_L1 >= tests::kMcMinOrderL1);
  CHECK(*last(mc).order_Linf >= tests::kMcMinOrderLinf);
  CHECK(*last(mc).order_Linf <= 1.6);  // clipping is real: an unlimited-looking Linf order would be a bug
  const auto donor = converge("sine2pi_1d", {"fv.scheme=donor", "fv.integrator=ssprk2", "fv.cfl=0.4"},
                              {128, 256, 512, 1024});
  CHECK(*last(donor).order_L1 >= tests::kDonorMinOrderL1);
}

TEST_CASE("Compressible sine flow: weak-form orders of reference table D", "[verification][compressible]") {
  const std::vector<int> levels{256, 512, 1024};
  const auto donor = converge("compressible_sine_1d", {"fv.scheme=donor"}, levels);
  CHECK(*last(donor).order_L1 == Approx(tests::kCompressibleDonorOrder).margin(tests::kCompressibleOrderTolerance));
  const auto mc = converge("compressible_sine_1d", {"fv.scheme=plm-mc"}, levels);
  CHECK(*last(mc).order_L1 == Approx(tests::kCompressibleMcOrder).margin(tests::kCompressibleOrderTolerance));
  // Table D's WENO5 row: dt ~ dx^(5/3) from CFL 0.4 at N = 32, so the time error stays below the space error.
  const auto weno = converge("compressible_sine_1d", {"fv.scheme=weno5js"}, {32, 64, 128, 256, 512, 1024}, 1.6667);
  CHECK(*last(weno).order_L1 == Approx(tests::kCompressibleWenoOrder).margin(tests::kCompressibleOrderTolerance));
  for (const auto* t : {&donor, &mc, &weno})
    for (const auto& l : t->levels) CHECK(std::abs(l.mass_drift) < tests::kCompressibleMassDrift);
}

TEST_CASE("Exact inflow and extrapolated outflow keep WENO5-Z fifth order and PLM-MC second order in L1",
          "[verification][boundary]") {
  // Design orders of the schemes (no published table for this case): the boundaries must not cost order.
  const auto weno = converge("expansion_1d", {"fv.scheme=weno5z", "fv.cfl=0.2"}, {100, 200, 400}, 1.6667);
  CHECK(*last(weno).order_L1 >= 4.8);
  CHECK(*last(weno).order_Linf >= 4.8);
  const auto mc = converge("expansion_1d", {"fv.scheme=plm-mc"}, {200, 400, 800});
  CHECK(*last(mc).order_L1 >= 1.9);
}

TEST_CASE("PPM with the Colella-Sekora limiter does not clip smooth extrema: fourth order in Linf too",
          "[verification][ppm]") {
  // Design order 4 of the fourth-order interface values (Colella & Sekora 2008); a TVD-style clip would show
  // Linf ~1.3 as in reference table C (an earlier version of our limiter did exactly that).
  const auto t = converge("sine_1d", {"fv.scheme=ppm", "fv.cfl=0.2"}, {40, 80, 160}, 1.6667);
  CHECK(*last(t).order_L1 >= 3.8);
  CHECK(*last(t).order_Linf >= 3.8);
}
