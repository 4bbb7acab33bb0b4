// A verification case: everything a run needs (DESIGN.md section 4): domain and boundaries, rho0, u, t_end, the
// exact solution, and per-solver settings, each setting remembering where it was written so a later check
// (a scheme name, a CFL limit) can still name the file, line, key and value.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "core/box.hpp"
#include "core/errors.hpp"
#include "core/exact_solution.hpp"
#include "core/profile.hpp"
#include "core/quadrature.hpp"
#include "core/settings_reader.hpp"
#include "core/velocity.hpp"

namespace masslab::core {

struct FvSettings {
  std::vector<int> cells;
  std::string scheme = "weno5z";
  std::string integrator = "ssprk3";
  double cfl = 0.4;
  double rtol = 1e-6, atol = 1e-10;  // integrator = "arkode" only
  std::string arkode_table = "bogacki-shampine";
  bool allow_unstable = false;  // run above the linear stability limit of scheme and integrator
  bool check_finite = true;     // look for NaN / Inf after every step
  bool sparse = true;           // skip rows of cells whose stencils are exactly zero (bit-identical results)
};

struct SphSettings {
  std::vector<int> particles;              // lattice particles per axis (default: the fv cells)
  std::string kernel = "cubic";            // cubic, quintic, wendland-c2, wendland-c4, wendland-c6, gaussian
  double h_over_dx = 2.0;                  // smoothing length over lattice spacing
  std::string density = "summation";      // summation, continuity, continuity-corrected
  std::string integrator = "rk4";          // rk4 or arkode (positions and continuity densities)
  double cfl = 0.4;                        // dt = cfl * dx / max |u|
  double rtol = 1e-8, atol = 1e-12;        // integrator = "arkode" only
  bool shepard = false;                    // Shepard-filter the density at output times
  bool dehnen_aly = false;                 // Dehnen & Aly 2012 self-contribution correction (Wendland, 3D)
  bool variable_h = false;                 // h = eta (m / rho)^(1/D), iterated
  double eta = 0.0;                        // 0: eta = h_over_dx (so that h = h_over_dx dx on the lattice)
  double h_tolerance = 1e-10;              // relative tolerance of the variable-h iteration
  double jitter = 0.0;                     // random lattice displacement, in lattice spacings, in [0, 0.5)
  long seed = 1;                           // jitter seed
  std::vector<int> grid;                   // projection grid for mass drift and cell averages (default: particles)
};

struct OutputSettings {
  std::string dir;
  std::vector<double> snapshots;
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
  QuadratureSpec quadrature;            // for exact cell averages
  std::optional<double> inflow_value;   // inflow ghost value; exact cell averages when absent
  FvSettings fv;
  SphSettings sph;
  OutputSettings output;
  CaseSource source;
  // Every other top-level table, raw, by name ([strong], and [fv] and [sph] too): each solver reads its own
  // (SolverTable::reader); compare/ rejects a table that no registered solver reads.
  std::map<std::string, SolverTable> solver_tables;
  // The table `name`, or an empty one when the case has none.
  SolverTable solver_table(const std::string& name) const {
    auto it = solver_tables.find(name);
    return it == solver_tables.end() ? SolverTable(name, nullptr, source.file(), {}) : it->second;
  }
};

using AnyCase = std::variant<Case<1>, Case<2>, Case<3>>;

// Reads and validates a case file; `overrides` are "key=value" strings (--set), the value in TOML syntax or a bare
// string. Every unknown key, wrong type or out-of-range value throws InputError naming file, line, key and value.
AnyCase load_case(const std::string& path, const std::vector<std::string>& overrides = {});

// Name and description of a case file, for `masslab cases`, without building the case.
std::pair<std::string, std::string> case_summary(const std::string& path);

}  // namespace masslab::core
