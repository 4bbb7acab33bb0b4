// Von Neumann CFL limits of the strong-form differences for rho_t + u rho_x = 0, constant u > 0, explicit RK:
// rho_j = e^{i j theta} gives rho_j' = (u/dx) lambda(theta) rho_j, one step multiplies it by R(nu lambda);
// nu* = the largest nu with |R| <= 1 for all theta (Hairer & Wanner 1996, ch. IV.2).
#pragma once

#include <string>

#include "core/butcher_tableau.hpp"

namespace masslab::fv {

// nu* = the largest CFL number nu = u dt / dx with |R(nu lambda(theta))| <= 1 for all theta (0 when unstable
// at every nu > 0, e.g. central2 with forward Euler). With constant u > 0 the advective form u D(rho) + rho
// D(u) (D(u) = 0) and the conservative form D(u rho) are the same operator, so `form` only has to be a known
// name: the limit depends on the difference and the tableau. Known values: upwind1 + euler 1; central2 +
// ssprk3 sqrt(3); central2 + rk4 2 sqrt(2); central2 + euler 0. The scan is fv::linear_cfl_limit on the
// difference's flux stencil. Throws std::invalid_argument for an unknown form or difference.
double strong_cfl_limit(const std::string& form, const std::string& difference,
                        const core::ButcherTableau& tableau);

}  // namespace masslab::fv
