// Lax-Wendroff, the one-step second-order scheme for q_t + u q_x = 0 (Lax & Wendroff 1960, CPAM 13:217), in
// flux form (LeVeque 2002, Finite Volume Methods for Hyperbolic Problems, eq. 6.13 with the downwind slope):
//   F_{i+1/2} = u [q_i + (1 - nu)/2 (q_{i+1} - q_i)],   q_i^{n+1} = q_i - (dt/dx) (F_{i+1/2} - F_{i-1/2}),
// for u > 0 and nu = u dt/dx. It is not a method of lines (the time step is inside the flux), so it has no place
// in the FV solver's menu: `masslab stability` shows it as the textbook reference beside the Runge-Kutta
// schemes. Amplification factor G(theta) = 1 - i nu sin(theta) - nu^2 (1 - cos(theta)), with
// |G|^2 = 1 - nu^2 (1 - nu^2) (1 - cos(theta))^2: stable for nu <= 1.
#pragma once

#include <cmath>
#include <complex>
#include <vector>

namespace masslab::fv {

inline std::complex<double> lax_wendroff_amplification(double nu, double theta) {
  return {1.0 - nu * nu * (1.0 - std::cos(theta)), -nu * std::sin(theta)};
}

// One step on a periodic row at CFL number nu (u > 0), in place.
inline void lax_wendroff_step(std::vector<double>& q, double nu, std::vector<double>& flux) {
  const std::size_t n = q.size();
  flux.resize(n);  // flux[i] = F_{i+1/2} / u
  for (std::size_t i = 0; i < n; ++i) {
    const double right = q[i + 1 == n ? 0 : i + 1];
    flux[i] = q[i] + 0.5 * (1.0 - nu) * (right - q[i]);
  }
  for (std::size_t i = 0; i < n; ++i) q[i] -= nu * (flux[i] - flux[i == 0 ? n - 1 : i - 1]);
}

// The largest nu with max over theta of |G| <= 1 (to 1e-12), from the symbol sampled at 1024 angles and
// bisected to 1e-6.
inline double lax_wendroff_cfl_limit() {
  auto stable = [](double nu) {
    for (int k = 0; k < 1024; ++k)
      if (std::abs(lax_wendroff_amplification(nu, 2.0 * M_PI * k / 1024)) > 1.0 + 1e-12) return false;
    return true;
  };
  double good = 0.0, bad = 4.0;
  while (bad - good > 1e-6) {
    const double mid = 0.5 * (good + bad);
    (stable(mid) ? good : bad) = mid;
  }
  return good;
}

}  // namespace masslab::fv
