// A user expression in x, y, z and t, parsed once by muparser and evaluated many times.
// Copies share one set of parsers, one per OpenMP thread (and one behind a lock for other threads), so an
// Expression is cheap to copy and may be evaluated from parallel loops.
#pragma once

#include <memory>
#include <string>

namespace masslab::core {

class Expression {
 public:
  // Throws std::invalid_argument with muparser's message if the text does not parse or names other variables.
  explicit Expression(const std::string& text);
  double operator()(double x, double y, double z, double t) const;
  // d/d(variable), variable 0..3 = x, y, z, t, by GSL's central difference with Richardson extrapolation
  // (gsl_deriv_central) from an absolute first step `step` (a fraction of the domain, not of |x|: muparser's own
  // Diff steps 1e-7 |x|, whose error grows without bound near x = 0). About 1e-11 relative on smooth data.
  double derivative(int variable, double x, double y, double z, double t, double step) const;
  // The fixed five-point central difference (f(-2h) - 8 f(-h) + 8 f(h) - f(2h)) / (12 h), itself a Richardson
  // extrapolation of two centred differences: error h^4 f^(5) / 30, four evaluations (half of derivative()).
  double central_difference(int variable, double x, double y, double z, double t, double h) const;
  const std::string& text() const;

 private:
  struct State;
  std::shared_ptr<State> state_;
};

}  // namespace masslab::core
