// A verification case: everything a run needs (DESIGN.md section 4): domain and boundaries, rho0, u, t_end,
// the exact solution, and each solver's own table kept raw for that solver to read (fv/fv_settings.hpp,
// fv/strong_settings.hpp, sph/sph_settings.hpp), each setting remembering where it was written so a later
// check (a scheme name, a CFL limit) can still name the file, line, key and value.
#pragma once

#include <array>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "core/box.hpp"
#include "core/errors.hpp"
#include "core/exact_solution.hpp"
#include "core/picture_format.hpp"
#include "core/profile.hpp"
#include "core/quadrature.hpp"
#include "core/settings_reader.hpp"
#include "core/velocity.hpp"

namespace masslab::core {

struct OutputSettings {
  std::string dir;
  std::vector<double> snapshots;
  bool pictures = true;  // output.pictures: false writes the gnuplot scripts but does not run gnuplot
  PictureFormat picture_format = PictureFormat::kSvg;
};

template <int D>
struct Case {
  static constexpr int kDim = D;
  std::string name, description;
  double t_end = 1.0;
  Box<D> box;
  Profile<D> rho0;
  VelocityField<D> velocity;
  ExactSolution<D> exact;
  QuadratureSpec quadrature;           // for exact cell averages
  std::optional<double> inflow_value;  // inflow ghost value; exact cell averages when absent
  // Cells (or particles) per axis that every solver defaults to and that `compare` measures all of them on:
  // [fv].cells when given, else 100 per axis.
  std::vector<int> default_cells;
  OutputSettings output;
  CaseSource source;
  // Every other top-level table, raw, by name ([strong], and [fv] and [sph] too): each solver reads its own
  // (SolverTable::reader); compare/ rejects a table that no registered solver reads.
  std::map<std::string, SolverTable> solver_tables;
  // The most time steps a run may take (--max-steps; default kDefaultMaxSteps), and the largest |u_a| per
  // axis and |u| seen on a probe lattice of the box at several times in [0, t_end]: the solvers' settings
  // readers estimate the step count from them before anything runs (check_step_count).
  double max_steps = kDefaultMaxSteps;
  std::array<double, D> speed_bound{};
  double speed_norm_bound = 0.0;
  // The table `name`, or an empty one when the case has none.
  SolverTable solver_table(const std::string& name) const {
    auto it = solver_tables.find(name);
    return it == solver_tables.end() ? SolverTable(name, nullptr, source.file(), {}) : it->second;
  }
};

using AnyCase = std::variant<Case<1>, Case<2>, Case<3>>;

// Reads and validates a case file; `overrides` are "key=value" strings (--set), the value in TOML syntax or a
// bare string. Every unknown key, wrong type or out-of-range value throws InputError naming file, line, key
// and value; so does an initial density or velocity that is not finite on a probe lattice of the box.
// `max_steps` becomes Case::max_steps.
AnyCase load_case(const std::string& path, const std::vector<std::string>& overrides = {},
                  double max_steps = kDefaultMaxSteps);
// The same from the text of a case file; `path` names it in messages.
AnyCase load_case_text(std::string_view text, const std::string& path,
                       const std::vector<std::string>& overrides = {}, double max_steps = kDefaultMaxSteps);

// Refuses, as bad input naming t_end and the step key of solver table `table` with their values and places, a
// run whose estimated step count t_end * rate / cfl exceeds c.max_steps: the key is <table>.cfl, or for
// integrator "arkode" <table>.integrator with CFL 2 assumed (ARKODE picks its steps; an explicit method's are
// bounded by stability near CFL 1 to 2). `rate` is the solver's signal rate per unit CFL number from the
// case's speed bound (FV and strong form: sum over axes of speed_bound[a] / dx_a; SPH: speed_norm_bound / the
// smallest lattice spacing).
template <int D>
void check_step_count(const Case<D>& c, const CaseSource& source, const std::string& table,
                      const std::string& integrator, double cfl, double rate);

// The FV and strong-form signal rate on `cells` per axis: sum over axes of speed_bound[a] * cells[a] /
// length.
template <int D>
double grid_signal_rate(const Case<D>& c, const std::vector<int>& cells);

// Name and description of a case file, for `masslab cases`, without building the case.
std::pair<std::string, std::string> case_summary(const std::string& path);

}  // namespace masslab::core
