// The part of a kernel inside a box (sph/kernel_box_fraction.*): exact halves, quarters and eighths on faces,
// edges and corners; the 2^D parts that D planes through one point cut sum to one (every topology of the 3D
// parts, the two-piece one between three caps included); agreement with nested adaptive quadrature (GSL QAG)
// of W over the box; and SphSolver::mass(), which sums m_j phi_j, against the grid projection on an open box.
#include <catch2/catch.hpp>

#include <omp.h>

#include <array>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <random>
#include <vector>

#include "core/quadrature.hpp"
#include "core/summation.hpp"
#include "sph/kernel_box_fraction.hpp"
#include "sph/sph_solver.hpp"
#include "tests/case_path.hpp"

using namespace masslab;
using sph::KernelKind;

namespace {

constexpr double kNoFace = std::numeric_limits<double>::infinity();

template <int D>
using Distances = std::array<std::array<double, 2>, D>;

template <int D>
Distances<D> no_faces() {
  Distances<D> d;
  for (auto& a : d) a = {kNoFace, kNoFace};
  return d;
}

// The integral of W(|x|, 1) over the box {-d_lo < x_a < d_hi} by GSL's QAG nested D deep, to 1e-11.
template <int D>
double nested_adaptive(KernelKind kernel, const Distances<D>& d) {
  const double q = sph::kernel_support(kernel);
  std::function<double(int, double)> level = [&](int a, double r2) -> double {
    const double reach = std::sqrt(std::max(0.0, q * q - r2));
    const double lo = std::max(-reach, -d[a][0]), hi = std::min(reach, d[a][1]);
    if (!(hi > lo)) return 0.0;
    auto f = [&](double x) {
      return a + 1 == D ? sph::kernel_w<D>(kernel, std::sqrt(r2 + x * x), 1.0) : level(a + 1, r2 + x * x);
    };
    return (hi - lo) * core::adaptive_average_1d(f, lo, hi, 1e-11);
  };
  return level(0, 0.0);
}

}  // namespace

TEST_CASE("The kernel's part inside a box is a half on a face, a quarter on an edge, an eighth at a corner",
          "[unit][sph][box_fraction]") {
  for (KernelKind k : sph::kAllKernels) {
    INFO(sph::kernel_name(k));
    const sph::KernelBoxFraction<1> f1(k);
    const sph::KernelBoxFraction<2> f2(k);
    const sph::KernelBoxFraction<3> f3(k);
    auto d1 = no_faces<1>();
    CHECK(f1(d1) == 1.0);
    d1[0][1] = 0.0;
    CHECK(f1(d1) == Approx(0.5).epsilon(1e-13));
    d1[0][1] = -sph::kernel_support(k);  // the support wholly beyond the face
    CHECK(f1(d1) == 0.0);
    auto d2 = no_faces<2>();
    d2[0][0] = 0.0;
    CHECK(f2(d2) == Approx(0.5).epsilon(1e-13));
    d2[1][1] = 0.0;
    CHECK(f2(d2) == Approx(0.25).epsilon(1e-13));
    auto d3 = no_faces<3>();
    d3[2][0] = 0.0;
    CHECK(f3(d3) == Approx(0.5).epsilon(1e-12));
    d3[0][1] = 0.0;
    CHECK(f3(d3) == Approx(0.25).epsilon(1e-12));
    d3[1][0] = 0.0;
    CHECK(f3(d3) == Approx(0.125).epsilon(1e-12));
    d3[1][0] = 1.01 * sph::kernel_support(k);  // that face out of reach: the edge again
    CHECK(f3(d3) == Approx(0.25).epsilon(1e-12));
  }
}

TEST_CASE("The 2^D parts of a kernel cut by D planes through one point sum to one",
          "[unit][sph][box_fraction]") {
  std::mt19937_64 engine(5);
  for (KernelKind k : sph::kAllKernels) {
    INFO(sph::kernel_name(k));
    const double q = sph::kernel_support(k);
    std::uniform_real_distribution<double> u(-1.05 * q, 1.05 * q);
    const sph::KernelBoxFraction<2> f2(k);
    const sph::KernelBoxFraction<3> f3(k);
    // (0.4, 1.1, 0.25) h from the corner: between r = 1.128 h and 1.196 h the part beyond the three planes is
    // two pieces, which Gauss-Bonnet alone (one piece assumed) got wrong by 7e-3 of the kernel's mass.
    std::vector<std::array<double, 3>> points{{0.4, 1.1, 0.25}, {0.0, 0.0, 0.0}};
    for (int i = 0; i < 40; ++i) points.push_back({u(engine), u(engine), u(engine)});
    for (const auto& p : points) {
      INFO("planes at " << p[0] << ", " << p[1] << ", " << p[2]);
      double sum2 = 0.0, sum3 = 0.0;
      for (int part = 0; part < 8; ++part) {
        // Part `part` lies below the plane of axis a (the box's upper face at p_a) or above it (its lower
        // face at -p_a).
        Distances<3> d = no_faces<3>();
        for (int a = 0; a < 3; ++a) d[a][(part >> a & 1) ? 0 : 1] = (part >> a & 1) ? -p[a] : p[a];
        sum3 += f3(d);
        if (part < 4) sum2 += f2({d[0], d[1]});
      }
      CHECK(sum2 == Approx(1.0).epsilon(1e-10));
      CHECK(sum3 == Approx(1.0).epsilon(1e-9));
    }
  }
}

