// compare::measure against a reference grid: the exact averages of a grid with the solver's cells are taken
// from the reference instead of being computed again (compare measures every solver on the default cells),
// and computed where the cells differ. Bit for bit the same norms as a run without a reference.
#include <catch2/catch.hpp>
#include <vector>

#include "compare/measure.hpp"
#include "compare/solver_registry.hpp"
#include "tests/case_path.hpp"

namespace {

using masslab::compare::MeasureOptions;
using masslab::compare::ReferenceGrid;
using masslab::compare::SolverReport;

template <int D>
SolverReport measured(const masslab::core::Case<D>& c, const ReferenceGrid<D>* reference) {
  MeasureOptions<D> o;
  o.keep_snapshots = true;
  o.history = 0;
  o.reference = reference;
  return masslab::compare::measure(masslab::compare::solver_entry("fv"), c, o);
}

}  // namespace

TEST_CASE("measure takes the exact averages of a reference grid with the solver's cells and only then",
          "[unit][compare]") {
  const auto c = masslab::tests::load<2>(
      "rotation_2d", {"fv.cells=[24,24]", "output.snapshots=[0.0, 1.0]", "output.pictures=false"});
  const SolverReport alone = measured(c, static_cast<const ReferenceGrid<2>*>(nullptr));
  REQUIRE(alone.snapshots.size() == 2);  // t = 0 and t_end = 1

  // The reference on the solver's cells: the same norms, bit for bit.
  const auto same = masslab::compare::make_reference_grid(c, {24, 24});
  const SolverReport with_same = measured(c, &same);
  CHECK(with_same.norms.L1 == alone.norms.L1);
  CHECK(with_same.norms.Linf == alone.norms.Linf);
  for (std::size_t k = 0; k < alone.snapshots.size(); ++k)
    CHECK(with_same.snapshots[k].grid_exact == alone.snapshots[k].grid_exact);

  // Doctored exact averages in the reference show which ones measure used: the reference's on the same
  // cells...
  auto doctored = same;
  for (auto& [t, exact] : doctored.exact)
    for (double& v : exact) v *= 2;
  const SolverReport with_doctored = measured(c, &doctored);
  CHECK(with_doctored.snapshots.back().grid_exact == doctored.exact.at(c.t_end));
  CHECK(with_doctored.norms.L1 != alone.norms.L1);

  // ...and its own on other cells (a reference grid of 32 x 32 against the solver's 24 x 24).
  auto other = masslab::compare::make_reference_grid(c, {32, 32});
  for (auto& [t, exact] : other.exact)
    for (double& v : exact) v *= 2;
  const SolverReport with_other = measured(c, &other);
  CHECK(with_other.norms.L1 == alone.norms.L1);
  CHECK(with_other.snapshots.back().grid_exact == alone.snapshots.back().grid_exact);
  // The reference densities: the solver's own averages on its cells, its averages on the other cells there.
  for (const auto& snapshot : with_same.snapshots) CHECK(snapshot.ref_rho == snapshot.grid_rho);
  CHECK(with_other.snapshots.back().ref_rho.size() == 32u * 32u);
}

TEST_CASE("measure reports what its mass history took besides the steps", "[unit][compare]") {
  const auto c = masslab::tests::load<2>("rotation_2d", {"fv.cells=[24,24]", "output.pictures=false"});
  MeasureOptions<2> o;
  o.history = 200;
  const SolverReport rows = masslab::compare::measure(masslab::compare::solver_entry("fv"), c, o);
  REQUIRE(rows.mass_series.size() > 100);
  CHECK(rows.history_s > 0);
  o.history = 0;
  const SolverReport none = masslab::compare::measure(masslab::compare::solver_entry("fv"), c, o);
  CHECK(none.mass_series.size() < 10);  // the snapshot times only
  CHECK(none.history_s == 0);
}
