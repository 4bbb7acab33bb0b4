// The finite-volume scheme menu: a run-time name from a case file becomes a pencil flux function once, here,
// with the facts every other part derives from the scheme's reconstruction (fv/reconstruction.hpp): stencil
// radius, outflow extrapolation degree, linear face stencil and fallbacks (von Neumann limit), TVD phi_max
// (TVD bound), divisions a face (the divider's roof).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "fv/linear_face_stencil.hpp"
#include "fv/pencil_flux.hpp"

namespace masslab::fv {

struct SchemeInfo {
  std::string name;
  int radius;                                     // reconstruction reads q_{i-radius .. i+radius}
  int extrapolation_degree;                       // outflow ghosts: polynomial degree of the extrapolation
  LinearFaceStencil linear_face;                  // the linear counterpart (fv/stability_limit.hpp)
  std::vector<LinearFaceStencil> fallback_faces;  // stencils the limiter falls back to (donor at extrema)
  std::optional<double> tvd_phi_max;              // Sweby's phi_max where the scheme is TVD, none otherwise
  int divisions_per_face;                         // taken at every face (the divider's roof of bench)
  FaceRowFluxFn fluxes;
  int ghost() const { return radius + 1; }
  // Fewest cells per axis the stencil accepts: one full flux stencil (2 ghost + 1) must fit.
  int min_cells() const { return 2 * ghost() + 1; }
};

// Throws std::invalid_argument naming the known schemes for any other name.
const SchemeInfo& scheme_info(const std::string& name);
std::vector<std::string> scheme_names();

}  // namespace masslab::fv
