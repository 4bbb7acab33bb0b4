// FvSolver: setting validation, initial exact cell averages, time stepping with CFL control and NaN detection.
#include "fv/fv_solver.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/grid_solver_state.hpp"
#include "core/make_time_integrator.hpp"
#include "core/quadrature.hpp"
#include "core/remap.hpp"
#include "core/step_plan.hpp"
#include "core/summation.hpp"
#include "fv/inflow_rule.hpp"
#include "fv/stability_limit.hpp"

namespace masslab::fv {

using core::Index;
using core::Vec;

namespace {

template <int D>
core::Grid<D> make_grid(const core::Case<D>& c, const FvSettings& s) {
  Index<D> n;
  for (int a = 0; a < D; ++a) n[a] = s.cells[a];
  return core::Grid<D>(c.box.lo, c.box.hi, n);
}

// The [fv] settings with the run options' overrides.
template <int D>
FvSettings settings_for(const core::Case<D>& c, core::CaseSource& source, const FvRunOptions& o) {
  FvSettings s = read_fv_settings(c, source);
  if (o.resolution) s.cells.assign(D, *o.resolution);
  s.allow_unstable = s.allow_unstable || o.allow_unstable;
  return s;
}

}  // namespace

template <int D>
FvSolver<D>::FvSolver(const core::Case<D>& c, FvRunOptions options)
    : source_(c.source), fv_(settings_for(c, source_, options)), grid_(make_grid(c, fv_)),
      options_(std::move(options)), cfl_(fv_.cfl), steady_(c.velocity.steady), check_finite_(fv_.check_finite) {
  const SchemeInfo* scheme = nullptr;
  try {
    scheme = &scheme_info(fv_.scheme);
  } catch (const std::invalid_argument& e) {
    source_.fail("fv.scheme", e.what());
  }
  const bool adaptive = fv_.integrator == "arkode";
  if (options_.communicator && options_.communicator->size() > 1) {
    if (D == 1) throw core::DistributedUnsupported("1D finite volumes run on one rank (MPI splits 2D and 3D grids)");
    try {
      decomposition_ = core::decompose<D>(*options_.communicator, grid_, c.box,
                                          std::max(scheme->min_cells(), kGhostLayers));
    } catch (const std::invalid_argument& e) {
      source_.fail("fv.cells", e.what());
    }
    grid_ = decomposition_->block;
  }
  if (!adaptive) {
    try {
      const auto& tableau = core::butcher_tableau(fv_.integrator);
      const CflLimits limits = cfl_limits(scheme->name, tableau);
      stability_limit_ = limits.max_stable;
      linear_limit_ = limits.linear;
      tvd_bound_ = limits.tvd;
    } catch (const std::out_of_range&) {
      source_.fail("fv.integrator", "unknown integrator (known: euler, ssprk2, ssprk3, rk4, arkode)");
    }
    if (cfl_ > stability_limit_ && !fv_.allow_unstable && !options_.fixed_dt)
      source_.fail("fv.cfl", fmt::format("above the linear stability limit {:.4g} of {} with {} (set "
                                          "fv.allow_unstable = true, or --allow-unstable, to run anyway)",
                                          stability_limit_, scheme->name, fv_.integrator));
  }

  // Inflow ghosts: a given value, or exact cell averages of the solution at the stage time.
  typename FluxDivergence<D>::InflowData inflow;
  if (c.inflow_value) {
    const double v = *c.inflow_value;
    inflow = [v](const Vec<D>&, const Vec<D>&, double) { return v; };
  } else {
    const core::GaussLegendre rule(inflow_rule_points<D>(c, make_grid(c, fv_), c.quadrature.points));
    inflow = [exact = c.exact, rule](const Vec<D>& lo, const Vec<D>& hi, double t) {
      return core::cell_average<D>([&](const Vec<D>& x) { return exact(x, t); }, lo, hi, rule);
    };
  }
  rhs_ = std::make_unique<FluxDivergence<D>>(grid_, c.box, c.velocity, *scheme, std::move(inflow), fv_.sparse,
                                             decomposition());
  // ... and where the solution is separable, a side's ghost slab at once: one-dimensional rows instead of a
  // tensor rule per ghost cell (expansion_3d at 64^3: most of each step was its inflow ghosts' quadrature).
  if (!c.inflow_value)
    rhs_->set_slab_inflow(
        [exact = c.exact, points = c.quadrature.points](const core::Grid<D>& slab, double t) {
          return exact.separable_averages(slab, t, points);
        });
  // The stencil must fit on every axis that carries flux; an axis with no velocity (a 2D case on a 3D grid with
  // one cell in z) may be a single cell. A general time-dependent field may switch an axis on later: all axes.
  const bool activity_known = c.velocity.steady || c.velocity.time_factor || c.velocity.uniform;
  for (int a = 0; a < D; ++a)
    if ((!activity_known || rhs_->axis_active(a)) && fv_.cells[a] < scheme->min_cells())
      source_.fail("fv.cells", fmt::format("{} needs at least {} cells on each axis with flow (stencil of {} cells)",
                                            scheme->name, scheme->min_cells(), scheme->min_cells()));

  y_ = core::cell_averages<D>(grid_, c.rho0.value, c.quadrature);
  cells_ = y_.size();
  if (fv_.zero_below > 0) {  // relative to max |rho0| over every rank's cells, so that each rank tests alike
    double peak = 0;
    for (double v : y_) peak = std::max(peak, std::abs(v));
    if (options_.communicator && options_.communicator->size() > 1) peak = options_.communicator->max(peak);
    rhs_->set_zero_below(fv_.zero_below * peak);
  }
  // The accumulated outflow: one entry after the cells, of rank 0 only in a distributed ARKODE state (it holds
  // the total there; the fused integrators keep each rank's own).
  if (!adaptive || !decomposition_ || decomposition_->comm->rank() == 0) y_.push_back(0.0);
  if (!adaptive) {
    fused_ = std::make_unique<FusedRungeKutta<D>>(core::butcher_tableau(fv_.integrator), *rhs_);
    fused_->load(std::span<const double>(y_).first(cells_), 0.0);
    return;
  }
  core::IntegratorOptions io;
  io.rtol = fv_.rtol;
  io.atol = fv_.atol;
  io.arkode_table = fv_.arkode_table;
  if (decomposition_) io.communicator = decomposition_->comm;
  auto f = [rhs = rhs_.get()](double t, std::span<const double> y, std::span<double> dydt) { (*rhs)(t, y, dydt); };
  try {
    integrator_ = core::make_time_integrator(fv_.integrator, f, y_.size(), io);
  } catch (const std::invalid_argument& e) {
    source_.fail("fv.arkode_table", e.what());
  }
}

template <int D>
FvSolver<D>::~FvSolver() = default;

template <int D>
long FvSolver<D>::stage_evaluations() const {
  return evaluations_offset_ + (fused_ ? fused_->rhs_evaluations() : integrator_->rhs_evaluations());
}

template <int D>
std::span<const double> FvSolver<D>::density() const {
  if (y_stale_) {
    fused_->store(std::span<double>(y_).first(cells_));
    y_.back() = fused_->outflow();
    y_stale_ = false;
  }
  return std::span<const double>(y_).first(cells_);
}

template <int D>
double FvSolver<D>::outflow() const {
  const double local = fused_ ? fused_->outflow() : (y_.size() > cells_ ? y_.back() : 0.0);
  if (!decomposition_) return local;
  core::ExactSum s;  // every rank's part (fused), or rank 0's total (ARKODE)
  s.add(local);
  return decomposition_->comm->exact_sum(s);
}

template <int D>
void FvSolver<D>::advance_to(double t_end) {
  if (t_end < t_) throw std::invalid_argument("FvSolver::advance_to: time runs forward only");
  if (t_end == t_) return;
  if (integrator_) {
    steps_ += integrator_->evolve(y_, t_, t_end);
    t_ = t_end;
    check_finite();
    if (options_.on_step) options_.on_step(t_);
    return;
  }
  auto cfl_dt = [&](double t) {
    return core::cfl_step([&](double time) { return rhs_->signal_rate(time); }, t, t_end, cfl_, steady_);
  };
  // Steady fields and fixed steps: equal steps that land on t_end; otherwise clip the last step.
  const bool equal_steps = options_.fixed_dt || steady_;
  core::StepPlan plan = segment_.begin(
      t_, t_end, [&] { return equal_steps ? (options_.fixed_dt ? *options_.fixed_dt : cfl_dt(t_)) : 0.0; });
  while (!plan.done()) {
    const double t = plan.time();
    const double dt = plan.next(plan.planned() ? 0.0 : cfl_dt(t));
    cfl_used_ = std::max(cfl_used_, dt * rhs_->signal_rate(t));
    fused_->step(t, dt);
    y_stale_ = true;
    ++steps_;
    segment_.step_taken();
    t_ = plan.time();
    if (check_finite_) check_finite();
    if (options_.on_step) options_.on_step(t_);
    if (options_.progress && steps_ % options_.progress_every == 0) options_.progress(t_, steps_);
  }
}

template <int D>
std::optional<double> FvSolver<D>::cfl_time_step() const {
  const double rate = rhs_->signal_rate(t_);
  return rate > 0 ? cfl_ / rate : std::numeric_limits<double>::infinity();
}

template <int D>
void FvSolver<D>::check_finite() const {
  // The fused steps check their rows as they write them: the field is copied out (density()) only to find the
  // cell, not at every step.
  bool ok = fused_ && fused_->finite();
  if (!ok) {
    double s = 0.0;
    for (double v : density()) s += v;
    ok = std::isfinite(s);
  }
  const core::Communicator* comm = decomposition_ ? decomposition_->comm.get() : nullptr;
  if (comm) ok = !comm->any(!ok);
  if (ok) return;
  const auto rho = density();
  // The first non-finite cell of the lowest rank that has one, as a global cell number and position on every
  // rank (the message is the same wherever it is printed).
  std::size_t k = 0;
  while (k < rho.size() && std::isfinite(rho[k])) ++k;
  const bool here = k < rho.size();
  std::array<double, D + 1> found;
  found.fill(-std::numeric_limits<double>::infinity());
  if (!comm || comm->first_rank_where(here) == comm->rank()) {
    Index<D> i{};
    std::size_t rest = std::min(k, rho.size() - 1);
    for (int a = 0; a < D; ++a) {
      i[a] = static_cast<int>(rest % grid_.cells(a));
      rest /= grid_.cells(a);
    }
    double global = 0, stride = 1;
    for (int a = 0; a < D; ++a) {
      global += (grid_.first()[a] + i[a]) * stride;
      stride *= grid_.global_cells()[a];
    }
    const auto pos = grid_.center(i);
    found[0] = global;
    for (int a = 0; a < D; ++a) found[a + 1] = pos[a];
  }
  if (comm) comm->max(found);
  std::string where = fmt::format("cell {} at x = (", static_cast<long>(found[0]));
  for (int a = 0; a < D; ++a) where += fmt::format("{}{:.6g}", a ? ", " : "", found[a + 1]);
  throw core::NumericalError(steps_, t_, where + ")", "non-finite density");
}

template <int D>
double FvSolver<D>::mass() const {
  // Exact, so that the same profile along x, y or z, and any rank count, give bit-identical mass.
  core::ExactSum s;
  if (fused_)
    s = fused_->interior_sum();  // in place, threaded: no copy of the field for each row of the mass history
  else
    s.add(density());
  return (decomposition_ ? decomposition_->comm->exact_sum(s) : s.value()) * grid_.volume();
}

template <int D>
core::Samples<D> FvSolver<D>::samples() const {
  return core::cell_samples(grid_, density());
}

template <int D>
std::vector<double> FvSolver<D>::cell_averages(const core::Grid<D>& grid) const {
  if (decomposition_ && !(grid == grid_))
    throw core::DistributedUnsupported("a distributed finite-volume run gives its averages on its own blocks only");
  return core::remap_cell_averages<D>(grid_, density(), grid);
}

template <int D>
std::vector<core::SolverExtra> FvSolver<D>::extras() const {
  std::vector<core::SolverExtra> e{{"cfl_used", cfl_used_}, {"cfl_stability_limit", stability_limit_}};
  if (!integrator_) e.push_back({"cfl_linear_limit", linear_limit_}), e.push_back({"cfl_tvd_bound", tvd_bound_});
  return e;
}

template <int D>
std::string FvSolver<D>::cfl_regime() const {
  if (integrator_) return {};  // ARKODE chooses its own steps
  // A tiny tolerance: equal steps are the CFL step up to rounding.
  const double used = cfl_used_ * (1 - 1e-12);
  if (used > stability_limit_) return "unstable";
  if (tvd_bound_ > 0 && used > tvd_bound_) return "above TVD bound";
  return "stable";
}

template <int D>
void FvSolver<D>::save_state(std::ostream& out) const {
  (void)density();  // brings y_ up to date with the fused integrator's arrays
  const auto carry = fused_ ? fused_->carried_rounding() : integrator_->carried_rounding();
  core::GridSolverState{y_, carry, t_, steps_, stage_evaluations(), cfl_used_}.save(out, "fv", segment_);
}

template <int D>
void FvSolver<D>::load_state(std::istream& in) {
  auto s = core::GridSolverState::load(in, "fv", y_.size(), "cell averages and outflow", segment_);
  y_ = std::move(s.y);
  y_stale_ = false;
  if (fused_) {
    fused_->load(std::span<const double>(y_).first(cells_), y_.back());
    if (!s.carry.empty()) fused_->set_carried_rounding(s.carry);
  } else if (!s.carry.empty()) {
    integrator_->set_carried_rounding(s.carry);
  }
  t_ = s.t;
  steps_ = s.steps;
  evaluations_offset_ = 0;
  evaluations_offset_ = s.evaluations - stage_evaluations();
  cfl_used_ = s.cfl_used;
}

template <int D>
std::unique_ptr<core::Solver<D>> FvMethod::make(const core::Case<D>& c, const core::SolverOptions& o) {
  FvRunOptions options;
  options.resolution = o.resolution;
  options.allow_unstable = o.allow_unstable;
  options.fixed_dt = o.fixed_dt;
  options.progress = o.progress;
  options.on_step = o.on_step;
  options.communicator = o.communicator;
  return std::make_unique<FvSolver<D>>(c, std::move(options));
}

template <int D>
void FvMethod::validate(const core::Case<D>& c) {
  // Keys, types and ranges, and the names; the stencil and the CFL limit are checked where the solver is built
  // (they depend on the run's resolution and options). No exact averages are computed here.
  core::CaseSource source = c.source;
  const FvSettings s = read_fv_settings(c, source);
  try {
    (void)scheme_info(s.scheme);
  } catch (const std::invalid_argument& e) {
    source.fail("fv.scheme", e.what());
  }
  if (s.integrator != "arkode") {
    try {
      (void)core::butcher_tableau(s.integrator);
    } catch (const std::out_of_range&) {
      source.fail("fv.integrator", "unknown integrator (known: euler, ssprk2, ssprk3, rk4, arkode)");
    }
  }
}

#define MASSLAB_INSTANTIATE(D)                                                                             \
  template class FvSolver<D>;                                                                             \
  template std::unique_ptr<core::Solver<D>> FvMethod::make<D>(const core::Case<D>&, const core::SolverOptions&); \
  template void FvMethod::validate<D>(const core::Case<D>&);
MASSLAB_INSTANTIATE(1)
MASSLAB_INSTANTIATE(2)
MASSLAB_INSTANTIATE(3)
#undef MASSLAB_INSTANTIATE

}  // namespace masslab::fv
