// Strong-form solver of rho_t + div(rho u) = 0: point values at the cell centres, method of lines with
// differences of the advective form u . grad rho + rho div u or the conservative form div(rho u) (LeVeque
// 2002, ch. 4 and 8; Fornberg 1988 for central4); the weak form's integrators; DESIGN.md 3's solver surface.
#pragma once

#include <array>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/case.hpp"
#include "core/grid.hpp"
#include "core/samples.hpp"
#include "core/segment_plan.hpp"
#include "core/settings_reader.hpp"
#include "core/solver.hpp"
#include "core/time_integrator.hpp"
#include "fv/strong_settings.hpp"

namespace masslab::fv {

template <int D>
class StrongOperator;

template <int D>
class StrongSolver final : public core::Solver<D> {
 public:
  // Reads the case's [strong] table (parse_strong_settings), checks the stencil against the points on every
  // axis with flow and the CFL number against the linear stability limit (unless allow_unstable, the options'
  // allow_unstable or a fixed dt), and throws InputError naming the file, key and value of the offending
  // setting. options.resolution replaces the points per axis on every axis.
  explicit StrongSolver(const core::Case<D>& c, const core::SolverOptions& options = {});
  ~StrongSolver() override;
  StrongSolver(const StrongSolver&) = delete;
  StrongSolver& operator=(const StrongSolver&) = delete;

  void advance_to(double t) override;
  double time() const override { return t_; }
  long steps() const override { return steps_; }
  long stage_evaluations() const override;

  double mass() const override;  // order-independent sum of rho_i V_i
  double history_mass() const override;  // Neumaier sum in storage order
  // Net mass that has left through the non-periodic boundaries, integrated with the same Runge-Kutta weights
  // as the points (an extra ODE component): the rate is sum over boundary faces of F A, F the numerical flux
  // of the conservative form of the same difference. Conservative form: mass() + outflow() is conserved to
  // round-off. Advective form: the same flux estimates the physical outflow, and mass() + outflow() - mass(0)
  // is the form's own (truncation-sized) mass defect.
  double outflow() const override { return y_.back(); }

  core::Samples<D> samples() const override;
  core::SampleRange sample_range() const override { return core::SampleRange::of(density()); }
  core::SampleKind sample_kind() const override { return core::SampleKind::kPointValues; }
  // Averages over the cells of any grid on the same box of the tensor-product cubic Lagrange interpolant
  // through the 4 nearest points per axis (wrapped on periodic axes, one-sided near the others), integrated
  // exactly piece by piece with Gauss-Legendre: 4th-order accurate cell averages. std::invalid_argument for a
  // grid on another box.
  std::vector<double> cell_averages(const core::Grid<D>& grid) const override;
  const core::Grid<D>& grid() const override { return grid_; }

  std::string settings() const override;  // e.g. "strong advective upwind1, ssprk3, CFL 0.4"
  double work() const override;           // points x stage evaluations
  std::string work_unit() const override { return "point-stage updates"; }
  // cfl_used (largest CFL number of any step), cfl_stability_limit (native integrators only).
  std::vector<core::SolverExtra> extras() const override;
  std::string cfl_regime() const override;
  // Point values with the outflow, time, steps, right-hand-side evaluations, largest CFL number and the step
  // plan in progress.
  void save_state(std::ostream& out) const override;
  void load_state(std::istream& in) override;

  std::span<const double> density() const { return std::span<const double>(y_).first(y_.size() - 1); }
  const StrongSettings& strong_settings() const { return settings_; }
  double stability_limit() const { return stability_limit_; }  // 0 for ARKODE (adaptive, no CFL limit)
  double cfl_used() const { return cfl_used_; }

 private:
  void check_finite() const;
  core::CaseSource source_;  // where each setting was written, for errors after construction
  StrongSettings settings_;
  core::Grid<D> grid_;
  core::SolverOptions options_;
  std::unique_ptr<StrongOperator<D>> op_;
  std::unique_ptr<core::TimeIntegrator> integrator_;
  std::vector<double> y_;  // point values, then the accumulated outflow
  double t_ = 0.0, stability_limit_ = 0.0, cfl_used_ = 0.0;
  long steps_ = 0;
  long evaluations_offset_ = 0;  // right-hand-side evaluations before a restart
  core::SegmentPlan segment_;
  bool steady_ = true;
  std::array<bool, D> periodic_{};  // per axis, for the interpolant of cell_averages
};

// The strong-form solver of the case's [strong] settings with the options' resolution, fixed step and
// stability waiver.
template <int D>
std::unique_ptr<core::Solver<D>> make_strong_solver(const core::Case<D>& c, const core::SolverOptions& o);

// Parses the [strong] table and checks what does not depend on how the solver is run: names, ranges, and the
// stencil against the points on every axis with flow. The CFL number against the stability limit depends on
// the run (a fixed dt or --allow-unstable waive it): the overload with options checks it as the solver does.
// Both throw InputError naming file, line, key and value.
template <int D>
void validate_strong_settings(const core::Case<D>& c);
template <int D>
void validate_strong_settings(const core::Case<D>& c, const core::SolverOptions& o);

extern template class StrongSolver<1>;
extern template class StrongSolver<2>;
extern template class StrongSolver<3>;

}  // namespace masslab::fv
