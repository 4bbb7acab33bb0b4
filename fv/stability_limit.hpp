// Linear (von Neumann) CFL limits of the finite-volume schemes under explicit Runge-Kutta integration:
//   q_j = e^{i j theta},  dq_i/dt = -(u/dx)(q_{i+1/2} - q_{i-1/2}) = (u/dx) lambda(theta) q_i,  one step: q
//   *= R(nu lambda), nu* = the largest nu with |R(nu lambda(theta))| <= 1 for all theta (Hairer & Wanner
//   1996, ch. IV.2; for linear WENO5 Wang & Spiteri 2007, SIAM J. Numer. Anal. 45:1871; Motamed, Macdonald &
//   Ruuth 2011, J. Sci. Comput. 47:127), and the TVD bound of the limited schemes (Harten 1983, JCP 49:357;
//   Gottlieb, Shu & Tadmor 2001, SIAM Rev. 43:89).
#pragma once

#include <complex>
#include <string>
#include <vector>

#include "core/butcher_tableau.hpp"
#include "fv/linear_face_stencil.hpp"

namespace masslab::fv {

// The linear counterpart of a registered scheme: its reconstruction's linear_face() trait through the
// registry (fv/scheme.hpp; the stencils and their references are in fv/reconstruction.hpp): donor q_i; every
// PLM scheme Fromm's centred slope; PPM the 4th-order interface value; WENO5 and upwind5 the 5th-order upwind
// value. Throws std::invalid_argument naming the known schemes for any other name.
LinearFaceStencil linear_counterpart(const std::string& scheme);
// The registry's names: every scheme has a stability entry.
std::vector<std::string> stability_scheme_names();

// lambda(theta) = -(1 - e^{-i theta}) sum_k w_k e^{i (first + k) theta}: the eigenvalue of the flux-form
// semi-discretisation in units of u/dx. Donor: the circle -1 + e^{-i theta}; a symmetric stencil: imaginary.
std::complex<double> semi_discrete_symbol(const LinearFaceStencil& stencil, double theta);

// Tolerance on |R| - 1 below which a Fourier mode counts as not growing.
inline constexpr double kStabilityTolerance = 1e-12;
// The scan's first CFL number and step: a pair unstable there is reported 0. Every positive limit found here
// is at least 1/2; below 1e-2 growth that is not at theta -> 0, e.g. |R|^2 - 1 = (nu |lambda|)^4 / 4 of
// SSPRK2 on the imaginary axis, sinks under the tolerance.
inline constexpr double kMinScannedCfl = 1e-2;

// nu* = sup { nu : |R(nu lambda(theta))| <= 1 + kStabilityTolerance for all theta and all CFL numbers in (0,
// nu] }. theta is sampled on 2048 points of [0, 2 pi) (evaluated on [0, pi]: |R(nu conj lambda)| = |R(nu
// lambda)|), plus log-spaced points below the grid spacing, with a golden-section refinement around the worst
// sample; the limit theta -> 0, where some pairs grow by an amount far below any tolerance (|R|^2 - 1 ~ nu^4
// theta^4 / 4 for SSPRK2 with a stencil whose dissipation starts at theta^6), is decided from the sign of the
// leading Taylor coefficient of |R(nu lambda(theta))|^2 - 1 in theta. The first unstable CFL number is
// bracketed by a scan in steps of kMinScannedCfl (relative steps of 1% above 1) and located with GSL's Brent
// solver. Returns 0 when the pair is unstable at kMinScannedCfl (e.g. forward Euler with Fromm, unlimited PPM
// or linear WENO5; SSPRK2 with PPM or WENO5), and +infinity for a (non-explicit) tableau still stable at a
// CFL number of 1e6 / max|lambda|.
double linear_cfl_limit(const LinearFaceStencil& stencil, const core::ButcherTableau& tableau);

// The TVD bound of a scheme with a strong-stability-preserving integrator (ssp_coefficient > 0), from its
// reconstruction's kTvdPhiMax trait: c_SSP / (1 + phi_max / 2), i.e. c_SSP for donor (phi_max = 0), 2/3 c_SSP
// for minmod (1), 1/2 c_SSP for MC, van Leer, superbee (2) (derivation in stability_limit.cpp); 0 for the
// schemes without the trait (plm-fromm, ppm, weno5js, weno5z, upwind5: not TVD) and for integrators that are
// not SSP (rk4, ...). Unknown scheme: std::invalid_argument.
double tvd_cfl_limit(const std::string& scheme, const core::ButcherTableau& tableau);

// The linear limit of a scheme: the smallest linear_cfl_limit over its linear counterpart and the stencils
// its limiter falls back to (SchemeInfo::fallback_faces: donor at extrema for PLM and PPM), e.g. PPM with RK4
// min(2.061, 1.393) = 1.393 (donor), measured 1.39 on random data by masslab stability.
double scheme_linear_cfl_limit(const std::string& scheme, const core::ButcherTableau& tableau);

// max(scheme_linear_cfl_limit(scheme, tableau), tvd_cfl_limit(scheme, tableau)). The max,
// because the two limits guard against different things and each is sufficient where it applies: the limiter
// is what makes PLM with forward Euler stable (its linear counterpart, Fromm's scheme, is unstable with Euler
// for every nu > 0, yet the limited scheme is TVD, hence bounded, up to the TVD bound), while the linear
// limit is what a smooth solution sees, where the limiter returns the centred slope and the scheme behaves
// like its linear counterpart.
double max_stable_cfl(const std::string& scheme, const core::ButcherTableau& tableau);

// The limits above of one scheme and tableau, each linear_cfl_limit evaluated once (a solver's set-up wants them
// all): linear (its linear counterpart's), scheme_linear, tvd and max_stable.
struct CflLimits {
  double linear = 0, scheme_linear = 0, tvd = 0, max_stable = 0;
};
CflLimits cfl_limits(const std::string& scheme, const core::ButcherTableau& tableau);

}  // namespace masslab::fv
