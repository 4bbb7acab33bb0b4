// Finite volumes in 2D and 3D (issue 3): axis symmetry to the bit, orders on gaussian_3d, exact discrete
// divergence on the deformation field, boundedness of limited schemes, sparse sweeps, skipped axes, threads.
#include <catch2/catch.hpp>

#include <omp.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "compare/measure.hpp"
#include "fv/fv_solver.hpp"
#include "tests/case_path.hpp"
#include "tests/thresholds.hpp"

using namespace masslab;

namespace {

// A periodic box, a profile of one coordinate and a uniform velocity along that axis.
std::string axis_case(int dim, int axis) {
  const char* var = "xyz";
  std::string lo, hi, cells, u;
  for (int a = 0; a < dim; ++a) {
    lo += std::string(a ? ", " : "") + "0.0";
    hi += std::string(a ? ", " : "") + "1.0";
    cells += std::string(a ? ", " : "") + (a == axis ? "40" : "3");
    u += std::string(a ? ", " : "") + (a == axis ? "1.0" : "0.0");
  }
  const std::string text = "name = \"axis\"\ndim = " + std::to_string(dim) + "\nt_end = 0.5\n[domain]\nlo = [" + lo +
                           "]\nhi = [" + hi + "]\nboundary = \"periodic\"\n[initial]\nexpr = \"exp(-40*(" +
                           std::string(1, var[axis]) + "-0.4)^2)\"\n[velocity]\nfield = \"uniform\"\nparams = { u = [" +
                           u + "] }\n[exact]\nquadrature = 1\n[fv]\ncells = [" + cells +
                           "]\nscheme = \"weno5z\"\n[output]\nsnapshots = [0.5]\n";
  const auto path = std::filesystem::temp_directory_path() /
                    ("masslab_axis_" + std::to_string(::getpid()) + "_" + std::to_string(dim) + std::to_string(axis) + ".toml");
  std::ofstream(path) << text;
  return path.string();
}

template <int D>
compare::SolverReport run_axis(int axis) {
  return compare::run_solver("fv", std::get<core::Case<D>>(core::load_case(axis_case(D, axis))), false);
}

}  // namespace

TEMPLATE_TEST_CASE_SIG("A 1D profile advected along x, y or z gives bit-identical norms and mass",
                       "[verification][multid]", ((int D), D), 2, 3) {
  const auto x = run_axis<D>(0);
  for (int axis = 1; axis < D; ++axis) {
    INFO("axis " << axis);
    const auto r = run_axis<D>(axis);
    CHECK(r.steps == x.steps);
    CHECK(r.norms.L1 == x.norms.L1);  // exact equality: the same arithmetic in a different memory order
    CHECK(r.norms.L2 == x.norms.L2);
    CHECK(r.norms.Linf == x.norms.Linf);
    CHECK(r.mass == x.mass);
    CHECK(r.mass0 == x.mass0);
  }
  CHECK(x.norms.L1 > 0);
}

TEST_CASE("gaussian_3d: WENO5-Z fifth order between 32^3 and 64^3, PLM-MC second order up to 128^3",
          "[verification][multid]") {
  const auto weno = compare::converge(compare::solver_entry("fv"), tests::load<3>("gaussian_3d", {"fv.scheme=weno5z"}), {32, 64}, 1.6667);
  CHECK(*weno.levels.back().order_L1 >= tests::kGaussian3dWenoOrder);
  const auto mc =
      compare::converge(compare::solver_entry("fv"), tests::load<3>("gaussian_3d", {"fv.scheme=plm-mc"}), {32, 64, 128}, std::nullopt);
  CHECK(*mc.levels[1].order_L1 >= tests::kGaussian3dMcOrder);            // measured 1.75
  CHECK(*mc.levels[2].order_L1 >= tests::kGaussian3dMcAsymptoticOrder);  // measured 1.84
}