TEST_CASE("The kernel's part inside a box agrees with nested adaptive quadrature of W over the box",
          "[unit][sph][box_fraction]") {
  for (KernelKind k :
       {KernelKind::kCubic, KernelKind::kQuintic, KernelKind::kWendlandC4, KernelKind::kGaussian}) {
    INFO(sph::kernel_name(k));
    const sph::KernelBoxFraction<2> f2(k);
    const sph::KernelBoxFraction<3> f3(k);
    // Near one face, an edge and a corner, outside the box, and (the inclusion-exclusion path) between both
    // faces of an axis narrower than the support.
    const std::vector<Distances<2>> cases2{{{{0.3, kNoFace}, {kNoFace, kNoFace}}},
                                           {{{0.7, kNoFace}, {kNoFace, -0.4}}},
                                           {{{-0.2, kNoFace}, {0.9, kNoFace}}},
                                           {{{0.6, 0.5}, {kNoFace, 1.3}}},
                                           {{{-0.0082, kNoFace}, {-0.2155, kNoFace}}}};
    for (const auto& d : cases2) CHECK(f2(d) == Approx(nested_adaptive<2>(k, d)).epsilon(0).margin(1e-9));
    const std::vector<Distances<3>> cases3{
        {{{0.7, kNoFace}, {kNoFace, -0.4}, {0.5, kNoFace}}},
        {{{0.4, kNoFace}, {1.1, kNoFace}, {kNoFace, 0.25}}},
        {{{0.6, 0.5}, {kNoFace, 1.3}, {kNoFace, kNoFace}}},
        // the circles of the two planes meet at r = 0.9988 h, near the knot at
        // h: Gauss-Legendre past that point was off by 1.3e-7 unmapped
        {{{0.9596, kNoFace}, {-0.2772, kNoFace}, {kNoFace, kNoFace}}}};
    for (const auto& d : cases3) CHECK(f3(d) == Approx(nested_adaptive<3>(k, d)).epsilon(0).margin(1e-8));
  }
  // Planes at the same distance up to rounding (expansion_3d at 10^3 particles: x = (-0.3 - 6e-17, -1.7,
  // -1.7), h = 0.39998944162233663, box [-1, 1]^3): a piece between two of those points, one rounding error
  // wide, gave NaN.
  for (KernelKind k : {KernelKind::kCubic, KernelKind::kQuintic}) {
    const sph::KernelBoxFraction<3> f3(k);
    const double h = 0.39998944162233663, x[3] = {-0.29999999999999993, -1.7, -1.7};
    Distances<3> d;
    for (int a = 0; a < 3; ++a) d[a] = {(x[a] + 1.0) / h, (1.0 - x[a]) / h};
    CHECK(f3(d) == Approx(nested_adaptive<3>(k, d)).epsilon(0).margin(1e-8));
    const Distances<3> near_equal{{{0.5, kNoFace}, {std::nextafter(-0.5, 0.0), kNoFace}, {kNoFace, 0.5}}};
    CHECK(f3(near_equal) == Approx(nested_adaptive<3>(k, near_equal)).epsilon(0).margin(1e-8));
  }
  // Random faces within the support (one side of each axis), where the kink radii fall anywhere: a piece that
  // only starts at a square-root point, not near one, was off by up to 4e-5 in 2D.
  std::mt19937_64 engine(11);
  for (KernelKind k : {KernelKind::kCubic, KernelKind::kWendlandC2}) {
    INFO(sph::kernel_name(k));
    const double q = sph::kernel_support(k);
    std::uniform_real_distribution<double> u(-q, q);
    const sph::KernelBoxFraction<2> f2(k);
    const sph::KernelBoxFraction<3> f3(k);
    for (int i = 0; i < 60; ++i) {
      const Distances<2> d{{{u(engine), kNoFace}, {kNoFace, u(engine)}}};
      CHECK(f2(d) == Approx(nested_adaptive<2>(k, d)).epsilon(0).margin(1e-9));
    }
    for (int i = 0; i < 4; ++i) {
      const Distances<3> d{{{u(engine), kNoFace}, {kNoFace, u(engine)}, {u(engine), kNoFace}}};
      CHECK(f3(d) == Approx(nested_adaptive<3>(k, d)).epsilon(0).margin(1e-8));
    }
  }
}

TEST_CASE(
    "SPH mass on an open box is the interpolant's integral over the box: the projection's sum to its rule",
    "[unit][sph][box_fraction]") {
  // expansion_3d at 12^3 particles: its inflow reservoir and variable h put kernels across every face and
  // corner.
  const auto c = tests::load<3>("expansion_3d", {"sph.particles=[12,12,12]", "sph.grid=[12,12,12]"});
  sph::SphSolver<3> solver(c);
  solver.advance_to(0.2);
  const double by_fraction = solver.mass();
  const auto& grid = solver.grid();
  const double projected = core::neumaier_sum(solver.cell_averages(grid), grid.volume());
  // The projection's tensor rule (about 3e-4 of the density a cell) puts the parts beyond the faces within
  // 1e-6 of the mass here (measured 1.5e-7); counting the kernels of the particles inside as wholly inside
  // would be 8 % off.
  CHECK(std::abs(by_fraction - projected) <= 1e-6 * projected);
  CHECK(solver.particle_mass() > 1.05 * by_fraction);
  // The parts are summed in particle order: the same bits on 1 and 2 threads (about 7,000 particles, above the
  // threading threshold of 4096).
  REQUIRE(solver.positions().size() > 4096);
  const int previous = omp_get_max_threads();
  omp_set_num_threads(1);
  const double one = solver.mass();
  omp_set_num_threads(2);
  const double two = solver.mass();
  omp_set_num_threads(previous);
  CHECK(std::memcmp(&one, &two, sizeof one) == 0);
  CHECK(std::memcmp(&one, &by_fraction, sizeof one) == 0);
}
