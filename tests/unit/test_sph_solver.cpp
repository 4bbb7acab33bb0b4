// The SPH solver: settings are validated with file, key and value; lattice masses are exact cell integrals and the
// jitter is seeded; the exact density along trajectories matches the closed form; sum(m) and the projected grid
// mass equal the exact mass at t_end (issue 4, acceptance 5); ARKODE and RK4 agree; every case of the catalogue
// runs with its [sph] defaults.
#include <omp.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>

#include "compare/measure.hpp"
#include "core/errors.hpp"
#include "sph/sph_solver.hpp"
#include "tests/case_path.hpp"
#include "tests/thresholds.hpp"

using namespace masslab;

namespace {

std::string input_error(const std::vector<std::string>& sets) {
  try {
    const auto c = tests::load<1>("compressible_sph_1d", sets);
    sph::SphSolver<1> solver(c);
  } catch (const core::InputError& e) {
    return e.key() + " | " + e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("Bad SPH settings are input errors naming the key and value", "[unit][sph][solver]") {
  CHECK(input_error({"sph.kernel=cubic-spline"}).starts_with("sph.kernel | "));
  CHECK(input_error({"sph.kernel=cubic-spline"}).find("cubic-spline") != std::string::npos);
  CHECK(input_error({"sph.density=lagrangian"}).starts_with("sph.density | "));
  CHECK(input_error({"sph.integrator=leapfrog"}).starts_with("sph.integrator | "));
  CHECK(input_error({"sph.dehnen_aly=true", "sph.kernel=wendland-c2"}).starts_with("sph.dehnen_aly | "));
  // 8 particles at h/dx 2.5: support 5/8 of the period, more than half of it.
  CHECK(input_error({"sph.particles=8", "sph.h_over_dx=2.5"}).starts_with("sph.h_over_dx | "));
  CHECK(input_error({}) == "no error");
  const std::vector<std::string> c3_sets{"sph.particles=8", "sph.grid=8", "sph.dehnen_aly=true"};
  const auto c3 = tests::load<3>("lattice_sph_3d", c3_sets);
  CHECK_THROWS_AS(sph::SphSolver<3>(c3), core::InputError);  // cubic: the fit is for Wendland kernels
  auto wendland_sets = c3_sets;
  wendland_sets.push_back("sph.kernel=wendland-c2");
  CHECK_NOTHROW(sph::SphSolver<3>(tests::load<3>("lattice_sph_3d", wendland_sets)));
}

TEST_CASE("Lattice masses are the exact cell integrals of rho0, the jitter is seeded and bounded",
          "[unit][sph][solver]") {
  const auto c = tests::load<1>("compressible_sph_1d", {"sph.particles=50"});
  const sph::SphSolver<1> solver(c);
  // rho0 = 1 + 0.25 sin(2 pi x) integrates to exactly 1 over the period.
  CHECK(solver.total_mass() == Approx(1.0).epsilon(1e-14));
  const double dx = 1.0 / 50;
  const auto x = solver.positions();
  for (std::size_t i = 0; i < x.size(); ++i) CHECK(x[i][0] == Approx((i + 0.5) * dx).epsilon(1e-14));
  const auto a = tests::load<2>("rotation_2d", {"sph.particles=12", "sph.grid=12", "sph.jitter=0.3", "sph.seed=5"});
  const sph::SphSolver<2> ja(a), jb(a);
  const auto b = tests::load<2>("rotation_2d", {"sph.particles=12", "sph.grid=12", "sph.jitter=0.3", "sph.seed=6"});
  const sph::SphSolver<2> jc(b);
  const auto pa = ja.positions(), pb = jb.positions(), pc = jc.positions();
  CHECK(pa == pb);
  CHECK(pa != pc);
  const double h = (a.box.hi[0] - a.box.lo[0]) / 12;
  for (std::size_t i = 0; i < pa.size(); ++i) {
    const double cell = std::floor((pa[i][0] - a.box.lo[0]) / h);
    CHECK(std::abs(pa[i][0] - (a.box.lo[0] + (cell + 0.5) * h)) <= 0.3 * h + 1e-12);
  }
}

TEST_CASE("The exact density along each trajectory matches the closed form at the particle, to RK4's order",
          "[unit][sph][solver]") {
  double worst[2] = {0, 0};
  for (int level = 0; level < 2; ++level) {
    const auto c = tests::load<1>("compressible_sph_1d", {"sph.particles=" + std::to_string(64 << level)});
    sph::SphSolver<1> solver(c);
    solver.advance_to(c.t_end);
    const auto along = solver.exact_density();
    const auto x = solver.positions();
    for (std::size_t i = 0; i < x.size(); ++i)
      worst[level] = std::max(worst[level], std::abs(along[i] - c.exact(x[i], c.t_end)));
  }
  CHECK(worst[0] < tests::kTrajectoryExactTolerance);
  CHECK(worst[0] > 0);                 // two independent paths
  CHECK(worst[0] / worst[1] > 12.0);  // dt halves: RK4's 2^4 = 16
}

TEST_CASE("The particles and the projected grid hold the exact mass of rho0 at t_end, volume consistency is reported",
          "[unit][sph][solver]") {
  // rho0 = 1 + 0.25 sin(2 pi x) over one period of [0, 1]: the exact mass is 1, in the flow at every time.
  constexpr double kExactMass = 1.0;
  for (const std::string density : {"summation", "continuity", "continuity-corrected"}) {
    INFO(density);
    const auto c = tests::load<1>("compressible_sph_1d", {"sph.particles=64", "sph.density=" + density});
    sph::SphSolver<1> solver(c);
    solver.advance_to(c.t_end);
    // Every particle still counted once inside the periodic box after moving a quarter period.
    CHECK(solver.particle_mass() == Approx(kExactMass).epsilon(1e-14));
    // Through an independent path: the kernel interpolant integrated over the cells of the projection grid,
    // at t = 0 and at t_end.
    const auto r = compare::run_solver("sph", c, false);
    CHECK(r.mass0 == Approx(kExactMass).epsilon(1e-13));
    CHECK(r.mass == Approx(kExactMass).epsilon(1e-13));
    CHECK(std::abs(*r.extra("volume_consistency")) < 0.05);  // about the density error at 64 particles, ~2e-2
    CHECK(r.native_norms->L2 < 0.02);
    CHECK(*r.extra("pair_interactions_per_s") > 0);
    // particle-steps/s: 64 particles x the steps taken in the measured wall time.
    REQUIRE(compare::particle_steps_per_s(r).has_value());
    CHECK(*compare::particle_steps_per_s(r) == Approx(64.0 * static_cast<double>(r.steps) / r.wall_s).epsilon(1e-12));
  }
}

TEST_CASE("ARKODE and RK4 move the particles to the same place", "[unit][sph][solver]") {
  const auto rk4 = tests::load<1>("compressible_sph_1d", {"sph.particles=32", "sph.density=continuity-corrected"});
  const auto ark = tests::load<1>("compressible_sph_1d", {"sph.particles=32", "sph.density=continuity-corrected",
                                                         "sph.integrator=arkode", "sph.rtol=1e-10", "sph.atol=1e-12"});
  sph::SphSolver<1> a(rk4), b(ark);
  a.advance_to(rk4.t_end);
  b.advance_to(rk4.t_end);
  const auto xa = a.positions(), xb = b.positions();
  for (std::size_t i = 0; i < xa.size(); ++i) {
    CHECK(xa[i][0] == Approx(xb[i][0]).margin(1e-8));
    CHECK(a.density()[i] == Approx(b.density()[i]).epsilon(1e-6));  // RK4's time error at dt = 4e-3
  }
}

TEST_CASE("Particles leaving a periodic side come back in through the other, every one of them",
          "[unit][sph][solver]") {
  // A 16^3 lattice translated by u t = (0.25, 0.125, 0.0625) of the unit box in 15 RK4 steps: whole planes of
  // particles cross each side, several in most blocks of the step's wrap, and each must land in [lo, hi) at
  // its translated place (to the steps' round-off).
  // Summation density steps block by block (steps_local, wrapped there); continuity density steps the whole
  // state, then wraps it (wrap_positions).
  const std::string density = GENERATE(as<std::string>{}, "summation", "continuity");
  INFO(density);
  const auto c =
      tests::load<3>("lattice_sph_3d", {"sph.particles=[16, 16, 16]", "sph.grid=[8, 8, 8]",
                                        "output.snapshots=[0.25]", "sph.density=\"" + density + "\""});
  sph::SphSolver<3> s(c);
  const auto x0 = s.positions();
  s.advance_to(c.t_end);
  const auto x = s.positions();
  const core::Vec<3> moved(0.25, 0.125, 0.0625);
  long outside = 0, misplaced = 0;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      outside += !(x[i][a] >= 0.0 && x[i][a] < 1.0);
      const double expected = std::fmod(x0[i][a] + moved[a], 1.0);
      misplaced += std::abs(x[i][a] - expected) > 1e-12;
    }
  CHECK(outside == 0);
  CHECK(misplaced == 0);
  CHECK(s.steps() > 1);
}

TEST_CASE("SPH steps taken in passes give the bits and the hook calls of one step at a time",
          "[unit][sph][solver]") {
  // Summation density under a uniform field: the particles move on their own, and the steps run in passes
  // (steps_local) unless every step's state is wanted. Three runs: on_step without wants_state (one step a
  // pass), wants_state true at step 7 only (passes of 7 and of the rest), no hooks (one pass).
  const auto c = tests::load<3>(
      "lattice_sph_3d", {"sph.particles=[16, 16, 16]", "sph.grid=[8, 8, 8]", "output.snapshots=[0.25]"});
  struct Call {
    double t, solver_t;
    long solver_steps;
  };
  std::vector<double> each;
  sph::SphRunOptions one;
  one.on_step = [&](double t) { each.push_back(t); };
  sph::SphSolver<3> a(c, one);
  a.advance_to(c.t_end);

  std::vector<Call> calls;
  const sph::SphSolver<3>* self = nullptr;
  std::vector<long> asked;
  sph::SphRunOptions passes;
  passes.on_step = [&](double t) { calls.push_back({t, self->time(), self->steps()}); };
  passes.wants_state = [&](double, long steps) {
    asked.push_back(steps);
    return steps == 7;
  };
  sph::SphSolver<3> b(c, passes);
  self = &b;
  b.advance_to(c.t_end);

  sph::SphSolver<3> quiet(c);
  quiet.advance_to(c.t_end);

  REQUIRE(a.steps() > 8);
  CHECK(b.steps() == a.steps());
  CHECK(quiet.steps() == a.steps());
  const auto xa = a.positions(), xb = b.positions(), xq = quiet.positions();
  REQUIRE(xa.size() == xb.size());
  CHECK(std::memcmp(xa.data(), xb.data(), xa.size() * sizeof(xa[0])) == 0);
  CHECK(std::memcmp(xa.data(), xq.data(), xa.size() * sizeof(xa[0])) == 0);
  // One call a step with that step's time; the state is that step's at 7 and at the end, later before them.
  REQUIRE(calls.size() == each.size());
  long later = 0;
  for (std::size_t q = 0; q < calls.size(); ++q) {
    INFO("step " << q + 1);
    CHECK(std::memcmp(&calls[q].t, &each[q], sizeof(double)) == 0);
    const bool current = q + 1 == 7 || q + 1 == calls.size();
    CHECK((calls[q].solver_t == calls[q].t) == current);
    CHECK(calls[q].solver_steps == (q + 1 <= 7 ? 7 : a.steps()));
    later += calls[q].solver_t > calls[q].t;
  }
  CHECK(later == a.steps() - 2);
  // Every step but the plan's last is asked about, in order.
  std::vector<long> expected;
  for (long k = 1; k < a.steps(); ++k) expected.push_back(k);
  CHECK(asked == expected);
}

TEST_CASE("Every case of the catalogue runs with its [sph] settings", "[unit][sph][solver]") {
  int ran = 0;
  for (const auto& e : std::filesystem::directory_iterator(MASSLAB_CASES_DIR)) {
    if (e.path().extension() != ".toml") continue;
    INFO(e.path().filename().string());
    // Small lattices and 2-point quadrature (exact cell averages, lattice masses) keep this a unit test.
    const std::string n = core::case_summary(e.path().string()).first.ends_with("_3d") ? "10" : "16";
    const auto any =
        core::load_case(e.path().string(), {"sph.particles=" + n, "sph.grid=" + n, "exact.quadrature=2"});
    std::visit(
        [&](const auto& c0) {
          auto c = c0;
          c.t_end = 0.05 * c0.t_end;
          c.output.snapshots = {c.t_end};
          const auto r = compare::run_solver("sph", c, false);
          CHECK(std::isfinite(r.norms.L1));
          CHECK(std::isfinite(r.native_norms->L2));
          ++ran;
        },
        any);
  }
  CHECK(ran >= 8);
}

TEST_CASE("The SPH grid projection is bit-identical on 1 and 2 threads", "[unit][sph][solver][threads]") {
  // Issue 9: per-thread partial grids added in thread order differed by up to 1.4e-15 between 1 and 2 threads.
  // 2D, 64^2 particles (above the threading threshold), jittered so that the sums are not symmetric.
  const auto c = tests::load<2>("rotation_2d", {"sph.particles=64", "sph.grid=48", "sph.jitter=0.2", "t_end=0.05",
                                                "output.snapshots=[0.05]"});
  const int previous = omp_get_max_threads();
  std::vector<std::vector<double>> fields;
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    sph::SphSolver<2> s(c);
    s.advance_to(c.t_end);
    fields.push_back(s.cell_averages(s.grid()));
  }
  omp_set_num_threads(previous);
  REQUIRE(fields[0].size() == fields[1].size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < fields[0].size(); ++i) differ += fields[0][i] != fields[1][i];
  CHECK(differ == 0);
}

TEST_CASE("A snapshot where a reversing field is at rest does not hand SPH one huge step", "[unit][sph][solver]") {
  // swirl_2d reverses at T/2 = 0.75, where u = 0: the step rule looked at the step's start only and took one
  // step of 0.75 from the snapshot to T (error 2.6e-2 against 1.8e-3 without the snapshot, 64^2 particles).
  const std::vector<std::string> common{"sph.particles=32", "fv.cells=32"};
  auto with = common, without = common;
  with.push_back("output.snapshots=[0.0,0.75,1.5]");
  without.push_back("output.snapshots=[0.0,1.5]");
  const auto a = compare::run_solver("sph", tests::load<2>("swirl_2d", with));
  const auto b = compare::run_solver("sph", tests::load<2>("swirl_2d", without));
  CHECK(std::abs(a.steps - b.steps) <= 3);
  CHECK(a.norms.L1 == Approx(b.norms.L1).epsilon(0.05));
}

TEST_CASE("A separable field's velocity is u(x, 0) g(t) bit for bit", "[unit][sph][solver][velocity]") {
  // The contract of VelocityField::time_factor and shape that SPH's CFL probes and first stages (they scale
  // u(x, 0)) and the traced characteristics (g once a batch) rely on.
  const auto swirl = tests::load<2>("swirl_2d");
  const auto deformation = tests::load<3>("deformation_3d");
  REQUIRE((swirl.velocity.time_factor && swirl.velocity.shape));
  REQUIRE((deformation.velocity.time_factor && deformation.velocity.shape));
  long checked = 0;
  for (int i = 0; i < 200; ++i) {
    const double t = 0.0137 * i, a = std::fmod(0.618034 * i, 1.0), b = std::fmod(0.414214 * i + 0.1, 1.0);
    const core::Vec<2> x2(a, b);
    const core::Vec<2> u2 = swirl.velocity.u(x2, 0.0) * swirl.velocity.time_factor(t);
    const core::Vec<2> w2 = swirl.velocity.u(x2, t),
                       s2 = swirl.velocity.shape(x2) * swirl.velocity.time_factor(t);
    CHECK(std::memcmp(u2.data(), w2.data(), sizeof u2) == 0);
    CHECK(std::memcmp(s2.data(), w2.data(), sizeof s2) == 0);
    const core::Vec<3> x3(a, b, std::fmod(a + b, 1.0));
    const core::Vec<3> u3 = deformation.velocity.u(x3, 0.0) * deformation.velocity.time_factor(t);
    const core::Vec<3> w3 = deformation.velocity.u(x3, t);
    const core::Vec<3> s3 = deformation.velocity.shape(x3) * deformation.velocity.time_factor(t);
    CHECK(std::memcmp(u3.data(), w3.data(), sizeof u3) == 0);
    CHECK(std::memcmp(s3.data(), w3.data(), sizeof s3) == 0);
    checked += u2.norm() > 0 && u3.norm() > 0;
  }
  CHECK(checked > 150);  // points where the fields do not vanish
}

TEST_CASE("SPH steps under a separable field are those of the same field evaluated in full",
          "[unit][sph][solver]") {
  // Separable fields: the CFL probes scale the particles' u(x, 0), computed once a step. Without time_factor
  // the probes evaluate u(x, t) at every particle each time: the same steps, bit for bit, and the same
  // particles.
  const auto c = tests::load<2>(
      "swirl_2d", {"sph.particles=[24, 24]", "fv.cells=[12, 12]", "output.snapshots=[0.0, 0.75, 1.5]"});
  auto plain = c;
  plain.velocity.time_factor = {};
  sph::SphSolver<2> a(c), b(plain);
  for (double t : {0.3, 0.75, 1.5}) {
    a.advance_to(t);
    b.advance_to(t);
    CHECK(a.steps() == b.steps());
    const auto xa = a.positions(), xb = b.positions();
    REQUIRE(xa.size() == xb.size());
    CHECK(std::memcmp(xa.data(), xb.data(), xa.size() * sizeof(xa[0])) == 0);
  }
  CHECK(a.steps() > 30);
}

TEST_CASE("An open-box mass between density evaluations is that of a density evaluated there (variable h)",
          "[unit][sph][solver]") {
  // expansion_1d spreads the particles, so h grows. The mass of a history row, between density evaluations,
  // is the interpolant's mass in the box with h carried from the last evaluation by each particle's volume
  // change (summation) or taken from the continuity density; `truth` evaluates the density at every step
  // (advance_to(time()) from the hook) before it reads the mass. The particles move the same in both runs.
  // The hook of the last step sees the density of t_end: its row is the run's final mass.
  for (const std::string density : {"summation", "continuity"}) {
    INFO(density);
    const auto c = tests::load<1>("expansion_1d", {"sph.density=\"" + density + "\""});
    std::vector<double> rows, truth;
    sph::SphSolver<1>* self = nullptr;
    sph::SphRunOptions row_options, truth_options;
    std::vector<double> hook_density;  // what the hook of the last step sees
    row_options.on_step = [&](double) {
      rows.push_back(self->mass());
      if (self->time() == c.t_end) hook_density.assign(self->density().begin(), self->density().end());
    };
    truth_options.on_step = [&](double) {
      self->advance_to(self->time());
      truth.push_back(self->mass());
    };
    sph::SphSolver<1> a(c, row_options);
    self = &a;
    a.advance_to(c.t_end);
    sph::SphSolver<1> b(c, truth_options);
    self = &b;
    b.advance_to(c.t_end);
    REQUIRE(rows.size() == truth.size());
    REQUIRE(rows.size() > 10);
    double worst = 0;
    for (std::size_t k = 0; k < rows.size(); ++k)
      worst = std::max(worst, std::abs(rows[k] - truth[k]) / truth[k]);
    INFO("worst relative difference " << worst << ", t_end row " << rows.back() << " against "
                                      << truth.back());
    CHECK(std::memcmp(&rows.back(), &truth.back(), sizeof(double)) == 0);  // the t_end row: its own density
    if (density == "continuity")
      CHECK(worst == 0);
    else
      CHECK(worst < 1e-6);
    CHECK(a.mass() == rows.back());
    REQUIRE(hook_density.size() == a.density().size());
    CHECK(std::memcmp(hook_density.data(), a.density().data(), hook_density.size() * sizeof(double)) == 0);
  }
}
