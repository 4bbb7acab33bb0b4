// Run-time choice of time integrator by name: the native explicit Runge-Kutta methods of the catalogue or the
// adaptive ARKODE integrator with an embedded pair (Butcher 2016, ch. 3; Reynolds et al., ACM TOMS 49:2,
// 2023).
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include "core/communicator.hpp"
#include "core/time_integrator.hpp"

namespace masslab::core {

struct IntegratorOptions {
  double rtol = 1e-6;                             // adaptive ARKODE only
  double atol = 1e-10;                            // adaptive ARKODE only
  std::string arkode_table = "bogacki-shampine";  // must have an embedded solution
  // ARKODE on a distributed state (more than one rank): each rank holds its part of y, and the error norm is
  // reduced over the ranks (core/arkode_integrator.hpp).
  std::shared_ptr<const Communicator> communicator;
};

// euler, ssprk2, ssprk3, rk4: native ExplicitRungeKutta (fixed step). arkode: adaptive ArkodeIntegrator with
// the embedded tableau opt.arkode_table. Throws std::invalid_argument for any other name or a tableau without
// embedding.
std::unique_ptr<TimeIntegrator> make_time_integrator(const std::string& name, RhsFunction rhs,
                                                     std::size_t size, const IntegratorOptions& opt = {});

}  // namespace masslab::core
