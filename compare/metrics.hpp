// Error norms and mass drift, defined once (DESIGN.md section 7):
//   L1 = sum |e_i| V_i / |Omega|,  L2 = sqrt(sum e_i^2 V_i / |Omega|),  Linf = max |e_i|,  rel_* = norm(e) / norm(exact);
//   mass_drift = (M(t) - M(0)) / max(|M(0)|, sum |rho0| V), sums exact (core::ExactSum) and rounded once, so
// that a permuted field, and the blocks of a distributed run reduced over their ranks (comm), give the same bits.
#pragma once

#include <span>

#include "core/communicator.hpp"

namespace masslab::compare {

struct ErrorNorms {
  double L1 = 0, L2 = 0, Linf = 0;
  double rel_L1 = 0, rel_L2 = 0, rel_Linf = 0;
};

// numeric and exact are cell averages on the same cells, each of volume `cell_volume`.
// comm: the cells are this rank's part, and the norms are those of all ranks' cells together.
ErrorNorms error_norms(std::span<const double> numeric, std::span<const double> exact, double cell_volume,
                       double domain_volume, const core::Communicator* comm = nullptr);

// The denominator of mass_drift: max(|M0|, sum |rho0_i| V_i).
double mass_scale(std::span<const double> rho0, double cell_volume, const core::Communicator* comm = nullptr);
inline double mass_drift(double mass, double mass0, double scale) { return (mass - mass0) / scale; }

}  // namespace masslab::compare
