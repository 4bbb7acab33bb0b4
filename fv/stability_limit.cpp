// Linear CFL limits: max_theta |R(nu lambda(theta))| against nu, bracketed by a scan, located by GSL's Brent
// solver; theta -> 0 from the Taylor series of |R(nu lambda(theta))|^2. TVD bounds: Harten's lemma (Harten
// 1983, JCP 49:357) and the SSP property (Gottlieb, Shu & Tadmor 2001, SIAM Rev. 43:89).
#include "fv/stability_limit.hpp"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_roots.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <stdexcept>

#include "fv/scheme.hpp"

namespace masslab::fv {
namespace {

using Complex = std::complex<double>;

constexpr int kThetaSamples = 2048;     // on [0, 2 pi); the half [0, pi] is evaluated
constexpr int kSmallThetaSamples = 48;  // log-spaced in [1e-4, grid spacing)
constexpr int kSeriesOrder = 24;        // Taylor terms in theta for the theta -> 0 limit
// A Taylor coefficient smaller than this fraction of the sum of the magnitudes of its contributions is a
// cancellation (zero in exact arithmetic: consistency, symmetry), not a sign.
constexpr double kSeriesCancellation = 1e-9;

bool is_explicit(const core::ButcherTableau& t) {
  for (int i = 0; i < t.a.rows(); ++i)
    for (int j = i; j < t.a.cols(); ++j)
      if (t.a(i, j) != 0.0) return false;
  return true;
}

// Taylor coefficients r_k of R(z) = 1 + z b^T (I - zA)^{-1} 1 = sum_k r_k z^k: r_0 = 1, r_k = b^T A^{k-1} 1.
// For an explicit tableau A is nilpotent and the sum stops at k = stages: R is this polynomial exactly.
std::vector<double> stability_polynomial(const core::ButcherTableau& t, int terms) {
  std::vector<double> r(terms + 1, 0.0);
  r[0] = 1.0;
  Eigen::VectorXd v = Eigen::VectorXd::Ones(t.stages());
  for (int k = 1; k <= terms; ++k) {
    r[k] = t.b.dot(v);
    v = t.a * v;
  }
  return r;
}

// Truncated product of two power series in theta.
template <class T>
std::vector<T> series_product(const std::vector<T>& x, const std::vector<T>& y) {
  std::vector<T> p(x.size(), T(0));
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t j = 0; i + j < x.size(); ++j) p[i + j] += x[i] * y[j];
  return p;
}

// Everything one linear_cfl_limit call needs, built once per call; evaluated as a function of nu.
class AmplificationScan {
 public:
  AmplificationScan(const LinearFaceStencil& stencil, const core::ButcherTableau& tableau)
      : stencil_(stencil), tableau_(tableau), explicit_(is_explicit(tableau)) {
    if (stencil.weights.empty()) throw std::invalid_argument("linear_cfl_limit: empty face stencil");
    r_ = stability_polynomial(tableau, std::max(tableau.stages(), kSeriesOrder));
    if (explicit_) {
      degree_ = 0;
      for (int k = 0; k <= tableau.stages(); ++k)
        if (r_[k] != 0.0) degree_ = k;
    }
    const double dtheta = 2 * std::numbers::pi / kThetaSamples;
    for (int k = 0; k < kSmallThetaSamples; ++k)
      theta_.push_back(1e-4 * std::pow(dtheta / 1e-4, static_cast<double>(k) / kSmallThetaSamples));
    for (int k = 0; k <= kThetaSamples / 2; ++k) theta_.push_back(k * dtheta);
    std::sort(theta_.begin(), theta_.end());
    for (double th : theta_) {
      const Complex lambda = semi_discrete_symbol(stencil, th);
      lambda_re_.push_back(lambda.real());
      lambda_im_.push_back(lambda.imag());
      max_abs_lambda_ = std::max(max_abs_lambda_, std::abs(lambda));
    }
    build_series(stencil);
  }

  double max_abs_lambda() const { return max_abs_lambda_; }
  bool is_explicit_tableau() const { return explicit_; }
  const std::vector<double>& polynomial() const { return r_; }
  int degree() const { return degree_; }

  double amplification(Complex z) const { return std::sqrt(amplification_squared(z.real(), z.imag())); }

