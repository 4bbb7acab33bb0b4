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

// What names a shape: kind, name, support (in units of h) and sigma_1D, sigma_2D, sigma_3D so that W integrates
// to 1. ShapeBase turns one such line into the members kKind, kName, kSupport and sigma<D>().
struct ShapeInfo {
  KernelKind kind;
  const char* name;
  double support;
  std::array<double, 3> sigma;
};
template <const ShapeInfo& Info>
struct ShapeBase {
  static constexpr KernelKind kKind = Info.kind;
  static constexpr const char* kName = Info.name;
  static constexpr double kSupport = Info.support;
  template <int D>
  static constexpr double sigma() {
    return Info.sigma[D - 1];
  }
};

// Each shape adds f<D>(q) and its derivative df<D>(q) = d f / d q; outside the support both are exactly 0.
inline constexpr ShapeInfo kCubicInfo{KernelKind::kCubic, "cubic", 2.0,
                                      {2.0 / 3.0, 10.0 / (7.0 * detail::kPi), 1.0 / detail::kPi}};
struct CubicM4 : ShapeBase<kCubicInfo> {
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

// The 3D constant is 1/(120 pi); the 3/(359 pi) still found in the literature is wrong (DESIGN.md section 10).
inline constexpr ShapeInfo kQuinticInfo{KernelKind::kQuintic, "quintic", 3.0,
                                        {1.0 / 120.0, 7.0 / (478.0 * detail::kPi), 1.0 / (120.0 * detail::kPi)}};
struct QuinticM6 : ShapeBase<kQuinticInfo> {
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

// The Wendland family in one definition: f(q) = t^p P(q), t = (1 - q/2)_+, so zero from q = 2 on, and
// f'(q) = t^(p-1) (t P'(q) - p/2 P(q)). The 1D functions are other polynomials than the 2D/3D ones:
//   C2: 1D t^3 (1 + 3/2 q),               2D/3D t^4 (1 + 2q)
//   C4: 1D t^5 (1 + 5/2 q + 2 q^2),       2D/3D t^6 (1 + 3q + 35/12 q^2)
//   C6: 1D t^7 (1 + 7/2 q + 19/4 q^2 + 21/8 q^3), 2D/3D t^8 (1 + 4q + 25/4 q^2 + 4 q^3).
struct WendlandForm {
  int power;
  std::array<double, 4> poly;  // ascending coefficients of P
};

inline constexpr ShapeInfo kWendlandC2Info{KernelKind::kWendlandC2, "wendland-c2", 2.0,
                                           {5.0 / 8.0, 7.0 / (4.0 * detail::kPi), 21.0 / (16.0 * detail::kPi)}};
inline constexpr ShapeInfo kWendlandC4Info{KernelKind::kWendlandC4, "wendland-c4", 2.0,
                                           {3.0 / 4.0, 9.0 / (4.0 * detail::kPi), 495.0 / (256.0 * detail::kPi)}};
inline constexpr ShapeInfo kWendlandC6Info{KernelKind::kWendlandC6, "wendland-c6", 2.0,
                                           {55.0 / 64.0, 39.0 / (14.0 * detail::kPi), 1365.0 / (512.0 * detail::kPi)}};

template <int K>
struct Wendland : ShapeBase<K == 2 ? kWendlandC2Info : K == 4 ? kWendlandC4Info : kWendlandC6Info> {
  static_assert(K == 2 || K == 4 || K == 6, "Wendland C2, C4, C6");
  static constexpr bool kWendland = true;
  template <int D>
  static constexpr WendlandForm form() {
    if (D == 1)
      return K == 2 ? WendlandForm{3, {1.0, 1.5, 0.0, 0.0}}
             : K == 4 ? WendlandForm{5, {1.0, 2.5, 2.0, 0.0}}
                      : WendlandForm{7, {1.0, 3.5, 19.0 / 4.0, 21.0 / 8.0}};
    return K == 2 ? WendlandForm{4, {1.0, 2.0, 0.0, 0.0}}
           : K == 4 ? WendlandForm{6, {1.0, 3.0, 35.0 / 12.0, 0.0}}
                    : WendlandForm{8, {1.0, 4.0, 25.0 / 4.0, 4.0}};
  }
  template <int D>
  static double f(double q) {
    constexpr WendlandForm w = form<D>();
    const double t = detail::positive_part(1.0 - 0.5 * q);
    return detail::pow_int(t, w.power) * (((w.poly[3] * q + w.poly[2]) * q + w.poly[1]) * q + w.poly[0]);
  }
  template <int D>
  static double df(double q) {
    constexpr WendlandForm w = form<D>();
    const double t = detail::positive_part(1.0 - 0.5 * q);
    const double p = ((w.poly[3] * q + w.poly[2]) * q + w.poly[1]) * q + w.poly[0];
    const double dp = (3.0 * w.poly[3] * q + 2.0 * w.poly[2]) * q + w.poly[1];
    return detail::pow_int(t, w.power - 1) * (t * dp - 0.5 * w.power * p);
  }
};
using WendlandC2 = Wendland<2>;
using WendlandC4 = Wendland<4>;
using WendlandC6 = Wendland<6>;

// exp(-q^2) cut at q = 3. The cut loses erfc(3) (1D), e^-9 (2D), erfc(3) + 6 e^-9 / sqrt(pi) (3D) of the mass
// (reference/sph.md); sigma is renormalised by 1 / (1 - loss) so the kernel integrates to 1 like the others.
// W jumps by sigma e^-9 h^-D at the cut.
namespace detail {
constexpr double kErfc3 = 2.2090496998585441e-05;     // erfc(3)
constexpr double kExpMinus9 = 1.2340980408667956e-04;  // e^-9
constexpr std::array<double, 3> kGaussianLoss = {kErfc3, kExpMinus9,
                                                 kErfc3 + 6.0 * std::numbers::inv_sqrtpi * kExpMinus9};
constexpr std::array<double, 3> kGaussianSigma = {std::numbers::inv_sqrtpi, 1.0 / kPi, std::numbers::inv_sqrtpi / kPi};
}  // namespace detail
inline constexpr ShapeInfo kGaussianInfo{KernelKind::kGaussian, "gaussian", 3.0,
                                         {detail::kGaussianSigma[0] / (1.0 - detail::kGaussianLoss[0]),
                                          detail::kGaussianSigma[1] / (1.0 - detail::kGaussianLoss[1]),
                                          detail::kGaussianSigma[2] / (1.0 - detail::kGaussianLoss[2])}};
struct TruncatedGaussian : ShapeBase<kGaussianInfo> {
  static constexpr double kErfc3 = detail::kErfc3;
  static constexpr double kExpMinus9 = detail::kExpMinus9;
  template <int D>
  static constexpr double lost_mass() {
    return detail::kGaussianLoss[D - 1];
  }
  template <int D>
  static constexpr double untruncated_sigma() {
    return detail::kGaussianSigma[D - 1];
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
