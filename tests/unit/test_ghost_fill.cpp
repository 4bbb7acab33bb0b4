// Outflow and inflow ghosts of the weak-form storage: the outflow extrapolation reproduces data that are a
// polynomial of the scheme's extrapolation degree in the cell index, on every side of every axis (x ghosts of
// a row, y and z ghost rows alike), and an inflow-outflow side takes its inflow averages exactly where the
// boundary face carries flow inwards.
#include <omp.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <optional>
#include <vector>

#include "core/box.hpp"
#include "core/grid.hpp"
#include "core/velocity.hpp"
#include "fv/face_velocities.hpp"
#include "fv/ghost_fill.hpp"
#include "fv/row_layout.hpp"

using namespace masslab;

namespace {

// A quartic in each index: the degree-4 extrapolation reproduces it exactly (to round-off).
double quartic(int i, int j, int l) {
  auto p = [](double s, double a) {
    return a + 0.3 * s - 0.02 * s * s + 0.001 * s * s * s - 2e-5 * s * s * s * s;
  };
  return p(i, 1.0) + p(j, 2.0) * 0.5 + p(l, -1.0) * 0.25;
}

}  // namespace

TEST_CASE(
    "Outflow ghosts extrapolate a quartic exactly on every side; inflow-outflow sides take inflow where "
    "the boundary face points inwards",
    "[unit][fv]") {
  const std::array<int, 3> cells{9, 10, 11};
  core::Box<3> box;
  box.lo = core::Vec<3>(0, 0, 0);
  box.hi = core::Vec<3>(1, 1, 1);
  for (int a = 0; a < 3; ++a) box.boundary[a] = {core::Boundary::kOutflow, core::Boundary::kOutflow};
  const core::Grid<3> grid(box.lo, box.hi, cells);
  const core::Grid<3> ghosted = grid.with_ghost(fv::kGhostLayers);
  const fv::RowLayout<3> rows(ghosted);
  // Rotation about the box centre's z line: u_x changes sign along y, u_y along x (the inflow-outflow check).
  core::VelocityField<3> velocity;
  velocity.name = "shear";
  velocity.u = [](const core::Vec<3>& x, double) { return core::Vec<3>(-(x[1] - 0.5), x[0] - 0.5, 0.3); };
  velocity.div = [](const core::Vec<3>&, double) { return 0.0; };
  constexpr double kInflowValue = 7.0;
  auto inflow = [](const core::Vec<3>&, const core::Vec<3>&, double) { return kInflowValue; };
  std::vector<double> q(ghosted.padded_size(), -99.0);
  auto at = [&](int i, int j, int l) -> double& { return q[ghosted.offset(core::Index<3>{i, j, l})]; };
  for (int l = 0; l < cells[2]; ++l)
    for (int j = 0; j < cells[1]; ++j)
      for (int i = 0; i < cells[0]; ++i) at(i, j, l) = quartic(i, j, l);
  {
    const fv::FaceVelocities<3> faces(ghosted, box, velocity);
    fv::GhostFill<3> fill(ghosted, box, faces, rows, 4, inflow);
    for (int a = 0; a < 3; ++a) fill.fill_axis(a, 0.0, q.data(), nullptr);
    double worst = 0;
    long checked = 0;
    const int g = fv::kGhostLayers;
    for (int l = -g; l < cells[2] + g; ++l)
      for (int j = -g; j < cells[1] + g; ++j)
        for (int i = -g; i < cells[0] + g; ++i) {
          const int outside = (i < 0 || i >= cells[0]) + (j < 0 || j >= cells[1]) + (l < 0 || l >= cells[2]);
          if (outside != 1) continue;  // the stencils act axis by axis: no edge or corner ghosts
          worst = std::max(worst, std::abs(at(i, j, l) - quartic(i, j, l)));
          ++checked;
        }
    CHECK(checked == 2 * g * (cells[0] * cells[1] + cells[1] * cells[2] + cells[0] * cells[2]));
    CHECK(worst <= 1e-12);
  }
  // Inflow-outflow: the inflow value where the boundary face's velocity points into the box, else the
  // extrapolation; the inflow from a cell average per ghost cell, then from a whole slab per side.
  for (int a = 0; a < 3; ++a)
    box.boundary[a] = {core::Boundary::kInflowOutflow, core::Boundary::kInflowOutflow};
  const fv::FaceVelocities<3> faces(ghosted, box, velocity);
  long inflow_cells = 0, wrong = 0;
  for (const bool by_slab : {false, true}) {
    fv::GhostFill<3> fill(ghosted, box, faces, rows, 4, inflow);
    const double want_inflow = by_slab ? kInflowValue + 1 : kInflowValue;
    if (by_slab)
      fill.set_slab_inflow([&](const core::Grid<3>& slab, double) {
        return std::optional<std::vector<double>>(std::vector<double>(slab.interior_size(), want_inflow));
      });
    for (int a = 0; a < 3; ++a) fill.fill_axis(a, 0.0, q.data(), nullptr);
    for (int a = 0; a < 3; ++a)
      for (int side = 0; side < 2; ++side)
        for (int k = 1; k <= fv::kGhostLayers; ++k)
          for (int v = 0; v < cells[(a + 2) % 3]; ++v)
            for (int w = 0; w < cells[(a + 1) % 3]; ++w) {
              core::Index<3> c{}, f{};
              c[a] = side == 0 ? -k : cells[a] - 1 + k;
              c[(a + 1) % 3] = w;
              c[(a + 2) % 3] = v;
              f = c;
              f[a] = side == 0 ? 0 : cells[a];
              const double u = faces.at(a, f);
              const bool in = side == 0 ? u > 0 : u < 0;
              inflow_cells += in;
              const double want = in ? want_inflow : quartic(c[0], c[1], c[2]);
              wrong += std::abs(at(c[0], c[1], c[2]) - want) > 1e-12;
            }
  }
  CHECK(wrong == 0);
  CHECK(inflow_cells > 100);  // both kinds on the x and y sides, inflow at the low z side
}

