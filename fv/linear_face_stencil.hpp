// The linear face stencil of a scheme: q_{i+1/2} = sum_k w_k q_{i + first + k} on the upwind side (u > 0),
// the linear counterpart whose Fourier symbol decides the von Neumann CFL limit (fv/stability_limit.hpp).
// Consistent stencils have weights summing to 1.
#pragma once

#include <vector>

namespace masslab::fv {

struct LinearFaceStencil {
  int first = 0;
  std::vector<double> weights;
};

}  // namespace masslab::fv
