// `masslab bench CASE --scaling --levels 32,64,128,256` (issue 10): wall time per time step against the
// number of cells (FV, strong form) or particles (SPH), N per axis, and the exponent p of t_step ~ count^p
// fitted by least squares on log-log (GSL gsl_fit_linear), with its standard error; an operator whose work is
// linear in the count shows p = 1 (target 1.00 +- 0.05 for FV and SPH). Beside it, the cost model
// t_step = a + b count (GSL gsl_fit_wlinear, weights 1 / t_step^2) separates what a step costs whatever its size
// (thread start-ups, per-row and per-stage work on small grids) from the cost per cell or particle. Each level
// is a case with `TABLE.KEY = N` set (fv.cells, strong.cells, sph.particles), so that the solver's own memory
// check (core::check_memory) refuses a level that does not fit before anything runs; the sweep stops after a
// level that took longer than the budget, or before one that would, its time predicted from the last level's
// in proportion to the count. A solver that takes several steps in one pass over its state (SPH, see
// core::SolverOptions::wants_state) takes each window of steps as one pass, as a run does between outputs.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "compare/solver_registry.hpp"
#include "core/case.hpp"

namespace masslab::compare {

struct ScalingLevel {
  int N = 0;
  double count = 0;    // cells or particles: N^D
  long steps = 0;      // timed steps per window
  double step_s = 0;   // wall time per step: the fastest window's mean
  double level_s = 0;  // the whole level: set-up and every step taken
};

struct ScalingStudy {
  std::string case_name, solver, settings, unit;  // unit: "cells" or "particles"
  int threads = 1;
  int dim = 1;
  double budget_s = 0;
  std::vector<ScalingLevel> levels;
  std::optional<double> exponent, exponent_stderr;  // stderr: with three levels or more
  // t_step = fixed_s + per_unit_s count, least squares with weights 1 / t_step^2 (every level's relative
  // error counts alike): what makes the exponent of small levels fall below 1.
  std::optional<double> fixed_s, per_unit_s;
  std::string stopped_by_budget;                    // "before N = 256 (predicted 140 s)", empty if not
  bool interrupted = false;
};

struct ScalingOptions {
  std::vector<int> levels;
  long steps = 20;  // timed steps per window
  int repeats = 3;  // windows per level; the fastest counts
  double budget_s = 60;
  std::function<bool()> stop;                        // Ctrl-C: asked after every step
  std::function<void(const std::string&)> progress;  // one line per level
};

// The case key that sets a solver's resolution: "fv.cells", "strong.cells", "sph.particles".
std::string resolution_key(const SolverEntry& e);

// `load(extra_sets)` builds the case with further --set overrides.
template <int D>
ScalingStudy scaling_study(const SolverEntry& e,
                           const std::function<core::Case<D>(const std::vector<std::string>&)>& load,
                           const ScalingOptions& o);

// The slope of log y against log x and its standard error (empty with fewer than two points or a value <= 0).
std::optional<std::pair<double, double>> log_log_slope(const std::vector<double>& x,
                                                       const std::vector<double>& y);

// a and b of y = a + b x, least squares weighted by 1 / y^2 (empty with fewer than two points or a y <= 0).
std::optional<std::pair<double, double>> relative_linear_fit(const std::vector<double>& x,
                                                             const std::vector<double>& y);

// The same for the case file with the command line's --set overrides and --max-steps.
template <int D>
ScalingStudy scaling_study(const SolverEntry& e, const std::string& case_file,
                           const std::vector<std::string>& sets, double max_steps, const ScalingOptions& o);

std::string scaling_text(const ScalingStudy& s);
std::string scaling_json(const ScalingStudy& s);
std::string scaling_csv(const ScalingStudy& s);
// scaling.json and scaling.csv in `dir` (written atomically).
void write_scaling_outputs(const ScalingStudy& s, const std::filesystem::path& dir);

}  // namespace masslab::compare
