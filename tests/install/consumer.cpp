// Loads a case through the installed headers and libraries, runs the FV solver and checks mass conservation.
#include <cmath>
#include <cstdio>

#include "compare/measure.hpp"
#include "fv/fv_solver.hpp"
#include "core/case.hpp"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const auto any = masslab::core::load_case(argv[1], {"fv.cells=40"});
  const auto& c = std::get<masslab::core::Case<1>>(any);
  const auto r = masslab::compare::run_solver("fv", c, false);
  std::printf("%s: L1 %.3e, mass drift %.1e\n", c.name.c_str(), r.norms.L1, r.mass_drift);
  return std::abs(r.mass_drift) < 1e-12 && r.norms.L1 < 1e-2 ? 0 : 1;
}
