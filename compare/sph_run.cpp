// run_sph and converge_sph.
#include "compare/sph_run.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <set>
#include <stdexcept>

#include <fmt/format.h>

#include "core/quadrature.hpp"
#include "core/summation.hpp"
#include "sph/sph_solver.hpp"

namespace masslab::compare {

using core::Vec;

ErrorNorms weighted_error_norms(std::span<const double> numeric, std::span<const double> exact,
                                std::span<const double> weights) {
  if (numeric.size() != exact.size() || numeric.size() != weights.size())
    throw std::invalid_argument("weighted_error_norms: sizes differ");
  core::NeumaierSum e1, e2, x1, x2, w;
  double einf = 0, xinf = 0;
  for (std::size_t i = 0; i < numeric.size(); ++i) {
    const double e = std::abs(numeric[i] - exact[i]), x = std::abs(exact[i]);
    e1.add(e * weights[i]);
    e2.add(e * e * weights[i]);
    x1.add(x * weights[i]);
    x2.add(x * x * weights[i]);
    w.add(weights[i]);
    einf = std::max(einf, e);
    xinf = std::max(xinf, x);
    if (!std::isfinite(e)) einf = e;
  }
  const double total = w.value() > 0 ? w.value() : 1.0;
  ErrorNorms n;
  n.L1 = e1.value() / total;
  n.L2 = std::sqrt(e2.value() / total);
  n.Linf = einf;
  const double r1 = x1.value() / total, r2 = std::sqrt(x2.value() / total);
  n.rel_L1 = r1 > 0 ? n.L1 / r1 : n.L1;
  n.rel_L2 = r2 > 0 ? n.L2 / r2 : n.L2;
  n.rel_Linf = xinf > 0 ? n.Linf / xinf : n.Linf;
  return n;
}

template <int D>
std::string sph_settings(const core::Case<D>& c) {
  const auto& s = c.sph;
  std::string out = fmt::format("sph {}, h/dx {:g}, {}", s.kernel, s.h_over_dx, s.density);
  if (s.variable_h) out += fmt::format(", variable h (eta {:g})", s.eta > 0 ? s.eta : s.h_over_dx);
  if (s.shepard) out += ", Shepard";
  if (s.dehnen_aly) out += ", Dehnen-Aly";
  if (s.jitter > 0) out += fmt::format(", jitter {:g} (seed {})", s.jitter, s.seed);
  if (s.integrator == "arkode") out += fmt::format(", arkode rtol {:g} atol {:g}", s.rtol, s.atol);
  else out += fmt::format(", {}, CFL {:g}", s.integrator, s.cfl);
  return out;
}

namespace {

// 1D: the particles inside the box sorted by x (x, rho_j, exact rho at x_j). 2D/3D: the projected cell averages and
// the exact cell averages on the projection grid, x fastest (x holds the cell centres' first coordinate).
template <int D, class ExactAt>
Snapshot snapshot(const sph::SphSolver<D>& solver, double t, const std::vector<double>& proj, ExactAt&& exact_at) {
  Snapshot snap;
  snap.t = t;
  if constexpr (D == 1) {
    const auto s = solver.samples();
    const auto exact = solver.exact_density();
    const auto in = solver.inside_mask();
    std::vector<double> exact_in;
    for (std::size_t i = 0; i < in.size(); ++i)
      if (in[i]) exact_in.push_back(exact[i]);
    std::vector<std::size_t> idx(s.values.size());
    std::iota(idx.begin(), idx.end(), 0);
    std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return s.positions[a][0] < s.positions[b][0]; });
    for (std::size_t k : idx) {
      snap.x.push_back(s.positions[k][0]);
      snap.rho.push_back(s.values[k]);
      snap.rho_exact.push_back(exact_in[k]);
    }
  } else {
    solver.grid().for_each_cell([&](const core::Index<D>& i) { snap.x.push_back(solver.grid().center(i)[0]); });
    snap.rho = proj;
    snap.rho_exact = exact_at(t);
  }
  return snap;
}

}  // namespace

