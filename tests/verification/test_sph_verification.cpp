// SPH verification (issue 4): the uniform-lattice summation densities of reference/sph.md within 5 % (acceptance 3),
// the orders and floors of the compressible case (acceptance 4), and a 3D run keeping sum(m) and the lattice
// density (acceptance 5).
#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>

#include "compare/measure.hpp"
#include "sph/density.hpp"
#include "sph/neighbours.hpp"
#include "sph/particles.hpp"
#include "tests/case_path.hpp"
#include "tests/thresholds.hpp"

using namespace masslab;

namespace {

// Relative summation-density error on a uniform periodic lattice of n per axis (unit cube, unit density).
template <int D>
double lattice_error(sph::KernelKind k, double h_over_dx, bool dehnen_aly, int n) {
  core::Box<D> box;
  for (int a = 0; a < D; ++a) box.boundary[a] = {core::Boundary::kPeriodic, core::Boundary::kPeriodic};
  core::Profile<D> one;
  one.name = "one";
  one.value = [](const sph::Vec<D>&) { return 1.0; };
  const double dx = 1.0 / n, h = h_over_dx * dx;
  const auto p = sph::lattice_particles<D>(box, std::vector<int>(D, n), one, core::QuadratureSpec{}, h);
  sph::CellList<D> cells(box, sph::kernel_support(k) * h);
  cells.build(p.x);
  std::vector<double> rho(p.size());
  sph::summation_density<D>(k, cells, p.m, std::span<const double>(&h, 1), rho);
  if (dehnen_aly) sph::dehnen_aly_correction<D>(k, h_over_dx, p.m, std::span<const double>(&h, 1), rho);
  // Every particle sees the same lattice: check that, then report one.
  for (double r : rho) CHECK(r == Approx(rho[0]).epsilon(1e-12));
  return rho[0] - 1.0;
}

compare::ConvergenceTable table(const std::vector<std::string>& sets) {
  const auto c = tests::load<1>("compressible_sph_1d", sets);
  auto t = compare::converge<1>(compare::solver_entry("sph"), c, {64, 128, 256, 512});
  std::cout << compare::format_table(t, "md") << "\n";
  return t;
}

}  // namespace

TEST_CASE("Summation density on a uniform periodic lattice matches the reference/sph.md table within 5 %",
          "[verification][sph][lattice]") {
  for (const auto& row : tests::kLatticeDensityTable) {
    INFO(row.kernel << " " << row.dim << "D h/dx " << row.h_over_dx << (row.dehnen_aly ? " Dehnen-Aly" : ""));
    const auto k = *sph::kernel_from_name(row.kernel);
    // 16^3 particles: support <= 4 dx, so 4 cells or more per periodic axis.
    const double e = row.dim == 3 ? lattice_error<3>(k, row.h_over_dx, row.dehnen_aly, 16)
                                  : lattice_error<1>(k, row.h_over_dx, row.dehnen_aly, 64);
    std::cout << row.kernel << " " << row.dim << "D h/dx " << row.h_over_dx << (row.dehnen_aly ? " DA" : "")
              << ": " << e << " (reference " << row.relative_error << ")\n";
    CHECK(e == Approx(row.relative_error).epsilon(tests::kLatticeDensityTolerance));
  }
  // [S] the B-splines are exact on the 1D lattice at integer h/dx.
  CHECK(std::abs(lattice_error<1>(sph::KernelKind::kCubic, 2.0, false, 64)) < tests::kExactLatticeTolerance);
  CHECK(std::abs(lattice_error<1>(sph::KernelKind::kQuintic, 1.0, false, 64)) < tests::kExactLatticeTolerance);
}