  // |R(x + i y)|^2: Horner's rule in real arithmetic (no complex library calls, so the theta loop vectorises).
  double amplification_squared(double x, double y) const {
    if (!explicit_) return std::norm(core::stability_function(tableau_, Complex(x, y)));
    double pr = r_[degree_], pi = 0;
    for (int k = degree_ - 1; k >= 0; --k) {
      const double qr = pr * x - pi * y + r_[k];
      pi = pr * y + pi * x;
      pr = qr;
    }
    return pr * pr + pi * pi;
  }

  // |R(nu lambda(theta_k))|^2 at every sample. For an explicit tableau each Horner step runs over all samples
  // (loops that vectorise; one loop over the degree inside did not), every sample with the operations of
  // amplification_squared in their order: the same bits.
  std::vector<double> sampled_amplification_squared(double nu) const {
    const std::size_t n = theta_.size();
    std::vector<double> squared(n);
    if (!explicit_) {
      for (std::size_t k = 0; k < n; ++k) squared[k] = amplification_squared(nu * lambda_re_[k], nu * lambda_im_[k]);
      return squared;
    }
    std::vector<double> pr(n, r_[degree_]), pi(n, 0.0);
    for (int d = degree_ - 1; d >= 0; --d) {
      const double rd = r_[d];
      for (std::size_t k = 0; k < n; ++k) {
        const double x = nu * lambda_re_[k], y = nu * lambda_im_[k];
        const double qr = pr[k] * x - pi[k] * y + rd;
        pi[k] = pr[k] * y + pi[k] * x;
        pr[k] = qr;
      }
    }
    for (std::size_t k = 0; k < n; ++k) squared[k] = pr[k] * pr[k] + pi[k] * pi[k];
    return squared;
  }

  // max_theta |R(nu lambda(theta))| - 1, with +1 (a plain "unstable") when the theta -> 0 limit grows.
  double excess(double nu) const {
    if (grows_as_theta_to_zero(nu)) return 1.0;
    // |R|^2 at every sample, then the largest: one square root, not one per sample.
    const std::vector<double> squared = sampled_amplification_squared(nu);
    const auto worst = static_cast<std::size_t>(std::max_element(squared.begin(), squared.end()) - squared.begin());
    const double worst_value = std::sqrt(squared[worst]);
    // Golden-section search for the maximum between the neighbours of the worst sample.
    auto at = [&](double th) { return amplification(nu * semi_discrete_symbol(stencil_, th)); };
    double lo = theta_[worst == 0 ? 0 : worst - 1];
    double hi = theta_[std::min(worst + 1, theta_.size() - 1)];
    const double g = (std::sqrt(5.0) - 1) / 2;
    double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
    double f1 = at(x1), f2 = at(x2);
    for (int it = 0; it < 60 && hi - lo > 1e-14; ++it) {
      if (f1 > f2) {
        hi = x2, x2 = x1, f2 = f1;
        x1 = hi - g * (hi - lo), f1 = at(x1);
      } else {
        lo = x1, x1 = x2, f1 = f2;
        x2 = lo + g * (hi - lo), f2 = at(x2);
      }
    }
    return std::max({worst_value, f1, f2}) - 1.0;
  }

  // The sign of the leading Taylor coefficient of |R(nu lambda(theta))|^2 - 1 in theta (an even function):
  // growth that no finite sample or tolerance can see, e.g. SSPRK2 with linear WENO5, |R|^2 - 1 ~ nu^4
  // theta^4 / 4.
  bool grows_as_theta_to_zero(double nu) const {
    for (int m = 1; m <= kSeriesOrder; ++m) {
      double c = 0, scale = 0, nu_p = 1;
      for (std::size_t p = 0; p < gamma_[m].size(); ++p, nu_p *= nu) {
        c += gamma_[m][p] * nu_p;
        scale += std::abs(gamma_[m][p]) * nu_p;
      }
      if (scale > 0 && std::abs(c) > 1e-12 * scale) return c > 0;  // else zero, or nu sits on a root of c_m
    }
    return false;  // neutral to this order (e.g. donor with Euler at nu = 1, |R| = 1 for every theta)
  }

