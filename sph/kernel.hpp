// SPH smoothing kernels W(r, h) = sigma_D h^-D f(q), q = r / h, one shape function per kernel for D = 1, 2, 3:
// cubic M4 (Monaghan 1992, ARAA 30:543), quintic M6 (Morris 1996), Wendland C2/C4/C6 (Wendland 1995; the 1D
// polynomials in 1D), truncated Gaussian. Constants and supports: ../shared/reference/sph.md.
#pragma once

#include <array>
#include <cmath>
#include <numbers>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/vec.hpp"

namespace masslab::sph {

using core::Vec;

enum class KernelKind { kCubic, kQuintic, kWendlandC2, kWendlandC4, kWendlandC6, kGaussian };

namespace detail {
constexpr double kPi = std::numbers::pi;
constexpr double pow_int(double x, int n) {
  double p = 1.0;
  for (int k = 0; k < n; ++k) p *= x;
  return p;
}
constexpr double positive_part(double x) { return x > 0.0 ? x : 0.0; }
// (base)^n for base > 0, else 0: the "terms with a negative base dropped" of the B-splines.
constexpr double positive_part_pow(double base, int n) { return pow_int(positive_part(base), n); }
}  // namespace detail

// Each shape: kSupport (in units of h), sigma<D>() so that W integrates to 1, f<D>(q) and its derivative
// df<D>(q) = d f / d q. Outside the support both are exactly 0.
struct CubicM4 {
  static constexpr KernelKind kKind = KernelKind::kCubic;
  static constexpr const char* kName = "cubic";
  static constexpr double kSupport = 2.0;
  template <int D>
  static constexpr double sigma() {
    return D == 1 ? 2.0 / 3.0 : D == 2 ? 10.0 / (7.0 * detail::kPi) : 1.0 / detail::kPi;
  }
  // Written as 1/4 (2-q)_+^3 - (1-q)_+^3 (= 1 - 3/2 q^2 + 3/4 q^3 on q < 1): branch-free, so pair loops vectorise.
  template <int D>
  static double f(double q) {
    const double a = detail::positive_part(2.0 - q), b = detail::positive_part(1.0 - q);
    return 0.25 * a * a * a - b * b * b;
  }
  template <int D>
  static double df(double q) {
    const double a = detail::positive_part(2.0 - q), b = detail::positive_part(1.0 - q);
    return -0.75 * a * a + 3.0 * b * b;
  }
};

struct QuinticM6 {
  static constexpr KernelKind kKind = KernelKind::kQuintic;
  static constexpr const char* kName = "quintic";
  static constexpr double kSupport = 3.0;
  // The 3D constant is 1/(120 pi); the 3/(359 pi) still found in the literature is wrong (DESIGN.md section 10).
  template <int D>
  static constexpr double sigma() {
    return D == 1 ? 1.0 / 120.0 : D == 2 ? 7.0 / (478.0 * detail::kPi) : 1.0 / (120.0 * detail::kPi);
  }
  template <int D>
  static double f(double q) {
    using detail::positive_part_pow;
    return positive_part_pow(3.0 - q, 5) - 6.0 * positive_part_pow(2.0 - q, 5) + 15.0 * positive_part_pow(1.0 - q, 5);
  }
  template <int D>
  static double df(double q) {
    using detail::positive_part_pow;
    return -5.0 * positive_part_pow(3.0 - q, 4) + 30.0 * positive_part_pow(2.0 - q, 4) -
           75.0 * positive_part_pow(1.0 - q, 4);
  }
};

// Wendland functions in the variable t = (1 - q/2)_+ (zero from q = 2 on). 1D: (t^3 (3/2 q + 1), t^5 (2 q^2 + 5/2 q + 1),
// t^7 (21/8 q^3 + 19/4 q^2 + 7/2 q + 1)); 2D/3D: (t^4 (2q + 1), t^6 (35/12 q^2 + 3q + 1),
// t^8 (4 q^3 + 25/4 q^2 + 4q + 1)). Derivatives differentiated by hand, checked against differences in the tests.
struct WendlandC2 {
  static constexpr KernelKind kKind = KernelKind::kWendlandC2;
  static constexpr const char* kName = "wendland-c2";
  static constexpr double kSupport = 2.0;
  static constexpr bool kWendland = true;
  template <int D>
  static constexpr double sigma() {
    return D == 1 ? 5.0 / 8.0 : D == 2 ? 7.0 / (4.0 * detail::kPi) : 21.0 / (16.0 * detail::kPi);
  }
  template <int D>
  static double f(double q) {
    const double t = detail::positive_part(1.0 - 0.5 * q);
    if constexpr (D == 1) return t * t * t * (1.5 * q + 1.0);
    else return detail::pow_int(t, 4) * (2.0 * q + 1.0);
  }
  template <int D>
  static double df(double q) {
    const double t = detail::positive_part(1.0 - 0.5 * q);
    if constexpr (D == 1) return -3.0 * q * t * t;
    else return -5.0 * q * t * t * t;
  }
};

struct WendlandC4 {
  static constexpr KernelKind kKind = KernelKind::kWendlandC4;
  static constexpr const char* kName = "wendland-c4";
  static constexpr double kSupport = 2.0;
  static constexpr bool kWendland = true;
  template <int D>
  static constexpr double sigma() {
    return D == 1 ? 3.0 / 4.0 : D == 2 ? 9.0 / (4.0 * detail::kPi) : 495.0 / (256.0 * detail::kPi);
  }
  template <int D>
  static double f(double q) {
    const double t = detail::positive_part(1.0 - 0.5 * q);
    if constexpr (D == 1) return detail::pow_int(t, 5) * (2.0 * q * q + 2.5 * q + 1.0);
    else return detail::pow_int(t, 6) * (35.0 / 12.0 * q * q + 3.0 * q + 1.0);
  }
  template <int D>
  static double df(double q) {
    const double t = detail::positive_part(1.0 - 0.5 * q);
    if constexpr (D == 1) return -3.5 * q * detail::pow_int(t, 4) * (1.0 + 2.0 * q);
    else return -14.0 / 3.0 * q * detail::pow_int(t, 5) * (1.0 + 2.5 * q);
  }
};

struct WendlandC6 {
  static constexpr KernelKind kKind = KernelKind::kWendlandC6;
  static constexpr const char* kName = "wendland-c6";
  static constexpr double kSupport = 2.0;
  static constexpr bool kWendland = true;
  template <int D>
  static constexpr double sigma() {
    return D == 1 ? 55.0 / 64.0 : D == 2 ? 39.0 / (14.0 * detail::kPi) : 1365.0 / (512.0 * detail::kPi);
  }
  template <int D>
  static double f(double q) {
    const double t = detail::positive_part(1.0 - 0.5 * q);
    if constexpr (D == 1) return detail::pow_int(t, 7) * (((21.0 / 8.0 * q + 19.0 / 4.0) * q + 3.5) * q + 1.0);
    else return detail::pow_int(t, 8) * (((4.0 * q + 25.0 / 4.0) * q + 4.0) * q + 1.0);
  }
  template <int D>
  static double df(double q) {
    const double t = detail::positive_part(1.0 - 0.5 * q);
    if constexpr (D == 1) return -4.5 * q * detail::pow_int(t, 6) * ((35.0 / 12.0 * q + 3.0) * q + 1.0);
    else return -5.5 * q * detail::pow_int(t, 7) * ((4.0 * q + 3.5) * q + 1.0);
  }
};

// exp(-q^2) cut at q = 3. The cut loses erfc(3) (1D), e^-9 (2D), erfc(3) + 6 e^-9 / sqrt(pi) (3D) of the mass
// (reference/sph.md); sigma is renormalised by 1 / (1 - loss) so the kernel integrates to 1 like the others.
// W jumps by sigma e^-9 h^-D at the cut.
struct TruncatedGaussian {
  static constexpr KernelKind kKind = KernelKind::kGaussian;
  static constexpr const char* kName = "gaussian";
  static constexpr double kSupport = 3.0;
  static constexpr double kErfc3 = 2.2090496998585441e-05;     // erfc(3)
  static constexpr double kExpMinus9 = 1.2340980408667956e-04;  // e^-9
  template <int D>
  static constexpr double lost_mass() {
    return D == 1 ? kErfc3 : D == 2 ? kExpMinus9 : kErfc3 + 6.0 * std::numbers::inv_sqrtpi * kExpMinus9;
  }
  template <int D>
  static constexpr double untruncated_sigma() {
    return D == 1 ? std::numbers::inv_sqrtpi : D == 2 ? 1.0 / detail::kPi : std::numbers::inv_sqrtpi / detail::kPi;
  }
  template <int D>
  static constexpr double sigma() {
    return untruncated_sigma<D>() / (1.0 - lost_mass<D>());
  }
  template <int D>
  static double f(double q) {
    return q < 3.0 ? std::exp(-q * q) : 0.0;
  }
  template <int D>
  static double df(double q) {
    return q < 3.0 ? -2.0 * q * std::exp(-q * q) : 0.0;
  }
};

template <class Shape>
concept WendlandShape = requires { Shape::kWendland; };

// W, dW/dr and grad W of one shape in D dimensions, for any h.
template <class Shape, int D>
struct Kernel {
  using ShapeType = Shape;
  static constexpr int kDim = D;
  static constexpr double kSupport = Shape::kSupport;
  static constexpr double kSigma = Shape::template sigma<D>();

