// The solvers compare/ knows, by name: each entry builds a core::Solver<D> from a case and checks the case's
// settings for it. An entry comes from a method struct in the solver's own folder (fv::FvMethod,
// fv::StrongMethod, sph::SphMethod: kName, kSummary, make<D>, validate<D>), so adding a solver is its folder
// plus one line in solver_registry.cpp.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/case.hpp"
#include "core/solver.hpp"

namespace masslab::compare {

class SolverEntry {
 public:
  template <class Method>
  static SolverEntry of() {
    SolverEntry e;
    e.name_ = Method::kName;
    e.summary_ = Method::kSummary;
    e.scheme_key_ = Method::kSchemeKey;
    e.integrator_key_ = Method::kIntegratorKey;
    e.scheme_names_ = Method::scheme_names();
    e.make_ = {&Method::template make<1>, &Method::template make<2>, &Method::template make<3>};
    e.validate_ = {&Method::template validate<1>, &Method::template validate<2>,
                   &Method::template validate<3>};
    return e;
  }
  const std::string& name() const { return name_; }
  const std::string& summary() const { return summary_; }
  // The case key of the solver's main choice (fv.scheme, strong.difference, sph.kernel), the names it takes,
  // and the key of its time integrator: what a work-precision study varies.
  const std::string& scheme_key() const { return scheme_key_; }
  const std::vector<std::string>& scheme_names() const { return scheme_names_; }
  const std::string& integrator_key() const { return integrator_key_; }
  template <int D>
  std::unique_ptr<core::Solver<D>> make(const core::Case<D>& c, const core::SolverOptions& o) const {
    return std::get<D - 1>(make_)(c, o);
  }
  template <int D>
  void validate(const core::Case<D>& c) const {
    std::get<D - 1>(validate_)(c);
  }

 private:
  template <int D>
  using Make = std::unique_ptr<core::Solver<D>> (*)(const core::Case<D>&, const core::SolverOptions&);
  template <int D>
  using Validate = void (*)(const core::Case<D>&);
  std::string name_, summary_, scheme_key_, integrator_key_;
  std::vector<std::string> scheme_names_;
  std::tuple<Make<1>, Make<2>, Make<3>> make_;
  std::tuple<Validate<1>, Validate<2>, Validate<3>> validate_;
};

// Every registered solver, in the order reports list them.
const std::vector<SolverEntry>& solver_registry();
// The entry of `name`; InputError naming `where` and the known names otherwise.
const SolverEntry& solver_entry(const std::string& name, const std::string& where = "command line",
                                const std::string& key = "--solver");
// "fv, strong, sph"
std::string solver_names();

// Rejects a top-level table that no registered solver reads (an "unknown key" error at its line), and checks
// the settings of every registered solver.
template <int D>
void validate_solver_tables(const core::Case<D>& c);

}  // namespace masslab::compare
