// measure, converge: the one driver for every solver.
#include "compare/measure.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <set>
#include <stdexcept>

#include "compare/run_checkpoint.hpp"
#include "core/errors.hpp"
#include "core/first_exception.hpp"
#include "core/parallel_for.hpp"
#include "core/quadrature.hpp"
#include "core/summation.hpp"

namespace masslab::compare {

using core::Vec;

std::optional<double> SolverReport::extra(const std::string& key) const {
  for (const auto& e : extras)
    if (e.key == key) return e.value;
  return std::nullopt;
}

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

namespace {

template <int D>
std::vector<double> exact_averages(const core::Case<D>& c, const core::Grid<D>& grid, double t) {
  return c.exact.cell_averages(grid, t, c.quadrature);
}

// Whether two grids have the same cells (ghost layers aside).
template <int D>
bool same_cells(const core::Grid<D>& a, const core::Grid<D>& b) {
  return a.with_ghost(0) == b.with_ghost(0);
}

// The exact averages at t on `grid`: the reference grid's where it has the same cells and holds time t
// (compare measures every solver on the default cells, which are the reference grid's too), else computed.
// The same function of the same cells either way: the same bits, one quadrature instead of one per solver.
template <int D>
std::vector<double> exact_averages(const core::Case<D>& c, const core::Grid<D>& grid, double t,
                                   const ReferenceGrid<D>* reference) {
  if (reference && same_cells(reference->grid, grid)) {
    const auto it = reference->exact.find(t);
    if (it != reference->exact.end()) return it->second;
  }
  return exact_averages(c, grid, t);
}

// The native samples with their exact values and weights.
template <int D>
struct Native {
  core::Samples<D> samples;
  std::vector<double> exact;
};

template <int D>
Native<D> native_samples(const core::Solver<D>& s, const core::Case<D>& c, double t) {
  Native<D> n{s.samples(), s.exact_at_samples()};
  if (n.exact.empty()) {
    // One exact value a sample, in parallel (an exact solution may be called from several threads; a traced
    // one solves an ODE a point, so the chunks are handed out as threads finish): 16.7M strong-form points of
    // blob_sparse_3d took a second on one thread.
    const long count = static_cast<long>(n.samples.values.size());
    n.exact.resize(count);
    core::FirstException error;
#pragma omp parallel for schedule(dynamic, 4096) if (count >= core::kParallelMinimumWork)
    for (long i = 0; i < count; ++i) error.capture([&] { n.exact[i] = c.exact(n.samples.positions[i], t); });
    error.rethrow();
  }
  return n;
}

}  // namespace

template <int D>
ReferenceGrid<D> make_reference_grid(const core::Case<D>& c, const std::vector<int>& cells) {
  core::Index<D> n;
  for (int a = 0; a < D; ++a) n[a] = cells.at(a);
  ReferenceGrid<D> r{core::Grid<D>(c.box.lo, c.box.hi, n), {}};
  std::set<double> times(c.output.snapshots.begin(), c.output.snapshots.end());
  times.insert(c.t_end);
  for (double t : times)
    if (t <= c.t_end) r.exact[t] = exact_averages(c, r.grid, t);
  return r;
}

template <int D>
SolverReport measure(const SolverEntry& entry, const core::Case<D>& c, const MeasureOptions<D>& o) {
  using Clock = std::chrono::steady_clock;
  auto seconds_since = [](Clock::time_point start) {
    return std::chrono::duration<double>(Clock::now() - start).count();
  };
  core::SolverOptions so = o.solver;
  // A distributed run: every rank runs this driver in step; sums, extrema and the stop request are agreed on.
  const core::Communicator* comm =
      so.communicator && so.communicator->size() > 1 ? so.communicator.get() : nullptr;
  auto stop_polled = [&] {
    const bool stop = o.stop_requested && o.stop_requested();
    return comm && o.stop_requested ? comm->any(stop) : stop;
  };
  if (o.progress) so.progress = [&](double t, long steps) { o.progress(entry.name(), t, c.t_end, steps); };
  // The mass history: at the first step past each of `history` equal times, so that sampling it changes no step
  // (landing on those times would cut the steps and lower the CFL number actually run).
  const core::Solver<D>* self = nullptr;
  double mass0 = 0, scale = 1, next_history = o.history > 0 ? c.t_end / o.history : 0;
  SolverReport r;
  r.solver = entry.name();
  auto nothing_measured = [&] {
    r.interrupted = true;  // nothing measured: no mass history, t_reached 0
    return r;
  };
  auto stop_asked_in_setup = [&] { return o.stop_during_setup && o.stop_requested && stop_polled(); };
  if (stop_asked_in_setup()) return nothing_measured();
  // history rows use the solver's cheapest exact-to-round-off sum; snapshot rows and t_end its mass().
  auto record = [&](double t, bool history = false) {
    const double m = history ? self->history_mass() : self->mass(), out = self->outflow();
    r.mass_series.push_back({t, m, mass_drift(m, mass0, scale), out, (m + out - mass0) / scale});
  };
  // Time spent recording or checkpointing inside the steps (not the solver's), the solver's wall time of the
  // finished advance_to calls, and when the current one began.
  double history_s = 0, wall = 0;
  auto step_start = Clock::now();
  const CheckpointOptions& cp = o.checkpoint;
  const bool checkpointing = cp.every > 0;
  long next_checkpoint = cp.every;
  core::CheckpointHeader header;
  auto write_state = [&] {
    const auto start = Clock::now();
    DriverState d{mass0, next_history, wall + seconds_since(step_start) - history_s, r.mass_series, r.snapshots};
    write_checkpoint(cp.file, header, *self, d);
    next_checkpoint = (self->steps() / cp.every + 1) * cp.every;
    history_s += seconds_since(start);
  };
  struct Stopped {};      // thrown from the step hook, caught around advance_to: the state is a whole step
  if (o.history > 0 || o.stop_requested || checkpointing)
    so.on_step = [&](double t) {
      // A step inside a solver's pass (SolverOptions::wants_state) leaves the state at the pass's last step:
      // it records its history row, which then reads no state, and leaves a stop and a checkpoint to that
      // step.
      const bool current = !self || self->time() == t;
      const bool stop = current && stop_polled();
      if (stop && !checkpointing) throw Stopped{};
      if (o.history > 0 && self && t >= next_history * (1 - 1e-12)) {
        const auto start = Clock::now();
        record(t, true);
        while (next_history <= t * (1 + 1e-12)) next_history += c.t_end / o.history;
        history_s += seconds_since(start);
      }
      // A stopped run leaves its last state behind, so that --restart gives the uninterrupted answer.
      if (checkpointing && self && current && (stop || self->steps() >= next_checkpoint)) write_state();
      if (stop) throw Stopped{};
    };
  // The steps whose on_step reads the state: a checkpoint's, a history row's where the solver's history reads
  // it, and the one a stop is asked at (polled here too, so that a pass ends there).
  so.wants_state = [&](double t, long steps) {
    const bool history =
        o.history > 0 && self && self->history_reads_state() && t >= next_history * (1 - 1e-12);
    return history || (checkpointing && steps >= next_checkpoint) || stop_polled();
  };
  const std::unique_ptr<core::Solver<D>> solver = entry.make(c, so);
  if (stop_asked_in_setup()) return nothing_measured();
  const auto& grid = solver->grid();

  r.settings = solver->settings();
  r.native_kind = solver->sample_kind() == core::SampleKind::kCellAverages ? "cell averages" : "point values";
  r.cells = static_cast<long>(grid.interior_size());
  if (comm) r.cells = comm->sum(r.cells);
  r.ranks = comm ? comm->size() : 1;
  for (int a = 0; a < D; ++a) r.grid_cells.push_back(grid.global_cells()[a]);
  if (comm)
    for (int a = 0; a < D; ++a) r.block_first.push_back(grid.first()[a]), r.block_cells.push_back(grid.cells(a));
  r.open_domain = c.box.has_open_side();  // walls keep the mass in: no outflow to report
  r.work_unit = solver->work_unit();
  const std::vector<double> avg0 = solver->cell_averages(grid);
  r.mass0 = mass0 = solver->mass();
  scale = mass_scale(avg0, grid.volume(), comm);
  if (stop_asked_in_setup()) return nothing_measured();
  if (checkpointing || !cp.restart.empty()) header = checkpoint_header(entry.name(), *solver, c.name, cp.case_text, cp.overrides);
  if (!cp.restart.empty()) {
    DriverState d = read_checkpoint(cp.restart, header, *solver);
    if (std::memcmp(&d.mass0, &mass0, sizeof mass0) != 0)
      throw core::InputError("command line", "--restart", cp.restart.string(),
                             fmt::format("the checkpoint starts from mass {:.17g}, this run from {:.17g}", d.mass0,
                                         mass0));
    if (comm && comm->min(static_cast<double>(solver->steps())) != comm->max(static_cast<double>(solver->steps())))
      throw core::InputError("command line", "--restart", cp.restart.string(),
                             "the ranks' checkpoints hold different steps (a run stopped while writing them)");
    next_history = d.next_history;
    wall = d.wall_s;
    r.mass_series = std::move(d.mass_series);
    r.snapshots = std::move(d.snapshots);
    if (checkpointing) next_checkpoint = (solver->steps() / cp.every + 1) * cp.every;
  }
  self = solver.get();

  // The snapshot times and t_end (the history rows come from on_step); a restart goes on with the first one not
  // finished when the checkpoint was written.
  std::set<double> times;
  for (double t : c.output.snapshots)
    if (t <= c.t_end && t >= solver->time()) times.insert(t);
  times.insert(c.t_end);
  const std::set<double> wanted(c.output.snapshots.begin(), c.output.snapshots.end());
  for (double target : times) {
    step_start = Clock::now();
    try {
      solver->advance_to(target);
    } catch (const Stopped&) {
      r.interrupted = true;
    }
    wall += seconds_since(step_start);
    const double t = solver->time();
    if (r.mass_series.empty() || r.mass_series.back().t != t) record(t);
    if (r.interrupted) break;
    if (!(o.keep_snapshots && wanted.count(t))) continue;
    Snapshot s;
    s.t = t;
    // A snapshot of the initial state (no step taken, no checkpoint read) is the set-up's projection: for SPH
    // each one costs a kernel quadrature per particle (about 0.9 s at 64^3 particles).
    const bool initial_state = solver->steps() == 0 && cp.restart.empty();
    s.grid_rho = initial_state ? avg0 : solver->cell_averages(grid);
    s.grid_exact = exact_averages(c, grid, t, o.reference);
    // On the solver's own cells the reference averages are those just taken (SPH: a projection less).
    if (o.reference)
      s.ref_rho = same_cells(o.reference->grid, grid) ? s.grid_rho : solver->cell_averages(o.reference->grid);
    if constexpr (D == 1) {
      const auto n = native_samples(*solver, c, t);
      std::vector<std::size_t> idx(n.samples.values.size());
      std::iota(idx.begin(), idx.end(), 0);
      std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) {
        return n.samples.positions[a][0] < n.samples.positions[b][0];
      });
      for (std::size_t k : idx) {
        s.x.push_back(n.samples.positions[k][0]);
        s.rho.push_back(n.samples.values[k]);
        s.rho_exact.push_back(solver->sample_kind() == core::SampleKind::kCellAverages ? s.grid_exact[k]
                                                                                       : n.exact[k]);
      }
    }
    r.snapshots.push_back(std::move(s));
  }
  // The snapshot at t_end already holds the exact averages: quadrature is the costliest part of a short run.
  r.t_reached = solver->time();
  const double t_final = r.t_reached;
  const bool at_end = !r.snapshots.empty() && r.snapshots.back().t == t_final;
  // A Ctrl-C between periods of a reversing field (deformation_3d at 48^3: a characteristic per node, about
  // 3e6) must not keep the user waiting for minutes: the state reached is written, its errors are not
  // measured.
  r.exact_skipped = r.interrupted && !at_end && c.exact.traced_at(t_final);
  if (r.exact_skipped) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    r.norms = ErrorNorms{nan, nan, nan, nan, nan, nan};
    if (solver->sample_kind() == core::SampleKind::kPointValues) r.native_norms = r.norms;
    if (o.reference) r.reference_norms = r.norms;
  } else {
    // The snapshot at t_final's arrays by reference (a copy of each is 128 MiB at 256^3), else computed here.
    std::vector<double> rho_now, exact_now;
    if (!at_end) {
      rho_now = solver->cell_averages(grid);
      exact_now = exact_averages(c, grid, t_final, o.reference);
    }
    const std::vector<double>& grid_rho = at_end ? r.snapshots.back().grid_rho : rho_now;
    const std::vector<double>& exact = at_end ? r.snapshots.back().grid_exact : exact_now;
    r.norms = error_norms(grid_rho, exact, grid.volume(), grid.domain_volume(), comm);
    if (solver->sample_kind() == core::SampleKind::kPointValues) {
      const auto n = native_samples(*solver, c, t_final);
      r.native_norms = weighted_error_norms(n.samples.values, n.exact, n.samples.volumes);
    }
    if (o.reference) {
      std::vector<double> ref_now, ref_exact_now;
      if (!at_end) ref_now = solver->cell_averages(o.reference->grid);
      const auto it = o.reference->exact.find(t_final);
      if (it == o.reference->exact.end()) ref_exact_now = exact_averages(c, o.reference->grid, t_final);
      const std::vector<double>& ref = at_end ? r.snapshots.back().ref_rho : ref_now;
      const std::vector<double>& ref_exact = it != o.reference->exact.end() ? it->second : ref_exact_now;
      r.reference_norms =
          error_norms(ref, ref_exact, o.reference->grid.volume(), o.reference->grid.domain_volume());
    }
  }
  for (const auto& m : r.mass_series) r.max_abs_mass_drift = std::max(r.max_abs_mass_drift, std::abs(m.drift));
  const auto& last = r.mass_series.back();
  r.mass = last.mass;
  r.mass_drift = last.drift;
  r.outflow = last.outflow;
  r.mass_balance = last.balance;
  const core::SampleRange range = solver->sample_range();
  r.samples = range.count;
  r.min = range.min;
  r.max = range.max;
  if (comm) {
    r.samples = comm->sum(r.samples);
    std::array<double, 2> extrema{-r.min, r.max};  // every rank has cells: no empty block
    comm->max(extrema);
    r.min = -extrema[0];
    r.max = extrema[1];
  }
  r.steps = solver->steps();
  r.stage_evaluations = solver->stage_evaluations();
  wall = std::max(0.0, wall - history_s);
  if (comm) wall = comm->max(wall);  // the run lasts as long as its slowest rank
  r.wall_s = wall;
  r.history_s = comm ? comm->max(history_s) : history_s;
  r.work = solver->work();
  if (comm) {
    core::ExactSum w;
    w.add(r.work);
    r.work = comm->exact_sum(w);
  }
  r.throughput = wall > 0 ? r.work / wall : 0;
  r.extras = solver->extras();
  r.cfl_regime = solver->cfl_regime();
  return r;
}

