// Convergence tables: error per resolution, observed order between consecutive levels
//   p = log(E_a / E_b) / log(dx_a / dx_b),
// and the least-squares order over all levels (GSL gsl_fit_linear on log E against log dx); DESIGN.md section 7.
// Written as Markdown, CSV, LaTeX or JSON (DESIGN.md section 6).
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace masslab::compare {

struct Level {
  int N = 0;
  double dx = 0;
  long steps = 0;
  double L1 = 0, L2 = 0, Linf = 0;
  double rel_L1 = 0;  // L1 over the exact solution's L1 norm
  std::optional<double> order_L1, order_L2, order_Linf;
  double mass_drift = 0;          // at t_end
  double max_abs_mass_drift = 0;  // over the run's history (200 equal intervals)
  double wall_s = 0;
};

struct ConvergenceTable {
  std::string case_name, solver, settings;  // settings: one line for the caption (scheme, integrator, CFL, ...)
  std::vector<Level> levels;
  std::optional<double> fitted_L1, fitted_L2, fitted_Linf;
  // A stop (Ctrl-C) ended the study during this level: it is not in `levels`, and no finer level was run.
  std::optional<int> interrupted_at;
};

double observed_order(double e_coarse, double e_fine, double dx_coarse, double dx_fine);
// Least-squares slope of log(error) against log(dx); empty with fewer than two levels or a non-positive error.
std::optional<double> fitted_order(const std::vector<double>& dx, const std::vector<double>& error);
// Fills the observed and fitted orders from the errors.
void compute_orders(ConvergenceTable& table);

std::string format_table(const ConvergenceTable& table, const std::string& format);  // md, csv, tex, json

// Several solvers' tables on the same levels: one table as format_table; more: md gives each table and a combined
// L1-against-N table, csv one block with a leading solver column, json an array of the tables, tex one table each.
std::string format_tables(const std::vector<ConvergenceTable>& tables, const std::string& format);

}  // namespace masslab::compare
