// Upwind face fluxes along a row of faces: F = u_f * q_upwind, the exact Godunov flux of the linear flux rho u.
// One flux per face, shared by both cells, is what makes the weak form conserve mass to round-off
// (DESIGN.md section 1). The stencil runs along the sweep axis with stride s, while the row runs over contiguous
// memory, so the same kernel serves x faces (s = 1, one row = one pencil) and y or z faces (s = the axis stride,
// one row = the faces of an x-row of cells), and vectorises in both (the AthenaK layout).
#pragma once

#include <cstddef>

namespace masslab::fv {

// Face m of the row lies between cells p[m - s] and p[m]; cells p[m + k s] for k = -(radius + 1) .. radius + 1
// must be readable. u_face: `count` face velocities, or nullptr for the single value u_uniform. flux overlaps
// neither (restrict: no run-time overlap test before the vector loops).
using FaceRowFluxFn = void (*)(const double* p, std::ptrdiff_t s, int count, const double* u_face, double u_uniform,
                               double* flux);

// flux[m] = face_flux(m) for m in [begin, end): two vector iterations at a time where the reconstruction asks
// for it (R::kUnrollFaceLoop, fv/reconstruction.hpp), one otherwise.
template <class R, class FaceFlux>
[[gnu::always_inline]] inline void face_loop(int begin, int end, double* __restrict flux,
                                             FaceFlux face_flux) {
  if constexpr (requires { requires R::kUnrollFaceLoop; }) {
#pragma GCC unroll 2
    for (int m = begin; m < end; ++m) flux[m] = face_flux(m);
  } else {
    for (int m = begin; m < end; ++m) flux[m] = face_flux(m);
  }
}

template <class R>
void face_row_fluxes(const double* __restrict p, std::ptrdiff_t s, int count, const double* __restrict u_face,
                     double u_uniform, double* __restrict flux) {
  auto from_left = [p, s](int m) { return R::face(p[m - 3 * s], p[m - 2 * s], p[m - s], p[m], p[m + s]); };
  auto from_right = [p, s](int m) { return R::face(p[m + 2 * s], p[m + s], p[m], p[m - s], p[m - 2 * s]); };
  if (!u_face) {
    // Uniform velocity: the upwind side is the same at every face, so the loop has no branch and vectorises.
    if (u_uniform >= 0)
      face_loop<R>(0, count, flux, [&](int m) { return u_uniform * from_left(m); });
    else
      face_loop<R>(0, count, flux, [&](int m) { return u_uniform * from_right(m); });
    return;
  }
  // Face velocities: the row is cut into runs of one upwind side (the sign of u changes rarely along a row), each
  // swept by a loop without a branch that vectorises; the same expression per face as a choice per face.
  for (int m = 0; m < count;) {
    const bool left = u_face[m] >= 0;  // a NaN goes right, as in u >= 0 ? left : right
    int end = m + 1;
    while (end < count && (u_face[end] >= 0) == left) ++end;
    if (left)
      face_loop<R>(m, end, flux, [&](int j) { return u_face[j] * from_left(j); });
    else
      face_loop<R>(m, end, flux, [&](int j) { return u_face[j] * from_right(j); });
    m = end;
  }
}

}  // namespace masslab::fv
