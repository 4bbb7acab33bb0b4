// Velocity catalogue and the closed-form characteristics of its fields.
//   uniform:  u = U;                       X = x - U t,                factor 1
//   sine:     u = a + b sin(pi k x) (1D);  tau(X) = tau(x) - t,        factor u(X) / u(x)
//   linear:   u_d = a_d (x_d - x0_d);      X = x0 + (x - x0) e^{-a t}, factor exp(-sum_d a_d t)
#include "core/velocity.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <set>
#include <stdexcept>

#include "core/errors.hpp"
#include "core/expression.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <optional>

namespace masslab::core {
namespace {

constexpr double kPi = std::numbers::pi;

// tau for a > |b| >= 0: (2 / (kappa s)) (atan((a tan(theta) + b) / s) + n pi), kappa x / 2 = n pi + theta,
// theta in [-pi/2, pi/2), s = sqrt(a^2 - b^2); continuous and increasing in x.
double travel_time_positive(double a, double b, double kappa, double x) {
  const double s = std::sqrt(a * a - b * b);
  const double half = 0.5 * kappa * x;
  const double n = std::floor(half / kPi + 0.5);
  const double theta = half - n * kPi;
  return 2.0 / (kappa * s) * (std::atan((a * std::tan(theta) + b) / s) + n * kPi);
}

double position_positive(double a, double b, double kappa, double tau) {
  const double s = std::sqrt(a * a - b * b);
  const double half = 0.5 * kappa * s * tau;
  const double n = std::floor(half / kPi + 0.5);
  const double psi = half - n * kPi;
  const double theta = std::atan((s * std::tan(psi) - b) / a);
  return 2.0 * (n * kPi + theta) / kappa;
}

}  // namespace

double sine_velocity_travel_time(double a, double b, double kappa, double x) {
  // For a < 0 the field is -(|a| - b sin): time runs the other way.
  return a > 0 ? travel_time_positive(a, b, kappa, x) : -travel_time_positive(-a, -b, kappa, x);
}

double sine_velocity_position(double a, double b, double kappa, double tau) {
  return a > 0 ? position_positive(a, b, kappa, tau) : position_positive(-a, -b, kappa, -tau);
}

std::vector<std::string> velocity_names() { return {"uniform", "sine", "linear", "rotation", "swirl", "deformation"}; }

namespace {

// The 5^D lattice (0.1, 0.3, ..., 0.9 of the box on each axis) at the start, middle and end of the run (at t = 0
// only for a steady field): where a user's potential or divergence is checked against the field it belongs to.
template <int D>
std::vector<std::pair<Vec<D>, double>> check_points(const Box<D>& box, bool steady, double t_end) {
  const std::vector<double> times = steady ? std::vector<double>{0.0} : std::vector<double>{0.0, 0.5 * t_end, t_end};
  std::vector<std::pair<Vec<D>, double>> points;
  Index<D> k{};
  for (;;) {
    Vec<D> x;
    for (int a = 0; a < D; ++a) x[a] = box.lo[a] + (0.1 + 0.2 * k[a]) * box.length(a);
    for (double t : times) points.push_back({x, t});
    int a = 0;
    while (a < D && ++k[a] == 5) k[a++] = 0;
    if (a == D) break;
  }
  return points;
}

// Rotation of v by angle theta about the unit vector k (Rodrigues' formula); in 2D about the normal.
template <int D>
Vec<D> rotate(const Vec<D>& v, double theta, const Vec<D>& k) {
  if constexpr (D == 2) {
    const double c = std::cos(theta), s = std::sin(theta);
    return Vec<D>(c * v[0] - s * v[1], s * v[0] + c * v[1]);
  } else {
    const double c = std::cos(theta), s = std::sin(theta);
    return v * c + k.cross(v) * s + k * k.dot(v) * (1 - c);
  }
}

// The fields of LeVeque 1996 (SIAM J. Numer. Anal. 33:627) reverse at t = T/2 and return every point at t = T.
template <int D>
void reversing_characteristic(VelocityField<D>& v, double period) {
  v.characteristic = [period](const Vec<D>& x, double t) -> std::optional<std::pair<Vec<D>, double>> {
    const double turns = t / period;
    if (std::abs(turns - std::round(turns)) > 1e-14) return std::nullopt;
    return std::pair<Vec<D>, double>(x, 1.0);
  };
}

}  // namespace

template <int D>
VelocityField<D> make_velocity(const std::string& name, Params& p, const std::string& where) {
  VelocityField<D> v;
  v.name = name;
  if (name == "uniform") {
    const Vec<D> U = to_vec<D>(p.numbers("u", D));
    v.u = [U](const Vec<D>&, double) { return U; };
    v.div = [](const Vec<D>&, double) { return 0.0; };
    v.uniform = true;
    v.characteristic = [U](const Vec<D>& x, double t) { return std::pair<Vec<D>, double>(x - U * t, 1.0); };
  } else if (name == "sine") {
    if constexpr (D != 1) {
      throw InputError(where, "velocity.field", name, "is one-dimensional (dim = 1 only)");
    } else {
      const double a = p.number("a"), b = p.number("b", 0.0), k = p.number("wavenumber", 1.0);
      const double kappa = kPi * k;
      v.u = [=](const Vec<D>& x, double) { return Vec<D>(a + b * std::sin(kappa * x[0])); };
      v.div = [=](const Vec<D>& x, double) { return b * kappa * std::cos(kappa * x[0]); };
      if (std::abs(b) < std::abs(a)) {
        v.characteristic = [=](const Vec<D>& x, double t) {
          const double tau = sine_velocity_travel_time(a, b, kappa, x[0]);
          const double foot = sine_velocity_position(a, b, kappa, tau - t);
          const double factor = (a + b * std::sin(kappa * foot)) / (a + b * std::sin(kappa * x[0]));
          return std::pair<Vec<D>, double>(Vec<D>(foot), factor);
        };
      }
    }
  } else if (name == "linear") {
    const Vec<D> rate = to_vec<D>(p.numbers("a", D));
    const Vec<D> x0 = to_vec<D>(p.numbers("x0", D, std::vector<double>(D, 0.0)));
    const double trace = rate.sum();
    v.u = [=](const Vec<D>& x, double) { return Vec<D>(rate.cwiseProduct(x - x0)); };
    v.div = [=](const Vec<D>&, double) { return trace; };
    v.characteristic = [=](const Vec<D>& x, double t) {
      const Vec<D> shrink = (-rate * t).array().exp().matrix();
      return std::pair<Vec<D>, double>(x0 + shrink.cwiseProduct(x - x0), std::exp(-trace * t));
    };
  } else if (name == "rotation") {
    // Solid-body rotation u = omega k x (x - c); stream function / potential -omega |x - c|_perp^2 / 2.
    if constexpr (D == 1) {
      throw InputError(where, "velocity.field", name, "needs dim = 2 or 3");
    } else {
      const double omega = p.number("omega", 2 * kPi);
      const Vec<D> c = to_vec<D>(p.numbers("center", D, std::vector<double>(D, 0.5)));
      Vec<D> k = Vec<D>::Zero();
      if constexpr (D == 3) {
        k = to_vec<D>(p.numbers("axis", D, std::vector<double>{0, 0, 1}));
        if (k.norm() == 0) p.fail("axis", "must be a non-zero vector");
        k.normalize();
      }
      v.u = [=](const Vec<D>& x, double) -> Vec<D> {
        const Vec<D> r = x - c;
        if constexpr (D == 2) return Vec<D>(-omega * r[1], omega * r[0]);
        else return omega * k.cross(r);
      };
      v.div = [](const Vec<D>&, double) { return 0.0; };
      v.characteristic = [=](const Vec<D>& x, double t) {
        return std::pair<Vec<D>, double>(c + rotate<D>(x - c, -omega * t, k), 1.0);
      };
      if constexpr (D == 2) {
        v.stream_function = [=](const Vec<D>& x, double) { return -0.5 * omega * (x - c).squaredNorm(); };
      } else {
        // A = -omega/2 |r_perp|^2 k gives curl A = omega k x r.
        v.vector_potential = [=](const Vec<D>& x, double) -> Vec<D> {
          const Vec<D> r = x - c;
          return -0.5 * omega * (r - k * k.dot(r)).squaredNorm() * k;
        };
      }
    }
  } else if (name == "swirl") {
    // u = sin^2(pi x) sin(2 pi y) g, v = -sin^2(pi y) sin(2 pi x) g, g = cos(pi t / T); psi = sin^2 sin^2 g / pi.
    if constexpr (D != 2) {
      throw InputError(where, "velocity.field", name, "is two-dimensional (dim = 2 only)");
    } else {
      const double T = p.number("period", 1.0);
      if (!(T > 0)) p.fail("period", "must be > 0");
      auto s2 = [](double x) { return std::sin(kPi * x) * std::sin(kPi * x); };
      auto shape = [=](const Vec<D>& x) {
        return Vec<D>(s2(x[0]) * std::sin(2 * kPi * x[1]), -s2(x[1]) * std::sin(2 * kPi * x[0]));
      };
      v.time_factor = [T](double t) { return std::cos(kPi * t / T); };
      v.shape = shape;
      v.u = [=](const Vec<D>& x, double t) -> Vec<D> { return shape(x) * std::cos(kPi * t / T); };
      v.div = [](const Vec<D>&, double) { return 0.0; };
      v.stream_function = [=](const Vec<D>& x, double t) { return s2(x[0]) * s2(x[1]) * std::cos(kPi * t / T) / kPi; };
      v.steady = false;
      reversing_characteristic(v, T);
    }
  } else if (name == "deformation") {
    // u = 2 S(x) s(y) s(z) g, v = -s(x) S(y) s(z) g, w = -s(x) s(y) S(z) g, S = sin^2(pi .), s = sin(2 pi .);
    // A = (0, -S(x) s(y) S(z), S(x) S(y) s(z)) g / pi.
    if constexpr (D != 3) {
      throw InputError(where, "velocity.field", name, "is three-dimensional (dim = 3 only)");
    } else {
      const double T = p.number("period", 3.0);
      if (!(T > 0)) p.fail("period", "must be > 0");
      auto S = [](double x) { return std::sin(kPi * x) * std::sin(kPi * x); };
      auto s = [](double x) { return std::sin(2 * kPi * x); };
      auto shape = [=](const Vec<D>& x) {
        return Vec<D>(2 * S(x[0]) * s(x[1]) * s(x[2]), -s(x[0]) * S(x[1]) * s(x[2]),
                      -s(x[0]) * s(x[1]) * S(x[2]));
      };
      v.time_factor = [T](double t) { return std::cos(kPi * t / T); };
      v.shape = shape;
      v.u = [=](const Vec<D>& x, double t) -> Vec<D> { return shape(x) * std::cos(kPi * t / T); };
      v.div = [](const Vec<D>&, double) { return 0.0; };
      v.vector_potential = [=](const Vec<D>& x, double t) {
        const double g = std::cos(kPi * t / T) / kPi;
        return Vec<D>(0.0, -S(x[0]) * s(x[1]) * S(x[2]) * g, S(x[0]) * S(x[1]) * s(x[2]) * g);
      };
      v.potential_component = [=](int e, const Vec<D>& x, double t) {
        if (e == 0) return 0.0;
        const double g = std::cos(kPi * t / T) / kPi;
        return e == 1 ? -S(x[0]) * s(x[1]) * S(x[2]) * g : S(x[0]) * S(x[1]) * s(x[2]) * g;
      };
      v.steady = false;
      reversing_characteristic(v, T);
    }
  } else {
    std::string names;
    for (const auto& n : velocity_names()) names += (names.empty() ? "" : ", ") + n;
    throw InputError(where, "velocity.field", name, "unknown velocity field (known: " + names + ", or velocity.expr)");
  }
  p.finish();
  return v;
}

template <int D>
VelocityField<D> make_expression_velocity(const std::vector<std::string>& components, const Box<D>& box,
                                          const std::string& where) {
  if (components.size() != static_cast<std::size_t>(D))
    throw InputError(where, "velocity.expr", std::to_string(components.size()) + " components",
                     "needs one expression per axis (" + std::to_string(D) + ")");
  std::vector<Expression> e;
  bool uses_t = false, uses_x = false;
  for (const auto& text : components) {
    try {
      e.emplace_back(text);
    } catch (const std::invalid_argument& err) {
      throw InputError(where, "velocity.expr", "\"" + text + "\"", std::string("malformed expression: ") + err.what());
    }
    // Cheap and honest dependency test: perturb each variable and look for a change.
    const double base = e.back()(0.3141, 0.2718, 0.1618, 0.5772);
    uses_t = uses_t || e.back()(0.3141, 0.2718, 0.1618, 0.9) != base;
    uses_x = uses_x || e.back()(0.7, 0.2718, 0.1618, 0.5772) != base || e.back()(0.3141, 0.7, 0.1618, 0.5772) != base ||
             e.back()(0.3141, 0.2718, 0.7, 0.5772) != base;
  }
  auto xyz = [](const Vec<D>& x, int a) { return component(x, a); };
  VelocityField<D> v;
  v.name = "expr";
  v.steady = !uses_t;
  v.uniform = !uses_x;
  v.u = [=](const Vec<D>& x, double t) {
    Vec<D> out;
    for (int a = 0; a < D; ++a) out[a] = e[a](xyz(x, 0), xyz(x, 1), xyz(x, 2), t);
    return out;
  };
  v.component = [=](int a, const Vec<D>& x, double t) { return e[a](xyz(x, 0), xyz(x, 1), xyz(x, 2), t); };
  // The divergence by numerical differentiation with steps scaled to the box, never to |x| (muparser's own Diff
  // steps 1e-7 |x| and fails near x = 0): the five-point difference with h = 2e-4 of the box (error below 2e-11
  // of |u| / box for wavelengths down to a quarter of the box, round-off 3e-13), unless on a probe lattice it
  // differs from the same difference at h / 2 (which estimates its error, 15/16 C h^4) by more than 1e-10 of
  // |u| / box: then GSL's adaptive Richardson extrapolation (gsl_deriv_central, twice the cost) is used.
  if (v.uniform) {
    v.div = [](const Vec<D>&, double) { return 0.0; };
  } else {
    v.numerical_divergence = true;
    Vec<D> h, step;
    double length = 0.0;
    for (int a = 0; a < D; ++a) {
      h[a] = 2e-4 * box.length(a);
      step[a] = 1e-3 * box.length(a);
      length = std::max(length, box.length(a));
    }
    auto fast = [=](const Vec<D>& x, double t) {
      double d = 0;
      for (int a = 0; a < D; ++a) d += e[a].central_difference(a, xyz(x, 0), xyz(x, 1), xyz(x, 2), t, h[a]);
      return d;
    };
    auto half = [=](const Vec<D>& x, double t) {
      double d = 0;
      for (int a = 0; a < D; ++a) d += e[a].central_difference(a, xyz(x, 0), xyz(x, 1), xyz(x, 2), t, h[a] / 2);
      return d;
    };
    auto adaptive = [=](const Vec<D>& x, double t) {
      double d = 0;
      for (int a = 0; a < D; ++a) d += e[a].derivative(a, xyz(x, 0), xyz(x, 1), xyz(x, 2), t, step[a]);
      return d;
    };
    double scale = 0.0, worst = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double t = v.steady ? 0.0 : 0.5 * k;
      Index<D> i{};
      for (;;) {
        Vec<D> x;
        for (int a = 0; a < D; ++a) x[a] = box.lo[a] + (0.05 + 0.15 * i[a]) * box.length(a);
        scale = std::max(scale, v.u(x, t).template lpNorm<Eigen::Infinity>() / length);
        worst = std::max(worst, std::abs(fast(x, t) - half(x, t)));
        int a = 0;
        while (a < D && ++i[a] == 7) i[a++] = 0;
        if (a == D) break;
      }
    }
    if (worst <= 1e-10 * scale)
      v.div = fast;
    else
      v.div = adaptive;
  }
  return v;
}

