// SPH density estimates: the fused cell-list summation, the Verlet-list summation and a direct sum agree; the
// gradient-corrected continuity rate is exact for linear velocities (Bonet & Lok 1999); the Shepard filter keeps a
// constant; variable h solves h = eta (m/rho)^(1/D); the Dehnen & Aly factor; the grid projection keeps mass.
#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <random>

#include "core/quadrature.hpp"
#include "core/summation.hpp"
#include "sph/density.hpp"
#include "sph/projection.hpp"
#include "tests/thresholds.hpp"

using namespace masslab;
using sph::KernelKind;
using sph::Vec;

namespace {

template <int D>
core::Box<D> box_of(bool periodic) {
  core::Box<D> b;
  for (int a = 0; a < D; ++a) {
    b.lo[a] = 0.0;
    b.hi[a] = 1.0 + 0.25 * a;
    const auto kind = periodic ? core::Boundary::kPeriodic : core::Boundary::kOutflow;
    b.boundary[a] = {kind, kind};
  }
  return b;
}

// A jittered lattice of n per axis with masses rho0 * volume, rho0 = 1 + 0.3 x_0.
template <int D>
void jittered_lattice(const core::Box<D>& box, int n, double jitter, std::vector<Vec<D>>& x, std::vector<double>& m) {
  std::mt19937_64 engine(99);
  std::uniform_real_distribution<double> u(-jitter, jitter);
  long total = 1;
  for (int a = 0; a < D; ++a) total *= n;
  x.resize(total);
  m.resize(total);
  double volume = 1;
  for (int a = 0; a < D; ++a) volume *= box.length(a) / n;
  for (long i = 0; i < total; ++i) {
    long r = i;
    for (int a = 0; a < D; ++a) {
      const double dx = box.length(a) / n;
      x[i][a] = box.lo[a] + (r % n + 0.5 + u(engine)) * dx;
      r /= n;
    }
    m[i] = (1.0 + 0.3 * x[i][0]) * volume;
  }
}

template <int D>
double direct_sum(KernelKind k, const core::Box<D>& box, const std::vector<Vec<D>>& x, const std::vector<double>& m,
                  double h, std::size_t i) {
  core::NeumaierSum s;
  for (std::size_t j = 0; j < x.size(); ++j) s.add(m[j] * sph::kernel_w<D>(k, box.minimum_image(x[i] - x[j]).norm(), h));
  return s.value();
}

}  // namespace

TEMPLATE_TEST_CASE_SIG("Summation density: the fused cell-list sweep, Verlet lists and a direct sum agree",
                       "[unit][sph][density]", ((int D), D), 1, 2, 3) {
  for (bool periodic : {true, false}) {
    const auto box = box_of<D>(periodic);
    const int n = D == 1 ? 64 : D == 2 ? 20 : 12;
    std::vector<Vec<D>> x;
    std::vector<double> m;
    jittered_lattice<D>(box, n, 0.3, x, m);
    for (KernelKind k : sph::kAllKernels) {
      INFO(sph::kernel_name(k) << (periodic ? " periodic" : " open"));
      const double h = 1.3 / n, support = sph::kernel_support(k) * h;
      sph::CellList<D> cells(box, support);
      cells.build(x);
      std::vector<double> fused(x.size()), listed(x.size());
      const long pairs = sph::summation_density<D>(k, cells, m, std::span<const double>(&h, 1), fused);
      sph::NeighbourList<D> list(box, 1.2 * support);
      list.build(x);
      CHECK(sph::summation_density<D>(k, list, x, m, std::span<const double>(&h, 1), listed) == pairs);
      for (std::size_t i = 0; i < x.size(); i += 7) {
        const double direct = direct_sum<D>(k, box, x, m, h, i);
        CHECK(fused[i] == Approx(direct).epsilon(1e-13));
        CHECK(listed[i] == Approx(direct).epsilon(1e-13));
      }
      // Per-particle h through the same paths (searches sized for the largest h).
      std::vector<double> hs(x.size());
      for (std::size_t i = 0; i < x.size(); ++i) hs[i] = h * (0.8 + 0.2 * (i % 3));
      sph::CellList<D> wide(box, 1.25 * support);
      wide.build(x);
      sph::NeighbourList<D> wide_list(box, 1.25 * support);
      wide_list.build(x);
      sph::summation_density<D>(k, wide, m, hs, fused);
      sph::summation_density<D>(k, wide_list, x, m, hs, listed);
      for (std::size_t i = 0; i < x.size(); i += 11) {
        CHECK(fused[i] == Approx(direct_sum<D>(k, box, x, m, hs[i], i)).epsilon(1e-13));
        CHECK(listed[i] == Approx(fused[i]).epsilon(1e-13));
      }
    }
  }
}

