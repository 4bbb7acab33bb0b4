// The [fv] table of a case: the weak-form solver's settings, read and validated here (core keeps the table raw).
// Every unknown key, wrong type or out-of-range value is an InputError naming file, line, key and value.
#pragma once

#include <string>
#include <vector>

#include "core/case.hpp"

namespace masslab::fv {

struct FvSettings {
  std::vector<int> cells;            // per axis; default: the case's default cells ([fv].cells, else 100)
  std::string scheme = "weno5z";
  std::string integrator = "ssprk3";
  double cfl = 0.4;
  double rtol = 1e-6, atol = 1e-10;  // integrator = "arkode" only
  std::string arkode_table = "bogacki-shampine";
  bool allow_unstable = false;  // run above the linear stability limit of scheme and integrator
  bool check_finite = true;     // look for NaN / Inf after every step
  bool sparse = true;           // skip rows of cells whose stencils are exactly zero (bit-identical results)
  // Face values |q_f| below zero_below x max |rho0| give a zero flux (0: off, the default). Conservative (a flux is
  // shared by its two cells); it stops WENO's and PPM's nonzero tails, far below round-off of the solution,
  // from spreading a stencil per stage, so that `sparse` can skip the far field.
  double zero_below = 0;
};

// Reads [fv] (ranges and types; names are checked by the solver, which knows the catalogues), recording where each
// key was written in `source`.
template <int D>
FvSettings read_fv_settings(const core::Case<D>& c, core::CaseSource& source);

// "fv weno5z, ssprk3, CFL 0.4"
std::string fv_settings_line(const FvSettings& s);

}  // namespace masslab::fv
