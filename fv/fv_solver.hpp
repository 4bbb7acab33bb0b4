// The weak-form finite-volume solver for rho_t + div(rho u) = 0: cell averages advanced by the method of lines,
// d(rho_bar)/dt = -div_h F (FluxDivergence), with a native Runge-Kutta or ARKODE integrator (DESIGN.md section 8).
// dt = cfl / sum_axes(max |u . n| / dx) from the face velocities at the step's start, or a fixed dt.
// The solver surface of DESIGN.md section 3: advance_to, time, mass, samples, cell_averages.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "core/case.hpp"
#include "core/decomposition.hpp"
#include "core/grid.hpp"
#include "core/samples.hpp"
#include "core/segment_plan.hpp"
#include "core/solver.hpp"
#include "core/summation.hpp"
#include "core/time_integrator.hpp"
#include "fv/flux_divergence.hpp"
#include "fv/fused_runge_kutta.hpp"
#include "fv/fv_settings.hpp"
#include "fv/scheme.hpp"

namespace masslab::fv {

struct FvRunOptions {
  std::optional<int> resolution;           // cells per axis, overriding fv.cells (convergence studies)
  bool allow_unstable = false;             // as fv.allow_unstable = true
  std::optional<double> fixed_dt;          // overrides the CFL step (convergence studies with --dt-power)
  std::function<void(double t, long steps)> progress;  // called about every progress_every steps
  std::function<void(double t)> on_step;               // called after every step
  long progress_every = 1000;
  // More than one rank: the grid is split into blocks (core/decomposition.hpp), this solver advancing one.
  std::shared_ptr<const core::Communicator> communicator;
};

template <int D>
class FvSolver final : public core::Solver<D> {
 public:
  // Reads and validates the case's [fv] table (scheme, integrator, cells, CFL against the stability limit) and throws
  // InputError naming the file, key and value of the offending setting.
  FvSolver(const core::Case<D>& c, FvRunOptions options = {});
  ~FvSolver() override;

  void advance_to(double t) override;
  double time() const override { return t_; }
  long steps() const override { return steps_; }
  long stage_evaluations() const override;
  // Cell-stage updates so far: cells times right-hand-side evaluations.
  double cell_stage_updates() const { return static_cast<double>(grid_.interior_size()) * stage_evaluations(); }
  // The exact sum of rho_bar_i V_i over all ranks, rounded once: the same bits for any order and rank count.
  double mass() const override;
  // Mass that has left through the domain boundary so far (net, time-integrated with the same Runge-Kutta
  // weights as the cells): mass() + outflow() is conserved to round-off on open domains too.
  double outflow() const override;  // over all ranks
  // The step the CFL number gives at the current time.
  std::optional<double> cfl_time_step() const override;
  double cfl_used() const { return cfl_used_; }  // largest CFL number of any step taken
  double stability_limit() const { return stability_limit_; }
  const SweepCounters& counters() const { return rhs_->counters(); }
  const HaloExchange<D>* halo() const { return rhs_->halo(); }  // distributed runs, else nullptr

  // This rank's cells: the whole grid on one process, its block (Grid::is_block) on several.
  const core::Grid<D>& grid() const override { return grid_; }
  std::span<const double> density() const;
  // The decomposition of a distributed run, or nullptr.
  const core::Decomposition<D>* decomposition() const { return decomposition_ ? &*decomposition_ : nullptr; }
  core::Samples<D> samples() const override;
  core::SampleRange sample_range() const override { return core::SampleRange::of(density()); }
  core::SampleKind sample_kind() const override { return core::SampleKind::kCellAverages; }
  // The cell averages remapped conservatively onto the cells of any grid on the box (own grid: an exact copy).
  std::vector<double> cell_averages(const core::Grid<D>& grid) const override;
  std::string settings() const override { return fv_settings_line(fv_); }
  const FvSettings& fv_settings() const { return fv_; }
  double work() const override { return cell_stage_updates(); }
  std::string work_unit() const override { return "cell-stage updates"; }
  std::vector<core::SolverExtra> extras() const override;
  std::string cfl_regime() const override;
  // Cell averages with the outflow, time, steps, right-hand-side evaluations, largest CFL number and the step
  // plan in progress.
  void save_state(std::ostream& out) const override;
  void load_state(std::istream& in) override;

 private:
  void check_finite() const;
  core::CaseSource source_;  // where each setting was written, for errors after construction
  FvSettings fv_;
  core::Grid<D> grid_;
  std::optional<core::Decomposition<D>> decomposition_;
  FvRunOptions options_;
  std::unique_ptr<FluxDivergence<D>> rhs_;
  // Native tableaux step fused with the sweep; ARKODE steps the flat vector y_ through TimeIntegrator.
  std::unique_ptr<FusedRungeKutta<D>> fused_;
  std::unique_ptr<core::TimeIntegrator> integrator_;
  mutable std::vector<double> y_;  // cell averages, then the accumulated outflow (a copy of fused_'s, when stale)
  std::size_t cells_ = 0;          // this rank's cells: y_'s first entries
  mutable bool y_stale_ = false;
  double t_ = 0.0, cfl_ = 0.4, cfl_used_ = 0.0, stability_limit_ = 0.0, linear_limit_ = 0.0, tvd_bound_ = 0.0;
  long steps_ = 0;
  long evaluations_offset_ = 0;  // right-hand-side evaluations before a restart
  core::SegmentPlan segment_;
  bool steady_ = true, check_finite_ = true;
};

// The registry's entry for the weak form (compare/solver_registry.cpp): a solver of the case's [fv] settings
// with the options' resolution (cells per axis), fixed step and stability waiver; and the check of the [fv]
// names (scheme, integrator, ARKODE table, CFL against the stability limit) without building a solver.
struct FvMethod {
  static constexpr const char* kName = "fv";
  static constexpr const char* kSummary = "weak form: finite volumes, one upwind flux per face";
  // The case keys a work-precision study varies, and the names the first one takes.
  static constexpr const char* kSchemeKey = "fv.scheme";
  static constexpr const char* kIntegratorKey = "fv.integrator";
  static std::vector<std::string> scheme_names() { return fv::scheme_names(); }
  template <int D>
  static std::unique_ptr<core::Solver<D>> make(const core::Case<D>& c, const core::SolverOptions& o);
  template <int D>
  static void validate(const core::Case<D>& c);
};

extern template class FvSolver<1>;
extern template class FvSolver<2>;
extern template class FvSolver<3>;

}  // namespace masslab::fv
