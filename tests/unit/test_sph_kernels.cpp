// SPH kernels (issue 4, acceptance 1): integral 1 within 1e-12 in every dimension, symmetry, compact support,
// second moments of reference/sph.md, and grad W / dW/dh against central differences of W; the kernels
// report.
#include <unistd.h>

#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "compare/gnuplot.hpp"
#include "compare/kernels_report.hpp"
#include "core/errors.hpp"
#include "sph/kernel.hpp"
#include "sph/kernel_properties.hpp"
#include "tests/thresholds.hpp"

using namespace masslab;
using sph::KernelKind;

namespace {

// The 1D cubic M4 and quintic M6 B-splines (Monaghan 2005, Rep. Prog. Phys. 68, 1703; Price 2012, J. Comput.
// Phys. 231, 759):
// W(r, h) = sigma / h f(r / h), sigma = 2/3 (M4) and 1/120 (M6). Written out here, apart from sph/kernel.hpp,
// as the reference the Figure 2 columns are checked against.
double textbook_w_1d(const std::string& kernel, double r, double h) {
  const double q = std::abs(r) / h;
  auto p = [](double base, int power) { return base > 0 ? std::pow(base, power) : 0.0; };
  if (kernel == "cubic") return 2.0 / 3.0 / h * (p(2 - q, 3) / 4 - p(1 - q, 3));
  if (kernel == "quintic") return 1.0 / 120.0 / h * (p(3 - q, 5) - 6 * p(2 - q, 5) + 15 * p(1 - q, 5));
  return std::nan("");
}

// Each chunk column is m_j W(x - x_j, h) and the sum column is rho(x) = sum_j m_j W(x - x_j, h), against the
// textbook kernel; x is printed to 12 and the columns to 10 significant digits.
void check_chunk_row(const std::string& kernel, double h, const double* r) {
  double rho = 0;
  for (int j = 0; j < 3; ++j) {
    const auto& c = compare::kFigure2Chunks[j];
    const double expected = c.m * textbook_w_1d(kernel, r[0] - c.x, h);
    CHECK(r[j + 1] == Approx(expected).epsilon(1e-9).margin(1e-10));
    rho += expected;
  }
  CHECK(r[4] == Approx(rho).epsilon(1e-9).margin(1e-10));
}

double reference_kappa2(KernelKind k, int dim) {
  for (const auto& row : tests::kKappa2Table)
    if (sph::kernel_name(k) == row.kernel) return dim == 1 ? row.d1 : dim == 2 ? row.d2 : row.d3;
  return std::nan("");
}

}  // namespace

TEMPLATE_TEST_CASE_SIG(
    "Every SPH kernel integrates to 1, is symmetric, vanishes outside its support and has the "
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
    CHECK(p.support ==
          (k == KernelKind::kQuintic || k == KernelKind::kGaussian ? 3.0 : 2.0));  // [S] supports
    if (k != KernelKind::kGaussian) {
      CHECK(p.second_moment ==
            Approx(reference_kappa2(k, D)).epsilon(tests::kKappa2Tolerance));  // [S] kappa2
    } else {
      // The cut Gaussian: a little below the untruncated 1/2, by the cut tail.
      CHECK(p.second_moment < 0.5);
      CHECK(p.second_moment > 0.498);
    }
  }
}

TEMPLATE_TEST_CASE_SIG("grad W and dW/dh of every kernel match central differences of W",
                       "[unit][sph][kernel]", ((int D), D), 1, 2, 3) {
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
        const double fd =
            (sph::kernel_w<D>(k, up.norm(), h) - sph::kernel_w<D>(k, down.norm(), h)) / (2 * step);
        CHECK(std::abs(grad[a] - fd) < tests::kKernelDerivativeTolerance * scale);
      }
      const double dh =
          sph::with_kernel(k, [&](auto s) { return sph::Kernel<decltype(s), D>::dw_dh(x.norm(), h); });
      const double fd_h =
          (sph::kernel_w<D>(k, x.norm(), h + step) - sph::kernel_w<D>(k, x.norm(), h - step)) / (2 * step);
      CHECK(std::abs(dh - fd_h) < tests::kKernelDerivativeTolerance * scale);
    }
    CHECK(sph::kernel_grad_w<D>(k, sph::Vec<D>::Zero(), h).norm() == 0.0);
  }
}

