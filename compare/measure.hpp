// Runs any registered solver on a case and measures it the same way (DESIGN.md section 7): errors on the
// solver's own grid (cell averages against exact cell averages), native errors where the solver holds point
// values (finite-difference points, particles: against exact point values, weighted by their volumes), errors
// on a common reference grid when asked (so that methods are compared alike), mass drift over a time history,
// steps, wall time and throughput; and convergence studies over resolutions with dt either at the case's CFL
// or dt = dt_coarsest (dx / dx_coarsest)^P.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "compare/convergence.hpp"
#include "compare/metrics.hpp"
#include "compare/solver_registry.hpp"
#include "core/case.hpp"

namespace masslab::compare {

struct Snapshot {
  double t = 0;
  // The native samples (1D sorted by x; multi-D: empty): positions' first coordinate, values, exact values
  // (exact cell averages for cell-average solvers, exact point values otherwise).
  std::vector<double> x, rho, rho_exact;
  // On the solver's own grid (x fastest): its cell averages and the exact cell averages.
  std::vector<double> grid_rho, grid_exact;
  // On the reference grid, when one was given.
  std::vector<double> ref_rho;
};

struct MassSample {
  double t, mass, drift;
  double outflow = 0, balance = 0;  // open domains: mass that left, and (M + outflow - M0) / scale
};

struct SolverReport {
  std::string solver, settings;
  std::string native_kind;  // "cell averages" or "point values"
  ErrorNorms norms;         // on the solver's own grid: cell averages against exact cell averages
  std::optional<ErrorNorms> native_norms;     // point-value solvers: samples against exact point values
  std::optional<ErrorNorms> reference_norms;  // on the reference grid, when one was given
  double mass0 = 0, mass = 0, mass_drift = 0, min = 0, max = 0;
  double max_abs_mass_drift = 0;  // over the whole history, not only at t_end
  // Open domains: mass that left through the boundary, and (M(t) + outflow - M(0)) / scale, the conservation
  // statement that still holds to round-off when mass_drift does not (flux forms: FV, the conservative strong
  // form; not the advective strong form; SPH counts a particle out when its position leaves while M integrates
  // its kernel over the box, so its balance is O(h), not round-off). Walls and periodic sides only: not open.
  double outflow = 0, mass_balance = 0;
  bool open_domain = false;
  long steps = 0, stage_evaluations = 0, cells = 0, samples = 0;
  int ranks = 1;  // MPI ranks that shared the run (work and throughput are their totals)
  std::vector<int> grid_cells;                  // the solver's own grid, cells per axis
  // A distributed run: this rank's block of that grid (its snapshots hold these cells only); else empty.
  std::vector<int> block_first, block_cells;
  double wall_s = 0, work = 0, throughput = 0;  // throughput: work / wall_s, in work_unit per second
  // What the step hook spent recording the mass history and writing checkpoints in this process, not in
  // wall_s (SPH on an open box: a grid projection a history row).
  double history_s = 0;
  std::string work_unit;
  std::vector<core::SolverExtra> extras;
  std::string cfl_regime;  // "stable", "above TVD bound", "unstable", or empty
  std::vector<MassSample> mass_series;
  std::vector<Snapshot> snapshots;
  bool interrupted = false;
  double t_reached = 0;  // t_end, or the time the run was stopped at
  // An interrupted run stopped where the exact solution has no closed form (2D, 3D): tracing it for every
  // node would take minutes, so its norms are NaN (null in summary.json) and not measured.
  bool exact_skipped = false;

