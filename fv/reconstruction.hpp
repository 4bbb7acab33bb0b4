// Face values of cell averages: each reconstruction is a stateless functor whose face() takes the five cell
// averages q_{i-2..i+2} and returns the value at face i+1/2 seen from cell i (the upwind state for u > 0).
// The state from the other side is the same function on the mirrored stencil, so every scheme is written
// once.
//   Donor cell (Godunov 1959); PLM slopes with minmod, MC (van Leer 1977), van Leer (1974), superbee (Roe
//   1985) and Fromm's unlimited slope; PPM with the Colella & Sekora 2008 (JCP 227:7069) extremum-preserving
//   limiter, eqs. 17-20 as restated by McCorquodale & Colella 2011; WENO5-JS (Jiang & Shu 1996, JCP 126:202,
//   eqs. 2.10-2.17) and WENO5-Z (Borges, Carmona, Costa & Don 2008, JCP 227:3191, eqs. 9-11, q = 1); the
//   linear fifth-order upwind value, WENO5's optimal-weight blend (Jiang & Shu 1996, eq. 2.8).
//
// Each reconstruction also carries the facts the rest of the code derives from it (the registry,
// fv/scheme.cpp, copies them into SchemeInfo, so a scheme without them does not compile):
//   kRadius               cells on each side of i that face() reads (the fewest cells a grid needs);
//   kExtrapolationDegree  degree of the polynomial that extrapolates interior averages into outflow ghosts
//                         (constant for donor, linear for PLM, quartic for PPM and the fifth-order schemes),
//                         so an outflow boundary does not cost order;
//   linear_face()         the linear counterpart's face stencil, whose symbol gives the von Neumann CFL limit
//                         (fv/stability_limit.hpp): the scheme itself where it is linear, else its
//                         linearisation on smooth monotone data;
//   fallback_faces()      the other linear stencils the limiter reduces the face value to on some data (PLM
//                         and PPM: donor at a local extremum); the scheme's linear CFL limit is the smallest
//                         over linear_face() and these, since data with extrema everywhere (random data, a
//                         grid-scale oscillation) run the fallback;
//   kTvdPhiMax            Sweby's phi_max where the scheme is TVD (phi(r) <= phi_max, phi(r)/r <= phi_max;
//                         donor 0), none otherwise: the TVD CFL bound c_SSP / (1 + phi_max / 2);
//   kDivisionsPerFace     the divisions face() takes at every face (a division by a constant such as 60 is
//                         one: without -freciprocal-math it is not a multiplication), not counting those of
//                         branches taken only at extrema (PPM's): the divider's roof of `bench --throughput`;
//   kUnrollFaceLoop       (optional) true where a face row is faster swept two vectors an iteration
//                         (fv/pencil_flux.hpp): PLM, whose limiter's selects then overlap the next vector's
//                         loads (128^3, 2 threads, 3 interleaved rounds: PLM-MC 8.2e8 to 8.3e8 -> 9.4e8 to
//                         9.8e8 cell-stage/s, van Leer +10 %); PPM lost 4 % and WENO5 gained nothing so.
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include "fv/linear_face_stencil.hpp"

