// SPH kernels (issue 4, acceptance 1): integral 1 within 1e-12 in every dimension, symmetry, compact support,
// second moments of reference/sph.md, and grad W / dW/dh against central differences of W; the kernels report.
#include <catch2/catch.hpp>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <random>
#include <sstream>
#include <string>

#include "compare/kernels_report.hpp"
#include "sph/kernel.hpp"
#include "sph/kernel_properties.hpp"
#include "tests/thresholds.hpp"

using namespace masslab;
using sph::KernelKind;

namespace {

double reference_kappa2(KernelKind k, int dim) {
  for (const auto& row : tests::kKappa2Table)
    if (sph::kernel_name(k) == row.kernel) return dim == 1 ? row.d1 : dim == 2 ? row.d2 : row.d3;
  return std::nan("");
}

}  // namespace

TEMPLATE_TEST_CASE_SIG("Every SPH kernel integrates to 1, is symmetric, vanishes outside its support and has the "
                       "reference second moment",
                       "[unit][sph][kernel]", ((int D), D), 1, 2, 3) {
  for (KernelKind k : sph::kAllKernels) {
    INFO(sph::kernel_name(k) << " in " << D << "D");
    const sph::KernelProperties p = sph::kernel_properties<D>(k);
    CHECK(std::abs(p.integral - 1.0) < tests::kKernelIntegralTolerance);           // [issue 4] 1e-12
    CHECK(std::abs(p.marginal_integral - 1.0) < tests::kKernelIntegralTolerance);  // the second path
    CHECK(std::abs(p.first_moment) < 1e-14);
    CHECK(p.symmetry_error == 0.0);
    CHECK(p.outside_max == 0.0);
    CHECK(p.support == (k == KernelKind::kQuintic || k == KernelKind::kGaussian ? 3.0 : 2.0));  // [S] supports
    if (k != KernelKind::kGaussian) {
      CHECK(p.second_moment == Approx(reference_kappa2(k, D)).epsilon(tests::kKappa2Tolerance));  // [S] kappa2
    } else {
      // The cut Gaussian: a little below the untruncated 1/2, by the cut tail.
      CHECK(p.second_moment < 0.5);
      CHECK(p.second_moment > 0.498);
    }
  }
}

TEMPLATE_TEST_CASE_SIG("grad W and dW/dh of every kernel match central differences of W", "[unit][sph][kernel]",
                       ((int D), D), 1, 2, 3) {
  std::mt19937_64 engine(7);
  for (KernelKind k : sph::kAllKernels) {
    INFO(sph::kernel_name(k) << " in " << D << "D");
    const double h = 0.37, support = sph::kernel_support(k) * h, step = 1e-5 * h;
    std::uniform_real_distribution<double> coordinate(-support, support);
    int tested = 0;
    while (tested < 200) {
      sph::Vec<D> x;
      for (int a = 0; a < D; ++a) x[a] = coordinate(engine);
      const double q = x.norm() / h;
      // Away from the origin and from the support edge (the cut Gaussian jumps there).
      if (q < 0.01 || q > sph::kernel_support(k) - 0.01) continue;
      ++tested;
      const sph::Vec<D> grad = sph::kernel_grad_w<D>(k, x, h);
      const double scale = std::abs(sph::kernel_dw_dr<D>(k, 0.5 * h, h)) + 1e-300;
      for (int a = 0; a < D; ++a) {
        sph::Vec<D> up = x, down = x;
        up[a] += step;
        down[a] -= step;
        const double fd = (sph::kernel_w<D>(k, up.norm(), h) - sph::kernel_w<D>(k, down.norm(), h)) / (2 * step);
        CHECK(std::abs(grad[a] - fd) < tests::kKernelDerivativeTolerance * scale);
      }
      const double dh = sph::with_kernel(k, [&](auto s) { return sph::Kernel<decltype(s), D>::dw_dh(x.norm(), h); });
      const double fd_h =
          (sph::kernel_w<D>(k, x.norm(), h + step) - sph::kernel_w<D>(k, x.norm(), h - step)) / (2 * step);
      CHECK(std::abs(dh - fd_h) < tests::kKernelDerivativeTolerance * scale);
    }
    CHECK(sph::kernel_grad_w<D>(k, sph::Vec<D>::Zero(), h).norm() == 0.0);
  }
}

