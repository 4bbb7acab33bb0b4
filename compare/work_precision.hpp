// Work-precision studies (DESIGN.md section 5, `masslab bench CASE --levels ...`): every method (a solver
// with one of its schemes and one integrator) at every resolution, relative L1 error at t_end against the
// wall time of the whole run (solver set-up with the initial cell averages, stepping, exact averages and
// norms), best of `repeats` timings per point. From the points: the Pareto front (no other point is both
// faster and more accurate) and the time each method needs to reach rel L1 <= eps for eps = 1e-1 ... 1e-8.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "compare/solver_registry.hpp"
#include "core/case.hpp"

namespace masslab::compare {

struct WorkPrecisionPoint {
  std::string method;  // "fv weno5z ssprk3"
  std::string solver;
  int N = 0;
  long steps = 0;
  double rel_L1 = 0, L1 = 0, wall_s = 0;  // wall_s: the fastest of the repeats, whole run
  bool pareto = false;
};

struct WorkPrecisionStudy {
  std::string case_name;
  int repeats = 3;
  double budget_s = 0;
  std::vector<WorkPrecisionPoint> points;
  std::vector<std::string> methods;            // in sweep order
  std::vector<std::string> stopped_by_budget;  // methods whose sweep the budget cut short (and at which N)
  std::string interrupted_at;  // "METHOD N = n": a stop (Ctrl-C) ended the sweep there (that run left out)
};

struct WorkPrecisionOptions {
  std::vector<const SolverEntry*> solvers;
  std::vector<std::string> schemes;      // each solver takes those it knows; none known: the case's own
  std::vector<std::string> integrators;  // empty: the case's own
  std::vector<int> levels;
  std::optional<double> dt_power;
  double budget_s = 60;  // a method's sweep stops after a level that took longer
  int repeats = 3;
  std::function<void(const std::string&)> progress;
  std::function<bool()>
      stop_requested;  // polled by every run: true ends the sweep (the run stopped is left out)
};

// `load(extra_sets)` builds the case with further --set overrides (scheme and integrator of a method).
template <int D>
WorkPrecisionStudy work_precision(const std::function<core::Case<D>(const std::vector<std::string>&)>& load,
                                  const WorkPrecisionOptions& options);

// The time-to-eps thresholds: 1e-1 ... 1e-8.
std::vector<double> work_precision_eps();

// Markdown (points, Pareto front, time to eps), CSV (the points), JSON (everything).
std::string work_precision_markdown(const WorkPrecisionStudy& s);
std::string work_precision_csv(const WorkPrecisionStudy& s);
std::string work_precision_json(const WorkPrecisionStudy& s);
// gnuplot script (data inline): rel L1 against wall time, log-log, one line per method, the Pareto front
// drawn over them; writes the temporary picture of plot_picture(dir, "work_precision", script, format).
std::string work_precision_gnuplot(const WorkPrecisionStudy& s, core::PictureFormat format);

}  // namespace masslab::compare
