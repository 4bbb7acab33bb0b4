// Linear CFL limits of the FV schemes with explicit Runge-Kutta integrators, checked against the
// imaginary-axis limits of reference/fv_1d.md section E, the real-axis roots of R for donor's circle, closed
// forms for PPM's non-dissipative symbol, and brute-force theta scans of |R(nu lambda)| with the symbols
// written out here.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <numbers>
#include <stdexcept>
#include <string>

#include "fv/scheme.hpp"
#include "fv/stability_limit.hpp"

namespace {

using masslab::core::butcher_tableau;
using masslab::core::ButcherTableau;
using masslab::core::stability_function;
using namespace masslab::fv;
using Complex = std::complex<double>;
using Symbol = std::function<Complex(double)>;

constexpr double kPi = std::numbers::pi;

// The symbols in closed form, derived by hand from the face stencils (not through semi_discrete_symbol).
Complex donor_symbol(double th) {
  return -1.0 + std::polar(1.0, -th);
}
// Fromm: -(1 - e^{-i th}) (1 + i sin th / 2).
Complex fromm_symbol(double th) {
  return {-std::pow(1 - std::cos(th), 2) / 2, -std::sin(th) * (3 - std::cos(th)) / 2};
}
// Fourth-order centred interface value: the difference of faces is i (8 sin th - sin 2 th) / 6.
Complex ppm_symbol(double th) {
  return {0.0, -(8 * std::sin(th) - std::sin(2 * th)) / 6};
}
Complex upwind5_symbol(double th) {
  const Complex e = std::polar(1.0, th);
  const Complex face = (2.0 / (e * e) - 13.0 / e + 47.0 + 27.0 * e - 3.0 * e * e) / 60.0;
  return -(1.0 - 1.0 / e) * face;
}

// max over theta in [0, 2 pi) of |R(nu lambda(theta))| - 1, on a dense grid, R from core::stability_function.
double brute_growth(const Symbol& lambda, const ButcherTableau& t, double nu, int samples = 20000) {
  double worst = -1;
  for (int k = 0; k < samples; ++k)
    worst = std::max(worst, std::abs(stability_function(t, nu * lambda(2 * kPi * k / samples))) - 1);
  return worst;
}

// Bisection for the root of f on [a, b] (f(a) and f(b) of opposite signs).
double bisect(const std::function<double(double)>& f, double a, double b) {
  const bool fa_negative = f(a) < 0;
  for (int it = 0; it < 200 && b - a > 1e-14; ++it) {
    const double m = (a + b) / 2;
    ((f(m) < 0) == fa_negative ? a : b) = m;
  }
  return (a + b) / 2;
}

// Largest y with |R(iy)| <= 1 + 1e-12 on [0, y]: scan from 0.01 in steps of 1e-3, then bisect.
double imaginary_axis_limit(const ButcherTableau& t) {
  auto growth = [&](double y) { return std::abs(stability_function(t, Complex(0, y))) - 1 - 1e-12; };
  double y = 0.01;
  while (growth(y) <= 0 && y < 10) y += 1e-3;
  return bisect(growth, y - 1e-3, y);
}

const LinearFaceStencil kCentred2{0, {0.5, 0.5}};  // lambda = -i sin(theta): max |lambda| = 1 at theta = pi/2

// Brute-force confirmation that nu is the first unstable CFL number: stable (to 1e-12) at nu (1 - 1e-6) and
// at fractions of it, unstable just above.
void check_is_first_instability(const Symbol& lambda, const ButcherTableau& t, double nu) {
  for (double f : {0.25, 0.5, 0.75, 1 - 1e-6}) {
    INFO("nu = " << f * nu);
    CHECK(brute_growth(lambda, t, f * nu) <= 1e-12);
  }
  CHECK(brute_growth(lambda, t, nu * (1 + 1e-4)) > 1e-12);
}

}  // namespace

