// The registry's entry for the strong form (compare/solver_registry.cpp): make_strong_solver and
// validate_strong_settings under the method-struct names every solver folder provides.
#pragma once

#include <memory>

#include "fv/strong_difference.hpp"
#include "fv/strong_solver.hpp"

namespace masslab::fv {

struct StrongMethod {
  static constexpr const char* kName = "strong";
  static constexpr const char* kSummary =
      "strong form: finite differences at points (advective or conservative)";
  static constexpr const char* kSchemeKey = "strong.difference";
  static constexpr const char* kIntegratorKey = "strong.integrator";
  static std::vector<std::string> scheme_names() { return strong_difference_names(); }
  template <int D>
  static std::unique_ptr<core::Solver<D>> make(const core::Case<D>& c, const core::SolverOptions& o) {
    return make_strong_solver<D>(c, o);
  }
  template <int D>
  static void validate(const core::Case<D>& c) {
    validate_strong_settings<D>(c);
  }
};

}  // namespace masslab::fv
