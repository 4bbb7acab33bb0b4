// SPH densities: summation rho_i = sum_j m_j W(x_i - x_j, h_i) (Monaghan 1992, ARAA 30:543); the continuity rate
// d rho_i/dt = sum_j m_j (u_i - u_j) . grad_i W_ij (Price 2012, JCP 231:759, eq. 33), optionally with the
// Bonet & Lok 1999 (CMAME 180:97) gradient correction; the Shepard filter; the Dehnen & Aly 2012 (MNRAS 425:1068)
// self-contribution correction; variable h = eta (m/rho)^(1/D) by Newton-Raphson (Price 2012, section 2.4).
#pragma once

#include <span>

#include "core/vec.hpp"
#include "sph/kernel.hpp"
#include "sph/neighbours.hpp"

namespace masslab::sph {

// Smoothing lengths: one for every particle (size 1) or one each (size N); gather form, W(r_ij, h_i).
// Every function returns the number of pair interactions it evaluated (pairs i != j inside the support of h_i).

// Summation density by a fused cell-list sweep (no lists stored). The cell list, built on the current positions,
// must have radius >= support of every h_i.
template <int D>
long summation_density(KernelKind kernel, const CellList<D>& cells, std::span<const double> m,
                       std::span<const double> h, std::span<double> rho);

// The same from Verlet lists and the current positions x (particle order); lists must cover the supports.
template <int D>
long summation_density(KernelKind kernel, const NeighbourList<D>& list, std::span<const Vec<D>> x,
                       std::span<const double> m, std::span<const double> h, std::span<double> rho);

struct VariableHResult {
  long pairs = 0;
  int iterations = 0;      // largest Newton iteration count of any particle
  bool needs_reach =
      false;         // some h_i wanted a support beyond its list: reach_i enlarged, update, call again
  double reach = 0;  // the largest reach_i on return
  long particles_beyond = 0;  // how many wanted more
  bool converged = true;
};

// Solves rho_i = sum_j m_j W(r_ij, h_i) together with h_i = eta (m_i / rho_i)^(1/D) for every particle by
// Newton-Raphson on F(h) = rho_sum(h) - m (eta / h)^D, to |dh| / h < tolerance; h holds the start values on
// input. Particle i's list must hold every pair closer than reach_i (particle order; NeighbourList::update
// with these radii); a particle whose support would pass it stops there, and reach_i is set to 1.25 of the
// support it wanted and the result asks for another call.
template <int D>
VariableHResult variable_h_summation(KernelKind kernel, const NeighbourList<D>& list, std::span<double> reach,
                                     std::span<const Vec<D>> x, std::span<const double> m, double eta,
                                     double tolerance, int max_iterations, std::span<double> h,
                                     std::span<double> rho);

// d rho_i / dt = sum_j m_j (u_i - u_j) . grad_i W_ij, or with the gradient correction
// d rho_i / dt = rho_i tr(M_i^-1 G_i), M_i = sum_j m_j grad_i W_ij (x_j - x_i)^T, G_i = sum_j m_j grad_i W_ij (u_i - u_j)^T,
// which is -rho_i div u exactly for every linear u (the correction matrix is built from the same weights m_j as the
// rate; with L_i = rho_i M_i^-1 it is Bonet & Lok's corrected gradient L_i grad W). A particle whose M_i is near
// singular (too few neighbours) falls back to the uncorrected rate.
template <int D>
long continuity_rate(KernelKind kernel, bool corrected, const NeighbourList<D>& list, std::span<const Vec<D>> x,
                     std::span<const Vec<D>> u, std::span<const double> m, std::span<const double> rho,
                     std::span<const double> h, std::span<double> drho_dt);

// Shepard filter: rho_i <- sum_j m_j W_ij / sum_j (m_j / rho_j) W_ij (self terms included).
template <int D>
long shepard_filter(KernelKind kernel, const CellList<D>& cells, std::span<const double> m,
                    std::span<const double> h, std::span<const double> rho, std::span<double> filtered);

// Dehnen & Aly 2012, section 5.1 and the fit of their table: rho_i -= eps m_i W_i(0), eps = eps100 (N_H / 100)^-alpha,
// (eps100, alpha) = (0.0294, 0.977) C2, (0.01342, 1.579) C4, (0.0116, 2.236) C6. N_H = (4 pi / 3) (H / Delta)^3 is
// the kernel's neighbour number, H = 2h its support and Delta the mean particle spacing, so H / Delta = 2 h / dx
// (fixed h) or 2 eta (variable h). Taking Delta from each particle's own density (m_i / rho_i)^(1/3) instead moves
// the 3D C2 lattice results at h/dx = 1.5 and 1.2 from -8.6e-5 and 5.33e-3 to -7.6e-5 and 5.54e-3
// (reference/sph.md: -9e-5 and 5.4e-3). Wendland kernels in 3D only.
struct DehnenAlyFit {
  double eps100, alpha;
};
DehnenAlyFit dehnen_aly_fit(KernelKind kernel);  // throws std::invalid_argument for non-Wendland kernels
double dehnen_aly_epsilon(KernelKind kernel, double h_over_spacing);
template <int D>
void dehnen_aly_correction(KernelKind kernel, double h_over_spacing, std::span<const double> m,
                           std::span<const double> h, std::span<double> rho);

}  // namespace masslab::sph
