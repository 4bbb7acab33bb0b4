// Expression: muparser with the variables x, y, z, t and the constants _pi and _e.
#include "core/expression.hpp"

#include <muParser.h>
#include <omp.h>

#include <algorithm>
#include <memory>
#include <mutex>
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

double Expression::derivative(int variable, double x, double y, double z, double t) const {
  return state_->with_slot([&](State::Slot& s) {
    s.var[0] = x;
    s.var[1] = y;
    s.var[2] = z;
    s.var[3] = t;
    return s.parser.Diff(&s.var[variable], s.var[variable]);
  });
}

const std::string& Expression::text() const { return state_->text; }

}  // namespace masslab::core
