// Runs the finite-volume solver on a case and measures it: error norms against exact cell averages at t_end,
// mass drift over the snapshots, steps, wall time and cell-stage updates per second; and convergence studies
// over a list of resolutions with dt either at the case's CFL or dt = dt_coarsest (dx / dx_coarsest)^P.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "compare/convergence.hpp"
#include "compare/metrics.hpp"
#include "core/case.hpp"
#include "fv/fv_solver.hpp"

namespace masslab::compare {

struct Snapshot {
  double t = 0;
  std::vector<double> x;  // cell centres (first coordinate)
  std::vector<double> rho, rho_exact;
};

struct MassSample {
  double t, mass, drift;
};

struct SolverReport {
  std::string solver, settings;
  ErrorNorms norms;
  double mass0 = 0, mass = 0, mass_drift = 0, min = 0, max = 0;
  // Open domains: mass that left through the boundary, and (M(t) + outflow - M(0)) / scale, the conservation
  // statement that still holds to round-off when mass_drift does not.
  double outflow = 0, mass_balance = 0;
  bool open_domain = false;
  // SPH only (DESIGN.md section 7): sum m_j is exact by construction, so mass_drift is measured on the grid
  // projection; particle norms compare rho_j with the exact density at x_j; volume consistency is
  // sum_j m_j / rho_j - |Omega| (relative to |Omega|), and the mass sum's own drift is reported too.
  std::optional<ErrorNorms> particle_norms;
  std::optional<double> volume_consistency, particle_mass_drift;
  long particles = 0;
  double pair_interactions_per_s = 0;
  long steps = 0, stage_evaluations = 0, cells = 0;
  double wall_s = 0, cell_updates_per_s = 0, cell_stage_updates_per_s = 0, cfl_used = 0, stability_limit = 0;
  std::vector<MassSample> mass_series;
  std::vector<Snapshot> snapshots;
};

using ProgressFn = std::function<void(const std::string& label, double t, double t_end, long steps)>;

template <int D>
SolverReport run_fv(const core::Case<D>& c, bool keep_snapshots, std::optional<double> fixed_dt = std::nullopt,
                    ProgressFn progress = {});

template <int D>
ConvergenceTable converge_fv(const core::Case<D>& c, const std::vector<int>& levels, std::optional<double> dt_power,
                             ProgressFn progress = {});

// One line naming the scheme, integrator and CFL of a case's fv settings.
template <int D>
std::string fv_settings(const core::Case<D>& c);

}  // namespace masslab::compare
