// Where the tests find the case catalogue, and a loader for one-dimensional cases with overrides.
#pragma once

#include <string>
#include <vector>

#include "core/case.hpp"

#ifndef MASSLAB_CASES_DIR
#error "MASSLAB_CASES_DIR must be defined by the build"
#endif

namespace masslab::tests {

inline std::string case_path(const std::string& name) { return std::string(MASSLAB_CASES_DIR) + "/" + name + ".toml"; }

template <int D = 1>
core::Case<D> load(const std::string& name, const std::vector<std::string>& sets = {}) {
  return std::get<core::Case<D>>(core::load_case(case_path(name), sets));
}

}  // namespace masslab::tests
