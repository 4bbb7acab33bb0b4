// SPH particles as a structure of arrays, and their lattice initialisation: one particle per lattice cell with
// mass m_i = integral of rho0 over the cell (core::cell_average, Gauss-Legendre or GSL adaptive), optionally
// displaced by a seeded jitter; on open axes the lattice continues outside the box as an upstream reservoir.
#pragma once

#include <span>
#include <vector>

#include "core/box.hpp"
#include "core/profile.hpp"
#include "core/quadrature.hpp"
#include "core/vec.hpp"

namespace masslab::sph {

using core::Vec;

template <int D>
struct ParticleSet {
  std::vector<Vec<D>> x;         // positions
  std::vector<double> m;         // masses, fixed for the whole run
  std::vector<double> rho;       // density
  std::vector<double> h;         // smoothing lengths
  std::vector<Vec<D>> x0;        // start of each trajectory
  std::vector<double> rho0_x0;   // rho0 at x0: the exact density along the trajectory is rho0_x0 / J
  std::size_t size() const { return x.size(); }
};

struct LatticeSpec {
  double jitter = 0.0;  // uniform displacement in [-jitter, jitter] lattice spacings per axis
  long seed = 1;
  // Extra lattice layers outside the box below lo and above hi of every open axis (ignored on periodic axes).
  std::vector<int> reservoir_lo, reservoir_hi;
};

// Lattice of counts[a] particles per axis over the box (cell centres), plus the reservoir layers; masses are exact
// cell integrals of rho0 to the quadrature spec; rho = rho0(x), h = h0.
template <int D>
ParticleSet<D> lattice_particles(const core::Box<D>& box, const std::vector<int>& counts, const core::Profile<D>& rho0,
                                 const core::QuadratureSpec& quadrature, double h0, const LatticeSpec& spec = {});

// Lattice spacing per axis and its geometric mean (the dx of h = (h/dx) dx).
template <int D>
Vec<D> lattice_spacing(const core::Box<D>& box, const std::vector<int>& counts);
template <int D>
double mean_spacing(const core::Box<D>& box, const std::vector<int>& counts);

template <int D>
bool inside(const core::Box<D>& box, const Vec<D>& x) {
  for (int a = 0; a < D; ++a)
    if (!box.periodic(a) && (x[a] < box.lo[a] || x[a] >= box.hi[a])) return false;
  return true;
}

}  // namespace masslab::sph