template <int D>
void attach_expression_potential(VelocityField<D>& v, const std::vector<std::string>& components, const Box<D>& box,
                                 double t_end, const std::string& where) {
  const std::string key = D == 2 ? "velocity.stream_function" : "velocity.vector_potential";
  if constexpr (D != 2 && D != 3) {
    throw InputError(where, "velocity.stream_function", components.empty() ? "" : components[0],
                     "a potential belongs to dim = 2 (stream_function) or dim = 3 (vector_potential)");
  } else {
    if (components.size() != (D == 2 ? 1u : 3u))
      throw InputError(where, key, std::to_string(components.size()) + " expressions",
                       D == 2 ? "needs one expression psi(x, y, t)" : "needs three expressions, A_x, A_y, A_z");
    std::vector<Expression> e;
    for (const auto& text : components) {
      try {
        e.emplace_back(text);
      } catch (const std::invalid_argument& err) {
        throw InputError(where, key, "\"" + text + "\"", std::string("malformed expression: ") + err.what());
      }
    }
    // u from the potential by numerical derivatives: 2D u = d psi/dy, v = -d psi/dx; 3D u = curl A.
    Vec<D> step;
    for (int a = 0; a < D; ++a) step[a] = 1e-3 * box.length(a);
    auto from_potential = [e, step](const Vec<D>& x, double t) {
      const double z = D == 3 ? x[D - 1] : 0.0;
      auto d = [&](int comp, int var) { return e[comp].derivative(var, x[0], x[1], z, t, step[var]); };
      Vec<D> u;
      if constexpr (D == 2) {
        u[0] = d(0, 1);
        u[1] = -d(0, 0);
      } else {
        u[0] = d(2, 1) - d(1, 2);
        u[1] = d(0, 2) - d(2, 0);
        u[2] = d(1, 0) - d(0, 1);
      }
      return u;
    };
    // The potential must give the field velocity.expr states: checked on a 5^D lattice of the box at the start,
    // middle and end of the run, to the accuracy of the numerical derivative.
    const auto points = check_points<D>(box, v.steady, t_end);
    double scale = 0.0;
    for (const auto& [x, t] : points) scale = std::max(scale, v.u(x, t).template lpNorm<Eigen::Infinity>());
    for (const auto& [x, t] : points) {
      const Vec<D> want = v.u(x, t), got = from_potential(x, t);
      if ((got - want).template lpNorm<Eigen::Infinity>() > 1e-6 * std::max(scale, 1e-300)) {
        auto list = [](const Vec<D>& p) { return fmt::format("{}", fmt::join(p.data(), p.data() + D, ", ")); };
        std::string text;
        for (const auto& c : components) text.append(text.empty() ? "\"" : ", \"").append(c).push_back('"');
        throw InputError(where, key, text,
                         fmt::format("does not give the velocity.expr field: at x = ({}), t = {:g} it gives u = ({}) "
                                     "against ({})",
                                     list(x), t, list(got), list(want)));
      }
    }
    if constexpr (D == 2) {
      v.stream_function = [e](const Vec<D>& x, double t) { return e[0](x[0], x[1], 0.0, t); };
    } else {
      v.vector_potential = [e](const Vec<D>& x, double t) {
        return Vec<D>(e[0](x[0], x[1], x[2], t), e[1](x[0], x[1], x[2], t), e[2](x[0], x[1], x[2], t));
      };
      v.potential_component = [e](int a, const Vec<D>& x, double t) { return e[a](x[0], x[1], x[2], t); };
    }
    v.div = [](const Vec<D>&, double) { return 0.0; };  // divergence-free by construction
    v.numerical_divergence = false;
  }
}

