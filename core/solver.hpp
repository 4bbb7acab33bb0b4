// The solver concept (DESIGN.md section 3): the one surface that every method (weak-form FV, strong-form
// differences, SPH) offers and that compare/ is written against - advance_to, time, steps, mass, samples,
// cell_averages on any grid - plus a few named extras for the report. Virtual at the run level only: no call
// through this interface sits inside a loop over cells or particles.
#pragma once

#include <algorithm>
#include <functional>
#include <istream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <ostream>
#include <span>
#include <string>
#include <vector>

#include "core/communicator.hpp"
#include "core/grid.hpp"
#include "core/samples.hpp"

namespace masslab::core {

// What a solver is asked for beyond its case: a resolution (cells or particles per axis) that overrides the
// case's, a fixed time step (convergence studies), permission to run above its stability limit, a progress
// hook.
struct SolverOptions {
  std::optional<int> resolution;
  std::optional<double> fixed_dt;
  bool allow_unstable = false;
  std::function<void(double t, long steps)> progress;
  // Called after every step (adaptive integrators: after each advance_to) with the new time, for histories
  // that must not change the steps taken.
  std::function<void(double t)> on_step;
  // Asked, by a solver that can take several steps in one pass over its state (SPH particles under summation
  // density each move on their own), for each step it plans, with that step's end time and step count: true
  // ends the pass there, so that on_step sees that step's state. After a pass, on_step is called for each of
  // its steps in order with their times, while the solver's state, time() and steps() are already those of
  // the pass's last step. Absent while on_step is set: every step is a pass of its own.
  std::function<bool(double t, long steps)> wants_state;
  // The ranks that share this run (core/communicator.hpp); empty or one rank: a single process. Solvers that
  // cannot be distributed refuse more than one rank (DistributedUnsupported).
  std::shared_ptr<const Communicator> communicator;
};

// Thrown by a solver asked to run on more than one rank that it cannot share: the message says so in one line.
struct DistributedUnsupported : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A named number for summary.json and the report (the CFL number used, a stability limit, pairs per second
// ...).
struct SolverExtra {
  std::string key;
  double value = 0;
};

// How the native samples compare with the exact solution: as cell averages over grid() (finite volumes), or
// as point values at the sample positions (finite differences, particles).
enum class SampleKind { kCellAverages, kPointValues };

// The count and the range of a solver's sample values (min = max = 0 without samples).
struct SampleRange {
  long count = 0;
  double min = 0, max = 0;
  static SampleRange of(std::span<const double> values) {
    SampleRange r;
    r.count = static_cast<long>(values.size());
    if (!values.empty()) {
      const auto [lo, hi] = std::minmax_element(values.begin(), values.end());
      r.min = *lo;
      r.max = *hi;
    }
    return r;
  }
};

template <int D>
class Solver {
 public:
  virtual ~Solver() = default;

  virtual void advance_to(double t) = 0;
  virtual double time() const = 0;
  virtual long steps() const = 0;
  virtual long stage_evaluations() const = 0;

  // The mass the method itself keeps: sum rho_i V_i over cells or points; SPH: its interpolant on grid().
  virtual double mass() const = 0;
  // mass() to round-off but in the cheapest order, for histories sampled during the run (mass() may sort its
  // terms so that permuted fields give the same bits: 0.2 s at 128^3, 200 times a run).
  virtual double history_mass() const { return mass(); }
  // Mass that has left through open boundaries so far (0 on closed domains).
  virtual double outflow() const { return 0.0; }
  // Whether history_mass() and outflow() read the state (false: constants of the run, SPH particles on a
  // periodic box), so that a history row needs no step's state of its own (SolverOptions::wants_state).
  virtual bool history_reads_state() const { return true; }

  // The solver's own samples (cells, points or particles inside the box) and how they compare with exact
  // values.
  virtual Samples<D> samples() const = 0;
  // How many samples there are and their smallest and largest value (what a report shows of them), without
  // samples()'s positions where the solver can (a finite-volume grid of 256^3 cells: 400 MB of centres).
  virtual SampleRange sample_range() const { return SampleRange::of(samples().values); }
  virtual SampleKind sample_kind() const = 0;
  // Exact values at the samples where the solver knows them better than the case's exact solution (SPH: the
  // density along each trajectory); empty: compare/ evaluates the exact solution at the sample positions.
  virtual std::vector<double> exact_at_samples() const { return {}; }
  // The density averaged over the cells of any grid on the same box (x fastest).
  virtual std::vector<double> cell_averages(const Grid<D>& grid) const = 0;
  // The solver's own grid: FV cells, the strong form's points as cell centres, SPH's projection grid.
  virtual const Grid<D>& grid() const = 0;

  // One line naming the method and its settings (scheme, integrator, CFL ...).
  virtual std::string settings() const = 0;
  // Work done so far in the unit of work_unit() (cell-stage or particle-stage updates), for the throughput.
  virtual double work() const = 0;
  virtual std::string work_unit() const = 0;
  virtual std::vector<SolverExtra> extras() const { return {}; }
  // Where the CFL numbers used so far stand against the method's limits: "stable", "above TVD bound" (linearly
  // stable, but a limited scheme may make new extrema) or "unstable" (above the linear stability limit, run
  // with --allow-unstable or a fixed step); empty where the solver has no such limit.
  virtual std::string cfl_regime() const { return {}; }
  // The step the CFL number gives now; empty for solvers whose steps are not set that way.
  virtual std::optional<double> cfl_time_step() const { return std::nullopt; }

  // Restartable state (masslab run --checkpoint-every / --restart): all that advance_to needs to go on
  // exactly as if it had never stopped - fields, time, steps, counters, the step plan in progress - with doubles
  // as raw bytes, so that the restarted run is bit for bit the uninterrupted one. save_state is called between
  // steps (from on_step, too); load_state on a solver just built from the same case and settings, and it throws
  // core::CheckpointError (core/checkpoint.hpp) for a stream that is short or holds other sizes. The header that
  // says which case and settings a checkpoint belongs to is the caller's (compare/run_checkpoint.hpp).
  virtual void save_state(std::ostream& out) const = 0;
  virtual void load_state(std::istream& in) = 0;
};

}  // namespace masslab::core
