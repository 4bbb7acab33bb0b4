// `masslab kernels [--dim D] [--kernel K] [--h H]`: every kernel's integral, first and second moments,
// support and symmetry error by GSL quadrature (sph/kernel_properties); the curves W(r) and dW/dr of every
// kernel (h = 1) in one figure; and the seed's Figure 2: three chunks of mass at x1, x2, x3 spread by one
// kernel of width h, rho(x) = sum_j m_j W(x - x_j, h), each contribution and their sum. Each figure is a CSV
// and a gnuplot PNG.
#pragma once

#include <array>
#include <string>

namespace masslab::compare {

// Figure 2's smoothing length when the caller names none (the seed's figure: cubic, h = 0.07).
inline constexpr double kChunksDefaultH = 0.07;
// Figure 2's chunks, mass m at x: two close enough to overlap and one apart, so the summed density is smooth
// where kernels overlap.
struct FigureChunk {
  double x, m;
};
inline constexpr std::array<FigureChunk, 3> kFigure2Chunks{{{0.30, 0.4}, {0.42, 0.3}, {0.70, 0.3}}};
// The largest h Figure 2 accepts: the chunks lie in [0, 1], so a wider kernel only shows one flat bump.
inline constexpr double kChunksMaxH = 10.0;

// The kernel table in Markdown, for dimension `dim` (1, 2, 3) or all three (0).
std::string kernel_table(int dim);

// The kernel curves at h = 1 for r = 0 .. 3 (the largest support) in steps of 1/200, in the forms of
// dimension `dim` (1, 2, 3; 0 means the 1D forms): header
// "r,W_cubic,W_quintic,...,W_gaussian,dWdr_cubic,...,dWdr_gaussian" (kernel names as sph::kernel_name), one
// row per r. Throws std::invalid_argument for a dim outside 0..3.
std::string kernel_curves_csv(int dim);

// The Figure 2 data for the named kernel (1D form) and smoothing length h: header
// "x,chunk1,chunk2,chunk3,sum" and one row per sample, x increasing over [0, 1] widened to cover every
// chunk's support, sampled finely enough across each support that the trapezoid rule integrates every column
// to its mass. Throws core::InputError("command line",
// "--kernel" or "--h", value, why) for an unknown kernel name or an h outside (0, kChunksMaxH].
std::string chunks_figure_csv(const std::string& kernel = "cubic", double h = kChunksDefaultH);

// Prints the table to stdout and writes into out_dir kernels_W.csv (the curves of kernel_curves_csv(dim)) and
// kernels_figure2.csv (chunks_figure_csv(kernel, h)), each with its .gp script and .png when gnuplot is
// installed (otherwise says so). Returns 0. Throws std::invalid_argument for a dim outside 0..3 and
// core::InputError for a bad kernel or h, both before anything is printed or written.
int run_kernels_command(int dim, const std::string& out_dir, const std::string& kernel = "cubic",
                        double h = kChunksDefaultH);

}  // namespace masslab::compare
