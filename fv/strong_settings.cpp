// Parsing and validation of the [strong] table of the strong-form solver of rho_t + div(rho u) = 0: names of
// form, difference, divergence, integrator and ARKODE table; ranges of cfl, rtol, atol as the loader's [fv].
#include "fv/strong_settings.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>

#include "core/butcher_tableau.hpp"
#include "fv/strong_difference.hpp"

namespace masslab::fv {

namespace {

std::string joined(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

bool contains(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

// Memory of a run per point, at least: point values, Runge-Kutta stages, velocities, samples and snapshots
// (measured: about 170 bytes per point on 64^3 and 128^3 grids, outputs included). More points than the
// machine holds are refused before anything is allocated.
constexpr double kBytesPerPoint = 96;

}  // namespace

std::vector<std::string> strong_form_names() {
  return {"advective", "conservative"};
}
std::vector<std::string> strong_integrator_names() {
  return {"euler", "ssprk2", "ssprk3", "rk4", "arkode"};
}

template <int D>
StrongSettings parse_strong_settings(const core::Case<D>& c, core::CaseSource& source) {
  StrongSettings s;
  const core::SolverTable table = c.solver_table("strong");
  core::SettingsReader r = table.reader(source);
  // Keys left at their defaults are recorded too, so that a later error (CFL above the limit) still names
  // them.
  auto record_default = [&](const std::string& k, const std::string& text) {
    if (!r.has(k)) source.record(r.key(k), {source.file() + " (default)", text});
  };

  if (auto cells = r.counts("cells", D)) {
    s.cells = *cells;
    s.cells_given = true;
  } else {
    s.cells = c.default_cells;
    const auto fv = source.at("fv.cells");
    std::string text = "[";
    for (std::size_t a = 0; a < s.cells.size(); ++a) text += (a ? ", " : "") + std::to_string(s.cells[a]);
    source.record("strong.cells", {fv.where + " (fv.cells; strong.cells not set)", text + "]"});
  }

  core::check_memory(r, source, "strong", "cells", s.cells, kBytesPerPoint, "point");

  s.form = r.text("form", s.form);
  if (!contains(strong_form_names(), s.form))
    r.fail("form", "unknown form (known: " + joined(strong_form_names()) + ")");
  record_default("form", "\"" + s.form + "\"");

  s.difference = r.text("difference", s.difference);
  if (!contains(strong_difference_names(), s.difference))
    r.fail("difference", "unknown difference (known: " + joined(strong_difference_names()) + ")");
  record_default("difference", "\"" + s.difference + "\"");

  if (auto div = r.text("divergence")) {
    if (*div != "discrete" && *div != "analytic")
      r.fail("divergence", "unknown divergence (known: discrete, analytic)");
    if (s.form != "advective")
      r.fail("divergence",
             "applies to strong.form = \"advective\" only (the conservative form has no div u term)");
    s.divergence = *div;
  }

  s.integrator = r.text("integrator", s.integrator);
  if (!contains(strong_integrator_names(), s.integrator))
    r.fail("integrator", "unknown integrator (known: " + joined(strong_integrator_names()) + ")");
  record_default("integrator", "\"" + s.integrator + "\"");

  s.cfl = r.number("cfl", s.cfl);
  if (!(s.cfl > 0)) r.fail("cfl", "the CFL number must be > 0");
  record_default("cfl", fmt::format("{}", s.cfl));
  s.rtol = r.number("rtol", s.rtol);
  core::check_rtol(r, s.rtol);
  s.atol = r.number("atol", s.atol);
  if (!(s.atol > 0)) r.fail("atol", "must be > 0");

  s.arkode_table = r.text("arkode_table", s.arkode_table);
  const core::ButcherTableau* tableau = nullptr;
  try {
    tableau = &core::butcher_tableau(s.arkode_table);
  } catch (const std::out_of_range&) {
    r.fail("arkode_table", "unknown tableau (known: " + joined(core::butcher_tableau_names()) + ")");
  }
  if (tableau->embedded_order == 0) {
    std::vector<std::string> embedded;
    for (const auto& n : core::butcher_tableau_names())
      if (core::butcher_tableau(n).embedded_order > 0) embedded.push_back(n);
    r.fail("arkode_table",
           "no embedded solution, so it cannot drive adaptive steps (embedded: " + joined(embedded) + ")");
  }

  s.allow_unstable = r.boolean("allow_unstable").value_or(false);
  s.check_finite = r.boolean("check_finite").value_or(true);
  r.finish();
  const double rate = core::grid_signal_rate(c, s.cells);
  core::check_step_count(c, source, "strong", s.integrator, s.cfl, rate);
  return s;
}

template StrongSettings parse_strong_settings<1>(const core::Case<1>&, core::CaseSource&);
template StrongSettings parse_strong_settings<2>(const core::Case<2>&, core::CaseSource&);
template StrongSettings parse_strong_settings<3>(const core::Case<3>&, core::CaseSource&);

}  // namespace masslab::fv