TEST_CASE("imaginary-axis stability limits: sqrt(3) for SSPRK3, 2 sqrt(2) for RK4, none for Euler and SSPRK2",
          "[stability]") {
  // reference/fv_1d.md section E: RK3 sqrt(3) = 1.732, RK4 2 sqrt(2) = 2.828.
  CHECK(imaginary_axis_limit(butcher_tableau("ssprk3")) == Approx(std::sqrt(3.0)).margin(1e-6));
  CHECK(imaginary_axis_limit(butcher_tableau("rk4")) == Approx(2 * std::sqrt(2.0)).margin(1e-6));
  // The same through linear_cfl_limit: the centred stencil's symbol -i sin(theta) sweeps [-i, i].
  CHECK(linear_cfl_limit(kCentred2, butcher_tableau("ssprk3")) == Approx(std::sqrt(3.0)).margin(1e-6));
  CHECK(linear_cfl_limit(kCentred2, butcher_tableau("rk4")) == Approx(2 * std::sqrt(2.0)).margin(1e-6));
  // |R(iy)|^2 = 1 + y^2 (Euler), 1 + y^4/4 (SSPRK2): growth for every y > 0, so no positive limit.
  for (double y = 0.01; y <= 3; y += 0.01) {
    CHECK(std::norm(stability_function(butcher_tableau("euler"), Complex(0, y))) - 1 ==
          Approx(y * y).epsilon(1e-6));
    CHECK(std::norm(stability_function(butcher_tableau("ssprk2"), Complex(0, y))) - 1 ==
          Approx(std::pow(y, 4) / 4).epsilon(1e-6));
  }
  CHECK(linear_cfl_limit(kCentred2, butcher_tableau("euler")) == 0.0);
  CHECK(linear_cfl_limit(kCentred2, butcher_tableau("ssprk2")) == 0.0);
}

TEST_CASE("semi-discrete symbols match their closed forms", "[stability]") {
  // Donor's symbol is the circle -1 + e^{-i theta}: -2 at theta = pi.
  const Complex donor_pi = semi_discrete_symbol(linear_counterpart("donor"), kPi);
  CHECK(donor_pi.real() == Approx(-2.0).margin(1e-15));
  CHECK(donor_pi.imag() == Approx(0.0).margin(1e-15));
  for (double th = 0.05; th < 2 * kPi; th += 0.1) {
    CHECK(std::abs(semi_discrete_symbol(linear_counterpart("donor"), th) - donor_symbol(th)) < 1e-14);
    CHECK(std::abs(semi_discrete_symbol(linear_counterpart("plm-mc"), th) - fromm_symbol(th)) < 1e-14);
    CHECK(std::abs(semi_discrete_symbol(linear_counterpart("ppm"), th) - ppm_symbol(th)) < 1e-14);
    CHECK(std::abs(semi_discrete_symbol(linear_counterpart("weno5z"), th) - upwind5_symbol(th)) < 1e-14);
    CHECK(std::abs(semi_discrete_symbol(linear_counterpart("upwind5"), th) - upwind5_symbol(th)) < 1e-14);
  }
  // Order of accuracy: lambda = -i theta + O(theta^{p+1}); upwind-5's leading error is the dissipative
  // -theta^6 / 60 (Taylor expansion of the stencil), PPM's interface value gives a real part of exactly 0.
  const double th = 0.05;
  const Complex e5 = semi_discrete_symbol(linear_counterpart("weno5js"), th) + Complex(0, th);
  CHECK(e5.real() == Approx(-std::pow(th, 6) / 60).epsilon(1e-2));
  CHECK(std::abs(semi_discrete_symbol(linear_counterpart("ppm"), th).real()) < 1e-16);
}

