// Finite differences d f/dx ~ (F_{i+1/2} - F_{i-1/2}) / dx of the strong form of rho_t + div(rho u) = 0, each
// through its flux F_{i+1/2} = sum_k w_k f_{i+first+k}: one table for derivative, boundary flux and symbol.
// LeVeque 2002, ch. 4 and 8 (upwind, flux form); Fornberg 1988, Math. Comp. 51:699 (central4 weights).
#pragma once

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "fv/stability_limit.hpp"

namespace masslab::fv {

// The widest stencil (central4) reaches two points on each side: derivative weights live at offsets -2..2.
inline constexpr int kStrongReach = 2;
using DerivativeWeights = std::array<double, 2 * kStrongReach + 1>;  // [offset + kStrongReach], units of 1/dx

struct StrongDifference {
  std::string name;
  int order = 1;                // formal order of accuracy
  int reach = 1;                // points used on each side at most: the ghost layer it needs
  int width = 2;                // points in the stencil: the fewest points an axis with flow may have
  bool upwind = true;           // upwind-biased: the stencil follows the sign of the velocity at the point
  LinearFaceStencil face_plus;  // the flux for velocity >= 0 (biased to the left)
  LinearFaceStencil
      face_minus;  // its mirror image about i + 1/2, for velocity < 0 (= face_plus if symmetric)
  DerivativeWeights plus{},
      minus{};  // d f / dx ~ sum_o plus[o + 2] f_{i+o} / dx (velocity >= 0), minus (< 0)
};

inline std::vector<std::string> strong_difference_names() {
  return {"upwind1", "upwind3", "central2", "central4"};
}

// The mirror image about i + 1/2 of a flux stencil: offset o -> 1 - o.
inline LinearFaceStencil mirrored(const LinearFaceStencil& s) {
  LinearFaceStencil m;
  m.first = 2 - s.first - static_cast<int>(s.weights.size());
  m.weights.assign(s.weights.rbegin(), s.weights.rend());
  return m;
}

// F_{i+1/2} - F_{i-1/2} as weights on f_{i+o}, o = -2..2: d[o] = w_{o - first} - w_{o + 1 - first}.
inline DerivativeWeights derivative_weights(const LinearFaceStencil& s) {
  auto w = [&](int k) { return k >= 0 && k < static_cast<int>(s.weights.size()) ? s.weights[k] : 0.0; };
  DerivativeWeights d{};
  for (int o = -kStrongReach; o <= kStrongReach; ++o)
    d[o + kStrongReach] = w(o - s.first) - w(o + 1 - s.first);
  return d;
}

// The catalogue; std::invalid_argument naming the known differences for any other name.
//   upwind1   F = f_i                                  d = (f_i - f_{i-1})                     order 1
//   upwind3   F = (-f_{i-1} + 5 f_i + 2 f_{i+1}) / 6   d = (f_{i-2} - 6 f_{i-1} + 3 f_i + 2 f_{i+1}) / 6
//   central2  F = (f_i + f_{i+1}) / 2                  d = (f_{i+1} - f_{i-1}) / 2             order 2
//   central4  F = (-f_{i-1} + 7 f_i + 7 f_{i+1} - f_{i+2}) / 12
//                                                      d = (f_{i-2} - 8 f_{i-1} + 8 f_{i+1} - f_{i+2}) / 12
inline StrongDifference strong_difference(const std::string& name) {
  StrongDifference d;
  d.name = name;
  if (name == "upwind1") {
    d.order = 1, d.reach = 1, d.width = 2, d.upwind = true;
    d.face_plus = {0, {1.0}};
  } else if (name == "upwind3") {
    d.order = 3, d.reach = 2, d.width = 4, d.upwind = true;
    d.face_plus = {-1, {-1.0 / 6, 5.0 / 6, 2.0 / 6}};
  } else if (name == "central2") {
    d.order = 2, d.reach = 1, d.width = 3, d.upwind = false;
    d.face_plus = {0, {0.5, 0.5}};
  } else if (name == "central4") {
    d.order = 4, d.reach = 2, d.width = 5, d.upwind = false;
    d.face_plus = {-1, {-1.0 / 12, 7.0 / 12, 7.0 / 12, -1.0 / 12}};
  } else {
    std::string known;
    for (const auto& n : strong_difference_names()) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown difference '" + name + "' (known: " + known + ")");
  }
  d.face_minus = d.upwind ? mirrored(d.face_plus) : d.face_plus;
  d.plus = derivative_weights(d.face_plus);
  d.minus = derivative_weights(d.face_minus);
  return d;
}

// Lagrange extrapolation to the ghost point at -distance (distance >= 1) from the interior points 0..degree:
// the weights e_j, ghost = sum_j e_j f_j; exact for polynomials of the given degree.
inline std::vector<double> extrapolation_weights(int degree, int distance) {
  std::vector<double> e(degree + 1, 1.0);
  const double x = -distance;
  for (int j = 0; j <= degree; ++j)
    for (int l = 0; l <= degree; ++l)
      if (l != j) e[j] *= (x - l) / static_cast<double>(j - l);
  return e;
}

}  // namespace masslab::fv
