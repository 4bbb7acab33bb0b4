// Compact profiles (core/compact_support.hpp): the cells where a bell, sphere or slotted disk is its outside
// value get the rule's average of that constant without evaluating their nodes. The averages are the same bits
// as node by node (a plain lambda hides the region), at t = 0 and translated across periodic sides, for the
// fixed and the error-controlled rules; a region never claims a cell where some point differs from its value,
// and does claim the far field.
#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "core/compact_support.hpp"
#include "core/exact_solution.hpp"
#include "core/params.hpp"
#include "core/profile.hpp"
#include "core/quadrature.hpp"
#include "core/velocity.hpp"

using namespace masslab;

namespace {

core::Params params(std::initializer_list<std::pair<std::string, core::Params::Value>> items) {
  core::Params p("params.", "test");
  for (const auto& [k, v] : items) p.set(k, {v, "test", ""});
  return p;
}

template <int D>
core::Profile<D> profile(const std::string& name, core::Params p) {
  return core::make_profile<D>(name, p, "test");
}

template <int D>
core::Box<D> periodic_box(double lo, double hi) {
  core::Box<D> box;
  box.lo = core::Vec<D>::Constant(lo);
  box.hi = core::Vec<D>::Constant(hi);
  for (auto& sides : box.boundary) sides = {core::Boundary::kPeriodic, core::Boundary::kPeriodic};
  return box;
}

// Every cell of the grid equal bit for bit, and the number of cells the region held.
template <int D>
long require_same_bits(const std::vector<double>& cheap, const std::vector<double>& nodes) {
  REQUIRE(cheap.size() == nodes.size());
  long differ = 0;
  for (std::size_t k = 0; k < cheap.size(); ++k) differ += cheap[k] != nodes[k];
  return differ;
}

}  // namespace

TEMPLATE_TEST_CASE_SIG("Compact profiles: averages off the support are the same bits as node by node",
                       "[unit][exact][quadrature]", ((int D), D), 2, 3) {
  const core::Box<D> box = periodic_box<D>(-0.5, 1.5);
  core::Index<D> n;
  for (int a = 0; a < D; ++a) n[a] = 17 + 3 * a;
  const core::Grid<D> grid(box.lo, box.hi, n);
  std::vector<double> centre, velocity;
  for (int a = 0; a < D; ++a) {
    centre.push_back(a == 0 ? 1.37 : -0.41 + 0.2 * a);  // near two periodic sides
    velocity.push_back(a == 0 ? 0.7 : (a == 1 ? -1.3 : 0.45));
  }
  std::vector<std::pair<std::string, core::Params>> profiles;
  profiles.push_back({"cosine_bell", params({{"center", centre}, {"radius", 0.3}, {"offset", 0.25}})});
  profiles.push_back({"sphere", params({{"center", centre}, {"radius", 0.35}, {"outside", -0.5}})});
  if constexpr (D == 2) profiles.push_back({"zalesak", params({{"center", centre}, {"radius", 0.3}})});
  for (const auto& [name, p] : profiles) {
    const core::Profile<D> rho0 = profile<D>(name, p);
    REQUIRE(core::constant_region<D>(rho0.value).constant_on);
    core::Params up = params({{"u", velocity}});
    const core::VelocityField<D> u = core::make_velocity<D>("uniform", up, "test");
    const core::ExactSolution<D> exact(box, rho0, u);
    for (bool controlled : {false, true}) {
      core::QuadratureSpec spec;
      spec.points = controlled ? 6 : 4;
      spec.error_controlled = controlled;
      for (double t : {0.0, 0.3, 1.9, 7.35}) {
        INFO(name << " in " << D << "D, t = " << t << (controlled ? ", error-controlled" : ""));
        const auto cheap = exact.cell_averages(grid, t, spec);
        // At t = 0 the averages are rho0's own (no periodic wrap of the nodes), as before the region existed.
        const auto nodes = core::cell_averages<D>(
            grid, [&](const core::Vec<D>& x) { return t == 0.0 ? rho0.value(x) : exact(x, t); }, spec);
        CHECK(require_same_bits<D>(cheap, nodes) == 0);
      }
    }
  }
}

TEST_CASE("A compact region claims the far field and never a cell where the profile differs from its value",
          "[unit][exact][quadrature]") {
  constexpr int D = 3;
  const core::Box<D> box = periodic_box<D>(0.0, 1.0);
  const core::Profile<D> bell = profile<D>(
      "cosine_bell", params({{"center", std::vector<double>{0.9, 0.05, 0.5}}, {"radius", 0.2}, {"offset", 0.125}}));
  const core::Vec<D> shift(1.75, -0.3, 0.05);
  const core::ConstantRegion<D> at_zero = core::constant_region<D>(bell.value);
  const core::ConstantRegion<D> moved = core::translated_region<D>(bell.value, box, shift);
  REQUIRE(at_zero.value == 0.125);
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> where(0.0, 1.0), size(0.0, 0.2);
  long claimed = 0, cells = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    core::Vec<D> lo, hi;
    for (int a = 0; a < D; ++a) {
      lo[a] = where(random);
      hi[a] = std::min(1.0, lo[a] + size(random));
    }
    ++cells;
    for (int which = 0; which < 2; ++which) {
      const bool says = which == 0 ? at_zero.constant_on(lo, hi) : moved.constant_on(lo, hi);
      if (!says) continue;
      claimed += which == 0;
      // Points of the closed box, faces and corners included: all exactly the outside value.
      for (int k = 0; k < 125; ++k) {
        core::Vec<D> x;
        int rest = k;
        for (int a = 0; a < D; ++a, rest /= 5) x[a] = lo[a] + (hi[a] - lo[a]) * (rest % 5) / 4.0;
        const double v = which == 0 ? bell.value(x) : bell.value(box.wrap(x - shift));
        INFO("trial " << trial << (which ? " translated" : " at t = 0"));
        REQUIRE(v == 0.125);
      }
    }
  }
  // The ball's box is 0.4^3 (wrapped): most random cells lie off it.
  CHECK(claimed > cells / 2);
}