template <int D>
void attach_expression_divergence(VelocityField<D>& v, const std::string& text, const Box<D>& box, double t_end,
                                  const std::string& where) {
  std::optional<Expression> e;
  try {
    e.emplace(text);
  } catch (const std::invalid_argument& err) {
    throw InputError(where, "velocity.div", "\"" + text + "\"", std::string("malformed expression: ") + err.what());
  }
  auto given = [e = *e](const Vec<D>& x, double t) {
    return e(component(x, 0), component(x, 1), component(x, 2), t);
  };
  // It must be the divergence of velocity.expr: checked against the numerical one on a 5^D lattice of the box at
  // the start, middle and end of the run, to 1e-6 of |u| / (box size).
  double scale = 0.0, length = 0.0;
  for (int a = 0; a < D; ++a) length = std::max(length, box.length(a));
  const auto points = check_points<D>(box, v.steady, t_end);
  for (const auto& [x, t] : points) scale = std::max(scale, v.u(x, t).template lpNorm<Eigen::Infinity>() / length);
  for (const auto& [x, t] : points) {
    const double want = v.div(x, t), got = given(x, t);
    if (!(std::abs(got - want) <= 1e-6 * std::max(scale, 1e-300)))
      throw InputError(where, "velocity.div", "\"" + text + "\"",
                       fmt::format("is not the divergence of velocity.expr: at x = ({}), t = {:g} it gives {:.10g} "
                                   "against {:.10g} by numerical differentiation",
                                   fmt::join(std::vector<double>(x.data(), x.data() + D), ", "), t, got, want));
  }
  v.div = given;
  v.numerical_divergence = false;
}