TEMPLATE_TEST_CASE_SIG("Gradient-corrected continuity is -rho div u exactly for a linear velocity, uncorrected is not",
                       "[unit][sph][density]", ((int D), D), 1, 2, 3) {
  const auto box = box_of<D>(false);
  const int n = D == 1 ? 40 : D == 2 ? 16 : 8;
  std::vector<Vec<D>> x;
  std::vector<double> m;
  jittered_lattice<D>(box, n, 0.25, x, m);
  Eigen::Matrix<double, D, D> a;
  for (int r = 0; r < D; ++r)
    for (int c = 0; c < D; ++c) a(r, c) = 0.3 + 0.7 * r - 0.4 * c + (r == c ? 1.0 : 0.0);
  const double div = a.trace();
  std::vector<Vec<D>> u(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) u[i] = a * x[i] + Vec<D>::Constant(0.5);
  std::vector<double> rho(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) rho[i] = 1.0 + 0.3 * x[i][0];
  for (KernelKind k : sph::kAllKernels) {
    INFO(sph::kernel_name(k));
    const double h = 1.5 * box.length(0) / n;
    sph::NeighbourList<D> list(box, 1.2 * sph::kernel_support(k) * h);
    list.build(x);
    std::vector<double> corrected(x.size()), plain(x.size());
    sph::continuity_rate<D>(k, true, list, x, u, m, rho, std::span<const double>(&h, 1), corrected);
    sph::continuity_rate<D>(k, false, list, x, u, m, rho, std::span<const double>(&h, 1), plain);
    double worst_corrected = 0, worst_plain = 0;
    for (std::size_t i = 0; i < x.size(); ++i) {
      const double exact = -rho[i] * div;
      worst_corrected = std::max(worst_corrected, std::abs(corrected[i] - exact) / std::abs(exact));
      worst_plain = std::max(worst_plain, std::abs(plain[i] - exact) / std::abs(exact));
    }
    CHECK(worst_corrected < tests::kLinearExactnessTolerance);
    CHECK(worst_plain > 1e-3);
  }
}

TEMPLATE_TEST_CASE_SIG("The Shepard filter keeps a constant density on a jittered set", "[unit][sph][density]",
                       ((int D), D), 1, 2, 3) {
  const auto box = box_of<D>(true);
  std::vector<Vec<D>> x;
  std::vector<double> m;
  jittered_lattice<D>(box, D == 1 ? 50 : D == 2 ? 16 : 8, 0.4, x, m);
  const std::vector<double> rho(x.size(), 2.5);
  std::vector<double> filtered(x.size());
  const double h = 1.2 / (D == 1 ? 50 : D == 2 ? 16 : 8);
  sph::CellList<D> cells(box, 2 * h);
  cells.build(x);
  sph::shepard_filter<D>(KernelKind::kCubic, cells, m, std::span<const double>(&h, 1), rho, filtered);
  for (double f : filtered) CHECK(f == Approx(2.5).epsilon(1e-14));
}

TEMPLATE_TEST_CASE_SIG("Variable h solves h = eta (m/rho)^(1/D) to the tolerance, on a lattice h = eta dx",
                       "[unit][sph][density]", ((int D), D), 1, 2, 3) {
  const auto box = box_of<D>(true);
  const int n = D == 1 ? 64 : D == 2 ? 20 : 12;
  for (double jitter : {0.0, 0.3}) {
    std::vector<Vec<D>> x;
    std::vector<double> m;
    jittered_lattice<D>(box, n, jitter, x, m);
    const double eta = 1.4, tol = 1e-10;
    double volume = 1;
    for (int a = 0; a < D; ++a) volume *= box.length(a) / n;
    const double dx = std::pow(volume, 1.0 / D);
    std::vector<double> h(x.size(), eta * dx), rho(x.size());
    std::vector<double> reach(x.size(), 1.5 * 2 * eta * dx);
    sph::NeighbourList<D> list(box, reach[0]);
    list.update(x, reach, 0.0);
    const auto r = sph::variable_h_summation<D>(KernelKind::kCubic, list, reach, x, m, eta, tol, 50, h, rho);
    CHECK(r.converged);
    CHECK_FALSE(r.needs_reach);
    for (std::size_t i = 0; i < x.size(); ++i) {
      CHECK(h[i] == Approx(eta * std::pow(m[i] / rho[i], 1.0 / D)).epsilon(10 * tol));
      // On the lattice, away from the jump of rho0 = 1 + 0.3 x_0 across the periodic wrap: h = eta dx.
      if (jitter == 0 && x[i][0] > 0.25 && x[i][0] < 0.75) CHECK(h[i] / dx == Approx(eta).epsilon(0.01));
    }
  }
}