TEST_CASE("donor-cell: nu = 1 with Euler, the real-axis intercept of R with SSPRK3 and RK4", "[stability]") {
  const auto donor = linear_counterpart("donor");
  // |1 + nu(-1 + e^{-i theta})| <= 1 iff nu <= 1 (the classical CFL condition).
  CHECK(linear_cfl_limit(donor, butcher_tableau("euler")) == Approx(1.0).margin(1e-9));
  CHECK(linear_cfl_limit(donor, butcher_tableau("ssprk2")) == Approx(1.0).margin(1e-9));
  // nu (-1 + e^{-i theta}) is the circle of centre -nu and radius nu; it reaches furthest, to -2 nu, at
  // theta = pi, so the limit is x / 2 for the real-axis end x of the stability region: R(x) = -1 for SSPRK3
  // (x = -2.5127), R(x) = 1 for RK4 (x = -2.7853; R_4 > 0 on the real axis). The brute-force scan confirms
  // that no other theta binds first.
  for (const auto& [name, boundary] : {std::pair{"ssprk3", -1.0}, std::pair{"rk4", 1.0}}) {
    INFO(name);
    const auto& t = butcher_tableau(name);
    const double b = boundary;
    const double x = bisect([&](double x) { return stability_function(t, x).real() - b; }, -3.0, -2.0);
    const double nu = linear_cfl_limit(donor, t);
    CHECK(nu == Approx(-x / 2).margin(1e-8));
    check_is_first_instability(donor_symbol, t, nu);
  }
  CHECK(linear_cfl_limit(donor, butcher_tableau("ssprk3")) == Approx(1.2564).margin(1e-4));
  CHECK(linear_cfl_limit(donor, butcher_tableau("rk4")) == Approx(1.3926).margin(1e-4));
}

TEST_CASE("linear WENO5 and unlimited PPM are unstable with forward Euler and SSPRK2", "[stability]") {
  for (const char* scheme : {"weno5js", "weno5z", "ppm", "plm-fromm"}) {
    INFO(scheme);
    CHECK(linear_cfl_limit(linear_counterpart(scheme), butcher_tableau("euler")) == 0.0);
  }
  // Brute force with Euler: growth at a CFL number as small as 0.05 (|R|^2 - 1 ~ nu^2 theta^2 for small
  // theta).
  CHECK(brute_growth(upwind5_symbol, butcher_tableau("euler"), 0.05) > 1e-6);
  CHECK(brute_growth(ppm_symbol, butcher_tableau("euler"), 0.05) > 1e-6);
  // SSPRK2 (Wang & Spiteri 2007, SIAM J. Numer. Anal. 45:1871): |R|^2 - 1 ~ nu^4 theta^4 / 4 - nu theta^6 /
  // 30 for upwind-5, growth at every nu > 0, at theta^2 < 7.5 nu^3, of about nu^10.
  CHECK(linear_cfl_limit(linear_counterpart("weno5z"), butcher_tableau("ssprk2")) == 0.0);
  CHECK(linear_cfl_limit(linear_counterpart("ppm"), butcher_tableau("ssprk2")) == 0.0);
  const auto& ssprk2 = butcher_tableau("ssprk2");
  CHECK(brute_growth(upwind5_symbol, ssprk2, 0.1) > 1e-11);   // about 1e-10 at theta = 0.07
  CHECK(brute_growth(upwind5_symbol, ssprk2, 0.05) < 1e-12);  // about 1e-13: below any sampling tolerance,
                                                              // which is why the theta -> 0 series decides it
  CHECK(brute_growth(ppm_symbol, ssprk2, 0.1) > 1e-6);        // (0.137)^4 / 8 at max |lambda|
}

TEST_CASE("linear WENO5 with SSPRK3 and RK4: about 1.43 and 1.73", "[stability]") {
  // Motamed, Macdonald & Ruuth 2011, J. Sci. Comput. 47:127: linearised WENO5 stable up to about 1.43 with
  // SSPRK3 and 1.73 with RK4; confirmed here by brute force rather than trusted.
  const double rk3 = linear_cfl_limit(linear_counterpart("weno5z"), butcher_tableau("ssprk3"));
  const double rk4 = linear_cfl_limit(linear_counterpart("weno5z"), butcher_tableau("rk4"));
  CHECK(rk3 == Approx(1.43).margin(0.01));
  CHECK(rk4 == Approx(1.73).margin(0.01));
  check_is_first_instability(upwind5_symbol, butcher_tableau("ssprk3"), rk3);
  check_is_first_instability(upwind5_symbol, butcher_tableau("rk4"), rk4);
  CHECK(linear_cfl_limit(linear_counterpart("weno5js"), butcher_tableau("rk4")) == Approx(rk4).margin(1e-12));
}

