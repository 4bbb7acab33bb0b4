// Kernel properties by GSL quadrature: the integral sigma_D integral_0^s f(q) S_D q^(D-1) dq (surface measure
// S_D = 2, 2 pi q, 4 pi q^2; gsl_integration_qag on each polynomial piece), the per-dimension second moment
// kappa2 = integral x_1^2 W / h^2 = (1/D) integral q^2 W, and from the marginal along x_1 (nested qagp) the zeroth
// and first moments; plus a pointwise symmetry error. Reference values: ../shared/reference/sph.md.
#pragma once

#include "sph/kernel.hpp"

namespace masslab::sph {

struct KernelProperties {
  KernelKind kernel = KernelKind::kCubic;
  int dim = 1;
  double support = 0;            // in units of h
  double integral = 0;           // radial quadrature; 1 for every kernel (the Gaussian renormalised)
  double marginal_integral = 0;  // the same by the x_1 marginal (an independent path)
  double first_moment = 0;       // integral x_1 W / h, by the marginal
  double second_moment = 0;      // kappa2
  double symmetry_error = 0;     // max over sample points of (|W(x) - W(-x)| + h |grad W(x) + grad W(-x)|) / W(0)
  double outside_max = 0;        // max |W| + h |grad W| at sample points on or beyond the support, over W(0)
  double truncation_loss = 0;    // Gaussian: mass the cut at q = 3 removes before renormalisation; 0 otherwise
};

template <int D>
KernelProperties kernel_properties(KernelKind kernel);

}  // namespace masslab::sph