TEST_CASE("The Dehnen & Aly factor follows eps100 (N_H/100)^-alpha and is refused for other kernels",
          "[unit][sph][density]") {
  const double n_h = 4.0 * std::numbers::pi / 3.0 * std::pow(2 * 1.5, 3);  // 113.1 neighbours at h/dx = 1.5
  CHECK(sph::dehnen_aly_epsilon(KernelKind::kWendlandC2, 1.5) == Approx(0.0294 * std::pow(n_h / 100, -0.977)));
  CHECK(sph::dehnen_aly_epsilon(KernelKind::kWendlandC6, 1.5) == Approx(0.0116 * std::pow(n_h / 100, -2.236)));
  CHECK_THROWS_AS(sph::dehnen_aly_fit(KernelKind::kCubic), std::invalid_argument);
  std::vector<double> m{1.0}, h{1.0}, rho{1.0};
  CHECK_THROWS_AS(sph::dehnen_aly_correction<2>(KernelKind::kWendlandC2, 1.5, m, h, rho), std::invalid_argument);
}

TEMPLATE_TEST_CASE_SIG("The grid projection hands out every particle's mass exactly", "[unit][sph][projection]",
                       ((int D), D), 1, 2, 3) {
  const auto box = box_of<D>(true);
  const int n = D == 1 ? 40 : D == 2 ? 12 : 6;
  std::vector<Vec<D>> x;
  std::vector<double> m;
  jittered_lattice<D>(box, n, 0.35, x, m);
  core::Index<D> cells;
  for (int a = 0; a < D; ++a) cells[a] = n + 3 * a;  // any grid, not the lattice
  const core::Grid<D> grid(box.lo, box.hi, cells);
  for (KernelKind k : sph::kAllKernels) {
    INFO(sph::kernel_name(k));
    const double h = 1.3 * box.length(0) / n;
    const auto avg = sph::project_to_grid<D>(k, box, grid, x, m, std::span<const double>(&h, 1));
    CHECK(core::neumaier_sum(avg, grid.volume()) == Approx(core::neumaier_sum(m)).epsilon(1e-14));
    for (double v : avg) CHECK(v >= 0);
    if constexpr (D > 1) {
      // The default rule against a finer one (16 points in 2D, 8 in 3D): within 1e-4 (2D) and 4e-4 (3D) of the
      // density (measured up to 6e-5 and 3e-4 against 16 points).
      const auto fine = sph::project_to_grid<D>(k, box, grid, x, m, std::span<const double>(&h, 1), D == 2 ? 16 : 8);
      for (std::size_t i = 0; i < avg.size(); ++i) CHECK(std::abs(avg[i] - fine[i]) < (D == 2 ? 1e-4 : 4e-4));
    }
  }
}

TEST_CASE("1D projection equals the adaptive cell averages of the interpolant, open sides lose the outside part",
          "[unit][sph][projection]") {
  const auto box = box_of<1>(false);
  std::vector<Vec<1>> x;
  std::vector<double> m;
  jittered_lattice<1>(box, 30, 0.3, x, m);
  const core::Grid<1> grid(box.lo, box.hi, core::Index<1>{17});
  for (KernelKind k : {KernelKind::kCubic, KernelKind::kQuintic, KernelKind::kWendlandC6}) {
    INFO(sph::kernel_name(k));
    const double h = 0.05;
    const auto avg = sph::project_to_grid<1>(k, box, grid, x, m, std::span<const double>(&h, 1));
    grid.for_each_cell([&](const core::Index<1>& i) {
      const double lo = grid.cell_lo(i)[0], hi = lo + grid.dx()[0];
      const double exact = core::adaptive_average_1d(
          [&](double s) {
            double v = 0;
            for (std::size_t j = 0; j < x.size(); ++j) v += m[j] * sph::kernel_w<1>(k, std::abs(s - x[j][0]), h);
            return v;
          },
          lo, hi, 1e-14);
      CHECK(avg[i[0]] == Approx(exact).epsilon(1e-12));
    });
  }
  // One particle on the open lower boundary keeps half its mass in the grid.
  const std::vector<Vec<1>> one{Vec<1>(0.0)};
  const std::vector<double> mass{2.0};
  const double h = 0.05;
  const auto avg = sph::project_to_grid<1>(KernelKind::kCubic, box, grid, one, mass, std::span<const double>(&h, 1));
  CHECK(core::neumaier_sum(avg, grid.volume()) == Approx(1.0).epsilon(1e-14));
}
