// The registration list: one line per solver.
#include "compare/solver_registry.hpp"

#include "fv/fv_solver.hpp"
#include "fv/strong_method.hpp"
#include "sph/sph_solver.hpp"

namespace masslab::compare {

const std::vector<SolverEntry>& solver_registry() {
  static const std::vector<SolverEntry> entries = {
      SolverEntry::of<fv::FvMethod>(),
      SolverEntry::of<fv::StrongMethod>(),
      SolverEntry::of<sph::SphMethod>(),
  };  // immutable table, built once
  return entries;
}

std::string solver_names() {
  std::string s;
  for (const auto& e : solver_registry()) s += (s.empty() ? "" : ", ") + e.name();
  return s;
}

const SolverEntry& solver_entry(const std::string& name, const std::string& where, const std::string& key) {
  for (const auto& e : solver_registry())
    if (e.name() == name) return e;
  throw core::InputError(where, key, name, "unknown solver (known: " + solver_names() + ")");
}

template <int D>
void validate_solver_tables(const core::Case<D>& c) {
  for (const auto& [name, table] : c.solver_tables) {
    bool known = false;
    for (const auto& e : solver_registry()) known = known || e.name() == name;
    if (!known) table.fail("unknown table (solver tables: " + solver_names() + ")");
  }
  for (const auto& e : solver_registry()) e.validate(c);
}

template void validate_solver_tables<1>(const core::Case<1>&);
template void validate_solver_tables<2>(const core::Case<2>&);
template void validate_solver_tables<3>(const core::Case<3>&);

}  // namespace masslab::compare