TEST_CASE("The deformation field keeps a uniform density uniform to 1e-13 over its full period",
          "[verification][multid][divergence]") {
  // Face fluxes from the circulation of the vector potential: the discrete divergence vanishes to round-off.
  auto c = tests::load<3>("deformation_3d", {"fv.cells=24", "initial.params.inside=2.0", "initial.params.outside=2.0",
                                              "output.snapshots=[3.0]"});
  fv::FvSolver<3> s(c);
  s.advance_to(c.t_end);
  for (double v : s.density()) REQUIRE(std::abs(v - 2.0) <= 1e-13);
  // The sphere: mass conserved within C steps eps, and the solution at T compared with the initial one.
  const auto sphere = compare::run_solver("fv", tests::load<3>("deformation_3d", {"fv.cells=24", "output.snapshots=[3.0]"}), false);
  CHECK(std::abs(sphere.mass_drift) <=
        tests::kConservationC * sphere.steps * std::numeric_limits<double>::epsilon());
  CHECK(sphere.norms.rel_L1 > 0);  // measured against rho0 (the closed form at t = T), not trivially zero
  // The case's PLM-MC against first-order donor cell on the same grid and run: at 24^3 (a radius of 3.6 cells)
  // both smear the sphere beyond its own L1 norm, but the limited slopes must still bring it back closer
  // (measured rel_L1 1.44 against 1.80); a limiter that fell back to zero slopes would be donor cell.
  const auto donor = compare::run_solver(
      "fv", tests::load<3>("deformation_3d", {"fv.cells=24", "output.snapshots=[3.0]", "fv.scheme=donor"}), false);
  INFO("rel_L1: plm-mc " << sphere.norms.rel_L1 << ", donor " << donor.norms.rel_L1);
  CHECK(sphere.norms.rel_L1 < 0.9 * donor.norms.rel_L1);
}

namespace {

// A cellular flow as user expressions, psi = sin(2 pi x) sin(4 pi y) / (8 pi), in 2D, or in 3D with w = 0 and
// A = (0, 0, psi), with or without its own potential. (A product psi = f(x) f(y) would not do: its point velocities
// at face centres telescope exactly on a square grid.)
std::string cellular_expression_case(int dim, bool potential) {
  std::string text = "name = \"cellular_expr\"\ndim = " + std::to_string(dim) + "\nt_end = 0.5\n[domain]\n";
  text += dim == 2 ? "lo = [0.0, 0.0]\nhi = [1.0, 1.0]\n" : "lo = [0.0, 0.0, 0.0]\nhi = [1.0, 1.0, 1.0]\n";
  text += "boundary = \"periodic\"\n[initial]\nexpr = \"2\"\n[velocity]\n";
  const std::string u = "\"sin(2*_pi*x)*cos(4*_pi*y)/2\", \"-cos(2*_pi*x)*sin(4*_pi*y)/4\"";
  const std::string psi = "\"sin(2*_pi*x)*sin(4*_pi*y)/(8*_pi)\"";
  text += "expr = [" + u + (dim == 3 ? ", \"0\"]\n" : "]\n");
  if (potential) text += dim == 2 ? "stream_function = " + psi + "\n" : "vector_potential = [\"0\", \"0\", " + psi + "]\n";
  text += "[exact]\nquadrature = 1\n[fv]\ncells = " + std::string(dim == 2 ? "[32, 32]" : "[16, 16, 4]") +
          "\nscheme = \"weno5z\"\n[output]\nsnapshots = [0.5]\n";
  const auto path = std::filesystem::temp_directory_path() /
                    ("masslab_cellular_expr_" + std::to_string(::getpid()) + "_" + std::to_string(dim) +
                     (potential ? "p" : "") + ".toml");
  std::ofstream(path) << text;
  return path.string();
}

template <int D>
double largest_departure_from_two(bool potential) {
  const auto c = std::get<core::Case<D>>(core::load_case(cellular_expression_case(D, potential)));
  fv::FvSolver<D> s(c);
  s.advance_to(c.t_end);
  double worst = 0;
  for (double v : s.density()) worst = std::max(worst, std::abs(v - 2.0));
  return worst;
}

}  // namespace

