// read_sph_settings.
#include "sph/sph_settings.hpp"

#include <fmt/format.h>

#include <algorithm>

namespace masslab::sph {

std::string density_method_name(DensityMethod m) {
  switch (m) {
    case DensityMethod::kSummation:
      return "summation";
    case DensityMethod::kContinuity:
      return "continuity";
    case DensityMethod::kContinuityCorrected:
      return "continuity-corrected";
  }
  return "summation";
}

namespace {

// Memory of a run per particle, at least: positions, masses, densities, smoothing lengths, integrator stages,
// cell lists and neighbour lists (measured: about 400 bytes per particle on 32^3 and 64^3 lattices); per cell
// of the projection grid, at least its cell averages and their scratch. More than the machine holds is
// refused before anything is allocated.
constexpr double kBytesPerParticle = 256, kBytesPerGridCell = 32;
// The smallest h/dx (and variable-h eta) accepted.
constexpr double kMinHOverDx = 0.5;


}  // namespace

template <int D>
SphSettings read_sph_settings(const core::Case<D>& c, core::CaseSource& source) {
  SphSettings s;
  core::SettingsReader r = c.solver_table("sph").reader(source);
  s.particles = r.counts("particles", D).value_or(c.default_cells);
  core::check_memory(r, source, "sph", "particles", s.particles, kBytesPerParticle, "particle");
  s.grid = r.counts("grid", D).value_or(s.particles);
  core::check_memory(r, source, "sph", "grid", s.grid, kBytesPerGridCell, "grid cell");
  s.kernel = r.text("kernel", s.kernel);
  if (const auto k = kernel_from_name(s.kernel))
    s.kernel_kind = *k;
  else
    r.fail("kernel", "unknown kernel (known: " + kernel_names() + ")");
  s.h_over_dx = r.number("h_over_dx", s.h_over_dx);
  // Below h/dx = 0.5 the support (1 to 3 h) reaches at most the nearest lattice neighbours, and a vanishing h
  // would ask the cell list for more cells than memory holds.
  if (!(s.h_over_dx >= kMinHOverDx && s.h_over_dx <= 10))
    r.fail("h_over_dx", "must be in [0.5, 10] (smoothing length over lattice spacing)");
  s.density = r.text("density", s.density);
  bool known = false;
  for (DensityMethod m :
       {DensityMethod::kSummation, DensityMethod::kContinuity, DensityMethod::kContinuityCorrected})
    if (s.density == density_method_name(m)) {
      s.method = m;
      known = true;
    }
  if (!known)
    r.fail("density", "unknown density method (known: summation, continuity, continuity-corrected)");
  s.integrator = r.text("integrator", s.integrator);
  if (s.integrator != "euler" && s.integrator != "ssprk2" && s.integrator != "ssprk3" &&
      s.integrator != "rk4" && s.integrator != "arkode")
    r.fail("integrator", "unknown integrator (known: euler, ssprk2, ssprk3, rk4, arkode)");
  core::read_time_stepping(r, s.cfl, s.rtol, s.atol);
  s.shepard = r.boolean("shepard").value_or(false);
  s.dehnen_aly = r.boolean("dehnen_aly").value_or(false);
  s.variable_h = r.boolean("variable_h").value_or(false);
  s.eta = r.number("eta", s.eta);
  if (!(s.eta == 0 || (s.eta >= kMinHOverDx && s.eta <= 10)))
    r.fail("eta", "must be 0 (eta = h_over_dx) or in [0.5, 10]");
  s.h_tolerance = r.number("h_tolerance", s.h_tolerance);
  if (!(s.h_tolerance > 0 && s.h_tolerance < 0.1)) r.fail("h_tolerance", "must be in (0, 0.1)");
  s.jitter = r.number("jitter", s.jitter);
  if (!(s.jitter >= 0 && s.jitter < 0.5)) r.fail("jitter", "must be in [0, 0.5) lattice spacings");
  s.seed = r.integer("seed").value_or(s.seed);
  r.finish();
  // dt = cfl * (smallest lattice spacing) / max |u|.
  double spacing = c.box.length(0) / s.particles[0];
  for (int a = 1; a < D; ++a) spacing = std::min(spacing, c.box.length(a) / s.particles[a]);
  const double rate = c.speed_norm_bound / spacing;
  core::check_step_count(c, source, "sph", s.integrator, s.cfl, rate);
  return s;
}

std::string sph_settings_line(const SphSettings& s) {
  std::string out = fmt::format("sph {}, h/dx {:g}, {}", s.kernel, s.h_over_dx, s.density);
  if (s.variable_h) out += fmt::format(", variable h (eta {:g})", s.eta > 0 ? s.eta : s.h_over_dx);
  if (s.shepard) out += ", Shepard";
  if (s.dehnen_aly) out += ", Dehnen-Aly";
  if (s.jitter > 0) out += fmt::format(", jitter {:g} (seed {})", s.jitter, s.seed);
  if (s.integrator == "arkode")
    out += fmt::format(", arkode rtol {:g} atol {:g}", s.rtol, s.atol);
  else
    out += fmt::format(", {}, CFL {:g}", s.integrator, s.cfl);
  return out;
}

template SphSettings read_sph_settings<1>(const core::Case<1>&, core::CaseSource&);
template SphSettings read_sph_settings<2>(const core::Case<2>&, core::CaseSource&);
template SphSettings read_sph_settings<3>(const core::Case<3>&, core::CaseSource&);

}  // namespace masslab::sph