  // The extra `key`, or std::nullopt.
  std::optional<double> extra(const std::string& key) const;
};

// Particle solvers: particles x steps / wall seconds (the throughput is per stage evaluation), the figure SPH
// codes are compared by; nothing for the others.
inline std::optional<double> particle_steps_per_s(const SolverReport& r) {
  if (r.work_unit != "particle-stage updates" || r.stage_evaluations <= 0) return std::nullopt;
  return r.throughput * static_cast<double>(r.steps) / static_cast<double>(r.stage_evaluations);
}

using ProgressFn = std::function<void(const std::string& label, double t, double t_end, long steps)>;

// A grid every solver is measured on in `compare` (the FV cells), with its exact cell averages by time.
template <int D>
struct ReferenceGrid {
  core::Grid<D> grid;
  std::map<double, std::vector<double>> exact;  // at t_end and every snapshot time
};

template <int D>
ReferenceGrid<D> make_reference_grid(const core::Case<D>& c, const std::vector<int>& cells);

// Restartable runs (masslab run --checkpoint-every, --restart): every `every` steps (0: never), and when the run is
// stopped, the solver's and the driver's state go to `file`, the latest replacing the one before; a non-empty
// `restart` continues from that file. `case_text` (the case file's bytes) and `overrides` (the --set list) name
// the case: a checkpoint of another case, overrides, solver, grid or settings is refused.
struct CheckpointOptions {
  long every = 0;
  std::filesystem::path file;
  std::filesystem::path restart;
  std::string case_text, overrides;
};

template <int D>
struct MeasureOptions {
  bool keep_snapshots = false;
  int history = 0;  // extra equally spaced times for mass.csv (0: the snapshot times and t_end only)
  core::SolverOptions solver;
  const ReferenceGrid<D>* reference = nullptr;
  ProgressFn progress;
  // Polled after every step: true stops the run at that step boundary, and the report measures the state
  // reached (interrupted = true, t_reached < t_end). Adaptive integrators are polled at snapshot times only.
  std::function<bool()> stop_requested;
  // With stop_requested, polled too before and after the solver is built (set-up: exact cell averages): a stop
  // there returns a report with interrupted = true and nothing measured (empty mass_series, no norms).
  bool stop_during_setup = false;
  CheckpointOptions checkpoint;
};

template <int D>
SolverReport measure(const SolverEntry& entry, const core::Case<D>& c, const MeasureOptions<D>& options = {});

// measure(solver_entry(name), c, {.keep_snapshots, .solver.fixed_dt}).
template <int D>
SolverReport run_solver(const std::string& name, const core::Case<D>& c, bool keep_snapshots = false,
                        std::optional<double> fixed_dt = std::nullopt, ProgressFn progress = {});

// The levels of a study (converge, bench): level n runs at resolution n with only t_end as snapshot; with
// dt_power, dt = dt0 (dx / dx0)^P, dt0 the CFL step of the first level (solvers without one ignore dt_power).
template <int D>
class StudyLevels {
 public:
  // comm: the ranks that share each level's run (empty: one process).
  StudyLevels(const SolverEntry& entry, const core::Case<D>& base, std::optional<double> dt_power,
              std::shared_ptr<const core::Communicator> comm = nullptr)
      : entry_(entry), base_(base), dt_power_(dt_power), comm_(std::move(comm)) {}
  core::Case<D> level_case() const {
    core::Case<D> c = base_;
    c.output.snapshots = {c.t_end};
    return c;
  }
  MeasureOptions<D> options(int n);
  bool fixed_steps() const { return dt_power_ && dt0_; }

 private:
  const SolverEntry& entry_;
  const core::Case<D>& base_;
  std::optional<double> dt_power_, dt0_, dx0_;
  std::shared_ptr<const core::Communicator> comm_;
};

// Which errors a convergence table reports: the native ones (cell averages for FV; point values for the
// strong form and particles for SPH) or those on the solver's own grid (cell averages against exact cell
// averages).
enum class TableNorms { kNative, kGrid };

// One level per entry of `levels` (cells or particles per axis). dt_power: dt = dt_coarsest
// (dx/dx_coarsest)^P, dt_coarsest from the coarsest level's first CFL step (solvers with adaptive steps
// ignore it).
template <int D>
ConvergenceTable converge(const SolverEntry& entry, const core::Case<D>& c, const std::vector<int>& levels,
                          std::optional<double> dt_power = std::nullopt, ProgressFn progress = {},
                          TableNorms norms = TableNorms::kNative,
                          std::shared_ptr<const core::Communicator> comm = nullptr,
                          std::function<bool()> stop_requested = {});

// L1, L2 (weighted by `weights`, normalised by their sum) and Linf of numeric - exact, with relative norms.
ErrorNorms weighted_error_norms(std::span<const double> numeric, std::span<const double> exact,
                                std::span<const double> weights);

}  // namespace masslab::compare