TEST_CASE(
    "Inflow ghosts by quadrature are filled by every thread, one inflow side or two, with the same bits",
    "[unit][fv]") {
  // Serial before: an expression profile's inflow on expansion_3d at 32^3 was 99 % of the run, on one thread.
  const std::array<int, 3> cells{40, 40, 40};
  core::Box<3> box;
  box.lo = core::Vec<3>(0, 0, 0);
  box.hi = core::Vec<3>(1, 1, 1);
  for (int a = 0; a < 3; ++a) box.boundary[a] = {core::Boundary::kInflow, core::Boundary::kOutflow};
  const core::Grid<3> grid(box.lo, box.hi, cells);
  const core::Grid<3> ghosted = grid.with_ghost(fv::kGhostLayers);
  const fv::RowLayout<3> rows(ghosted);
  core::VelocityField<3> velocity;
  velocity.name = "uniform";
  velocity.u = [](const core::Vec<3>&, double) { return core::Vec<3>(1.0, 0.5, 0.25); };
  velocity.div = [](const core::Vec<3>&, double) { return 0.0; };
  const fv::FaceVelocities<3> faces(ghosted, box, velocity);
  std::array<std::atomic<long>, 2> calls{};
  auto inflow = [&calls](const core::Vec<3>& lo, const core::Vec<3>& hi, double t) {
    const int thread = omp_get_thread_num();
    if (thread < 2) ++calls[thread];
    return std::sin(3 * lo[0] + 2 * hi[1] - lo[2] + t);
  };
  auto fill = [&](int threads, int axis) {
    std::vector<double> q(ghosted.padded_size(), 0.5);
    for (auto& c : calls) c = 0;
    const int before = omp_get_max_threads();
    omp_set_num_threads(threads);
    fv::GhostFill<3> g(ghosted, box, faces, rows, 4, inflow);
    g.fill_axis(axis, 0.25, q.data(), nullptr);
    omp_set_num_threads(before);
    return q;
  };
  for (int axis = 0; axis < 3; ++axis) {
    INFO("axis " << axis);
    const auto one = fill(1, axis);
    CHECK(calls[1] == 0);
    const auto two = fill(2, axis);
    CHECK(calls[0] > 0);
    CHECK(calls[1] > 0);  // y and z: the inflow side's rows were all one thread's (static halves by side)
    CHECK(std::memcmp(one.data(), two.data(), one.size() * sizeof(double)) == 0);
  }
}