template <int D>
SolverReport run_sph(const core::Case<D>& c, bool keep_snapshots, ProgressFn progress) {
  sph::SphRunOptions options;
  if (progress) options.progress = [&](double t, long steps) { progress("sph", t, c.t_end, steps); };
  const auto start = std::chrono::steady_clock::now();
  sph::SphSolver<D> solver(c, options);
  double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const auto& grid = solver.grid();
  const double cell_volume = grid.volume();
  auto exact_at = [&](double t) {
    return core::cell_averages<D>(grid, [&](const Vec<D>& x) { return c.exact(x, t); }, c.quadrature);
  };
  auto grid_mass = [&](const std::vector<double>& avg) { return core::neumaier_sum(avg, cell_volume); };

  SolverReport r;
  r.solver = "sph";
  r.settings = sph_settings(c);
  r.cells = static_cast<long>(grid.interior_size());
  r.particles = static_cast<long>(solver.particle_count());
  r.open_domain = !c.box.all_periodic();
  const std::vector<double> proj0 = solver.cell_averages(grid);
  r.mass0 = grid_mass(proj0);
  const double scale = mass_scale(proj0, cell_volume);
  const double particle_mass0 = solver.mass(), total_mass0 = solver.total_mass();

  std::set<double> times;
  for (double t : c.output.snapshots)
    if (t <= c.t_end) times.insert(t);
  times.insert(c.t_end);
  std::vector<double> proj = proj0;
  for (double t : times) {
    const auto step_start = std::chrono::steady_clock::now();
    solver.advance_to(t);
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - step_start).count();
    proj = solver.cell_averages(grid);
    const double m = grid_mass(proj);
    r.mass_series.push_back({t, m, mass_drift(m, r.mass0, scale)});
    const bool wanted = std::find(c.output.snapshots.begin(), c.output.snapshots.end(), t) != c.output.snapshots.end();
    if (keep_snapshots && wanted) r.snapshots.push_back(snapshot(solver, t, proj, exact_at));
  }
  r.norms = error_norms(proj, exact_at(c.t_end), cell_volume, grid.domain_volume());
  r.mass = r.mass_series.back().mass;
  r.mass_drift = r.mass_series.back().drift;

  const auto rho = solver.density();
  const auto exact = solver.exact_density();
  const auto in = solver.inside_mask();
  const auto volumes = solver.material_volumes();
  std::vector<double> num, ex, weight;
  for (std::size_t i = 0; i < rho.size(); ++i) {
    if (!in[i]) continue;
    num.push_back(rho[i]);
    ex.push_back(exact[i]);
    weight.push_back(volumes[i]);
  }
  r.particle_norms = weighted_error_norms(num, ex, weight);
  r.volume_consistency = solver.volume_consistency();
  const double particle_mass = solver.mass();
  r.particle_mass_drift = (particle_mass - particle_mass0) / scale;
  if (r.open_domain) {
    r.outflow = particle_mass0 - particle_mass;
    r.mass_balance = (r.mass + r.outflow - r.mass0) / scale;
    r.particle_mass_drift = (solver.total_mass() - total_mass0) / scale;  // all particles, reservoir included
  }
  if (!num.empty()) {
    const auto [lo, hi] = std::minmax_element(num.begin(), num.end());
    r.min = *lo;
    r.max = *hi;
  }
  r.steps = solver.steps();
  r.stage_evaluations = solver.stage_evaluations();
  r.wall_s = wall;
  r.pair_interactions_per_s = solver.pair_seconds() > 0 ? solver.pair_interactions() / solver.pair_seconds() : 0;
  return r;
}

template <int D>
ConvergenceTable converge_sph(const core::Case<D>& base, const std::vector<int>& levels, ProgressFn progress,
                              SphTableNorms norms) {
  ConvergenceTable table;
  table.case_name = base.name;
  table.solver = "sph";
  table.settings = sph_settings(base) + (norms == SphTableNorms::kParticle
                                             ? ", particle norms (rho_j against the exact density along trajectories)"
                                             : ", projected norms (grid cell averages against exact cell averages)");
  for (int n : levels) {
    core::Case<D> c = base;
    c.sph.particles.assign(D, n);
    c.sph.grid.assign(D, n);
    c.output.snapshots = {c.t_end};
    ProgressFn level_progress;
    if (progress)
      level_progress = [&, n](const std::string&, double t, double t_end, long steps) {
        progress(fmt::format("sph N={}", n), t, t_end, steps);
      };
    const SolverReport r = run_sph(c, false, level_progress);
    const ErrorNorms& e = norms == SphTableNorms::kParticle ? *r.particle_norms : r.norms;
    table.levels.push_back(Level{.N = n,
                                 .dx = (c.box.hi[0] - c.box.lo[0]) / n,
                                 .steps = r.steps,
                                 .L1 = e.L1,
                                 .L2 = e.L2,
                                 .Linf = e.Linf,
                                 .rel_L1 = e.rel_L1,
                                 .order_L1 = std::nullopt,  // compute_orders fills them
                                 .order_L2 = std::nullopt,
                                 .order_Linf = std::nullopt,
                                 .mass_drift = r.mass_drift,
                                 .wall_s = r.wall_s});
  }
  compute_orders(table);
  return table;
}

#define MASSLAB_INSTANTIATE(D)                                                                              \
  template std::string sph_settings<D>(const core::Case<D>&);                                              \
  template SolverReport run_sph<D>(const core::Case<D>&, bool, ProgressFn);                                \
  template ConvergenceTable converge_sph<D>(const core::Case<D>&, const std::vector<int>&, ProgressFn,     \
                                            SphTableNorms);
MASSLAB_INSTANTIATE(1)
MASSLAB_INSTANTIATE(2)
MASSLAB_INSTANTIATE(3)
#undef MASSLAB_INSTANTIATE

}  // namespace masslab::compare
