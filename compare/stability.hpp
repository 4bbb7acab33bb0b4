// masslab stability: the von Neumann CFL limit nu* = sup{nu : |R(nu lambda(theta))| <= 1 for all theta} of
// every linear scheme (FV linear counterparts, strong-form differences) with every explicit integrator, the
// TVD bound c_SSP / (1 + phi_max / 2) of the limited schemes, and both measured with the actual FV solver on
// a periodic grid.
//
// Theory (fv/stability_limit.hpp): the linear limit is the smallest of those of the scheme's linear
// counterpart and of the stencils its limiter falls back to (donor at extrema for PLM and PPM; Hairer &
// Wanner 1996, ch. IV.2). The TVD bound is a different number: with q_{i+1/2} = q_i + phi(r_i)(q_i -
// q_{i-1})/2 and forward Euler, Harten's incremental form q_i^{n+1} = q_i - C_{i-1/2}(q_i - q_{i-1}) has
// C_{i-1/2} = nu (1 + phi(r_i)/2 - phi(r_{i-1})/(2 r_{i-1})), which lies in [0, 1] for every data when
//   0 <= phi(r) <= phi_max, 0 <= phi(r)/r <= phi_max, phi_max <= 2 and nu <= 1 / (1 + phi_max / 2)
// (Harten 1983, JCP 49:357, Lemma 2.2; Sweby 1984, SIAM J. Numer. Anal. 21:995: phi_max = 1 for minmod, 2 for
// MC, van Leer and superbee), i.e. nu <= 2/3 (minmod) and 1/2 (MC, van Leer, superbee), 1 for donor; an SSP
// Runge-Kutta method keeps it up to c_SSP times that (Gottlieb, Shu & Tadmor 2001, SIAM Rev. 43:89; SSPRK2
// and SSPRK3 have c_SSP = 1), a non-SSP one (RK4) promises nothing. Harten's C in [0, 1] makes q_i^{n+1} a
// convex combination of q_i and q_{i-1}: no new extrema, which is what the experiment checks.
//
// Experiment: `steps` steps of fv::FusedRungeKutta on fv::FluxDivergence (the solver's own step), periodic
// [0, 1) with `cells` cells, u = 1, dt = nu / cells:
//   L2 growth: zero-mean random data (every Fourier mode excited; the mean is conserved, so it is removed),
//   and
//     smooth data exp(sin 2 pi x) - mean; g = the largest |q_{n+1}| / |q_n| - 1 over the last quarter of the
//     steps. For a linear scheme the operator is circulant, hence normal: |q_{n+1}| <= |q_n| at every step
//     when max |R| <= 1, and the ratio is a power iteration's estimate of max |R| (nondecreasing in n), so g
//     > kGrowthTolerance (or a non-finite value) proves instability and measures it from below;
//   new extrema: a square wave and random data in [0, 1]; a new extremum is max q^n > max q^0 + 1e-12 or
//     min q^n < min q^0 - 1e-12 at any step.
// Each limit is the last stable CFL number of the scan a:b:step before the first unstable one, then bisected
// until the bracket is within 1% (kBisectionTolerance).
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace masslab::compare {

inline constexpr double kGrowthTolerance = 1e-9;     // relative L2 growth per step counted as growth
inline constexpr double kExtremumTolerance = 1e-12;  // overshoot counted as a new extremum
inline constexpr double kBisectionTolerance = 0.01;  // relative width of the final bracket

struct StabilityOptions {
  double cfl_lo = 0.05, cfl_hi = 3.0, cfl_step = 0.05;
  long steps = 200;
  int cells = 64;
  std::vector<std::string> schemes;      // FV schemes; empty: every scheme of the menu
  std::vector<std::string> integrators;  // empty: euler, ssprk2, ssprk3, rk4
  bool experiments = true;               // false: theory only
};

// A measured limit: the largest stable CFL number found, or none when the first scanned one already failed;
// `above_range` when every scanned CFL number passed (the limit is at least cfl_hi); `first_failure` the
// smallest CFL number seen to fail (the bracket's upper end).
struct MeasuredLimit {
  std::optional<double> limit;
  std::optional<double> first_failure;
  bool above_range = false;
};

enum class InitialData { kRandom, kSmooth, kSquare, kRandomPositive };

struct FvStabilityRow {
  std::string scheme, integrator;
  double linear_limit = 0;  // fv::scheme_linear_cfl_limit: linear counterpart and fallbacks (0: unstable)
  double tvd_bound = 0;     // 0: the scheme or the integrator promises no TVD property
  MeasuredLimit l2_random, l2_smooth;
  std::optional<MeasuredLimit> no_new_extrema;  // TVD schemes only (tvd_bound > 0 with an SSP integrator)
};

struct StrongStabilityRow {
  std::string difference, integrator;
  double linear_limit = 0;
};

// A one-step scheme (time step inside the flux, no integrator): Lax-Wendroff.
struct OneStepStabilityRow {
  std::string scheme;
  double linear_limit = 0;
  MeasuredLimit l2_random, l2_smooth;
};

struct StabilityStudy {
  std::string case_name;
  StabilityOptions options;
  std::vector<FvStabilityRow> fv;
  std::vector<StrongStabilityRow> strong;
  std::vector<OneStepStabilityRow> one_step;
};

// Checks the options (InputError naming --cfl, --steps, --schemes, --integrators) and runs theory and
// experiment.
StabilityStudy stability_study(const std::string& case_name, const StabilityOptions& options);

// The largest growth per step of the L2 norm over the last quarter of `steps` steps at CFL number nu
// (+infinity when a value became non-finite), and whether a new extremum appeared; both on the periodic unit
// grid.
double l2_growth_per_step(const std::string& scheme, const std::string& integrator, double nu, long steps,
                          int cells, InitialData data);
bool makes_new_extrema(const std::string& scheme, const std::string& integrator, double nu, long steps,
                       int cells, InitialData data);
// The same L2 growth for Lax-Wendroff (fv/lax_wendroff.hpp).
double lax_wendroff_l2_growth_per_step(double nu, long steps, int cells, InitialData data);

// The report (compare/stability_report.cpp).
std::string stability_markdown(const StabilityStudy& study);
std::string stability_json(const StabilityStudy& study);
// Writes the region boundaries |R(z)| = 1 and the scaled spectra nu* lambda(theta) as data files into dir and
// returns the gnuplot script of stability.png (one panel per integrator).
std::string stability_gnuplot(const StabilityStudy& study, const std::filesystem::path& dir);

}  // namespace masslab::compare
