// The finite-volume scheme menu: a run-time name from a case file becomes a pencil flux function once, here.
#pragma once

#include <string>
#include <vector>

#include "fv/pencil_flux.hpp"

namespace masslab::fv {

struct SchemeInfo {
  std::string name;
  int radius;           // reconstruction reads q_{i-radius .. i+radius}
  FaceRowFluxFn fluxes;
  int ghost() const { return radius + 1; }
  // Fewest cells per axis the stencil accepts: one full flux stencil (2 ghost + 1) must fit.
  int min_cells() const { return 2 * ghost() + 1; }
};

// Throws std::invalid_argument naming the known schemes for any other name.
const SchemeInfo& scheme_info(const std::string& name);
std::vector<std::string> scheme_names();

}  // namespace masslab::fv
