// Upwind face fluxes along one contiguous pencil of cells: F_{f} = u_f * q_upwind at face f (between cells f-1
// and f), the exact Godunov flux of the linear advection flux rho u. One flux per face, shared by both cells, is
// what makes the weak form conserve mass to round-off (DESIGN.md section 1).
#pragma once

#include <cstddef>

namespace masslab::fv {

// q points at cell 0 of a pencil readable at -(R::kRadius + 1) .. n + R::kRadius; flux receives n + 1 values.
// u_face: n + 1 face velocities, or nullptr for the single value u_uniform.
using PencilFluxFn = void (*)(const double* q, int n, const double* u_face, double u_uniform, double* flux);

template <class R>
void pencil_fluxes(const double* q, int n, const double* u_face, double u_uniform, double* flux) {
  auto from_left = [q](int f) { return R::face(q[f - 3], q[f - 2], q[f - 1], q[f], q[f + 1]); };
  auto from_right = [q](int f) { return R::face(q[f + 2], q[f + 1], q[f], q[f - 1], q[f - 2]); };
  if (!u_face) {
    // Uniform velocity: the upwind side is the same at every face, so the loop has no branch and vectorises.
    if (u_uniform >= 0) {
      for (int f = 0; f <= n; ++f) flux[f] = u_uniform * from_left(f);
    } else {
      for (int f = 0; f <= n; ++f) flux[f] = u_uniform * from_right(f);
    }
    return;
  }
  for (int f = 0; f <= n; ++f) {
    const double u = u_face[f];
    flux[f] = u >= 0 ? u * from_left(f) : u * from_right(f);
  }
}

}  // namespace masslab::fv