TEST_CASE(
    "The cut Gaussian loses erfc(3), e^-9 and erfc(3) + 6 e^-9 / sqrt(pi) of its mass and is renormalised",
    "[unit][sph][kernel]") {
  using G = sph::TruncatedGaussian;
  CHECK(G::kErfc3 == Approx(std::erfc(3.0)).epsilon(1e-15));
  CHECK(G::kExpMinus9 == Approx(std::exp(-9.0)).epsilon(1e-15));
  const double loss[3] = {G::lost_mass<1>(), G::lost_mass<2>(), G::lost_mass<3>()};
  for (int d = 0; d < 3; ++d)
    CHECK(loss[d] == Approx(tests::kGaussianCutLoss[d]).epsilon(tests::kGaussianCutLossTolerance));
  CHECK(sph::kernel_properties<3>(KernelKind::kGaussian).truncation_loss == loss[2]);
  // The renormalisation is the only change: sigma / sigma_untruncated = 1 / (1 - loss).
  CHECK(G::sigma<3>() * (1 - loss[2]) == Approx(G::untruncated_sigma<3>()).epsilon(1e-15));
}

TEST_CASE("Kernel names map to kernels and back, the 3D quintic constant is 1/(120 pi)",
          "[unit][sph][kernel]") {
  for (KernelKind k : sph::kAllKernels) CHECK(sph::kernel_from_name(sph::kernel_name(k)) == k);
  CHECK_FALSE(sph::kernel_from_name("cubic-spline").has_value());
  CHECK(std::strstr(sph::kernel_names().c_str(), "wendland-c4") != nullptr);
  CHECK(sph::QuinticM6::sigma<3>() ==
        Approx(1.0 / (120.0 * std::numbers::pi)).epsilon(1e-15));  // DESIGN.md 10
  CHECK(sph::is_wendland(KernelKind::kWendlandC2));
  CHECK_FALSE(sph::is_wendland(KernelKind::kCubic));
  // The branch-free cubic equals the textbook piecewise form.
  for (double q : {0.0, 0.3, 0.999, 1.0, 1.5, 1.999, 2.0, 2.5}) {
    const double textbook = q < 1   ? 1 - 1.5 * q * q + 0.75 * q * q * q
                            : q < 2 ? 0.25 * std::pow(2 - q, 3)
                                    : 0.0;
    CHECK(sph::CubicM4::f<3>(q) == Approx(textbook).margin(1e-15));
  }
}

