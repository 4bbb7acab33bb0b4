// The rule of inflow ghost cells averaged one at a time (fv/inflow_rule.hpp): fewer points where smooth
// inflow data agree with the case's rule, the full rule where a jump crosses the ghost cells, and the case's
// rule where the slab path (a separable form) makes no per-cell rule.
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/case.hpp"
#include "core/quadrature.hpp"
#include "fv/ghost_fill.hpp"
#include "fv/inflow_rule.hpp"
#include "tests/case_path.hpp"

using namespace masslab;

using tests::grid_of;

TEST_CASE("Inflow ghosts take fewer points where smooth data agree and the full rule across a jump",
          "[unit][fv][quadrature]") {
  // expansion_3d with its Gaussian written as an expression: no separable form, so every ghost cell is
  // averaged at every stage, by the 8^3 default rule before.
  const auto smooth = tests::load_text<3>(R"toml(name = "t"
dim = 3
t_end = 0.5
[domain]
lo = [-1.0, -1.0, -1.0]
hi = [1.0, 1.0, 1.0]
boundary = "inflow-outflow"
[initial]
expr = "0.5 + exp(-((x+0.3)*(x+0.3) + (y+0.2)*(y+0.2) + (z+0.1)*(z+0.1)) / 0.08)"
[velocity]
field = "linear"
params = { a = [1.0, 0.5, 0.25], x0 = [-1.5, -2.0, -3.0] }
)toml");
  REQUIRE(smooth.quadrature.points == 8);
  const auto grid = grid_of<3>(smooth, 32);
  const int p = fv::inflow_rule_points<3>(smooth, grid, 8);
  CHECK(p < 8);
  // At cells and a time outside the sample, the chosen rule still agrees with the full one.
  const core::GaussLegendre chosen(p), full(8);
  const core::Grid<3> slab = grid.beside(0, 0, fv::kGhostLayers);
  double worst = 0, scale = 0;
  for (int k = 0; k < fv::kGhostLayers; ++k)
    for (int j = 1; j < 32; j += 3)
      for (int i = 2; i < 32; i += 5) {
        const core::Vec<3> lo = slab.cell_lo(core::Index<3>{k, i, j});
        auto f = [&](const core::Vec<3>& x) { return smooth.exact(x, 0.37); };
        const double a = core::cell_average<3>(f, lo, lo + grid.dx(), chosen);
        const double b = core::cell_average<3>(f, lo, lo + grid.dx(), full);
        worst = std::max(worst, std::abs(a - b));
        scale = std::max(scale, std::abs(b));
      }
  INFO(p << " points: largest difference " << worst << " of " << scale);
  CHECK(worst <= 10 * fv::kInflowRuleAgreement * scale);

  // A jump that the ghost cells' characteristics cross at t = t_end / 2: no smaller rule agrees.
  const auto jump = tests::load_text<1>(R"toml(name = "t"
dim = 1
t_end = 0.5
[domain]
lo = [0.0]
hi = [1.0]
boundary = "inflow-outflow"
[initial]
expr = "x < -0.263 ? 1 : 0.5"
[velocity]
field = "uniform"
params = { u = [1.0] }
)toml");
  CHECK(fv::inflow_rule_points<1>(jump, grid_of<1>(jump, 100), jump.quadrature.points) ==
        jump.quadrature.points);
  // The same data, smooth: fewer points.
  auto smooth_1d = jump;
  smooth_1d.rho0.value = [](const core::Vec<1>& x) { return 0.75 + 0.25 * std::tanh(x[0] + 0.263); };
  smooth_1d.exact = core::ExactSolution<1>(smooth_1d.box, smooth_1d.rho0, smooth_1d.velocity);
  CHECK(fv::inflow_rule_points<1>(smooth_1d, grid_of<1>(smooth_1d, 100), 8) < 8);

  // The catalogue's expansion_3d: a separable Gaussian, averaged by slabs; its rule stays the case's.
  const auto separable = tests::load<3>("expansion_3d", {});
  CHECK(fv::inflow_rule_points<3>(separable, grid_of<3>(separable, 16), separable.quadrature.points) ==
        separable.quadrature.points);
}
