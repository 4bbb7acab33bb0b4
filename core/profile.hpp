// Initial density rho0(x): the built-in catalogue (sine, gaussian, square, jiang_shu) and user expressions.
// Formulas of each entry are in cases/README.md; jiang_shu is Jiang & Shu 1996, JCP 126:202, section 4.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/params.hpp"
#include "core/vec.hpp"

namespace masslab::core {

template <int D>
struct Profile {
  std::string name;
  // Gaussian, sine and square hold a SeparableFunction (core/separable.hpp): the same point values, and the
  // product form that cell_averages uses in 2D and 3D.
  std::function<double(const Vec<D>&)> value;
  bool discontinuous = false;  // exact cell averages then use adaptive quadrature (1D) or more points
};

// Builds a catalogue profile; unknown names or parameters are InputErrors naming `where`.
template <int D>
Profile<D> make_profile(const std::string& name, Params& params, const std::string& where);

template <int D>
Profile<D> make_expression_profile(const std::string& text, const std::string& where);

std::vector<std::string> profile_names();

}  // namespace masslab::core
