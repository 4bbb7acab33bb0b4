// The [strong] table: form, difference, divergence, integrator and CFL number of the strong-form solver of
// rho_t + div(rho u) = 0 (advective u . grad rho + rho div u, or conservative div(rho u)), read strictly with
// core::SettingsReader: every bad key, name or value is an InputError naming file, line, key and value.
#pragma once

#include <string>
#include <vector>

#include "core/case.hpp"
#include "core/settings_reader.hpp"

namespace masslab::fv {

struct StrongSettings {
  std::vector<int> cells;              // points per axis; strong.cells, else the case's fv.cells
  bool cells_given = false;            // strong.cells was in the table
  std::string form = "advective";      // advective: u . grad rho + rho div u; conservative: div(rho u)
  std::string difference = "upwind1";  // upwind1, upwind3, central2, central4
  // Advective form only: rho div u with div u from VelocityField::div at the points ("analytic", the default:
  // it reproduces reference fv_1d.md table D, e.g. upwind L1 3.93e-1 at N = 32 and drift +3.0e-3 at 1024), or
  // by the same difference applied to the point velocities ("discrete": with central2 the discrete product
  // rule telescopes on a periodic grid and mass is kept to round-off; upwind1 then drifts twice as much).
  std::string divergence = "analytic";
  std::string integrator = "ssprk3";  // euler, ssprk2, ssprk3, rk4, arkode
  double cfl = 0.4;                   // dt = cfl / sum_axes(max |u_a| / dx_a)
  double rtol = 1e-6, atol = 1e-10;   // integrator = "arkode" only
  std::string arkode_table = "bogacki-shampine";
  bool allow_unstable = false;  // run above the linear stability limit of difference and integrator
  bool check_finite = true;     // look for NaN / Inf after every step
};

std::vector<std::string> strong_form_names();
std::vector<std::string> strong_integrator_names();

// Reads c.solver_table("strong"); every key it reads (and, for keys left at their defaults, the default) is
// recorded in `source`, so later checks can name file, line, key and value through source.fail(...). Checks
// names and ranges only: the stencil against the cell counts and the CFL number against the stability limit
// are the solver's (validate_strong_settings, StrongSolver).
template <int D>
StrongSettings parse_strong_settings(const core::Case<D>& c, core::CaseSource& source);

}  // namespace masslab::fv
