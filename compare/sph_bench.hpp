// Throughput of the SPH summation density (DESIGN.md section 9, issue 4 acceptance 6): the case's lattice, kernel
// and h/dx, neighbour search included: pair interactions (pairs i != j inside the support) per second of cell-list
// binning plus the fused summation sweep, best of `repeats`; and the build times per particle of the cell list
// and of the Verlet lists (radius support (1 + skin)) that the continuity densities use.
#pragma once

#include <string>

#include "core/case.hpp"

namespace masslab::compare {

struct SphThroughput {
  std::string kernel;
  double h_over_dx = 0;
  long particles = 0;
  int threads = 0;
  int repeats = 0;
  long pairs = 0;                      // per density evaluation
  double cell_build_s = 0;             // cell-list binning, best of repeats
  double density_s = 0;                // fused summation sweep, best of repeats
  double pair_interactions_per_s = 0;  // pairs / (cell_build_s + density_s)
  double cell_build_s_per_particle = 0;
  double verlet_build_s_per_particle = 0;  // Verlet lists with the solver's skin, best of repeats
  double verlet_pairs_per_particle = 0;    // list entries per particle
};

// threads <= 0: OpenMP's default. The OpenMP thread count is restored afterwards.
template <int D>
SphThroughput sph_throughput(const core::Case<D>& c, int threads = 2, int repeats = 5);

}  // namespace masslab::compare