TEST_CASE(
    "Figure 2: three chunks are m_j W of the textbook cubic, integrate to their masses, the report writes its files",
    "[unit][sph][kernel][report][kernels]") {
  std::istringstream csv(compare::chunks_figure_csv());
  std::string line;
  std::getline(csv, line);
  CHECK(line == "x,chunk1,chunk2,chunk3,sum");
  std::vector<std::array<double, 5>> rows;
  while (std::getline(csv, line)) {
    std::array<double, 5> r{};
    CHECK(std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf", &r[0], &r[1], &r[2], &r[3], &r[4]) == 5);
    check_chunk_row("cubic", compare::kChunksDefaultH, r.data());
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
  if (std::system("command -v gnuplot >/dev/null 2>&1") == 0)
    CHECK(std::filesystem::exists(dir / "kernels_figure2.png"));
  CHECK(std::filesystem::exists(dir / "kernels_W.csv"));
  if (compare::gnuplot_available()) CHECK(std::filesystem::exists(dir / "kernels_W.png"));
  std::filesystem::remove_all(dir);
  CHECK_THROWS_AS(compare::kernel_table(4), std::invalid_argument);
}

namespace {

// A CSV of numbers under one header line: the header's names and the rows.
struct Csv {
  std::vector<std::string> names;
  std::vector<std::vector<double>> rows;
  int column(const std::string& name) const {
    const auto it = std::find(names.begin(), names.end(), name);
    return it == names.end() ? -1 : static_cast<int>(it - names.begin());
  }
};

Csv parse_csv(const std::string& text) {
  Csv csv;
  std::istringstream in(text);
  std::string line, cell;
  std::getline(in, line);
  std::istringstream header(line);
  while (std::getline(header, cell, ',')) csv.names.push_back(cell);
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::istringstream cells(line);
    while (std::getline(cells, cell, ',')) row.push_back(std::stod(cell));
    REQUIRE(row.size() == csv.names.size());
    csv.rows.push_back(row);
  }
  return csv;
}

template <int D>
void check_kernel_curves(int dim) {
  const Csv csv = parse_csv(compare::kernel_curves_csv(dim));
  REQUIRE(csv.names.size() == 1 + 2 * sph::kAllKernels.size());
  CHECK(csv.names[0] == "r");
  REQUIRE(csv.rows.size() > 100);
  CHECK(csv.rows.front()[0] == 0.0);
  CHECK(csv.rows.back()[0] == Approx(3.0).margin(1e-12));  // r up to the largest support (h = 1)
  const double dr = csv.rows[1][0] - csv.rows[0][0];
  for (KernelKind k : sph::kAllKernels) {
    INFO(sph::kernel_name(k) << ", " << D << "D forms");
    const int w = csv.column("W_" + sph::kernel_name(k)), dw = csv.column("dWdr_" + sph::kernel_name(k));
    REQUIRE(w > 0);
    REQUIRE(dw > 0);
    const double support = sph::kernel_support(k);
    // W(0) as printed (12 significant digits); every shape is flat at the origin.
    CHECK(csv.rows[0][w] == Approx(sph::kernel_w<D>(k, 0.0, 1.0)).epsilon(1e-11));
    CHECK(csv.rows[0][dw] == 0.0);
    int outside = 0;
    for (const auto& row : csv.rows)
      if (row[0] >= support) {
        CHECK(row[w] == 0.0);
        CHECK(row[dw] == 0.0);
        ++outside;
      }
    CHECK(outside >= 1);  // the support itself is a sample (r = 2 or 3)
    // The central difference (W(r + dr) - W(r - dr)) / (2 dr) differs from W'(r) by dr^2 / 6 |W'''| at some
    // point of [r - dr, r + dr]. M3 >= max |W'''| is measured apart from the CSV, by third differences of
    // sph::kernel_w with step 1e-3 (W''' is bounded and piecewise continuous: piecewise polynomials, or
    // exp(-r^2)); the factor 1.5 covers the finite step and W''' jumping at the spline knots. Printing to 12
    // significant digits adds at most 1e-12 W(0) / dr + 1e-12 |W'|, below 1e-9. The cut Gaussian jumps by
    // sigma e^-9 at r = 3: stencils reaching the cut are not checked.
    double m3 = 0;
    const double s = 1e-3;
    auto W = [&](double x) { return sph::kernel_w<D>(k, x, 1.0); };
    for (double r = 1.5 * s; r + 1.5 * s < std::min(support, 2.99); r += s / 4)
      m3 = std::max(m3, std::abs(W(r + 1.5 * s) - 3 * W(r + 0.5 * s) + 3 * W(r - 0.5 * s) - W(r - 1.5 * s)) /
                            (s * s * s));
    const double tolerance = 1.5 * dr * dr / 6 * m3 + 1e-9;
    CHECK(tolerance < 1e-3);  // a check that means something: the curves are of order 1 at h = 1
    double worst = 0;
    for (std::size_t i = 1; i + 1 < csv.rows.size(); ++i) {
      if (k == KernelKind::kGaussian && csv.rows[i + 1][0] >= 3.0) continue;
      const double fd = (csv.rows[i + 1][w] - csv.rows[i - 1][w]) / (csv.rows[i + 1][0] - csv.rows[i - 1][0]);
      worst = std::max(worst, std::abs(fd - csv.rows[i][dw]));
    }
    INFO("worst |FD - dW/dr| " << worst << ", tolerance " << tolerance);
    CHECK(worst <= tolerance);
  }
}

}  // namespace

TEST_CASE("The kernel curves figure: W and dW/dr of every kernel at h = 1 in the forms of each dimension",
          "[unit][sph][kernel][report][kernels]") {
  check_kernel_curves<1>(0);  // no dimension: the 1D forms
  check_kernel_curves<1>(1);
  check_kernel_curves<2>(2);
  check_kernel_curves<3>(3);
  CHECK(compare::kernel_curves_csv(0) == compare::kernel_curves_csv(1));
  // The 1D Wendland functions are other polynomials than the 2D/3D ones: the curves follow the dimension.
  CHECK(compare::kernel_curves_csv(1) != compare::kernel_curves_csv(3));
  CHECK_THROWS_AS(compare::kernel_curves_csv(4), std::invalid_argument);
}

TEST_CASE("Figure 2 with the quintic kernel and h = 0.5: the chunks are m_j W of the textbook quintic",
          "[unit][sph][kernel][report][kernels]") {
  const Csv csv = parse_csv(compare::chunks_figure_csv("quintic", 0.5));
  REQUIRE(csv.names == std::vector<std::string>{"x", "chunk1", "chunk2", "chunk3", "sum"});
  REQUIRE(csv.rows.size() > 100);
  // The range covers every support (quintic: 3 h = 1.5 about x = 0.3 and x = 0.7): the density is 0 at both
  // ends.
  CHECK(csv.rows.front()[0] <= 0.3 - 1.5 + 1e-12);
  CHECK(csv.rows.back()[0] >= 0.7 + 1.5 - 1e-12);
  for (int col = 1; col <= 4; ++col) {
    CHECK(csv.rows.front()[col] == 0.0);
    CHECK(csv.rows.back()[col] == 0.0);
  }
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    const auto& r = csv.rows[i];
    if (i > 0) REQUIRE(r[0] > csv.rows[i - 1][0]);
    check_chunk_row("quintic", 0.5, r.data());
  }
  // The chunks m = 0.4, 0.3, 0.3, each spread by a kernel of integral 1, hold their masses. Across each
  // support the samples are 6 h / 480 apart or closer (dx <= 6.25e-3) with the knots x_j +- h, +- 2h among
  // them, and |rho''| <= sum_j m_j max |W''| ~ 1 / h^3 = 8, so the trapezoid rule errs by at most about
  // (span 3.4) dx^2 / 12 * 8 ~ 1e-4 even without the cancellation that makes it far smaller for a function
  // that vanishes, with its derivatives, at both ends. 1e-6 relative is asserted (measured: about 1e-9);
  // printing x to 12 and rho to 10 significant digits costs about 1e-10.
  const double expected[4] = {0.4, 0.3, 0.3, 1.0};
  for (int col = 1; col <= 4; ++col) {
    double integral = 0;
    for (std::size_t i = 1; i < csv.rows.size(); ++i)
      integral += 0.5 * (csv.rows[i][col] + csv.rows[i - 1][col]) * (csv.rows[i][0] - csv.rows[i - 1][0]);
    INFO("column " << csv.names[col] << ": integral - mass = " << integral - expected[col - 1]);
    CHECK(integral == Approx(expected[col - 1]).epsilon(1e-6));
  }
  // The defaults are the seed's figure: cubic, h = 0.07.
  CHECK(compare::kChunksDefaultH == 0.07);
  CHECK(compare::chunks_figure_csv() == compare::chunks_figure_csv("cubic", 0.07));
  CHECK(compare::chunks_figure_csv() != compare::chunks_figure_csv("quintic", 0.07));

  const auto dir =
      std::filesystem::temp_directory_path() / ("masslab_kernels_q_" + std::to_string(::getpid()));
  CHECK(compare::run_kernels_command(3, dir.string(), "quintic", 0.5) == 0);
  CHECK(std::filesystem::exists(dir / "kernels_W.csv"));
  CHECK(std::filesystem::exists(dir / "kernels_figure2.csv"));
  if (compare::gnuplot_available()) {
    CHECK(std::filesystem::exists(dir / "kernels_W.png"));
    CHECK(std::filesystem::exists(dir / "kernels_figure2.png"));
  }
  if (std::getenv("MASSLAB_KEEP_KERNELS_FIGURES") == nullptr) std::filesystem::remove_all(dir);
}