 private:
  // |R(nu lambda(theta))|^2 = sum_{m,p} gamma_[m][p] theta^m nu^p, with
  //   gamma_{m,p} = sum_{k + k' = p} r_k r_k' sum_{a + b = m} Re([lambda^k]_a conj([lambda^k']_b)),
  // [lambda^k]_a the theta^a coefficient of lambda^k. Splitting by the power of nu keeps each coefficient a
  // sum of terms of one scale, so an exact cancellation (consistency, a symmetric stencil's zero real part)
  // is told from a true value at every nu: coefficients below kSeriesCancellation times their terms'
  // magnitudes are zeroed.
  void build_series(const LinearFaceStencil& stencil) {
    const int n = kSeriesOrder;
    // lambda(theta) = -sum_k w_k (e^{i j theta} - e^{i (j-1) theta}), j = first + k.
    std::vector<Complex> lambda(n + 1, Complex(0));
    std::vector<double> lambda_scale(n + 1, 0.0);
    for (int a = 1; a <= n; ++a) {
      const Complex i_a = std::pow(Complex(0, 1), a);
      const double factorial = std::tgamma(a + 1.0);
      for (std::size_t k = 0; k < stencil.weights.size(); ++k) {
        const double j = stencil.first + static_cast<double>(k);
        const double diff = std::pow(j, a) - std::pow(j - 1, a);
        lambda[a] -= stencil.weights[k] * i_a * diff / factorial;
        lambda_scale[a] += std::abs(stencil.weights[k] * diff) / factorial;
      }
    }
    // lambda has no constant term, so lambda^k starts at theta^k: powers above n do not reach theta^n.
    const int kmax = explicit_ ? std::min(degree_, n) : n;
    std::vector<std::vector<Complex>> power(kmax + 1, std::vector<Complex>(n + 1, Complex(0)));
    std::vector<std::vector<double>> power_scale(kmax + 1, std::vector<double>(n + 1, 0.0));
    power[0][0] = 1.0, power_scale[0][0] = 1.0;
    for (int k = 1; k <= kmax; ++k) {
      power[k] = series_product(power[k - 1], lambda);
      power_scale[k] = series_product(power_scale[k - 1], lambda_scale);
    }
    gamma_.assign(n + 1, std::vector<double>(2 * kmax + 1, 0.0));
    std::vector<std::vector<double>> scale(n + 1, std::vector<double>(2 * kmax + 1, 0.0));
    for (int k = 0; k <= kmax; ++k)
      for (int kk = 0; kk <= kmax; ++kk) {
        const double rr = r_[k] * r_[kk];
        if (rr == 0) continue;
        for (int a = 0; a <= n; ++a)
          for (int b = 0; a + b <= n; ++b) {
            gamma_[a + b][k + kk] += rr * (power[k][a] * std::conj(power[kk][b])).real();
            scale[a + b][k + kk] += std::abs(rr) * power_scale[k][a] * power_scale[kk][b];
          }
      }
    for (int m = 0; m <= n; ++m)
      for (int p = 0; p <= 2 * kmax; ++p)
        if (std::abs(gamma_[m][p]) <= kSeriesCancellation * scale[m][p]) gamma_[m][p] = 0;
  }

  const LinearFaceStencil& stencil_;
  const core::ButcherTableau& tableau_;
  bool explicit_;
  std::vector<double> r_;
  int degree_ = 0;
  std::vector<double> theta_;
  std::vector<double> lambda_re_, lambda_im_;  // lambda(theta_k), split for the vectorised loop
  double max_abs_lambda_ = 0;
  std::vector<std::vector<double>> gamma_;  // [theta power][nu power]
};

double excess_minus_tolerance(double nu, void* params) {
  return static_cast<const AmplificationScan*>(params)->excess(nu) - kStabilityTolerance;
}

// Beyond this |z| no explicit method is stable: Cauchy's bound on the roots of R(z) = e^{i phi},
// |z| <= 1 + max(|1 - e^{i phi}|, |r_1|, ..., |r_{p-1}|) / |r_p|, p the degree.
double explicit_stability_radius(const AmplificationScan& scan) {
  const auto& r = scan.polynomial();
  const int p = scan.degree();
  double m = 2.0;
  for (int k = 1; k < p; ++k) m = std::max(m, std::abs(r[k]));
  return 1.0 + m / std::abs(r[p]);
}

}  // namespace

std::vector<std::string> stability_scheme_names() {
  return scheme_names();
}

LinearFaceStencil linear_counterpart(const std::string& scheme) {
  return scheme_info(scheme).linear_face;
}

Complex semi_discrete_symbol(const LinearFaceStencil& stencil, double theta) {
  Complex face(0);
  for (std::size_t k = 0; k < stencil.weights.size(); ++k)
    face += stencil.weights[k] * std::polar(1.0, (stencil.first + static_cast<double>(k)) * theta);
  return -(1.0 - std::polar(1.0, -theta)) * face;
}

