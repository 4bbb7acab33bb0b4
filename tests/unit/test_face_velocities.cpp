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

TEST_CASE(
    "Face velocities from a 3D vector potential: discretely divergence-free, second-order face values, "
    "the same bits from one component as from the whole vector",
    "[unit][fv]") {
  const auto c = tests::load<3>("deformation_3d");
  REQUIRE(c.velocity.potential_component);
  const std::array<int, 3> cells{12, 14, 16};
  const core::Grid<3> grid(c.box.lo, c.box.hi, cells);
  const core::Grid<3> ghosted = grid.with_ghost(fv::kGhostLayers);
  auto whole_vector = c.velocity;
  whole_vector.potential_component = nullptr;
  // An expression potential (the deformation's A, written out) takes the same path with its own components.
  const auto expression = core::make_expression_velocity<3>(
      {"2*sin(_pi*x)^2*sin(2*_pi*y)*sin(2*_pi*z)", "-sin(2*_pi*x)*sin(_pi*y)^2*sin(2*_pi*z)",
       "-sin(2*_pi*x)*sin(2*_pi*y)*sin(_pi*z)^2"},
      c.box, "test");
  auto with_potential = expression;
  core::attach_expression_potential<3>(
      with_potential,
      {"0", "-sin(_pi*x)^2*sin(2*_pi*y)*sin(_pi*z)^2/_pi", "sin(_pi*x)^2*sin(_pi*y)^2*sin(2*_pi*z)/_pi"},
      c.box, 0.0, "test");
  REQUIRE(with_potential.potential_component);
  auto expression_whole = with_potential;
  expression_whole.potential_component = nullptr;
  const double t = 0.4;
  for (const core::VelocityField<3>* pair :
       {&c.velocity, static_cast<const core::VelocityField<3>*>(&with_potential)}) {
    const auto& field = *pair;
    fv::FaceVelocities<3> faces(ghosted, c.box, field),
        reference(ghosted, c.box, pair == &c.velocity ? whole_vector : expression_whole);
    faces.update(t);
    reference.update(t);
    long differing = 0;
    double worst_divergence = 0, worst_face = 0, scale = 0;
    for (int z = 0; z <= cells[2]; ++z)
      for (int y = 0; y <= cells[1]; ++y)
        for (int x = 0; x <= cells[0]; ++x) {
          const core::Index<3> f{x, y, z};
          for (int a = 0; a < 3; ++a) {
            if (f[(a + 1) % 3] == cells[(a + 1) % 3] || f[(a + 2) % 3] == cells[(a + 2) % 3]) continue;
            differing += faces.at(a, f) != reference.at(a, f);
            core::Vec<3> centre;
            for (int b = 0; b < 3; ++b)
              centre[b] = c.box.lo[b] + (f[b] + (b == a ? 0.0 : 0.5)) * grid.dx()[b];
            const double point = field.u(centre, t)[a];
            worst_face = std::max(worst_face, std::abs(faces.at(a, f) - point));
            scale = std::max(scale, std::abs(point));
          }
          if (x == cells[0] || y == cells[1] || z == cells[2]) continue;
          double divergence = 0;
          for (int a = 0; a < 3; ++a) {
            core::Index<3> up = f;
            ++up[a];
            divergence += (faces.at(a, up) - faces.at(a, f)) / grid.dx()[a];
          }
          worst_divergence = std::max(worst_divergence, std::abs(divergence));
        }
    CHECK(differing == 0);
    CHECK(worst_divergence <= 1e-13 * scale / grid.dx()[0]);
    // The face average against the centre's point value: O(h^2), here under 0.05 of the largest speed.
    CHECK(worst_face <= 0.05 * scale);
    CHECK(worst_face > 0);  // averages, not point values
  }
}