template <int D>
SolverReport run_solver(const std::string& name, const core::Case<D>& c, bool keep_snapshots,
                        std::optional<double> fixed_dt, ProgressFn progress) {
  MeasureOptions<D> o;
  o.keep_snapshots = keep_snapshots;
  o.solver.fixed_dt = fixed_dt;
  o.progress = std::move(progress);
  return measure(solver_entry(name), c, o);
}

template <int D>
MeasureOptions<D> StudyLevels<D>::options(int n) {
  MeasureOptions<D> o;
  o.solver.resolution = n;
  o.solver.communicator = comm_;
  if (!dt_power_) return o;
  const double dx = (base_.box.hi - base_.box.lo).minCoeff() / n;
  if (!dx0_) {
    dt0_ = entry_.make(level_case(), o.solver)->cfl_time_step();
    dx0_ = dx;
  }
  if (dt0_) o.solver.fixed_dt = *dt0_ * std::pow(dx / *dx0_, *dt_power_);
  return o;
}

template <int D>
ConvergenceTable converge(const SolverEntry& entry, const core::Case<D>& base, const std::vector<int>& levels,
                          std::optional<double> dt_power, ProgressFn progress, TableNorms norms,
                          std::shared_ptr<const core::Communicator> comm,
                          std::function<bool()> stop_requested) {
  ConvergenceTable table;
  table.case_name = base.name;
  table.solver = entry.name();
  StudyLevels<D> study(entry, base, dt_power, std::move(comm));
  const core::Case<D> c = study.level_case();
  for (int n : levels) {
    MeasureOptions<D> o = study.options(n);
    o.history = 200;  // the history changes no step (on_step), and gives the largest drift over the run
    if (progress)
      o.progress = [&, n](const std::string& label, double t, double t_end, long steps) {
        progress(fmt::format("{} N={}", label, n), t, t_end, steps);
      };
    o.stop_requested = stop_requested;
    o.stop_during_setup = static_cast<bool>(stop_requested);
    const SolverReport r = measure(entry, c, o);
    if (r.interrupted) {  // a level stopped part way measures another time: left out, and the study ends
      table.interrupted_at = n;
      break;
    }
    if (table.settings.empty()) {
      const bool native = norms == TableNorms::kNative && r.native_norms;
      table.settings =
          r.settings + (study.fixed_steps() ? fmt::format(", dt ~ dx^{:g}", *dt_power) : std::string());
      table.settings += native ? ", " + r.native_kind + " against exact point values"
                               : ", cell averages against exact cell averages";
    }
    const ErrorNorms& e = norms == TableNorms::kNative && r.native_norms ? *r.native_norms : r.norms;
    Level l;
    l.N = n;
    l.dx = (c.box.hi[0] - c.box.lo[0]) / n;
    l.steps = r.steps;
    l.L1 = e.L1;
    l.L2 = e.L2;
    l.Linf = e.Linf;
    l.rel_L1 = e.rel_L1;
    l.mass_drift = r.mass_drift;
    l.max_abs_mass_drift = r.max_abs_mass_drift;
    l.wall_s = r.wall_s;
    table.levels.push_back(l);
  }
  compute_orders(table);
  return table;
}

#define MASSLAB_INSTANTIATE(D)                                                                               \
  template class StudyLevels<D>;                                                                             \
  template ReferenceGrid<D> make_reference_grid<D>(const core::Case<D>&, const std::vector<int>&);           \
  template SolverReport measure<D>(const SolverEntry&, const core::Case<D>&, const MeasureOptions<D>&);      \
  template SolverReport run_solver<D>(const std::string&, const core::Case<D>&, bool, std::optional<double>, \
                                      ProgressFn);                                                           \
  template ConvergenceTable converge<D>(const SolverEntry&, const core::Case<D>&, const std::vector<int>&,   \
                                        std::optional<double>, ProgressFn, TableNorms,                       \
                                        std::shared_ptr<const core::Communicator>, std::function<bool()>);
MASSLAB_INSTANTIATE(1)
MASSLAB_INSTANTIATE(2)
MASSLAB_INSTANTIATE(3)
#undef MASSLAB_INSTANTIATE

}  // namespace masslab::compare