namespace masslab::fv {

struct Donor {
  static constexpr int kRadius = 0;
  static constexpr int kExtrapolationDegree = 0;
  static constexpr std::optional<double> kTvdPhiMax = 0.0;
  static constexpr int kDivisionsPerFace = 0;
  static LinearFaceStencil linear_face() { return {0, {1.0}}; }
  static std::vector<LinearFaceStencil> fallback_faces() { return {}; }
  static double face(double, double, double q0, double, double) { return q0; }
};

// Limited slopes; dm = q_i - q_{i-1}, dp = q_{i+1} - q_i. kPhiMax: Sweby's bound on phi(r) and phi(r)/r
// (Sweby 1984, SIAM J. Numer. Anal. 21:995), none for the unlimited slope. Each is written as its value on
// same-signed differences, then a select to 0 where they are not (dm dp <= 0): no branch, so the face loops
// compile to a few vector minima, sign copies and one mask instead of nested blends (PLM-MC's loop 37 -> 26
// instructions per 4 faces). The same bits as the branching form for finite differences (a unit test): |dm|,
// |dp| and their minima are exact, and the sign is that of dm (and of dp, where the value is used).
namespace detail {
// value, but 0 where dm dp <= 0 (a NaN keeps value, as the branching form did).
inline double same_sign_or_zero(double dm, double dp, double value) {
  return !(dm * dp <= 0) ? value : 0.0;
}
}  // namespace detail
struct Minmod {
  static constexpr std::optional<double> kPhiMax = 1.0;
  static constexpr int kDivisions = 0;
  static double slope(double dm, double dp) {
    return detail::same_sign_or_zero(dm, dp, std::copysign(std::min(std::abs(dm), std::abs(dp)), dm));
  }
};
struct MonotonizedCentral {
  static constexpr std::optional<double> kPhiMax = 2.0;
  static constexpr int kDivisions = 0;
  static double slope(double dm, double dp) {
    const double m = std::min(std::min(2 * std::abs(dm), 2 * std::abs(dp)), 0.5 * std::abs(dm + dp));
    return detail::same_sign_or_zero(dm, dp, std::copysign(m, dm));
  }
};
struct VanLeer {
  static constexpr std::optional<double> kPhiMax = 2.0;
  static constexpr int kDivisions = 1;  // computed on every lane
  static double slope(double dm, double dp) {
    return detail::same_sign_or_zero(dm, dp, 2 * dm * dp / (dm + dp));
  }
};
struct Superbee {
  static constexpr std::optional<double> kPhiMax = 2.0;
  static constexpr int kDivisions = 0;
  static double slope(double dm, double dp) {
    const double a = std::abs(dm), b = std::abs(dp);
    return detail::same_sign_or_zero(dm, dp,
                                     std::copysign(std::max(std::min(2 * a, b), std::min(a, 2 * b)), dm));
  }
};
struct Unlimited {
  static constexpr std::optional<double> kPhiMax = std::nullopt;
  static constexpr int kDivisions = 0;
  static double slope(double dm, double dp) { return 0.5 * (dm + dp); }
};

template <class Limiter>
struct Plm {
  static constexpr int kRadius = 1;
  static constexpr int kExtrapolationDegree = 1;
  static constexpr std::optional<double> kTvdPhiMax = Limiter::kPhiMax;
  static constexpr int kDivisionsPerFace = Limiter::kDivisions;
  static constexpr bool kUnrollFaceLoop = true;
  // Fromm's centred slope q_i + (q_{i+1} - q_{i-1}) / 4 for every limiter: MC and van Leer return it to first
  // order about r = 1; minmod and superbee have a kink there, of which this is the mean.
  static LinearFaceStencil linear_face() { return {-1, {-0.25, 1.0, 0.25}}; }
  // A limited slope is 0 at a local extremum: donor there.
  static std::vector<LinearFaceStencil> fallback_faces() {
    if (Limiter::kPhiMax) return {Donor::linear_face()};
    return {};
  }
  static double face(double, double qm1, double q0, double qp1, double) {
    return q0 + 0.5 * Limiter::slope(q0 - qm1, qp1 - q0);
  }
};

struct Ppm {
  static constexpr int kRadius = 2;
  static constexpr int kExtrapolationDegree = 4;
  static constexpr std::optional<double> kTvdPhiMax = std::nullopt;
  static constexpr int kDivisionsPerFace = 0;
  // The unlimited 4th-order interface value 7/12 (q_i + q_{i+1}) - 1/12 (q_{i-1} + q_{i+2}) (Colella &
  // Woodward 1984, JCP 54:174): symmetric, so the linear scheme is non-dissipative.
  static LinearFaceStencil linear_face() { return {-1, {-1.0 / 12, 7.0 / 12, 7.0 / 12, -1.0 / 12}}; }
  // At a local extremum whose curvatures disagree the limited curvature is 0 and the face value is q_i: donor
  // (CS08 eqs. 19-20). Its limit binds with RK4 (1.39 against the 4th-order stencil's 2.06; a square wave on
  // 100 cells blew up at CFL 1.6) and, narrowly, with SSPRK3.
  static std::vector<LinearFaceStencil> fallback_faces() { return {Donor::linear_face()}; }
  static constexpr double kC = 1.25;  // Colella & Sekora's C

