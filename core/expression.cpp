// Expression: muparser with the variables x, y, z, t and the constants _pi and _e; derivatives by GSL.
#include "core/expression.hpp"

#include <gsl/gsl_deriv.h>
#include <muParser.h>
#include <omp.h>

#include <algorithm>
#include <memory>
#include <mutex>
#include <numbers>
#include <vector>

#include <stdexcept>

namespace masslab::core {

// One parser per OpenMP thread, each with its own variables, so that cell averages may be computed in parallel
// (a muparser Parser evaluates in place; distinct parsers are independent). Threads numbered beyond the slots made
// at construction share the last slot under a lock.
struct Expression::State {
  struct Slot {
    mu::Parser parser;
    double var[4] = {0, 0, 0, 0};
  };
  std::vector<std::unique_ptr<Slot>> slots;
  std::mutex shared_slot;
  std::string text;

  template <class F>
  double with_slot(F&& f) {
    const auto thread = static_cast<std::size_t>(omp_get_thread_num());
    if (thread + 1 < slots.size()) return f(*slots[thread]);
    std::lock_guard<std::mutex> lock(shared_slot);
    return f(*slots.back());
  }
};

Expression::Expression(const std::string& text) : state_(std::make_shared<State>()) {
  state_->text = text;
  const int count = std::max(omp_get_max_threads(), omp_get_num_procs()) + 1;
  try {
    for (int k = 0; k < count; ++k) {
      auto slot = std::make_unique<State::Slot>();
      auto& p = slot->parser;
      p.DefineVar("x", &slot->var[0]);
      p.DefineVar("y", &slot->var[1]);
      p.DefineVar("z", &slot->var[2]);
      p.DefineVar("t", &slot->var[3]);
      // Debian's muparser 2.3.3 defines _pi as 3.141592653589 (8e-13 short), so sin(2*_pi*x) is not periodic
      // to round-off: the constants to full double precision.
      p.DefineConst("_pi", std::numbers::pi);
      p.DefineConst("_e", std::numbers::e);
      p.SetExpr(text);
      p.Eval();  // parses and reports undefined names or syntax errors now, not mid-run
      state_->slots.push_back(std::move(slot));
    }
  } catch (const mu::Parser::exception_type& e) {
    throw std::invalid_argument(e.GetMsg());
  }
}

double Expression::operator()(double x, double y, double z, double t) const {
  return state_->with_slot([&](State::Slot& s) {
    s.var[0] = x;
    s.var[1] = y;
    s.var[2] = z;
    s.var[3] = t;
    return s.parser.Eval();
  });
}

double Expression::derivative(int variable, double x, double y, double z, double t, double step) const {
  return state_->with_slot([&](State::Slot& s) {
    s.var[0] = x;
    s.var[1] = y;
    s.var[2] = z;
    s.var[3] = t;
    struct Along {
      State::Slot* slot;
      int variable;
    } along{&s, variable};
    gsl_function g;
    g.function = [](double v, void* p) {
      auto* a = static_cast<Along*>(p);
      a->slot->var[a->variable] = v;
      return a->slot->parser.Eval();
    };
    g.params = &along;
    const double at = s.var[variable];
    double result = 0.0, error = 0.0;
    gsl_deriv_central(&g, at, step, &result, &error);
    return result;
  });
}

double Expression::central_difference(int variable, double x, double y, double z, double t, double h) const {
  return state_->with_slot([&](State::Slot& s) {
    s.var[0] = x;
    s.var[1] = y;
    s.var[2] = z;
    s.var[3] = t;
    const double at = s.var[variable];
    auto f = [&](double offset) {
      s.var[variable] = at + offset;
      return s.parser.Eval();
    };
    const double a = f(-2 * h), b = f(-h), c = f(h), d = f(2 * h);
    s.var[variable] = at;
    return ((a - d) + 8 * (c - b)) / (12 * h);
  });
}

const std::string& Expression::text() const { return state_->text; }

}  // namespace masslab::core