TEST_CASE("The cut Gaussian loses erfc(3), e^-9 and erfc(3) + 6 e^-9 / sqrt(pi) of its mass and is renormalised",
          "[unit][sph][kernel]") {
  using G = sph::TruncatedGaussian;
  CHECK(G::kErfc3 == Approx(std::erfc(3.0)).epsilon(1e-15));
  CHECK(G::kExpMinus9 == Approx(std::exp(-9.0)).epsilon(1e-15));
  const double loss[3] = {G::lost_mass<1>(), G::lost_mass<2>(), G::lost_mass<3>()};
  for (int d = 0; d < 3; ++d) CHECK(loss[d] == Approx(tests::kGaussianCutLoss[d]).epsilon(tests::kGaussianCutLossTolerance));
  CHECK(sph::kernel_properties<3>(KernelKind::kGaussian).truncation_loss == loss[2]);
  // The renormalisation is the only change: sigma / sigma_untruncated = 1 / (1 - loss).
  CHECK(G::sigma<3>() * (1 - loss[2]) == Approx(G::untruncated_sigma<3>()).epsilon(1e-15));
}

TEST_CASE("Kernel names map to kernels and back, the 3D quintic constant is 1/(120 pi)", "[unit][sph][kernel]") {
  for (KernelKind k : sph::kAllKernels) CHECK(sph::kernel_from_name(sph::kernel_name(k)) == k);
  CHECK_FALSE(sph::kernel_from_name("cubic-spline").has_value());
  CHECK(std::strstr(sph::kernel_names().c_str(), "wendland-c4") != nullptr);
  CHECK(sph::QuinticM6::sigma<3>() == Approx(1.0 / (120.0 * std::numbers::pi)).epsilon(1e-15));  // DESIGN.md 10
  CHECK(sph::is_wendland(KernelKind::kWendlandC2));
  CHECK_FALSE(sph::is_wendland(KernelKind::kCubic));
  // The branch-free cubic equals the textbook piecewise form.
  for (double q : {0.0, 0.3, 0.999, 1.0, 1.5, 1.999, 2.0, 2.5}) {
    const double textbook = q < 1 ? 1 - 1.5 * q * q + 0.75 * q * q * q : q < 2 ? 0.25 * std::pow(2 - q, 3) : 0.0;
    CHECK(sph::CubicM4::f<3>(q) == Approx(textbook).margin(1e-15));
  }
}

TEST_CASE("Figure 2: three chunks integrate to their masses and sum to the density, the report writes its files",
          "[unit][sph][kernel][report]") {
  std::istringstream csv(compare::chunks_figure_csv());
  std::string line;
  std::getline(csv, line);
  CHECK(line == "x,chunk1,chunk2,chunk3,sum");
  std::vector<std::array<double, 5>> rows;
  while (std::getline(csv, line)) {
    std::array<double, 5> r{};
    CHECK(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf", &r[0], &r[1], &r[2], &r[3], &r[4]) == 5);
    CHECK(r[4] == Approx(r[1] + r[2] + r[3]).epsilon(1e-9));
    rows.push_back(r);
  }
  REQUIRE(rows.size() > 100);
  // Trapezoidal integrals: the masses 0.4, 0.3, 0.3 and their total 1.
  const double expected[4] = {0.4, 0.3, 0.3, 1.0};
  for (int col = 1; col <= 4; ++col) {
    double integral = 0;
    for (std::size_t k = 1; k < rows.size(); ++k)
      integral += 0.5 * (rows[k][col] + rows[k - 1][col]) * (rows[k][0] - rows[k - 1][0]);
    CHECK(integral == Approx(expected[col - 1]).epsilon(1e-4));
  }
  const std::string table = compare::kernel_table(0);
  CHECK(std::count(table.begin(), table.end(), '\n') == 2 + 18);  // header, rule, 6 kernels x 3 dimensions
  const auto dir = std::filesystem::temp_directory_path() / ("masslab_kernels_" + std::to_string(::getpid()));
  CHECK(compare::run_kernels_command(2, dir.string()) == 0);
  CHECK(std::filesystem::exists(dir / "kernels_figure2.csv"));
  if (std::system("command -v gnuplot >/dev/null 2>&1") == 0) CHECK(std::filesystem::exists(dir / "kernels_figure2.png"));
  std::filesystem::remove_all(dir);
  CHECK_THROWS_AS(compare::kernel_table(4), std::invalid_argument);
}
