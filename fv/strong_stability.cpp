// strong_cfl_limit: the symbol of a strong-form difference written as a flux stencil, scanned by
// fv::linear_cfl_limit (|R(nu lambda(theta))| <= 1 for all theta; Hairer & Wanner 1996, ch. IV.2).
#include "fv/strong_stability.hpp"

#include <stdexcept>

#include "fv/stability_limit.hpp"
#include "fv/strong_difference.hpp"

namespace masslab::fv {

double strong_cfl_limit(const std::string& form, const std::string& difference,
                        const core::ButcherTableau& tableau) {
  if (form != "advective" && form != "conservative")
    throw std::invalid_argument("unknown form '" + form + "' (known: advective, conservative)");
  // d/dx by the face stencil: F_{i+1/2} - F_{i-1/2}, whose symbol is semi_discrete_symbol(face_plus).
  return linear_cfl_limit(strong_difference(difference).face_plus, tableau);
}

}  // namespace masslab::fv
