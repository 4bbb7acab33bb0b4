// `masslab kernels [--dim D]`: every kernel's integral, first and second moments, support and symmetry error by
// GSL quadrature (sph/kernel_properties), and the seed's Figure 2: three chunks of mass at x1, x2, x3 spread by the
// cubic kernel, rho(x) = sum_j m_j W(x - x_j, h), each contribution and their sum, as CSV and a gnuplot PNG.
#pragma once

#include <string>

namespace masslab::compare {

// The kernel table in Markdown, for dimension `dim` (1, 2, 3) or all three (0).
std::string kernel_table(int dim);

// The Figure 2 data: header "x,chunk1,chunk2,chunk3,sum" and one row per sample.
std::string chunks_figure_csv();

// Prints the table to stdout and writes kernels_figure2.csv (and .png when gnuplot is installed; otherwise says
// so) into out_dir. Returns 0. Throws std::invalid_argument for a dim outside 0..3.
int run_kernels_command(int dim, const std::string& out_dir);

}  // namespace masslab::compare