double linear_cfl_limit(const LinearFaceStencil& stencil, const core::ButcherTableau& tableau) {
  const AmplificationScan scan(stencil, tableau);
  if (scan.max_abs_lambda() == 0) return std::numeric_limits<double>::infinity();  // dq/dt = 0
  if (scan.is_explicit_tableau() && scan.degree() == 0) return 0.0;                // R = 1, inconsistent
  const double nu_cap =
      (scan.is_explicit_tableau() ? explicit_stability_radius(scan) : 1e6) / scan.max_abs_lambda();
  double stable = 0, unstable = kMinScannedCfl;
  while (scan.excess(unstable) <= kStabilityTolerance) {
    stable = unstable;
    if (stable >= nu_cap) return std::numeric_limits<double>::infinity();
    unstable = std::min(stable + kMinScannedCfl * std::max(1.0, stable), nu_cap);  // 1% steps above 1
  }
  if (stable == 0) return 0.0;  // unstable at the first CFL number scanned

  gsl_function f{&excess_minus_tolerance, const_cast<AmplificationScan*>(&scan)};
  std::unique_ptr<gsl_root_fsolver, decltype(&gsl_root_fsolver_free)> solver(
      gsl_root_fsolver_alloc(gsl_root_fsolver_brent), &gsl_root_fsolver_free);
  if (!solver) throw std::bad_alloc();
  gsl_root_fsolver_set(solver.get(), &f, stable, unstable);  // g(stable) <= 0 < g(unstable): a valid bracket
  for (int it = 0; it < 200; ++it) {
    gsl_root_fsolver_iterate(solver.get());
    const double lo = gsl_root_fsolver_x_lower(solver.get()), hi = gsl_root_fsolver_x_upper(solver.get());
    if (gsl_root_test_interval(lo, hi, 1e-14, 1e-13) == GSL_SUCCESS) break;
  }
  return gsl_root_fsolver_root(solver.get());
}

// Harten's lemma (Harten 1983; LeVeque 2002, Finite Volume Methods for Hyperbolic Problems, ch. 6): forward
// Euler written as q_i^{n+1} = q_i - C_{i-1/2} (q_i - q_{i-1}) is TVD when 0 <= C_{i-1/2} <= 1. With the
// limited face value q_{i+1/2} = q_i + phi(r_i) (q_i - q_{i-1}) / 2, r_i = (q_{i+1} - q_i) / (q_i - q_{i-1}),
//   C_{i-1/2} = nu (1 + phi(r_i) / 2 - phi(r_{i-1}) / (2 r_{i-1})).
// Every limiter here has 0 <= phi(r) <= phi_max and 0 <= phi(r) / r <= phi_max (Sweby 1984, SIAM J. Numer.
// Anal. 21:995: phi_max = 1 for minmod, 2 for MC, van Leer and superbee), so C lies in [nu (1 - phi_max/2),
// nu (1 + phi_max/2)]: TVD for phi_max <= 2 and nu <= 1 / (1 + phi_max / 2). An SSP Runge-Kutta method is a
// convex combination of Euler steps and keeps the property up to c_SSP times that step (Gottlieb, Shu &
// Tadmor 2001). Donor (phi = 0) gives nu <= 1.
double tvd_cfl_limit(const std::string& scheme, const core::ButcherTableau& tableau) {
  const auto phi_max = scheme_info(scheme).tvd_phi_max;
  if (!phi_max) return 0.0;  // not TVD: unlimited, or limited towards accuracy rather than total variation
  if (tableau.ssp_coefficient <= 0) return 0.0;
  return tableau.ssp_coefficient / (1 + *phi_max / 2);
}

CflLimits cfl_limits(const std::string& scheme, const core::ButcherTableau& tableau) {
  const SchemeInfo& info = scheme_info(scheme);
  CflLimits l;
  l.linear = linear_cfl_limit(info.linear_face, tableau);
  l.scheme_linear = l.linear;
  for (const auto& f : info.fallback_faces) l.scheme_linear = std::min(l.scheme_linear, linear_cfl_limit(f, tableau));
  l.tvd = tvd_cfl_limit(scheme, tableau);
  l.max_stable = std::max(l.scheme_linear, l.tvd);
  return l;
}

double scheme_linear_cfl_limit(const std::string& scheme, const core::ButcherTableau& tableau) {
  return cfl_limits(scheme, tableau).scheme_linear;
}

double max_stable_cfl(const std::string& scheme, const core::ButcherTableau& tableau) {
  return cfl_limits(scheme, tableau).max_stable;
}

}  // namespace masslab::fv