TEST_CASE("unlimited PPM is non-dissipative: its limits are the imaginary-axis limits over max |lambda|",
          "[stability]") {
  // max of (8 sin th - sin 2 th)/6 is at cos th = 1 - sqrt(6)/2.
  const double c = 1 - std::sqrt(6.0) / 2, s = std::sqrt(1 - c * c);
  const double y_max = (8 * s - 2 * s * c) / 6;  // 1.3722
  CHECK(linear_cfl_limit(linear_counterpart("ppm"), butcher_tableau("ssprk3")) ==
        Approx(std::sqrt(3.0) / y_max).margin(1e-6));
  CHECK(linear_cfl_limit(linear_counterpart("ppm"), butcher_tableau("rk4")) ==
        Approx(2 * std::sqrt(2.0) / y_max).margin(1e-6));
  check_is_first_instability(ppm_symbol, butcher_tableau("rk4"),
                             linear_cfl_limit(linear_counterpart("ppm"), butcher_tableau("rk4")));
}

TEST_CASE(
    "Fromm's scheme: unstable with Euler, nu = 1 with SSPRK2 (lambda(pi) = -2 meets R_2's interval [-2, 0])",
    "[stability]") {
  const auto fromm = linear_counterpart("plm-fromm");
  const double nu = linear_cfl_limit(fromm, butcher_tableau("ssprk2"));
  CHECK(nu == Approx(1.0).margin(1e-8));
  check_is_first_instability(fromm_symbol, butcher_tableau("ssprk2"), nu);
  for (const char* integrator : {"ssprk3", "rk4"}) {
    INFO(integrator);
    const auto& t = butcher_tableau(integrator);
    check_is_first_instability(fromm_symbol, t, linear_cfl_limit(fromm, t));
  }
}

TEST_CASE("TVD bounds of the limited schemes: c_SSP / (1 + phi_max / 2)", "[stability]") {
  // Harten 1983 with 0 <= phi(r), phi(r)/r <= phi_max (Sweby 1984); SSP: Gottlieb, Shu & Tadmor 2001.
  const auto& euler = butcher_tableau("euler");
  const auto& ssprk2 = butcher_tableau("ssprk2");
  CHECK(tvd_cfl_limit("plm-minmod", euler) == Approx(2.0 / 3).margin(1e-15));
  CHECK(tvd_cfl_limit("plm-mc", ssprk2) == Approx(0.5).margin(1e-15));
  CHECK(tvd_cfl_limit("plm-superbee", butcher_tableau("ssprk3")) == Approx(0.5).margin(1e-15));
  CHECK(tvd_cfl_limit("donor", ssprk2) == Approx(1.0).margin(1e-15));
  CHECK(tvd_cfl_limit("plm-mc", butcher_tableau("rk4")) == 0.0);  // RK4 is not SSP
  CHECK(tvd_cfl_limit("weno5z", butcher_tableau("ssprk3")) == 0.0);
  CHECK(tvd_cfl_limit("plm-fromm", euler) == 0.0);
  // max_stable_cfl: with Euler the PLM limit is the TVD one (Fromm, their linear counterpart, is unstable).
  CHECK(max_stable_cfl("plm-minmod", euler) == Approx(2.0 / 3).margin(1e-15));
  CHECK(max_stable_cfl("plm-vanleer", euler) == Approx(0.5).margin(1e-15));
  CHECK(max_stable_cfl("plm-mc", ssprk2) >= 0.5);
  CHECK(max_stable_cfl("plm-mc", ssprk2) == Approx(1.0).margin(1e-8));  // Fromm + SSPRK2 above
  CHECK(max_stable_cfl("weno5z", euler) == 0.0);
}

TEST_CASE("unknown scheme names are rejected with the list of known ones", "[stability]") {
  CHECK_THROWS_AS(linear_counterpart("lax-wendroff"), std::invalid_argument);
  CHECK_THROWS_WITH(linear_counterpart("weno7"), Catch::Contains("weno5z") && Catch::Contains("donor"));
  CHECK_THROWS_AS(tvd_cfl_limit("weno7", butcher_tableau("ssprk3")), std::invalid_argument);
  CHECK_THROWS_AS(max_stable_cfl("", butcher_tableau("rk4")), std::invalid_argument);
}

