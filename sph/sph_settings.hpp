// The [sph] table of a case: the particle solver's settings, read and validated here (core keeps the table raw):
// ranges, types and the kernel and density names. Errors are InputErrors naming file, line, key and value.
#pragma once

#include <string>
#include <vector>

#include "core/case.hpp"
#include "sph/kernel.hpp"

namespace masslab::sph {

enum class DensityMethod { kSummation, kContinuity, kContinuityCorrected };
std::string density_method_name(DensityMethod m);

struct SphSettings {
  std::vector<int> particles;          // lattice particles per axis (default: the case's default cells)
  std::string kernel = "cubic";        // cubic, quintic, wendland-c2, wendland-c4, wendland-c6, gaussian
  double h_over_dx = 2.0;              // smoothing length over lattice spacing, (0, 10]
  std::string density = "summation";  // summation, continuity, continuity-corrected
  std::string integrator = "rk4";      // euler, ssprk2, ssprk3, rk4 or arkode (positions and continuity densities)
  double cfl = 0.4;                    // dt = cfl * dx / max |u|
  double rtol = 1e-8, atol = 1e-12;    // integrator = "arkode" only
  bool shepard = false;                // Shepard-filter the density at output times
  bool dehnen_aly = false;             // Dehnen & Aly 2012 self-contribution correction (Wendland, 3D)
  bool variable_h = false;             // h = eta (m / rho)^(1/D), iterated
  double eta = 0.0;                    // 0: eta = h_over_dx (so that h = h_over_dx dx on the lattice)
  double h_tolerance = 1e-10;          // relative tolerance of the variable-h iteration
  double jitter = 0.0;                 // random lattice displacement, in lattice spacings, in [0, 0.5)
  long seed = 1;                       // jitter seed
  std::vector<int> grid;               // projection grid for mass drift and cell averages (default: particles)
  KernelKind kernel_kind = KernelKind::kCubic;
  DensityMethod method = DensityMethod::kSummation;
};

// Reads [sph], recording where each key was written in `source`.
template <int D>
SphSettings read_sph_settings(const core::Case<D>& c, core::CaseSource& source);

// "sph cubic, h/dx 2, summation, rk4, CFL 0.4"
std::string sph_settings_line(const SphSettings& s);

}  // namespace masslab::sph
