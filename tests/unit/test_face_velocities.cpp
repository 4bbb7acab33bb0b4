// Face velocities of time-dependent fields: the largest face speeds that set the CFL step are those of the
// faces the sweep uses at that time, to the bit, whether the field is separable (u = g(t) u(x, 0): |g| times
// the shape's largest, no pass over the faces) or recomputed (an expression in t); for a separable field
// asking for them leaves the faces of the last sweep's time in place.
#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "core/case.hpp"
#include "fv/face_velocities.hpp"
#include "fv/row_layout.hpp"
#include "tests/case_path.hpp"

using namespace masslab;

namespace {

// max |u . n| over every face of each axis, from the faces as update(t) leaves them.
template <int D>
std::array<double, D> brute_max(fv::FaceVelocities<D>& faces, const core::Grid<D>& grid, double t) {
  faces.update(t);
  std::array<double, D> m{};
  for (int a = 0; a < D; ++a) {
    core::Index<D> hi;
    for (int b = 0; b < D; ++b) hi[b] = grid.cells(b) + (b == a);
    core::Index<D> f{};
    for (;;) {
      m[a] = std::max(m[a], std::abs(faces.at(a, f)));
      int b = 0;
      while (b < D && ++f[b] == hi[b]) f[b] = 0, ++b;
      if (b == D) break;
    }
  }
  return m;
}

template <int D>
void check_field(const core::Box<D>& box, const core::VelocityField<D>& velocity,
                 const std::vector<double>& times) {
  std::array<int, D> cells;
  for (int a = 0; a < D; ++a) cells[a] = 12 + 2 * a;
  const core::Grid<D> grid(box.lo, box.hi, cells);
  const core::Grid<D> ghosted = grid.with_ghost(fv::kGhostLayers);
  fv::FaceVelocities<D> asked(ghosted, box, velocity), reference(ghosted, box, velocity);
  for (double t : times) {
    INFO(velocity.name << " at t = " << t);
    asked.update(0.125);  // the last sweep's time
    const std::array<double, D> m = asked.max_speeds(t), expected = brute_max(reference, grid, t);
    for (int a = 0; a < D; ++a) {
      CHECK(expected[a] > 0);  // none of these times stops the flow
      CHECK(m[a] == expected[a]);
    }
    // A separable field's faces are still those of t = 0.125 (a recomputed field's are those of t: the sweep
    // updates them to its own time either way).
    for (int a = 0; a < D && velocity.time_factor; ++a) {
      core::Index<D> f{};
      f[a] = 1;
      fv::FaceVelocities<D> at_sweep(ghosted, box, velocity);
      at_sweep.update(0.125);
      CHECK(asked.at(a, f) == at_sweep.at(a, f));
    }
  }
}

}  // namespace

TEST_CASE("The largest face speeds of a time-dependent field are those of its faces at that time, to the bit",
          "[unit][fv]") {
  // swirl (T = 1.5) and deformation (T = 3) are separable: g = cos(pi t / T) changes sign at T / 2.
  const auto swirl = tests::load<2>("swirl_2d");
  REQUIRE(swirl.velocity.time_factor);
  check_field<2>(swirl.box, swirl.velocity, {0.0, 0.3, 0.7, 0.9, 1.4, 2.1});
  const auto deformation = tests::load<3>("deformation_3d");
  REQUIRE(deformation.velocity.time_factor);
  check_field<3>(deformation.box, deformation.velocity, {0.0, 0.4, 1.2, 1.7, 2.9});
  // An expression in t is recomputed at each time (no time factor).
  const auto expression = core::make_expression_velocity<2>(
      {"-(y - 0.5) * (1 + t)", "(x - 0.5) * (1 - 2 * t)"}, swirl.box, "test");
  REQUIRE_FALSE(expression.time_factor);
  check_field<2>(swirl.box, expression, {0.0, 0.3, 0.7});
}
