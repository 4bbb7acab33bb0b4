// read_fv_settings.
#include "fv/fv_settings.hpp"

#include <fmt/format.h>

namespace masslab::fv {

namespace {

// Memory of a run per cell, at least: cell averages, Runge-Kutta stages, face fluxes, samples and snapshots
// (measured: about 170 bytes per cell on 64^3 and 128^3 grids, outputs included). A grid that needs more than
// the machine has is refused before anything is allocated.
constexpr double kBytesPerCell = 96;
// fv.zero_below at most: meant for tails below round-off (1e-16 .. 1e-12 of the peak), not for cutting a solution.
constexpr double kMaxZeroBelow = 1e-6;

}  // namespace

template <int D>
FvSettings read_fv_settings(const core::Case<D>& c, core::CaseSource& source) {
  FvSettings s;
  core::SettingsReader r = c.solver_table("fv").reader(source);
  s.cells = r.counts("cells", D).value_or(c.default_cells);
  s.scheme = r.text("scheme", s.scheme);
  s.integrator = r.text("integrator", s.integrator);
  core::check_memory(r, source, "fv", "cells", s.cells, kBytesPerCell, "cell");
  core::read_time_stepping(r, s.cfl, s.rtol, s.atol);
  s.arkode_table = r.text("arkode_table", s.arkode_table);
  s.allow_unstable = r.boolean("allow_unstable").value_or(false);
  s.check_finite = r.boolean("check_finite").value_or(true);
  s.sparse = r.boolean("sparse").value_or(true);
  s.zero_below = r.number("zero_below", 0.0);
  if (!(s.zero_below >= 0 && s.zero_below <= kMaxZeroBelow))
    r.fail("zero_below", fmt::format("must be in [0, {:g}] (a fraction of max |rho0|; 0 is off)", kMaxZeroBelow));
  r.finish();
  const double rate = core::grid_signal_rate(c, s.cells);
  core::check_step_count(c, source, "fv", s.integrator, s.cfl, rate);
  return s;
}

std::string fv_settings_line(const FvSettings& s) {
  std::string line = fmt::format("fv {}, {}", s.scheme, s.integrator);
  if (s.zero_below > 0) line += fmt::format(", zero below {:g}", s.zero_below);
  if (s.integrator == "arkode")
    line += fmt::format(" {} rtol {:g} atol {:g}", s.arkode_table, s.rtol, s.atol);
  else
    line += fmt::format(", CFL {:g}", s.cfl);
  return line;
}

template FvSettings read_fv_settings<1>(const core::Case<1>&, core::CaseSource&);
template FvSettings read_fv_settings<2>(const core::Case<2>&, core::CaseSource&);
template FvSettings read_fv_settings<3>(const core::Case<3>&, core::CaseSource&);

}  // namespace masslab::fv