  // sign(a) min(C|b|, C|c|, |a|) when a, b, c share a sign, else 0.
  static double limited_curvature(double a, double b, double c, double d) {
    if (!((a > 0 && b > 0 && c > 0 && d > 0) || (a < 0 && b < 0 && c < 0 && d < 0))) return 0.0;
    const double m = std::min({kC * std::abs(b), kC * std::abs(c), kC * std::abs(d), std::abs(a)});
    return a > 0 ? m : -m;
  }
  // Fourth-order interface value between q0 and qp1, limited at extrema (CS08 eqs. 17-18).
  static double interface(double qm1, double q0, double qp1, double qp2) {
    double a = 7.0 / 12.0 * (q0 + qp1) - 1.0 / 12.0 * (qm1 + qp2);
    if ((a - q0) * (qp1 - a) < 0) {
      const double d2 = 3 * (q0 - 2 * a + qp1), d2l = qm1 - 2 * q0 + qp1, d2r = q0 - 2 * qp1 + qp2;
      // d2 = 3 (q0 - 2 a + qp1), so a = (q0 + qp1) / 2 - d2 / 6 exactly: the limited curvature replaces d2
      // there.
      a = 0.5 * (q0 + qp1) - limited_curvature(d2, d2l, d2r, d2r) / 6.0;
    }
    return a;
  }
  static double face(double qm2, double qm1, double q0, double qp1, double qp2) {
    double al = interface(qm2, qm1, q0, qp1), ar = interface(qm1, q0, qp1, qp2);
    if ((ar - q0) * (q0 - al) <= 0 || (qp1 - q0) * (q0 - qm1) <= 0) {
      // Local extremum: scale the parabola's curvature by the limited one (CS08 eqs. 19-20).
      const double d2 = 6 * (al + ar - 2 * q0), d2c = qm1 - 2 * q0 + qp1;
      const double d2l = qm2 - 2 * qm1 + q0, d2r = q0 - 2 * qp1 + qp2;
      const double lim = limited_curvature(d2, d2c, d2l, d2r);
      ar = d2 != 0 ? q0 + (ar - q0) * (lim / d2) : q0;  // 0 <= lim / d2 <= 1
    } else if (std::abs(ar - q0) >= 2 * std::abs(al - q0)) {
      ar = q0 - 2 * (al - q0);  // the parabola would overshoot inside the cell (Colella & Woodward 1984)
    }
    return ar;
  }
};

// The fifth-order upwind face value (2 q_{i-2} - 13 q_{i-1} + 47 q_i + 27 q_{i+1} - 3 q_{i+2}) / 60: WENO5
// with its optimal weights 1/10, 6/10, 3/10, unlimited (linear, so its von Neumann limit is exactly the WENO5
// schemes').
struct Upwind5 {
  static constexpr int kRadius = 2;
  static constexpr int kExtrapolationDegree = 4;
  static constexpr std::optional<double> kTvdPhiMax = std::nullopt;
  static constexpr int kDivisionsPerFace = 1;
  static LinearFaceStencil linear_face() {
    return {-2, {2.0 / 60, -13.0 / 60, 47.0 / 60, 27.0 / 60, -3.0 / 60}};
  }
  static std::vector<LinearFaceStencil> fallback_faces() { return {}; }
  static double face(double qm2, double qm1, double q0, double qp1, double qp2) {
    return (2 * qm2 - 13 * qm1 + 47 * q0 + 27 * qp1 - 3 * qp2) / 60;
  }
};

// The three third-order candidate face values and smoothness indicators of WENO5 (Jiang & Shu 1996).
// The three candidate values are kept times 6 (p_k = 6 q_k) and the one division by 6 is folded into the blend's:
// divisions bound the WENO face (seven per face took 8 cycles of the divider), so four instead of seven.
struct Weno5Stencils {
  double p0, p1, p2, b0, b1, b2;
  Weno5Stencils(double qm2, double qm1, double q0, double qp1, double qp2) {
    p0 = 2 * qm2 - 7 * qm1 + 11 * q0;
    p1 = -qm1 + 5 * q0 + 2 * qp1;
    p2 = 2 * q0 + 5 * qp1 - qp2;
    const double c0 = qm2 - 2 * qm1 + q0, c1 = qm1 - 2 * q0 + qp1, c2 = q0 - 2 * qp1 + qp2;
    const double s0 = qm2 - 4 * qm1 + 3 * q0, s1 = qm1 - qp1, s2 = 3 * q0 - 4 * qp1 + qp2;
    b0 = 13.0 / 12 * c0 * c0 + 0.25 * s0 * s0;
    b1 = 13.0 / 12 * c1 * c1 + 0.25 * s1 * s1;
    b2 = 13.0 / 12 * c2 * c2 + 0.25 * s2 * s2;
  }
  double blend(double a0, double a1, double a2) const {
    return (a0 * p0 + a1 * p1 + a2 * p2) / (6 * (a0 + a1 + a2));
  }
};

struct Weno5JS {
  static constexpr int kRadius = 2;
  static constexpr int kExtrapolationDegree = 4;
  static constexpr std::optional<double> kTvdPhiMax = std::nullopt;
  static constexpr int kDivisionsPerFace = 4;
  static LinearFaceStencil linear_face() { return Upwind5::linear_face(); }  // the optimal weights
  // The candidate stencils it weights towards near extrema: none binds (measured limits lie above the linear
  // one: masslab stability).
  static std::vector<LinearFaceStencil> fallback_faces() { return {}; }
  static constexpr double kEps = 1e-6;
  static double face(double qm2, double qm1, double q0, double qp1, double qp2) {
    const Weno5Stencils s(qm2, qm1, q0, qp1, qp2);
    const double a0 = 0.1 / ((kEps + s.b0) * (kEps + s.b0));
    const double a1 = 0.6 / ((kEps + s.b1) * (kEps + s.b1));
    const double a2 = 0.3 / ((kEps + s.b2) * (kEps + s.b2));
    return s.blend(a0, a1, a2);
  }
};

struct Weno5Z {
  static constexpr int kRadius = 2;
  static constexpr int kExtrapolationDegree = 4;
  static constexpr std::optional<double> kTvdPhiMax = std::nullopt;
  static constexpr int kDivisionsPerFace = 4;
  static LinearFaceStencil linear_face() { return Upwind5::linear_face(); }  // the optimal weights
  // The candidate stencils it weights towards near extrema: none binds (measured limits lie above the linear
  // one: masslab stability).
  static std::vector<LinearFaceStencil> fallback_faces() { return {}; }
  static constexpr double kEps = 1e-40;
  static double face(double qm2, double qm1, double q0, double qp1, double qp2) {
    const Weno5Stencils s(qm2, qm1, q0, qp1, qp2);
    const double tau5 = std::abs(s.b0 - s.b2);
    const double a0 = 0.1 * (1 + tau5 / (s.b0 + kEps));
    const double a1 = 0.6 * (1 + tau5 / (s.b1 + kEps));
    const double a2 = 0.3 * (1 + tau5 / (s.b2 + kEps));
    return s.blend(a0, a1, a2);
  }
};

}  // namespace masslab::fv
