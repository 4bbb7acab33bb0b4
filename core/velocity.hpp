// Prescribed velocity u(x,t): the catalogue (uniform, sine, linear, expression) with divergence and, where one
// exists, the closed-form backward characteristic used by ExactSolution (DESIGN.md section 3).
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <utility>

#include "core/params.hpp"
#include "core/box.hpp"
#include "core/vec.hpp"

namespace masslab::core {

template <int D>
struct VelocityField {
  std::string name;
  std::function<Vec<D>(const Vec<D>&, double)> u;
  std::function<double(const Vec<D>&, double)> div;
  // One component u_a(x, t), where that is cheaper than the whole vector (expression fields); may be empty.
  std::function<double(int, const Vec<D>&, double)> component;
  bool steady = true;
  bool uniform = false;  // the same vector everywhere (possibly time dependent if !steady)
  // div comes from numerical differentiation (an expression field without velocity.div): accurate to ~1e-11
  // but not smooth below that, so the characteristics' tolerance on the divergence integral stays above it.
  bool numerical_divergence = false;
  // Closed form of the characteristic through (x, t): its foot X at time 0 and the density factor
  // exp(-integral_0^t div u(X(s), s) ds), so that rho(x, t) = rho0(X) * factor. Empty when none is known;
  // nullopt at times where the closed form does not apply (reversing fields between periods).
  std::function<std::optional<std::pair<Vec<D>, double>>(const Vec<D>&, double)> characteristic;
  // Divergence-free fields carry a potential so that face fluxes telescope exactly (DESIGN.md section 10):
  // 2D stream function psi (u = d psi / dy, v = -d psi / dx); 3D vector potential A (u = curl A).
  std::function<double(const Vec<D>&, double)> stream_function;
  std::function<Vec<D>(const Vec<D>&, double)> vector_potential;
  // One component A_e(x, t) of it, the same bits as vector_potential(x, t)[e], where cheaper (the face
  // velocities integrate each edge's own component); may be empty.
  std::function<double(int, const Vec<D>&, double)> potential_component;
  // Separable fields u(x, t) = g(t) u(x, 0) with g(0) = 1: face velocities are computed once and scaled by g,
  // SPH's CFL probes scale the particles' u(x, 0). u(x, t) is u(x, 0) * g(t), bit for bit (the last product).
  std::function<double(double)> time_factor;
  // Where set (with time_factor), u(x, 0) without evaluating g(0): shape(x) * g(t) is u(x, t), bit for bit.
  std::function<Vec<D>(const Vec<D>&)> shape;
};

// Builds a catalogue field; unknown names or parameters are InputErrors naming `where`.
// Multi-D entries: rotation (2D; 3D about `axis`), swirl (LeVeque 1996 time-reversing vortex, 2D),
// deformation (LeVeque 1996 3D deformation, T = 3 by default).
template <int D>
VelocityField<D> make_velocity(const std::string& name, Params& params, const std::string& where);

// One muparser expression per component, in x, y, z, t; the divergence by numerical differentiation with steps
// scaled to the box (Expression::derivative), zero for a uniform field.
template <int D>
VelocityField<D> make_expression_velocity(const std::vector<std::string>& components, const Box<D>& box,
                                          const std::string& where);

// A user divergence for an expression field (`velocity.div`), exact where numerical differentiation is not: it
// must agree with the numerical divergence at sample points of the box up to t_end, else InputError naming `where`.
template <int D>
void attach_expression_divergence(VelocityField<D>& v, const std::string& text, const Box<D>& box, double t_end,
                                  const std::string& where);

// A user potential for an expression field: 2D stream function psi(x, y, t) (one expression), 3D vector potential
// A(x, y, z, t) (three). It must reproduce u (checked at sample points of the box up to t_end, else InputError
// naming `where`); the FV face fluxes then come from it and the field is divergence-free.
template <int D>
void attach_expression_potential(VelocityField<D>& v, const std::vector<std::string>& components, const Box<D>& box,
                                 double t_end, const std::string& where);

std::vector<std::string> velocity_names();

// Time for the 1D field a + b sin(pi k x), |b| < |a|, to carry a point from 0 to x (continuous in x);
// the closed form through atan, integral of dx / (a + b sin(kappa x)).
double sine_velocity_travel_time(double a, double b, double kappa, double x);
double sine_velocity_position(double a, double b, double kappa, double travel_time);

}  // namespace masslab::core
