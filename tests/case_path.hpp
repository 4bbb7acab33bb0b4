// Where the tests find the case catalogue, a loader for its cases with overrides, and case files written from
// a test's own text.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/case.hpp"
#include "core/grid.hpp"

#ifndef MASSLAB_CASES_DIR
#error "MASSLAB_CASES_DIR must be defined by the build"
#endif

namespace masslab::tests {

inline std::string case_path(const std::string& name) { return std::string(MASSLAB_CASES_DIR) + "/" + name + ".toml"; }

template <int D = 1>
core::Case<D> load(const std::string& name, const std::vector<std::string>& sets = {}) {
  return std::get<core::Case<D>>(core::load_case(case_path(name), sets));
}

// `text` written to a new file masslab_<tag>_<pid>_<n>.toml in the temporary folder; its path.
inline std::string write_case(const std::string& text, const std::string& tag = "case") {
  static int counter = 0;  // unique names within this test process
  const auto path =
      std::filesystem::temp_directory_path() /
      ("masslab_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(counter++) + ".toml");
  std::ofstream(path) << text;
  return path.string();
}

template <int D>
core::Case<D> load_text(const std::string& text, const std::vector<std::string>& sets = {}) {
  return std::get<core::Case<D>>(core::load_case(write_case(text), sets));
}

// n cells per axis over the case's box.
template <int D>
core::Grid<D> grid_of(const core::Case<D>& c, int n) {
  core::Index<D> cells;
  cells.fill(n);
  return core::Grid<D>(c.box.lo, c.box.hi, cells);
}

}  // namespace masslab::tests
