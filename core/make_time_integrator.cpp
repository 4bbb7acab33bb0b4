// Maps an integrator name from a case file or the command line to a TimeIntegrator, once, before stepping.
#include "core/make_time_integrator.hpp"

#include <stdexcept>

#include "core/arkode_integrator.hpp"
#include "core/butcher_tableau.hpp"

namespace masslab::core {

std::unique_ptr<TimeIntegrator> make_time_integrator(const std::string& name, RhsFunction rhs,
                                                     std::size_t size, const IntegratorOptions& opt) {
  if (name == "euler" || name == "ssprk2" || name == "ssprk3" || name == "rk4")
    return std::make_unique<ExplicitRungeKutta>(butcher_tableau(name), std::move(rhs), size);
  if (name == "arkode") {
    const ButcherTableau* tableau = nullptr;
    try {
      tableau = &butcher_tableau(opt.arkode_table);
    } catch (const std::out_of_range& e) {
      throw std::invalid_argument(std::string("arkode table: ") + e.what());
    }
    if (tableau->b_embedded.size() == 0) {
      std::string embedded;
      for (const auto& n : butcher_tableau_names())
        if (butcher_tableau(n).b_embedded.size() != 0) embedded += (embedded.empty() ? "" : ", ") + n;
      throw std::invalid_argument(
          "arkode table '" + opt.arkode_table +
          "' has no embedded solution, so it cannot drive adaptive steps (embedded: " + embedded + ")");
    }
    return ArkodeIntegrator::adaptive_step(*tableau, std::move(rhs), size, opt.rtol, opt.atol, opt.communicator);
  }
  throw std::invalid_argument("unknown time integrator '" + name +
                              "' (valid: euler, ssprk2, ssprk3, rk4, arkode)");
}

}  // namespace masslab::core
