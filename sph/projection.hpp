// The SPH interpolant rho(x) = sum_j m_j W(x - x_j, h_j) averaged over the cells of any grid (DESIGN.md section 3,
// cell_averages): each particle's kernel is integrated over the cells it overlaps (1D: Gauss-Legendre split at the
// kernel's knots, exact for the polynomial kernels; 2D/3D: tensor Gauss-Legendre on the cell part inside the
// support) and its mass is shared in those proportions, renormalised so every particle hands out exactly m_j.
#pragma once

#include <span>
#include <vector>

#include "core/box.hpp"
#include "core/grid.hpp"
#include "sph/kernel.hpp"

namespace masslab::sph {

// Cell averages (x fastest) over the grid's interior cells. On periodic axes the grid must span the box; on open
// axes the part of a kernel outside the grid is lost (that mass has left the grid). h: one value or one per
// particle. points: Gauss-Legendre points per axis and cell (0: 6 per knot interval in 1D, exact for the
// polynomial kernels; in 2D/3D about 6 per h, 3 to 8 per cell, in 3D at most about 16 across the support). Against
// a 16-point rule the default cell averages differ by at most 6e-5 (2D) and 3e-4 (3D) of the density at h/dx 1.2
// to 2; the renormalisation keeps that out of the mass.
template <int D>
std::vector<double> project_to_grid(KernelKind kernel, const core::Box<D>& box, const core::Grid<D>& grid,
                                    std::span<const Vec<D>> x, std::span<const double> m, std::span<const double> h,
                                    int points = 0);

}  // namespace masslab::sph