  static constexpr double support(double h) { return kSupport * h; }
  static double w(double r, double h) { return kSigma / detail::pow_int(h, D) * Shape::template f<D>(r / h); }
  static double dw_dr(double r, double h) {
    return kSigma / detail::pow_int(h, D + 1) * Shape::template df<D>(r / h);
  }
  // grad_i W(|x_i - x_j|, h) for x_ij = x_i - x_j; zero at x_ij = 0 (every shape is flat there).
  static Vec<D> grad_w(const Vec<D>& x_ij, double h) {
    const double r = x_ij.norm();
    if (r == 0.0) return Vec<D>::Zero();
    return (dw_dr(r, h) / r) * x_ij;
  }
  // dW/dh at fixed r: -(sigma / h^(D+1)) (D f(q) + q f'(q)), for the variable-h Newton iteration (Price 2012).
  static double dw_dh(double r, double h) {
    const double q = r / h;
    return -kSigma / detail::pow_int(h, D + 1) * (D * Shape::template f<D>(q) + q * Shape::template df<D>(q));
  }
};

// The kernel at one fixed h, with the powers of h taken once: what the pair loops evaluate.
template <class Shape, int D>
class ScaledKernel {
 public:
  explicit ScaledKernel(double h)
      : inv_h_(1.0 / h), w_norm_(Shape::template sigma<D>() / detail::pow_int(h, D)), g_norm_(w_norm_ / h),
        support_(Shape::kSupport * h) {}
  double support() const { return support_; }
  double support_squared() const { return support_ * support_; }
  double w(double r) const { return w_norm_ * Shape::template f<D>(r * inv_h_); }
  double w0() const { return w_norm_ * Shape::template f<D>(0.0); }
  double dw_dr(double r) const { return g_norm_ * Shape::template df<D>(r * inv_h_); }
  // Unnormalised shape, for sums that are scaled once at the end.
  double f(double r) const { return Shape::template f<D>(r * inv_h_); }
  double w_norm() const { return w_norm_; }

