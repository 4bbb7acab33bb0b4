// Exact density of rho_t + div(rho u) = 0 for a prescribed u (DESIGN.md section 3):
//   rho(x, t) = rho0(X) * exp(-integral_0^t div u(X(s), s) ds),  X the foot at t = 0 of the characteristic through x.
// Closed form where the velocity field offers one; otherwise the characteristic and the divergence integral are
// integrated backwards with GSL's odeiv2 (Runge-Kutta-Prince-Dormand 8(9)) to a tight tolerance.
#pragma once

#include <utility>

#include "core/box.hpp"
#include "core/profile.hpp"
#include "core/velocity.hpp"

namespace masslab::core {

template <int D>
class ExactSolution {
 public:
  enum class Path { kClosedFormIfKnown, kCharacteristics };
  ExactSolution(Box<D> box, Profile<D> rho0, VelocityField<D> u, Path path = Path::kClosedFormIfKnown);

  double operator()(const Vec<D>& x, double t) const;
  // Foot X of the characteristic and the factor exp(-int div u), by the chosen path.
  std::pair<Vec<D>, double> characteristic(const Vec<D>& x, double t) const;
  bool closed_form() const { return use_closed_form_; }
  const Profile<D>& initial() const { return rho0_; }

 private:
  std::pair<Vec<D>, double> integrate_backwards(const Vec<D>& x, double t) const;
  Box<D> box_;
  Profile<D> rho0_;
  VelocityField<D> u_;
  bool use_closed_form_;
};

extern template class ExactSolution<1>;
extern template class ExactSolution<2>;
extern template class ExactSolution<3>;

}  // namespace masslab::core