template VelocityField<1> make_velocity<1>(const std::string&, Params&, const std::string&);
template VelocityField<2> make_velocity<2>(const std::string&, Params&, const std::string&);
template VelocityField<3> make_velocity<3>(const std::string&, Params&, const std::string&);
template VelocityField<1> make_expression_velocity<1>(const std::vector<std::string>&, const Box<1>&,
                                                      const std::string&);
template VelocityField<2> make_expression_velocity<2>(const std::vector<std::string>&, const Box<2>&,
                                                      const std::string&);
template VelocityField<3> make_expression_velocity<3>(const std::vector<std::string>&, const Box<3>&,
                                                      const std::string&);
template void attach_expression_divergence<1>(VelocityField<1>&, const std::string&, const Box<1>&, double,
                                              const std::string&);
template void attach_expression_divergence<2>(VelocityField<2>&, const std::string&, const Box<2>&, double,
                                              const std::string&);
template void attach_expression_divergence<3>(VelocityField<3>&, const std::string&, const Box<3>&, double,
                                              const std::string&);
template void attach_expression_potential<1>(VelocityField<1>&, const std::vector<std::string>&, const Box<1>&, double,
                                             const std::string&);
template void attach_expression_potential<2>(VelocityField<2>&, const std::vector<std::string>&, const Box<2>&, double,
                                             const std::string&);
template void attach_expression_potential<3>(VelocityField<3>&, const std::vector<std::string>&, const Box<3>&, double,
                                             const std::string&);

}  // namespace masslab::core