 private:
  double inv_h_, w_norm_, g_norm_, support_;
};

// Calls fn(Shape{}) for the shape of `kind`: the one place a run-time kernel name becomes a type.
template <class Fn>
decltype(auto) with_kernel(KernelKind kind, Fn&& fn) {
  switch (kind) {
    case KernelKind::kCubic: return fn(CubicM4{});
    case KernelKind::kQuintic: return fn(QuinticM6{});
    case KernelKind::kWendlandC2: return fn(WendlandC2{});
    case KernelKind::kWendlandC4: return fn(WendlandC4{});
    case KernelKind::kWendlandC6: return fn(WendlandC6{});
    case KernelKind::kGaussian: break;
  }
  return fn(TruncatedGaussian{});
}

inline constexpr std::array<KernelKind, 6> kAllKernels = {KernelKind::kCubic,      KernelKind::kQuintic,
                                                          KernelKind::kWendlandC2, KernelKind::kWendlandC4,
                                                          KernelKind::kWendlandC6, KernelKind::kGaussian};

inline std::string kernel_name(KernelKind kind) {
  return with_kernel(kind, [](auto s) { return std::string(decltype(s)::kName); });
}
inline double kernel_support(KernelKind kind) {
  return with_kernel(kind, [](auto s) { return decltype(s)::kSupport; });
}
inline bool is_wendland(KernelKind kind) {
  return with_kernel(kind, [](auto s) { return WendlandShape<decltype(s)>; });
}
inline std::optional<KernelKind> kernel_from_name(std::string_view name) {
  for (KernelKind k : kAllKernels)
    if (kernel_name(k) == name) return k;
  return std::nullopt;
}
// "cubic, quintic, ...", for messages.
inline std::string kernel_names() {
  std::string s;
  for (KernelKind k : kAllKernels) s += (s.empty() ? "" : ", ") + kernel_name(k);
  return s;
}

// Run-time evaluation for tests and reports (not for pair loops): W, dW/dr, grad W and the support of `kind`.
template <int D>
double kernel_w(KernelKind kind, double r, double h) {
  return with_kernel(kind, [&](auto s) { return Kernel<decltype(s), D>::w(r, h); });
}
template <int D>
double kernel_dw_dr(KernelKind kind, double r, double h) {
  return with_kernel(kind, [&](auto s) { return Kernel<decltype(s), D>::dw_dr(r, h); });
}
template <int D>
Vec<D> kernel_grad_w(KernelKind kind, const Vec<D>& x_ij, double h) {
  return with_kernel(kind, [&](auto s) { return Kernel<decltype(s), D>::grad_w(x_ij, h); });
}

}  // namespace masslab::sph
