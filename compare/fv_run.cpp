// run_fv and converge_fv.
#include "compare/fv_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

#include <fmt/format.h>

#include "core/quadrature.hpp"

namespace masslab::compare {

using core::Vec;

template <int D>
std::string fv_settings(const core::Case<D>& c) {
  std::string s = fmt::format("fv {}, {}", c.fv.scheme, c.fv.integrator);
  if (c.fv.integrator == "arkode") s += fmt::format(" {} rtol {:g} atol {:g}", c.fv.arkode_table, c.fv.rtol, c.fv.atol);
  else s += fmt::format(", CFL {:g}", c.fv.cfl);
  return s;
}

template <int D>
SolverReport run_fv(const core::Case<D>& c, bool keep_snapshots, std::optional<double> fixed_dt, ProgressFn progress) {
  fv::FvRunOptions options;
  options.fixed_dt = fixed_dt;
  if (progress) options.progress = [&](double t, long steps) { progress("fv", t, c.t_end, steps); };
  fv::FvSolver<D> solver(c, options);
  const auto& grid = solver.grid();
  auto exact_at = [&](double t) {
    return core::cell_averages<D>(grid, [&](const Vec<D>& x) { return c.exact(x, t); }, c.quadrature);
  };

  SolverReport r;
  r.solver = "fv";
  r.settings = fv_settings(c);
  r.cells = static_cast<long>(grid.interior_size());
  const std::vector<double> rho0(solver.density().begin(), solver.density().end());
  r.mass0 = solver.mass();
  const double scale = mass_scale(rho0, grid.volume());

  std::set<double> times;
  for (double t : c.output.snapshots)
    if (t <= c.t_end) times.insert(t);
  times.insert(c.t_end);
  double wall = 0;
  for (double t : times) {
    const auto start = std::chrono::steady_clock::now();
    solver.advance_to(t);
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    r.mass_series.push_back({t, solver.mass(), mass_drift(solver.mass(), r.mass0, scale)});
    const bool wanted = std::find(c.output.snapshots.begin(), c.output.snapshots.end(), t) != c.output.snapshots.end();
    if (keep_snapshots && wanted) {
      Snapshot s;
      s.t = t;
      for (const auto& x : solver.samples().positions) s.x.push_back(x[0]);
      s.rho.assign(solver.density().begin(), solver.density().end());
      s.rho_exact = exact_at(t);
      r.snapshots.push_back(std::move(s));
    }
  }
  // The snapshot at t_end already holds the exact averages: quadrature of the exact solution is the costliest
  // part of a short run.
  const bool at_end = !r.snapshots.empty() && r.snapshots.back().t == c.t_end;
  const std::vector<double> exact = at_end ? r.snapshots.back().rho_exact : exact_at(c.t_end);
  r.norms = error_norms(solver.density(), exact, grid.volume(), grid.domain_volume());
  r.mass = solver.mass();
  r.mass_drift = mass_drift(r.mass, r.mass0, scale);
  r.outflow = solver.outflow();
  r.mass_balance = (r.mass + r.outflow - r.mass0) / scale;
  r.open_domain = !c.box.all_periodic();
  const auto [lo, hi] = std::minmax_element(solver.density().begin(), solver.density().end());
  r.min = *lo;
  r.max = *hi;
  r.steps = solver.steps();
  r.stage_evaluations = solver.stage_evaluations();
  r.wall_s = wall;
  r.cell_updates_per_s = wall > 0 ? static_cast<double>(r.cells) * r.steps / wall : 0;
  r.cell_stage_updates_per_s = wall > 0 ? solver.cell_stage_updates() / wall : 0;
  r.cfl_used = solver.cfl_used();
  r.stability_limit = solver.stability_limit();
  return r;
}

template <int D>
ConvergenceTable converge_fv(const core::Case<D>& base, const std::vector<int>& levels, std::optional<double> dt_power,
                             ProgressFn progress) {
  ConvergenceTable table;
  table.case_name = base.name;
  table.solver = "fv";
  table.settings = fv_settings(base) + (dt_power ? fmt::format(", dt ~ dx^{:g}", *dt_power) : std::string());
  std::optional<double> dt0, dx0;
  for (int n : levels) {
    core::Case<D> c = base;
    c.fv.cells.assign(D, n);
    c.output.snapshots = {c.t_end};
    std::optional<double> fixed_dt;
    if (dt_power && c.fv.integrator != "arkode") {
      const double dx = (c.box.hi - c.box.lo).minCoeff() / n;
      if (!dt0) {
        dt0 = fv::FvSolver<D>(c).cfl_time_step();
        dx0 = dx;
      }
      fixed_dt = *dt0 * std::pow(dx / *dx0, *dt_power);
    }
    ProgressFn level_progress;
    if (progress)
      level_progress = [&, n](const std::string&, double t, double t_end, long steps) {
        progress(fmt::format("fv N={}", n), t, t_end, steps);
      };
    const SolverReport r = run_fv(c, false, fixed_dt, level_progress);
    Level l;
    l.N = n;
    l.dx = (c.box.hi[0] - c.box.lo[0]) / n;
    l.steps = r.steps;
    l.L1 = r.norms.L1;
    l.rel_L1 = r.norms.rel_L1;
    l.L2 = r.norms.L2;
    l.Linf = r.norms.Linf;
    l.mass_drift = r.mass_drift;
    l.wall_s = r.wall_s;
    table.levels.push_back(l);
  }
  compute_orders(table);
  return table;
}

#define MASSLAB_INSTANTIATE(D)                                                                                    \
  template std::string fv_settings<D>(const core::Case<D>&);                                                     \
  template SolverReport run_fv<D>(const core::Case<D>&, bool, std::optional<double>, ProgressFn);                \
  template ConvergenceTable converge_fv<D>(const core::Case<D>&, const std::vector<int>&, std::optional<double>, \
                                           ProgressFn);
MASSLAB_INSTANTIATE(1)
MASSLAB_INSTANTIATE(2)
MASSLAB_INSTANTIATE(3)
#undef MASSLAB_INSTANTIATE

}  // namespace masslab::compare