TEST_CASE("Each scheme's linear face stencil is the derivative of its reconstruction at linear data",
          "[stability]") {
  // Face between cells -1 and 0 of q_j = 0.3 + j, seen from cell i = -1; central differences in each q_{i+k}
  // (at the kinks of minmod and superbee at r = 1 they give the mean of the one-sided derivatives).
  const double eps = 1e-6;
  for (const auto& name : masslab::fv::scheme_names()) {
    INFO(name);
    const auto& s = masslab::fv::scheme_info(name);
    const auto& st = s.linear_face;
    for (int k = -2; k <= 2; ++k) {
      auto face = [&](double dq) {
        double q[7];
        for (int j = 0; j < 7; ++j) q[j] = 0.3 + (j - 3);
        q[3 - 1 + k] += dq;  // q[3] is cell 0, so cell i + k = k - 1
        double flux = 0;
        s.fluxes(q + 3, 1, 1, nullptr, 1.0, &flux);
        return flux;
      };
      const double derivative = (face(eps) - face(-eps)) / (2 * eps);
      const int w = k - st.first;
      const double weight = w >= 0 && w < static_cast<int>(st.weights.size()) ? st.weights[w] : 0.0;
      INFO("cell i" << (k < 0 ? "" : "+") << k);
      CHECK(derivative == Approx(weight).margin(1e-8));
    }
  }
}

TEST_CASE("Fallback stencils are what the reconstruction returns at an extremum and bind PPM with RK4",
          "[stability]") {
  // A local maximum at cell i = -1 whose curvatures disagree: q_{i-2..i+2} = 0.1, 0.5, 1, 0.3, 0.2.
  double q[7] = {0.0, 0.1, 0.5, 1.0, 0.3, 0.2, 0.0};
  for (const auto& name : masslab::fv::scheme_names()) {
    const auto& s = masslab::fv::scheme_info(name);
    if (s.fallback_faces.empty()) continue;
    INFO(name);
    REQUIRE(s.fallback_faces.size() == 1);
    const auto& f = s.fallback_faces.front();
    double expected = 0;  // the fallback stencil applied to the same data
    for (std::size_t k = 0; k < f.weights.size(); ++k)
      expected += f.weights[k] * q[3 + f.first + static_cast<int>(k)];
    double flux = 0;
    s.fluxes(q + 4, 1, 1, nullptr, 1.0, &flux);
    CHECK(flux == expected);
  }
  const auto& rk4 = butcher_tableau("rk4");
  const double donor = linear_cfl_limit(linear_counterpart("donor"), rk4);
  CHECK(linear_cfl_limit(linear_counterpart("ppm"), rk4) > 2.0);
  CHECK(scheme_linear_cfl_limit("ppm", rk4) == donor);
  CHECK(max_stable_cfl("ppm", rk4) == Approx(1.3926).margin(1e-4));
  // Where the linear counterpart binds, the fallback changes nothing: PLM-MC with SSPRK3 keeps
  // Fromm's 1.1758.
  CHECK(scheme_linear_cfl_limit("plm-mc", butcher_tableau("ssprk3")) ==
        linear_cfl_limit(linear_counterpart("plm-fromm"), butcher_tableau("ssprk3")));
}

TEST_CASE("cfl_limits gives each limit of a scheme as the functions above do, bit for bit", "[stability]") {
  for (const char* scheme : {"donor", "plm-mc", "ppm", "weno5z"})
    for (const char* integrator : {"euler", "ssprk3", "rk4"}) {
      INFO(scheme << " with " << integrator);
      const auto& t = butcher_tableau(integrator);
      const auto& info = masslab::fv::scheme_info(scheme);
      const CflLimits l = cfl_limits(scheme, t);
      const double linear = linear_cfl_limit(info.linear_face, t);
      double with_fallbacks = linear;
      for (const auto& f : info.fallback_faces) with_fallbacks = std::min(with_fallbacks, linear_cfl_limit(f, t));
      CHECK(l.linear == linear);
      CHECK(l.scheme_linear == with_fallbacks);
      CHECK(l.tvd == tvd_cfl_limit(scheme, t));
      CHECK(l.max_stable == std::max(with_fallbacks, l.tvd));
    }
}
