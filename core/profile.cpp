// Profile catalogue. Each entry reads its parameters from Params and rejects the rest.
#include "core/profile.hpp"

#include <bit>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "core/compact_support.hpp"
#include "core/errors.hpp"
#include "core/expression.hpp"
#include "core/separable.hpp"

namespace masslab::core {
namespace {

// The box around the ball |x - c| < r, off which the bell, sphere and disk profiles are their outside value.
template <int D>
Vec<D> ball_lo(const Vec<D>& c, double r) {
  return c - Vec<D>::Constant(r);
}
template <int D>
Vec<D> ball_hi(const Vec<D>& c, double r) {
  return c + Vec<D>::Constant(r);
}

// Jiang & Shu (1996) eq. (4.3)-(4.5): Gaussians, a square, a triangle and a half ellipse on [-1, 1].
double jiang_shu(double x) {
  constexpr double a = 0.5, z = -0.7, delta = 0.005, alpha = 10.0;
  const double beta = std::log(2.0) / (36.0 * delta * delta);
  auto g = [&](double c) { return std::exp(-beta * (x - c) * (x - c)); };
  auto f = [&](double c) { return std::sqrt(std::max(1.0 - alpha * alpha * (x - c) * (x - c), 0.0)); };
  if (x >= -0.8 && x <= -0.6) return (g(z - delta) + g(z + delta) + 4.0 * g(z)) / 6.0;
  if (x >= -0.4 && x <= -0.2) return 1.0;
  if (x >= 0.0 && x <= 0.2) return 1.0 - std::abs(10.0 * (x - 0.1));
  if (x >= 0.4 && x <= 0.6) return (f(a - delta) + f(a + delta) + 4.0 * f(a)) / 6.0;
  return 0.0;
}

}  // namespace

std::vector<std::string> profile_names() {
  return {"sine", "gaussian", "square", "jiang_shu", "cosine_bell", "sphere", "zalesak"};
}

template <int D>
Profile<D> make_profile(const std::string& name, Params& p, const std::string& where) {
  Profile<D> out;
  out.name = name;
  if (name == "sine") {
    // offset + amplitude * sin(pi * k . x)
    const double offset = p.number("offset", 0.0), amplitude = p.number("amplitude", 1.0);
    const Vec<D> k = to_vec<D>(p.numbers("wavenumber", D, std::vector<double>(D, 1.0)));
    // Separable as Im prod_a (cos + i sin)(pi k_a x_a): the terms with an odd number m of sines, sign + for
    // m = 1 (mod 4), - for m = 3 (mod 4).
    SeparableForm<D> form;
    form.offset = offset;
    for (int sines = 0; sines < (1 << D); ++sines) {
      const int m = std::popcount(static_cast<unsigned>(sines));
      if (m % 2 == 0) continue;
      SeparableTerm<D> term;
      term.coefficient = m % 4 == 1 ? amplitude : -amplitude;
      for (int a = 0; a < D; ++a) {
        const double kappa = std::numbers::pi * k[a];
        if (sines >> a & 1) term.factor[a] = [kappa](double s) { return std::sin(kappa * s); };
        else term.factor[a] = [kappa](double s) { return std::cos(kappa * s); };
      }
      form.terms.push_back(std::move(term));
    }
    out.value = SeparableFunction<D>{
        [=](const Vec<D>& x) { return offset + amplitude * std::sin(std::numbers::pi * k.dot(x)); }, std::move(form)};
  } else if (name == "gaussian") {
    // offset + amplitude * exp(-|x - c|^2 / (2 w^2))
    const double offset = p.number("offset", 0.0), amplitude = p.number("amplitude", 1.0);
    const double w = p.number("width");
    if (!(w > 0)) p.fail("width", "must be > 0");
    const Vec<D> c = to_vec<D>(p.numbers("center", D));
    SeparableTerm<D> term;  // exp(-|x - c|^2 / (2 w^2)) = prod_a exp(-(x_a - c_a)^2 / (2 w^2))
    term.coefficient = amplitude;
    for (int a = 0; a < D; ++a)
      term.factor[a] = [ca = c[a], w](double s) { return std::exp(-(s - ca) * (s - ca) / (2 * w * w)); };
    out.value = SeparableFunction<D>{
        [=](const Vec<D>& x) { return offset + amplitude * std::exp(-(x - c).squaredNorm() / (2 * w * w)); },
        SeparableForm<D>{offset, {term}}};
  } else if (name == "square") {
    // inside where lo <= x < hi on every axis, else outside
    const Vec<D> lo = to_vec<D>(p.numbers("lo", D)), hi = to_vec<D>(p.numbers("hi", D));
    const double in = p.number("inside", 1.0), outside = p.number("outside", 0.0);
    for (int a = 0; a < D; ++a)
      if (!(hi[a] > lo[a])) p.fail("hi", "must exceed lo on every axis");
    SeparableTerm<D> term;  // outside + (inside - outside) prod_a [lo_a <= x_a < hi_a]
    term.coefficient = in - outside;
    for (int a = 0; a < D; ++a)
      term.factor[a] = [l = lo[a], h = hi[a]](double s) { return s < l || s >= h ? 0.0 : 1.0; };
    out.value = SeparableFunction<D>{[=](const Vec<D>& x) {
                                       for (int a = 0; a < D; ++a)
                                         if (x[a] < lo[a] || x[a] >= hi[a]) return outside;
                                       return in;
                                     },
                                     SeparableForm<D>{outside, {term}}};
    out.discontinuous = true;
  } else if (name == "cosine_bell") {
    // offset + amplitude (1 + cos(pi r / R)) / 2 for r = |x - c| < R (LeVeque 1996)
    const double offset = p.number("offset", 0.0), amplitude = p.number("amplitude", 1.0);
    const double radius = p.number("radius");
    if (!(radius > 0)) p.fail("radius", "must be > 0");
    const Vec<D> c = to_vec<D>(p.numbers("center", D));
    out.value = CompactFunction<D>{[=](const Vec<D>& x) {
                                     const double r = (x - c).norm();
                                     return r < radius ? offset + amplitude * 0.5 *
                                                                      (1 + std::cos(std::numbers::pi * r / radius))
                                                       : offset;
                                   },
                                   ball_lo(c, radius), ball_hi(c, radius), offset};
  } else if (name == "sphere") {
    // inside for |x - c| < R (a disk in 2D), else outside
    const double radius = p.number("radius");
    if (!(radius > 0)) p.fail("radius", "must be > 0");
    const Vec<D> c = to_vec<D>(p.numbers("center", D));
    const double in = p.number("inside", 1.0), outside = p.number("outside", 0.0);
    out.value = CompactFunction<D>{
        [=](const Vec<D>& x) { return (x - c).squaredNorm() < radius * radius ? in : outside; }, ball_lo(c, radius),
        ball_hi(c, radius), outside};
    out.discontinuous = true;
  } else if (name == "zalesak") {
    // Zalesak 1979 slotted disk: disk of radius R at c minus the slot |x - c_x| < w/2, y < c_y - R + length.
    if constexpr (D != 2) throw InputError(where, "initial.profile", name, "is two-dimensional (dim = 2 only)");
    const Vec<D> c = to_vec<D>(p.numbers("center", D, std::vector<double>{0.5, 0.75}));
    const double radius = p.number("radius", 0.15), width = p.number("slot_width", 0.05);
    const double length = p.number("slot_length", 0.25);
    const double in = p.number("inside", 1.0), outside = p.number("outside", 0.0);
    out.value = CompactFunction<D>{
        [=](const Vec<D>& x) {
          if ((x - c).squaredNorm() >= radius * radius) return outside;
          const bool slot =
              std::abs(x[0] - c[0]) < 0.5 * width && x[D > 1 ? 1 : 0] < c[D > 1 ? 1 : 0] - radius + length;
          return slot ? outside : in;
        },
        ball_lo(c, radius), ball_hi(c, radius), outside};
    out.discontinuous = true;
  } else if (name == "jiang_shu") {
    if constexpr (D != 1) throw InputError(where, "initial.profile", name, "is one-dimensional (dim = 1 only)");
    else out.value = [](const Vec<D>& x) { return jiang_shu(x[0]); };
    out.discontinuous = true;
  } else {
    std::string names;
    for (const auto& n : profile_names()) names += (names.empty() ? "" : ", ") + n;
    throw InputError(where, "initial.profile", name, "unknown profile (known: " + names + ", or initial.expr)");
  }
  p.finish();
  return out;
}

template <int D>
Profile<D> make_expression_profile(const std::string& text, const std::string& where) {
  Profile<D> out;
  out.name = "expr";
  try {
    Expression e(text);
    out.value = [e](const Vec<D>& x) { return e(component(x, 0), component(x, 1), component(x, 2), 0.0); };
  } catch (const std::invalid_argument& err) {
    throw InputError(where, "initial.expr", "\"" + text + "\"", std::string("malformed expression: ") + err.what());
  }
  return out;
}

template Profile<1> make_profile<1>(const std::string&, Params&, const std::string&);
template Profile<2> make_profile<2>(const std::string&, Params&, const std::string&);
template Profile<3> make_profile<3>(const std::string&, Params&, const std::string&);
template Profile<1> make_expression_profile<1>(const std::string&, const std::string&);
template Profile<2> make_expression_profile<2>(const std::string&, const std::string&);
template Profile<3> make_expression_profile<3>(const std::string&, const std::string&);

}  // namespace masslab::core
