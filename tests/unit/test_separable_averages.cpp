// Cheap exact cell averages (core/separable.hpp, ExactSolution's reuse of t = 0 at whole periods): on every
// catalogue case they agree with the n^D-node tensor rule to 1e-13 relative; they do not depend on the thread
// count. SPH lattice masses of an expression profile with a jump come from the error-controlled rule.
#include <omp.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <set>
#include <string>
#include <variant>

#include "core/case.hpp"
#include "core/profile.hpp"
#include "core/quadrature.hpp"
#include "core/separable.hpp"
#include "fv/face_velocities.hpp"
#include "fv/ghost_fill.hpp"
#include "fv/row_layout.hpp"
#include "sph/particles.hpp"
#include "tests/case_path.hpp"

using namespace masslab;

namespace {

// max |a - b| / max |b|
double relative_difference(const std::vector<double>& a, const std::vector<double>& b) {
  REQUIRE(a.size() == b.size());
  double diff = 0, scale = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    diff = std::max(diff, std::abs(a[k] - b[k]));
    scale = std::max(scale, std::abs(b[k]));
  }
  return scale > 0 ? diff / scale : diff;
}

// The averages as they were computed before the cheap paths: the tensor rule on every cell's n^D nodes, of rho0
// at t = 0 and of the closed form rho0(wrap(X)) * factor after (a plain lambda hides the separable form).
template <int D>
std::vector<double> tensor_averages(const core::Case<D>& c, const core::Grid<D>& grid, double t) {
  if (t == 0.0)
    return core::cell_averages<D>(grid, [&](const core::Vec<D>& x) { return c.rho0.value(x); }, c.quadrature);
  return core::cell_averages<D>(grid, [&](const core::Vec<D>& x) { return c.exact(x, t); }, c.quadrature);
}

std::string cells_for(int dim) {
  return dim == 1 ? "fv.cells=[64]" : (dim == 2 ? "fv.cells=[20, 26]" : "fv.cells=[10, 12, 14]");
}

}  // namespace

TEST_CASE("Cheap exact averages agree with the tensor rule to 1e-13 relative on every catalogue case",
          "[unit][exact][quadrature]") {
  int compared = 0, separable = 0;
  for (const auto& entry : std::filesystem::directory_iterator(MASSLAB_CASES_DIR)) {
    if (entry.path().extension() != ".toml") continue;
    const std::string name = entry.path().stem().string();
    // The dimension first (cells are given per axis).
    const int dim = static_cast<int>(core::load_case(entry.path().string()).index()) + 1;
    const auto any = core::load_case(entry.path().string(), {cells_for(dim)});
    std::visit(
        [&]<int D>(const core::Case<D>& c) {
          core::Index<D> n;
          for (int a = 0; a < D; ++a) n[a] = c.default_cells[a];
          const core::Grid<D> grid(c.box.lo, c.box.hi, n);
          if (core::separable_form<D>(c.rho0.value)) ++separable;
          std::set<double> times(c.output.snapshots.begin(), c.output.snapshots.end());
          times.insert(c.t_end);
          const core::Vec<D> centre = 0.5 * (c.box.lo + c.box.hi);
          for (double t : times) {
            // Only the closed-form branch changed; traced times keep their code.
            if (t != 0.0 && !(c.velocity.characteristic && c.exact.closed_form() && c.velocity.characteristic(centre, t)))
              continue;
            INFO(name << " at t = " << t);
            const auto cheap = c.exact.cell_averages(grid, t, c.quadrature);
            const auto tensor = tensor_averages<D>(c, grid, t);
            CHECK(relative_difference(cheap, tensor) <= 1e-13);
            ++compared;
          }
        },
        any);
  }
  CHECK(compared >= 30);   // 16 cases, at two or more times each
  CHECK(separable == 11);  // the gaussian, sine and square cases carry their form
}

TEST_CASE("Separable averages of a translated Gaussian are bit-identical on 1 and 2 threads", "[unit][exact]") {
  const auto c = tests::load<3>("gaussian_3d", {"fv.cells=[40, 40, 40]", "velocity.params.u=[0.3, -0.7, 0.45]"});
  const core::Grid<3> grid(c.box.lo, c.box.hi, core::Index<3>{40, 40, 41});
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto one = c.exact.cell_averages(grid, 0.37, c.quadrature);
  const auto init_one = core::cell_averages<3>(grid, c.rho0.value, c.quadrature);
  omp_set_num_threads(2);
  const auto two = c.exact.cell_averages(grid, 0.37, c.quadrature);
  const auto init_two = core::cell_averages<3>(grid, c.rho0.value, c.quadrature);
  omp_set_num_threads(threads);
  CHECK(one == two);
  CHECK(init_one == init_two);
  // And the shift is real: the averages at 0.37 are not those at 0.
  CHECK(relative_difference(one, init_one) > 0.1);
}

