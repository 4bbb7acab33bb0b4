// Kernel integrals and moments with GSL QAG / QAGP (break points at the polynomial knots), h = 1.
#include "sph/kernel_properties.hpp"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_integration.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

namespace masslab::sph {
namespace {

constexpr double kTolerance = 1e-14;

class Integrator {
 public:
  Integrator() : ws_(gsl_integration_workspace_alloc(kLimit), &gsl_integration_workspace_free) {}
  // Integral of f over [a, b] with break points inside (QAGP), to kTolerance absolute and relative.
  double operator()(const std::function<double(double)>& f, double a, double b, std::vector<double> breaks = {}) {
    std::vector<double> pts{a};
    for (double p : breaks)
      if (p > a && p < b) pts.push_back(p);
    pts.push_back(b);
    gsl_function g;
    g.function = [](double x, void* p) { return (*static_cast<const std::function<double(double)>*>(p))(x); };
    g.params = const_cast<std::function<double(double)>*>(&f);
    double result = 0, error = 0;
    gsl_error_handler_t* old = gsl_set_error_handler_off();
    const int status = gsl_integration_qagp(&g, pts.data(), pts.size(), kTolerance, kTolerance, kLimit, ws_.get(),
                                            &result, &error);
    gsl_set_error_handler(old);
    // Round-off limits at this tolerance are expected: the result is then as good as doubles allow.
    if (status != GSL_SUCCESS && status != GSL_EROUND)
      throw std::runtime_error(std::string("kernel quadrature failed: ") + gsl_strerror(status));
    return result;
  }

 private:
  static constexpr std::size_t kLimit = 1000;
  std::unique_ptr<gsl_integration_workspace, decltype(&gsl_integration_workspace_free)> ws_;
};

template <class S, int D>
KernelProperties properties() {
  using K = Kernel<S, D>;
  constexpr double s = S::kSupport;
  constexpr double kPi = std::numbers::pi;
  const double surface = D == 1 ? 2.0 : D == 2 ? 2.0 * kPi : 4.0 * kPi;
  std::vector<double> knots;
  for (int k = 1; k < static_cast<int>(s); ++k) knots.push_back(k);
  Integrator outer, inner;
  auto radial = [&](int power) {
    return outer([&](double q) { return K::w(q, 1.0) * surface * std::pow(q, D - 1 + power); }, 0.0, s, knots);
  };
  KernelProperties p;
  p.kernel = S::kKind;
  p.dim = D;
  p.support = s;
  p.integral = radial(0);
  p.second_moment = radial(2) / D;
  // Marginal along x_1: w1(x) = integral of W over the transverse (D-1)-space, by its radial measure.
  auto marginal = [&](double x) {
    if constexpr (D == 1) {
      return K::w(std::abs(x), 1.0);
    } else {
      const double top2 = s * s - x * x;
      if (top2 <= 0) return 0.0;
      std::vector<double> breaks;
      for (int k = 1; k < static_cast<int>(s); ++k)
        if (k > std::abs(x)) breaks.push_back(std::sqrt(k * k - x * x));
      const double transverse = D == 2 ? 2.0 : 2.0 * kPi;
      return transverse * inner(
                              [&](double t) {
                                const double r = std::sqrt(x * x + t * t);
                                return K::w(r, 1.0) * (D == 3 ? t : 1.0);
                              },
                              0.0, std::sqrt(top2), breaks);
    }
  };
  std::vector<double> axis_knots{0.0};
  for (int k = 1; k < static_cast<int>(s); ++k) {
    axis_knots.push_back(k);
    axis_knots.push_back(-k);
  }
  std::sort(axis_knots.begin(), axis_knots.end());
  p.marginal_integral = outer(marginal, -s, s, axis_knots);
  p.first_moment = outer([&](double x) { return x * marginal(x); }, -s, s, axis_knots);

  std::mt19937_64 engine(20120723);
  std::uniform_real_distribution<double> inside(-s, s), direction(-1.0, 1.0), beyond(s, 2 * s);
  const double w0 = K::w(0.0, 1.0);
  for (int k = 0; k < 2000; ++k) {
    Vec<D> x;
    for (int a = 0; a < D; ++a) x[a] = inside(engine) / std::sqrt(static_cast<double>(D));
    const double e = std::abs(K::w(x.norm(), 1.0) - K::w((-x).norm(), 1.0)) +
                     (K::grad_w(x, 1.0) + K::grad_w(-x, 1.0)).norm();
    p.symmetry_error = std::max(p.symmetry_error, e / w0);
    Vec<D> dir;
    for (int a = 0; a < D; ++a) dir[a] = direction(engine);
    if (dir.norm() == 0) continue;
    const Vec<D> out = beyond(engine) * dir.normalized();
    p.outside_max = std::max(p.outside_max, (std::abs(K::w(out.norm(), 1.0)) + K::grad_w(out, 1.0).norm()) / w0);
  }
  p.outside_max = std::max(p.outside_max, (std::abs(K::w(s, 1.0)) + std::abs(K::dw_dr(s, 1.0))) / w0);
  if constexpr (S::kKind == KernelKind::kGaussian) p.truncation_loss = S::template lost_mass<D>();
  return p;
}

}  // namespace

template <int D>
KernelProperties kernel_properties(KernelKind kernel) {
  return with_kernel(kernel, [](auto s) { return properties<decltype(s), D>(); });
}

template KernelProperties kernel_properties<1>(KernelKind);
template KernelProperties kernel_properties<2>(KernelKind);
template KernelProperties kernel_properties<3>(KernelKind);

}  // namespace masslab::sph
