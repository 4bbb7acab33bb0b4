// A user expression in x, y, z and t, parsed once by muparser and evaluated many times.
// Copies share one parser, so an Expression is cheap to copy but must not be evaluated from two threads at once.
#pragma once

#include <memory>
#include <string>

namespace masslab::core {

class Expression {
 public:
  // Throws std::invalid_argument with muparser's message if the text does not parse or names other variables.
  explicit Expression(const std::string& text);
  double operator()(double x, double y, double z, double t) const;
  // d/d(variable) by muparser's numerical differentiation; variable 0..3 = x, y, z, t.
  double derivative(int variable, double x, double y, double z, double t) const;
  const std::string& text() const;

 private:
  struct State;
  std::shared_ptr<State> state_;
};

}  // namespace masslab::core