TEST_CASE("At a whole period the exact averages are those of t = 0, computed once", "[unit][exact]") {
  // gaussian_3d: u = (1, 1, 1) on the unit cube, t_end = 1. rotation_2d: one turn at t = 1 (not separable).
  const auto g = tests::load<3>("gaussian_3d", {"fv.cells=[12, 12, 12]"});
  const core::Grid<3> g3(g.box.lo, g.box.hi, core::Index<3>{12, 12, 12});
  CHECK(g.exact.cell_averages(g3, 1.0, g.quadrature) == g.exact.cell_averages(g3, 0.0, g.quadrature));
  CHECK(g.exact.cell_averages(g3, 0.5, g.quadrature) != g.exact.cell_averages(g3, 0.0, g.quadrature));
  const auto r = tests::load<2>("rotation_2d", {"fv.cells=[24, 24]"});
  const core::Grid<2> g2(r.box.lo, r.box.hi, core::Index<2>{24, 24});
  const auto home = r.exact.cell_averages(g2, 1.0, r.quadrature);
  CHECK(home == r.exact.cell_averages(g2, 0.0, r.quadrature));
  const auto rotated = core::cell_averages<2>(g2, [&](const core::Vec<2>& x) { return r.exact(x, 1.0); },
                                              r.quadrature);
  CHECK(relative_difference(home, rotated) <= 1e-13);
}

TEST_CASE("SPH lattice masses of an expression profile with a jump match QAG masses to 1e-10", "[unit][sph]") {
  // Jumps at x = 0.3137 and 0.71 fall inside lattice cells of 50 on [0, 1].
  const auto rho0 = core::make_expression_profile<1>("(x > 0.3137 && x < 0.71) ? 2 + sin(3*x) : 0.5", "test");
  core::Box<1> box;
  box.boundary[0] = {core::Boundary::kPeriodic, core::Boundary::kPeriodic};
  core::QuadratureSpec spec;
  spec.error_controlled = true;  // what the case loader sets for expression profiles
  const auto p = sph::lattice_particles<1>(box, {50}, rho0, spec, 0.04);
  core::QuadratureSpec fixed;  // the plain 8-point rule: what the error control guards against
  const auto q = sph::lattice_particles<1>(box, {50}, rho0, fixed, 0.04);
  REQUIRE(p.size() == 50);
  double worst = 0, worst_fixed = 0;
  for (int i = 0; i < 50; ++i) {
    const double lo = i / 50.0, hi = (i + 1) / 50.0;
    const double qag = core::adaptive_average_1d([&](double s) { return rho0.value(core::Vec<1>(s)); }, lo, hi,
                                                 1e-13) * (hi - lo);
    worst = std::max(worst, std::abs(p.m[i] - qag) / qag);
    worst_fixed = std::max(worst_fixed, std::abs(q.m[i] - qag) / qag);
  }
  CHECK(worst <= 1e-10);
  CHECK(worst_fixed > 1e-4);
}

TEST_CASE("Inflow ghosts from a side's slab agree with a tensor rule per ghost cell to 1e-13",
          "[unit][exact]") {
  // expansion_3d (inflow and outflow sides, a separable solution under the linear field): every ghost of
  // every axis filled by GhostFill with the slab of each side (ExactSolution::separable_averages over
  // Grid::beside) against the same fill cell by cell (cell_average, the case's points per axis).
  const auto c = tests::load<3>("expansion_3d", {"fv.cells=[10,8,6]"});
  const core::Grid<3> grid(c.box.lo, c.box.hi, {10, 8, 6});
  const core::Grid<3> ghosted = grid.with_ghost(fv::kGhostLayers);
  const fv::FaceVelocities<3> faces(ghosted, c.box, c.velocity);
  const fv::RowLayout<3> rows(ghosted);
  const core::GaussLegendre rule(c.quadrature.points);
  auto cell = [&](const core::Vec<3>& lo, const core::Vec<3>& hi, double t) {
    return core::cell_average<3>([&](const core::Vec<3>& x) { return c.exact(x, t); }, lo, hi, rule);
  };
  fv::GhostFill<3> per_cell(ghosted, c.box, faces, rows, 4, cell),
      by_slab(ghosted, c.box, faces, rows, 4, cell);
  int slabs = 0;
  by_slab.set_slab_inflow([&](const core::Grid<3>& slab, double t) {
    ++slabs;
    return c.exact.separable_averages(slab, t, c.quadrature.points);
  });
  std::vector<double> a(ghosted.padded_size(), 1.0), b = a;
  const double t = 0.3;
  for (int axis = 0; axis < 3; ++axis) {
    per_cell.fill_axis(axis, t, a.data(), nullptr);
    by_slab.fill_axis(axis, t, b.data(), nullptr);
  }
  CHECK(slabs == 6);  // both sides of each axis may take inflow
  double diff = 0, scale = 0;
  long differing = 0, written = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    diff = std::max(diff, std::abs(a[k] - b[k]));
    scale = std::max(scale, std::abs(a[k]));
    differing += a[k] != b[k];
    written += a[k] != 1.0;  // the storage started at 1: ghosts written
  }
  INFO("largest difference " << diff << " of " << scale << ", " << differing << " values differ");
  CHECK(diff <= 1e-13 * scale);
  CHECK(written > 500);  // 3 layers of 3 inflow sides at least (10 x 8 x 6 cells: 3 x (48 + 60 + 80) = 564)
}
