// Runs the SPH solver on a case and measures it (DESIGN.md section 7): the interpolant projected on the sph.grid
// cells against exact cell averages (norms, mass drift), particle norms of rho_j against the exact density along
// each trajectory (weights: the exact material volume V0 J_j of each particle), volume consistency sum m_j / rho_j - |Omega|; and convergence
// studies over particles per axis at fixed h/dx.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "compare/convergence.hpp"
#include "compare/fv_run.hpp"
#include "compare/metrics.hpp"
#include "core/case.hpp"

namespace masslab::compare {

// Which errors a convergence table of the SPH solver reports: the particle norms (default: what SPH computes, at
// the particles) or the grid projection against exact cell averages (comparable with FV tables, but it adds the
// kernel smoothing of the projection itself).
enum class SphTableNorms { kParticle, kProjected };

// Fills norms (projected), mass0 / mass / mass_drift (projected mass), particle_norms, volume_consistency,
// particle_mass_drift (sum m_j inside the box: exactly 0 on periodic cases), min / max (particle densities), steps,
// stage_evaluations, cells (projection grid), wall_s (time stepping and densities, not the projections), particles
// (all, reservoir included), pair_interactions_per_s, mass_series (projected), snapshots (1D: the particles by x,
// rho_j and the exact density at x_j; 2D/3D: projected and exact cell averages on the sph.grid cells, x fastest).
// Open domains: outflow = particle mass that left the box, mass_balance = (M_grid(t) + outflow - M_grid(0)) / scale.
template <int D>
SolverReport run_sph(const core::Case<D>& c, bool keep_snapshots, ProgressFn progress = {});

// One level per entry of `levels` (particles per axis; the projection grid follows), h = h_over_dx dx at every level,
// the case's CFL. Levels carry the norms chosen by `norms`; mass_drift is always the projected one.
template <int D>
ConvergenceTable converge_sph(const core::Case<D>& c, const std::vector<int>& levels, ProgressFn progress = {},
                              SphTableNorms norms = SphTableNorms::kParticle);

// One line naming kernel, h/dx, density method, integrator, CFL and options of a case's sph settings.
template <int D>
std::string sph_settings(const core::Case<D>& c);

// L1, L2 (weighted by `weights`, normalised by their sum) and Linf of numeric - exact, with relative norms.
ErrorNorms weighted_error_norms(std::span<const double> numeric, std::span<const double> exact,
                                std::span<const double> weights);

}  // namespace masslab::compare
