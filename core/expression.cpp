// Expression: muparser with the variables x, y, z, t and the constants _pi and _e.
#include "core/expression.hpp"

#include <muParser.h>

#include <stdexcept>

namespace masslab::core {

struct Expression::State {
  mu::Parser parser;
  double var[4] = {0, 0, 0, 0};
  std::string text;
};

Expression::Expression(const std::string& text) : state_(std::make_shared<State>()) {
  state_->text = text;
  try {
    auto& p = state_->parser;
    p.DefineVar("x", &state_->var[0]);
    p.DefineVar("y", &state_->var[1]);
    p.DefineVar("z", &state_->var[2]);
    p.DefineVar("t", &state_->var[3]);
    p.SetExpr(text);
    p.Eval();  // parses and reports undefined names or syntax errors now, not mid-run
  } catch (const mu::Parser::exception_type& e) {
    throw std::invalid_argument(e.GetMsg());
  }
}

double Expression::operator()(double x, double y, double z, double t) const {
  auto& s = *state_;
  s.var[0] = x;
  s.var[1] = y;
  s.var[2] = z;
  s.var[3] = t;
  return s.parser.Eval();
}

double Expression::derivative(int variable, double x, double y, double z, double t) const {
  auto& s = *state_;
  s.var[0] = x;
  s.var[1] = y;
  s.var[2] = z;
  s.var[3] = t;
  return s.parser.Diff(&s.var[variable], s.var[variable]);
}

const std::string& Expression::text() const { return state_->text; }

}  // namespace masslab::core
