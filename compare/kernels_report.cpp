// The kernel table, the kernel curves W(r) and dW/dr, and Figure 2 (three chunks and their summed density),
// with gnuplot when installed.
#include "compare/kernels_report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include "compare/gnuplot.hpp"
#include "compare/output.hpp"
#include "core/errors.hpp"
#include "sph/kernel.hpp"
#include "sph/kernel_properties.hpp"

namespace masslab::compare {
namespace {

using Chunk = FigureChunk;
constexpr const auto& kChunks = kFigure2Chunks;

// The kernel curves: r = 0 .. kCurvesMaxR (the largest support at h = 1) in kCurvesSteps steps, so the knots
// of the splines (r = 1, 2) and both supports (2, 3) are sample points.
constexpr double kCurvesMaxR = 3.0;
constexpr int kCurvesSteps = 600;

// Figure 2's samples: kBackgroundSteps over the whole x range, plus kSupportSteps across each chunk's support
// [x_j - s h, x_j + s h]. 480 is divisible by 4 and 6, so the spline knots (every h, on a support of 4 h or 6
// h) are sample points whatever h is, and the trapezoid rule stays accurate however small h is.
constexpr int kBackgroundSteps = 800;
constexpr int kSupportSteps = 480;

sph::KernelKind figure_kernel(const std::string& name) {
  if (const auto k = sph::kernel_from_name(name)) return *k;
  throw core::InputError("command line", "--kernel", name,
                         "unknown kernel (known: " + sph::kernel_names() + ")");
}

void check_figure_h(double h) {
  if (!(h > 0.0 && h <= kChunksMaxH))  // also refuses NaN and infinity
    throw core::InputError("command line", "--h", fmt::format("{}", h),
                           fmt::format("the smoothing length must be > 0 and at most {:g} (the chunks lie in "
                                       "[0, 1]; default {:g})",
                                       kChunksMaxH, kChunksDefaultH));
}

int curves_dim(int dim) {
  if (dim < 0 || dim > 3) throw std::invalid_argument("kernels: --dim must be 1, 2 or 3 (or absent for all)");
  return dim == 0 ? 1 : dim;
}

template <int D>
void rows(std::string& out) {
  for (sph::KernelKind k : sph::kAllKernels) {
    const sph::KernelProperties p = sph::kernel_properties<D>(k);
    out +=
        fmt::format("| {} | {} | {:g} h | {:+.2e} | {:+.2e} | {:+.2e} | {:.12f} | {:.1e} | {:.1e} | {} |\n",
                    sph::kernel_name(k), D, p.support, p.integral - 1, p.marginal_integral - 1,
                    p.first_moment, p.second_moment, p.symmetry_error, p.outside_max,
                    p.truncation_loss > 0 ? fmt::format("{:.3e} (renormalised)", p.truncation_loss) : "-");
  }
}

template <int D>
std::string curves_csv() {
  std::string csv = "r";
  for (const char* prefix : {"W_", "dWdr_"})
    for (sph::KernelKind k : sph::kAllKernels) csv += fmt::format(",{}{}", prefix, sph::kernel_name(k));
  csv += '\n';
  for (int i = 0; i <= kCurvesSteps; ++i) {
    const double r = kCurvesMaxR * i / kCurvesSteps;
    csv += fmt::format("{:.12g}", r);
    for (sph::KernelKind k : sph::kAllKernels) csv += fmt::format(",{:.12g}", sph::kernel_w<D>(k, r, 1.0));
    for (sph::KernelKind k : sph::kAllKernels)
      csv += fmt::format(",{:.12g}", sph::kernel_dw_dr<D>(k, r, 1.0) + 0.0);  // + 0: no "-0"
    csv += '\n';
  }
  return csv;
}

// The x range of Figure 2: [0, 1] widened to every chunk's support.
std::array<double, 2> chunks_range(sph::KernelKind kernel, double h) {
  const double reach = sph::kernel_support(kernel) * h;
  double lo = 0.0, hi = 1.0;
  for (const Chunk& c : kChunks) {
    lo = std::min(lo, c.x - reach);
    hi = std::max(hi, c.x + reach);
  }
  return {lo, hi};
}

std::vector<double> chunks_samples(sph::KernelKind kernel, double h) {
  const auto [lo, hi] = chunks_range(kernel, h);
  const double reach = sph::kernel_support(kernel) * h;
  std::vector<double> xs;
  for (int k = 0; k <= kBackgroundSteps; ++k) xs.push_back(lo + (hi - lo) * k / kBackgroundSteps);
  for (const Chunk& c : kChunks)
    for (int k = 0; k <= kSupportSteps; ++k) xs.push_back(c.x - reach + 2.0 * reach * k / kSupportSteps);
  std::sort(xs.begin(), xs.end());
  // Points closer than the printed precision would repeat an x: keep one.
  const double merge = 1e-11 * (hi - lo);
  xs.erase(std::unique(xs.begin(), xs.end(), [&](double a, double b) { return b - a <= merge; }), xs.end());
  return xs;
}

// Figure 2's rows: x and the three chunks' densities m_j W(|x - x_j|, h).
std::vector<std::array<double, 4>> chunks_rows(sph::KernelKind kernel, double h) {
  std::vector<std::array<double, 4>> out;
  for (double x : chunks_samples(kernel, h)) {
    std::array<double, 4> row{x};
    for (int j = 0; j < 3; ++j)
      row[j + 1] = kChunks[j].m * sph::kernel_w<1>(kernel, std::abs(x - kChunks[j].x), h);
    out.push_back(row);
  }
  return out;
}

std::string dim_label(int d) {
  return fmt::format("{}D forms", d);
}

int dash_type(sph::KernelKind k) {
  if (sph::is_wendland(k)) return 2;
  return k == sph::KernelKind::kGaussian ? 4 : 1;
}

std::string curves_script(int d) {
  const std::string csv = gnuplot_quote("kernels_W.csv");
  // Dark2 and black: six colours that stay apart on white; the Wendland family dashed and the Gaussian
  // dash-dotted, so curves that nearly coincide (quintic and Gaussian) stay apart.
  constexpr const char* kColours[] = {"#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#000000"};
  auto plot = [&](int first_column) {
    std::string p = "plot ";
    for (std::size_t j = 0; j < sph::kAllKernels.size(); ++j) {
      const sph::KernelKind k = sph::kAllKernels[j];
      p += fmt::format("{}{} using 1:{} with lines lw 2 dt {} lc rgb {} title {}", j == 0 ? "" : ", ",
                       j == 0 ? csv : "''", first_column + static_cast<int>(j), dash_type(k),
                       gnuplot_quote(kColours[j]), gnuplot_quote(sph::kernel_name(k)));
    }
    return p + "\n";
  };
  const int n = static_cast<int>(sph::kAllKernels.size());
  return fmt::format(
      "set terminal pngcairo size 1000,1000 noenhanced\nset output {}\nset datafile separator ','\n"
      "set datafile columnheaders\nset multiplot layout 2,1\nset grid\nset xrange [0:{:g}]\n"
      "set xlabel {}\nset key top right box opaque\nset ylabel {}\nset title {}\n{}"
      "set xzeroaxis lt -1\nset key bottom right box opaque\nset ylabel {}\nset title {}\n{}"
      "unset multiplot\n",
      gnuplot_quote(gnuplot_temporary("kernels_W", PictureFormat::kPng)), kCurvesMaxR, gnuplot_quote("r (h = 1)"),
      gnuplot_quote("W(r)"), gnuplot_quote("W(r, h=1), " + dim_label(d)), plot(2), gnuplot_quote("dW/dr"),
      gnuplot_quote("dW/dr (r, h=1), " + dim_label(d)), plot(2 + n));
}

std::string chunks_script(sph::KernelKind kernel, double h, double peak) {
  const auto [lo, hi] = chunks_range(kernel, h);
  const std::string name = sph::kernel_name(kernel);
  const std::string csv = gnuplot_quote("kernels_figure2.csv");
  auto chunk = [](int j) {
    return gnuplot_quote(fmt::format("chunk {} (m = {:g} at x = {:g})", j + 1, kChunks[j].m, kChunks[j].x));
  };
  // Headroom above the peak for the key, so it covers no curve.
  return fmt::format(
      "set terminal pngcairo size 1000,600 noenhanced\nset output {}\nset datafile separator ','\n"
      "set datafile columnheaders\nset key top right box opaque\nset xlabel 'x'\n"
      "set ylabel 'density rho(x)'\n"
      "set xrange [{:.12g}:{:.12g}]\nset yrange [0:{:.6g}]\nset style fill transparent solid 0.35 noborder\n"
      "set title {}\n"
      "plot {} using 1:2 with filledcurves y1=0 title {}, '' using 1:3 with filledcurves y1=0 title {}, "
      "'' using 1:4 with filledcurves y1=0 title {}, '' using 1:5 with lines lw 3 lc 'black' title {}\n",
      gnuplot_quote(gnuplot_temporary("kernels_figure2", PictureFormat::kPng)), lo, hi, 1.5 * peak,
      gnuplot_quote(fmt::format(
          "rho(x) = sum_j m_j W(x - x_j, h): three chunks and their sum ({} kernel, h = {:g})", name, h)),
      csv, chunk(0), chunk(1), chunk(2), gnuplot_quote(fmt::format("sum = rho(x) ({}, h = {:g})", name, h)));
}

void plot_or_say(const std::filesystem::path& dir, const std::string& stem, const std::string& script) {
  if (const auto png = plot_picture(dir, stem, script, PictureFormat::kPng); !png.empty()) {
    std::fprintf(stdout, "plot: %s\n", png.string().c_str());
  } else {
    std::fputs("gnuplot failed: wrote the CSV only\n", stdout);
  }
}

}  // namespace

std::string kernel_table(int dim) {
  if (dim < 0 || dim > 3) throw std::invalid_argument("kernels: --dim must be 1, 2 or 3 (or absent for all)");
  std::string out =
      "| kernel | D | support | integral - 1 | marginal integral - 1 | first moment / h | kappa2 = int x1^2 "
      "W / h^2 | "
      "symmetry error | max outside support | truncation loss |\n"
      "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- |\n";
  if (dim == 0 || dim == 1) rows<1>(out);
  if (dim == 0 || dim == 2) rows<2>(out);
  if (dim == 0 || dim == 3) rows<3>(out);
  return out;
}

std::string kernel_curves_csv(int dim) {
  switch (curves_dim(dim)) {
    case 1:
      return curves_csv<1>();
    case 2:
      return curves_csv<2>();
    default:
      return curves_csv<3>();
  }
}

std::string chunks_figure_csv(const std::string& kernel, double h) {
  const sph::KernelKind k = figure_kernel(kernel);
  check_figure_h(h);
  std::string csv = "x,chunk1,chunk2,chunk3,sum\n";
  for (const auto& r : chunks_rows(k, h))
    csv +=
        fmt::format("{:.12g},{:.10g},{:.10g},{:.10g},{:.10g}\n", r[0], r[1], r[2], r[3], r[1] + r[2] + r[3]);
  return csv;
}

int run_kernels_command(int dim, const std::string& out_dir, const std::string& kernel, double h) {
  // Every argument is checked before anything is printed or written.
  const int d = curves_dim(dim);
  const sph::KernelKind k = figure_kernel(kernel);
  check_figure_h(h);

  const std::string table = kernel_table(dim);
  std::fputs(table.c_str(), stdout);
  std::fputs(
      "\nW = sigma_D h^-D f(r/h); integrals and moments by GSL QAGP (h = 1), break points at the polynomial "
      "knots; the truncated Gaussian is renormalised by 1 / (1 - truncation loss).\n",
      stdout);
  const std::filesystem::path dir(out_dir);
  const std::filesystem::path curves = dir / "kernels_W.csv";
  write_file_atomic(curves, kernel_curves_csv(d));
  std::fprintf(stdout, "\nKernel curves (W and dW/dr of every kernel, h = 1, %dD forms): %s\n", d,
               curves.string().c_str());
  const std::filesystem::path csv = dir / "kernels_figure2.csv";
  write_file_atomic(csv, chunks_figure_csv(kernel, h));
  std::fprintf(stdout, "Figure 2 (three chunks m = %g, %g, %g at x = %g, %g, %g, %s, h = %g): %s\n",
               kChunks[0].m, kChunks[1].m, kChunks[2].m, kChunks[0].x, kChunks[1].x, kChunks[2].x,
               sph::kernel_name(k).c_str(), h, csv.string().c_str());
  if (!gnuplot_available()) {
    std::fputs("gnuplot is not installed: wrote the CSVs only\n", stdout);
    return 0;
  }
  plot_or_say(dir, "kernels_W", curves_script(d));
  double peak = 0;
  for (const auto& r : chunks_rows(k, h)) peak = std::max(peak, r[1] + r[2] + r[3]);
  plot_or_say(dir, "kernels_figure2", chunks_script(k, h, peak));
  return 0;
}

}  // namespace masslab::compare