TEST_CASE("Compressible 1D: cubic summation with variable h (eta 2) converges at order 2, at 1.2 it floors",
          "[verification][sph][convergence]") {
  const auto two = table({"sph.density=summation", "sph.variable_h=true", "sph.h_over_dx=2.0"});
  CHECK(*two.levels.back().order_L2 >= tests::kSphMinOrder);
  const auto floor = table({"sph.density=summation", "sph.variable_h=true", "sph.h_over_dx=1.2"});
  CHECK(*floor.levels.back().order_L2 < tests::kSphFloorMaxOrder);
  CHECK(floor.levels.back().L2 > tests::kSphFloorMinL2);
  // With one fixed h the local h/dx drifts off 2 as the particles bunch: summation floors too.
  const auto fixed = table({"sph.density=summation", "sph.variable_h=false", "sph.h_over_dx=2.0"});
  CHECK(*fixed.levels.back().order_L2 < tests::kSphFloorMaxOrder);
}

TEST_CASE("Compressible 1D at fixed h: corrected continuity converges at order 2, uncorrected floors",
          "[verification][sph][convergence]") {
  const auto corrected = table({"sph.density=continuity-corrected", "sph.variable_h=false"});
  CHECK(*corrected.levels.back().order_L2 >= tests::kSphMinOrder);
  const auto plain = table({"sph.density=continuity", "sph.variable_h=false"});
  CHECK(*plain.levels.back().order_L2 < tests::kSphFloorMaxOrder);
  CHECK(plain.levels.back().L2 > tests::kSphFloorMinL2);
  for (const auto& l : corrected.levels) CHECK(std::abs(l.mass_drift) < 1e-14);
}

TEST_CASE("3D lattice translated periodically keeps sum(m) to the last bit and the lattice density",
          "[verification][sph][conservation]") {
  const auto c = tests::load<3>("lattice_sph_3d", {"sph.particles=20", "sph.grid=10"});
  const auto r = compare::run_solver<3>("sph", c, false);
  CHECK(*r.extra("particle_mass_drift") == 0.0);
  // A translated lattice is still the lattice: the cubic h/dx 1.2 floor, +8.1e-4 [S].
  CHECK(r.max - 1.0 == Approx(8.1e-4).epsilon(tests::kLatticeDensityTolerance));
  CHECK(r.min - 1.0 == Approx(8.1e-4).epsilon(tests::kLatticeDensityTolerance));
  CHECK(*r.extra("volume_consistency") == Approx(1.0 / (1.0 + 8.1e-4) - 1.0).epsilon(tests::kLatticeDensityTolerance));
  CHECK(std::abs(r.mass_drift) < 1e-13);
  std::cout << "lattice_sph_3d 20^3: volume consistency " << *r.extra("volume_consistency") << ", grid mass drift "
            << r.mass_drift << ", " << (*r.extra("pair_interactions_per_s")) << " pair interactions/s\n";
}

TEST_CASE("SPH on an open line: the mass balance lags by a particle layer and shrinks at order 1 with h",
          "[verification][sph][open]") {
  // The outflow counts a particle's whole mass when its position leaves the box, while M(t) projects the
  // kernels onto the grid: a kernel crossing a side loses mass from M before its particle is counted (and an
  // inflow particle adds it before). (M + outflow - M0) / M0 is then of the order of the mass within h of the
  // open sides, O(h), not round-off as for the grid solvers. sum(m) itself never changes.
  std::vector<double> worst;
  for (int n : {100, 200, 400}) {
    const auto c = tests::load<1>("expansion_1d", {"sph.particles=" + std::to_string(n)});
    compare::MeasureOptions<1> o;
    o.history = 200;  // as `masslab run` records it
    const auto r = compare::measure<1>(compare::solver_entry("sph"), c, o);
    REQUIRE(r.open_domain);
    CHECK(*r.extra("particle_mass_drift") == 0.0);
    double w = 0;
    for (const auto& s : r.mass_series) w = std::max(w, std::abs(s.balance));
    std::cout << "expansion_1d SPH " << n << " particles: largest |mass balance| " << w << ", outflow "
              << r.outflow << "\n";
    worst.push_back(w);
  }
  for (std::size_t i = 1; i < worst.size(); ++i) {
    const double order = std::log2(worst[i - 1] / worst[i]);
    CHECK(order > 0.9);
    CHECK(order < 1.1);
  }
  CHECK(worst.back() < 2e-3);
}
