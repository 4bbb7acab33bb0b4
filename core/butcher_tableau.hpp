// Explicit Runge-Kutta tableaux shared by the native integrator and the ARKODE adapter:
//   y_{n+1} = y_n + dt sum_i b_i k_i,  k_i = f(t_n + c_i dt, y_n + dt sum_{j<i} a_ij k_j)   (Butcher 2016, ch. 3).
// SSP coefficients: Gottlieb, Shu & Tadmor 2001, SIAM Rev. 43:89. Embedded pairs for adaptive stepping.
#pragma once

#include <Eigen/Core>
#include <complex>
#include <string>
#include <vector>

namespace masslab::core {

struct ButcherTableau {
  std::string name;
  int order = 0;
  int embedded_order = 0;  // 0 when there is no embedded solution
  Eigen::MatrixXd a;       // strictly lower triangular, stages x stages
  Eigen::VectorXd b, c;
  Eigen::VectorXd b_embedded;  // empty when embedded_order == 0
  double ssp_coefficient = 0;  // 0 when the method is not strong-stability preserving
  // Two-register (Shu-Osher) form, where the method has one: Y_1 = y_n,
  // Y_{i+1} = alpha_i y_n + beta_i (Y_i + dt f(t_n + c_i dt, Y_i)), y_{n+1} = Y_{s+1}; empty otherwise.
  // The same method as (a, b, c), with other rounding and two arrays of storage (Shu & Osher 1988, JCP 77:439).
  std::vector<double> shu_osher_alpha, shu_osher_beta;
  int stages() const { return static_cast<int>(b.size()); }
};

// The catalogue: euler, ssprk2, ssprk3, rk4, heun-euler, bogacki-shampine, dormand-prince.
// Throws std::out_of_range naming the known tableaux for any other name.
const ButcherTableau& butcher_tableau(const std::string& name);
std::vector<std::string> butcher_tableau_names();

// Linear stability function R(z) = 1 + z b^T (I - z A)^{-1} 1 (Eigen's LU on the small complex system).
std::complex<double> stability_function(const ButcherTableau& tableau, std::complex<double> z);

}  // namespace masslab::core
