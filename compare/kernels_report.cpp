// The kernel table and Figure 2 (three chunks and their summed density), with gnuplot when installed.
#include "compare/kernels_report.hpp"

#include "compare/gnuplot.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include <fmt/format.h>

#include "compare/output.hpp"
#include "sph/kernel.hpp"
#include "sph/kernel_properties.hpp"

namespace masslab::compare {
namespace {

struct Chunk {
  double x, m;
};
// Two chunks close enough to overlap and one apart: the summed density is smooth where kernels overlap.
constexpr Chunk kChunks[] = {{0.30, 0.4}, {0.42, 0.3}, {0.70, 0.3}};
constexpr double kChunkH = 0.07;

template <int D>
void rows(std::string& out) {
  for (sph::KernelKind k : sph::kAllKernels) {
    const sph::KernelProperties p = sph::kernel_properties<D>(k);
    out += fmt::format("| {} | {} | {:g} h | {:+.2e} | {:+.2e} | {:+.2e} | {:.12f} | {:.1e} | {:.1e} | {} |\n",
                       sph::kernel_name(k), D, p.support, p.integral - 1, p.marginal_integral - 1, p.first_moment,
                       p.second_moment, p.symmetry_error, p.outside_max,
                       p.truncation_loss > 0 ? fmt::format("{:.3e} (renormalised)", p.truncation_loss) : "-");
  }
}

}  // namespace

std::string kernel_table(int dim) {
  if (dim < 0 || dim > 3) throw std::invalid_argument("kernels: --dim must be 1, 2 or 3 (or absent for all)");
  std::string out =
      "| kernel | D | support | integral - 1 | marginal integral - 1 | first moment / h | kappa2 = int x1^2 W / h^2 | "
      "symmetry error | max outside support | truncation loss |\n"
      "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |\n";
  if (dim == 0 || dim == 1) rows<1>(out);
  if (dim == 0 || dim == 2) rows<2>(out);
  if (dim == 0 || dim == 3) rows<3>(out);
  return out;
}

std::string chunks_figure_csv() {
  std::string csv = "x,chunk1,chunk2,chunk3,sum\n";
  constexpr int kSamples = 800;
  for (int k = 0; k <= kSamples; ++k) {
    const double x = static_cast<double>(k) / kSamples;
    double parts[3], sum = 0;
    for (int j = 0; j < 3; ++j) {
      parts[j] = kChunks[j].m * sph::kernel_w<1>(sph::KernelKind::kCubic, std::abs(x - kChunks[j].x), kChunkH);
      sum += parts[j];
    }
    csv += fmt::format("{:.6f},{:.10g},{:.10g},{:.10g},{:.10g}\n", x, parts[0], parts[1], parts[2], sum);
  }
  return csv;
}

int run_kernels_command(int dim, const std::string& out_dir) {
  const std::string table = kernel_table(dim);
  std::fputs(table.c_str(), stdout);
  std::fputs("\nW = sigma_D h^-D f(r/h); integrals and moments by GSL QAGP (h = 1), break points at the polynomial "
             "knots; the truncated Gaussian is renormalised by 1 / (1 - truncation loss).\n",
             stdout);
  const std::filesystem::path dir(out_dir);
  const std::filesystem::path csv = dir / "kernels_figure2.csv";
  write_file_atomic(csv, chunks_figure_csv());
  std::fprintf(stdout, "\nFigure 2 (three chunks m = %g, %g, %g at x = %g, %g, %g, cubic, h = %g): %s\n", kChunks[0].m,
               kChunks[1].m, kChunks[2].m, kChunks[0].x, kChunks[1].x, kChunks[2].x, kChunkH, csv.string().c_str());
  if (!gnuplot_available()) {
    std::fputs("gnuplot is not installed: wrote the CSV only\n", stdout);
    return 0;
  }
  const std::string script = fmt::format(
      "set terminal pngcairo size 1000,600 noenhanced\nset output {}\nset datafile separator ','\n"
      "set key top right\nset xlabel 'x'\nset ylabel 'density'\nset style fill transparent solid 0.35 noborder\n"
      "set title 'rho(x) = sum_j m_j W(x - x_j, h): three chunks and their sum (cubic M4)'\n"
      "plot 'kernels_figure2.csv' using 1:2 with filledcurves y1=0 title 'chunk 1 (m = 0.4)', "
      "'' using 1:3 with filledcurves y1=0 title 'chunk 2 (m = 0.3)', "
      "'' using 1:4 with filledcurves y1=0 title 'chunk 3 (m = 0.3)', "
      "'' using 1:5 with lines lw 3 lc 'black' title 'sum = rho(x)'\n",
      gnuplot_quote(gnuplot_temporary("kernels_figure2")));
  if (const auto png = plot_png(dir, "kernels_figure2", script); !png.empty()) {
    std::fprintf(stdout, "plot: %s\n", png.string().c_str());
  } else {
    std::fputs("gnuplot failed: wrote the CSV only\n", stdout);
  }
  return 0;
}

}  // namespace masslab::compare