TEMPLATE_TEST_CASE_SIG("An expression field with its own potential keeps a uniform density uniform",
                       "[verification][multid][divergence]", ((int D), D), 2, 3) {
  // Face fluxes from psi (2D) or A = (0, 0, psi) (3D): the discrete divergence vanishes to round-off. Point
  // velocities at face centres do not telescope for this field (measured departure 1.5e-2 at 32^2, 5.2e-2 at
  // 16 x 16 x 4).
  CHECK(largest_departure_from_two<D>(true) <= 1e-13);
  CHECK(largest_departure_from_two<D>(false) > 1e-6);
}

TEST_CASE("Limited schemes keep the slotted disk and the swirled bell within [0, 1] at 128^2",
          "[verification][multid][bounds]") {
  for (const std::string name : {"zalesak_2d", "swirl_2d"}) {
    for (const std::string scheme : {"donor", "plm-minmod", "plm-mc", "plm-vanleer", "plm-superbee"}) {
      INFO(name << " " << scheme);
      const auto r = compare::run_solver("fv", tests::load<2>(name, {"fv.scheme=" + scheme, "output.snapshots=[]"}), false);
      CHECK(r.min >= -1e-12);
      CHECK(r.max <= 1 + 1e-12);
      CHECK(r.norms.L1 > 0);
    }
  }
}

