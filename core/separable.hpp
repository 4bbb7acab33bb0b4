// Separable profiles and their cheap cell averages. A profile of the form
//   rho0(x) = offset + sum_t c_t prod_a f_{t,a}(x_a)
// (Gaussians, boxes: one term; sin(pi k . x): the 2^(D-1) odd terms of Im prod_a (cos + i sin)(pi k_a x_a))
// has, under a tensor Gauss-Legendre rule of n points per axis, the cell average
//   avg = offset + sum_t c_t prod_a (1/2) sum_j w_j f_{t,a}(mid_a + half_a xi_j),
// the same rule as the n^D-node sum up to round-off, from D rows of one-dimensional averages (n evaluations per
// cell and axis, shared by all cells of a slab) instead of n^D evaluations per cell. Characteristics that map
// each axis on its own (uniform translation, the linear field; periodic wrapping is per axis too) keep the form.
#pragma once

#include <array>
#include <functional>
#include <vector>

#include "core/grid.hpp"
#include "core/quadrature.hpp"
#include "core/vec.hpp"

namespace masslab::core {

template <int D>
struct SeparableTerm {
  double coefficient = 1.0;
  std::array<std::function<double(double)>, D> factor;  // f_{t,a}(x_a)
};

template <int D>
struct SeparableForm {
  double offset = 0.0;
  std::vector<SeparableTerm<D>> terms;
};

// A profile's value that also carries its separable form. The call is the profile's own formula (point values
// stay what they were); cell_averages finds the form through std::function::target.
template <int D>
struct SeparableFunction {
  std::function<double(const Vec<D>&)> pointwise;
  SeparableForm<D> form;
  double operator()(const Vec<D>& x) const { return pointwise(x); }
};

// The form behind f, or nullptr when f is not a SeparableFunction.
template <int D>
const SeparableForm<D>* separable_form(const std::function<double(const Vec<D>&)>& f) {
  const auto* s = f.template target<SeparableFunction<D>>();
  return s ? &s->form : nullptr;
}

// Whether the separable averages reproduce the rule `spec` names: the fixed tensor rule in 2D and 3D (1D has
// nothing to factor; adaptive and error-controlled rules act on whole cells).
template <int D>
bool separable_rule_applies(const QuadratureSpec& spec) {
  return D > 1 && !spec.adaptive && !spec.error_controlled;
}

// Averages of the form over every interior cell of the grid (x fastest) by spec.points Gauss-Legendre points per
// axis. Independent of the thread count.
template <int D>
std::vector<double> separable_cell_averages(const Grid<D>& grid, const SeparableForm<D>& form,
                                            const QuadratureSpec& spec);

// The form composed with a per-axis map: x_a -> foot_a(x_a), every term scaled by `factor` (exact solutions
// rho0(X(x)) * factor of characteristics that map each axis on its own).
template <int D>
SeparableForm<D> composed(const SeparableForm<D>& form, std::array<std::function<double(double)>, D> foot,
                          double factor);

extern template std::vector<double> separable_cell_averages<1>(const Grid<1>&, const SeparableForm<1>&,
                                                               const QuadratureSpec&);
extern template std::vector<double> separable_cell_averages<2>(const Grid<2>&, const SeparableForm<2>&,
                                                               const QuadratureSpec&);
extern template std::vector<double> separable_cell_averages<3>(const Grid<3>&, const SeparableForm<3>&,
                                                               const QuadratureSpec&);

}  // namespace masslab::core