TEST_CASE(
    "The kernels command refuses an unknown --kernel and an --h not positive or above 10, before writing anything",
    "[unit][sph][kernel][report][kernels]") {
  const auto dir =
      std::filesystem::temp_directory_path() / ("masslab_kernels_bad_" + std::to_string(::getpid()));
  auto refused = [&](const std::string& kernel, double h, const std::string& key) {
    INFO("--kernel '" << kernel << "' --h " << h);
    try {
      compare::run_kernels_command(1, dir.string(), kernel, h);
      FAIL_CHECK("no InputError");
    } catch (const core::InputError& e) {
      CHECK(e.where() == "command line");
      CHECK(e.key() == key);
      if (key == "--kernel") {
        CHECK(e.value() == kernel);
        CHECK(std::strstr(e.what(), ("known: " + sph::kernel_names()).c_str()) != nullptr);
      }
    }
    CHECK_THROWS_AS(compare::chunks_figure_csv(kernel, h), core::InputError);
    CHECK_FALSE(std::filesystem::exists(dir));
  };
  refused("cubic-spline", 0.07, "--kernel");
  refused("", 0.07, "--kernel");
  refused("Cubic", 0.07, "--kernel");
  refused("cubic", 0.0, "--h");
  refused("cubic", -0.1, "--h");
  refused("quintic", 10.5, "--h");
  refused("quintic", std::nan(""), "--h");
  refused("quintic", std::numeric_limits<double>::infinity(), "--h");
  // The bounds themselves are accepted; a tiny h is still resolved (samples follow each support).
  CHECK_NOTHROW(compare::chunks_figure_csv("gaussian", 10.0));
  CHECK_NOTHROW(compare::chunks_figure_csv("wendland-c2", 1e-4));
  CHECK_THROWS_AS(compare::run_kernels_command(4, dir.string()), std::invalid_argument);
  CHECK_FALSE(std::filesystem::exists(dir));
}