TEST_CASE("The sparse sweep gives bit-identical fields and skips the empty rows", "[verification][multid][sparse]") {
  const std::vector<std::string> common{"fv.cells=48", "t_end=0.01", "output.snapshots=[]"};
  auto sparse_case = tests::load<3>("blob_sparse_3d", common);
  auto dense_sets = common;
  dense_sets.push_back("fv.sparse=false");
  const auto dense_case = tests::load<3>("blob_sparse_3d", dense_sets);
  fv::FvSolver<3> sparse(sparse_case), dense(dense_case);
  sparse.advance_to(sparse_case.t_end);
  dense.advance_to(dense_case.t_end);
  const auto a = sparse.density(), b = dense.density();
  REQUIRE(a.size() == b.size());
  CHECK(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
  long skipped = 0, computed = 0;
  for (int k = 0; k < 3; ++k) {
    skipped += sparse.counters().skipped_rows[k];
    computed += sparse.counters().face_rows[k];
    CHECK(dense.counters().skipped_rows[k] == 0);
  }
  CHECK(skipped > 2 * computed);  // a bell of radius 0.1: most rows are exactly zero
  // ... and in the rows it crosses, only the faces whose stencils reach it are computed.
  long faces = 0, dense_faces = 0;
  for (int k = 0; k < 3; ++k) faces += sparse.counters().faces[k], dense_faces += dense.counters().faces[k];
  INFO(faces << " faces computed in " << computed << " face rows of 48 or 49");
  CHECK(faces * 4 < computed * 48 * 3);  // 58 % measured (WENO5 tails widen the rows at 48^3)
  CHECK(dense_faces > 0);
}

TEST_CASE("fv.zero_below: sparse and dense keep the same bits, the mass is kept, the far tails stop spreading",
          "[verification][multid][sparse]") {
  // 48^3, 30 steps: WENO5-Z's nonzero tails (1e-80 and below) spread 3 cells a stage; zero fluxes for face
  // values below 1e-14 of the peak stop them, conservatively.
  const std::vector<std::string> common{"fv.cells=48", "t_end=0.125", "output.snapshots=[]"};
  auto with = [&](std::vector<std::string> extra) {
    auto sets = common;
    sets.insert(sets.end(), extra.begin(), extra.end());
    return tests::load<3>("blob_sparse_3d", sets);
  };
  const auto plain_case = with({"fv.zero_below=0"}), floor_case = with({"fv.zero_below=1e-14"}),
             dense_case = with({"fv.zero_below=1e-14", "fv.sparse=false"}),
             plain_dense_case = with({"fv.zero_below=0", "fv.sparse=false"});
  fv::FvSolver<3> plain(plain_case), floored(floor_case), dense(dense_case), plain_dense(plain_dense_case);
  plain.advance_to(plain_case.t_end);
  floored.advance_to(floor_case.t_end);
  dense.advance_to(dense_case.t_end);
  plain_dense.advance_to(plain_dense_case.t_end);
  const auto a = floored.density(), b = dense.density(), p = plain.density();
  REQUIRE(a.size() == b.size());
  CHECK(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
  // Without the floor the tails reach every row within a few steps, and from then on the sparse sweep chooses
  // its faces as dense mode does (every interior row flagged): the same bits as dense mode all along.
  const auto pd = plain_dense.density();
  REQUIRE(p.size() == pd.size());
  CHECK(std::memcmp(p.data(), pd.data(), p.size() * sizeof(double)) == 0);
  // Conservative: the mass is the initial one to round-off, as without the floor.
  CHECK(std::abs(floored.mass() - plain.mass()) <= 1e-13 * std::abs(plain.mass()));
  // Each stage drops at most the floor's flux on each of a cell's 6 faces (times CFL 0.4 and the stage weight),
  // so the solution (peak 1) moves by less than 6 x 1e-14 per stage anywhere (measured: 2.9e-12 after 81).
  double largest = 0;
  for (std::size_t i = 0; i < a.size(); ++i) largest = std::max(largest, std::abs(a[i] - p[i]));
  INFO("largest change " << largest << " after " << 3 * floored.steps() << " stages");
  CHECK(largest > 0);
  CHECK(largest < 6 * 1e-14 * 3 * static_cast<double>(floored.steps()));
  // ... and far fewer rows are left to compute.
  long rows_plain = 0, rows_floor = 0;
  for (int k = 0; k < 3; ++k) {
    rows_plain += plain.counters().face_rows[k];
    rows_floor += floored.counters().face_rows[k];
  }
  INFO("face rows computed: " << rows_plain << " without the floor, " << rows_floor << " with it");
  CHECK(rows_floor * 3 < rows_plain * 2);
}

TEST_CASE("A 2D case on a 3D grid with one cell in z does no z work", "[verification][multid]") {
  const auto c = tests::load<3>("gaussian_3d", {"fv.cells=[16, 16, 1]", "velocity.params.u=[1.0, 0.5, 0.0]",
                                                 "fv.scheme=plm-mc", "t_end=0.05", "output.snapshots=[]"});
  fv::FvSolver<3> s(c);
  s.advance_to(c.t_end);
  CHECK(s.counters().face_rows[0] > 0);
  CHECK(s.counters().face_rows[1] > 0);
  CHECK(s.counters().face_rows[2] == 0);
}

TEST_CASE("Results do not depend on the number of threads", "[verification][multid][threads]") {
  const auto c = tests::load<3>("deformation_3d", {"fv.cells=32", "t_end=0.1", "output.snapshots=[]"});
  const int before = omp_get_max_threads();
  omp_set_num_threads(1);
  fv::FvSolver<3> one(c);
  one.advance_to(c.t_end);
  omp_set_num_threads(2);
  fv::FvSolver<3> two(c);
  two.advance_to(c.t_end);
  omp_set_num_threads(before);
  CHECK(std::memcmp(one.density().data(), two.density().data(), one.density().size() * sizeof(double)) == 0);
  // At 32^3 the 2-thread run times stages forked and on one thread (fv/fork_choice.hpp): both kinds are in
  // it.
  CHECK(two.counters().forked_stages > 0);
  CHECK(two.counters().serial_stages >= fv::ForkChoice::kTrials / 2);
  CHECK(one.counters().forked_stages == 0);
}
