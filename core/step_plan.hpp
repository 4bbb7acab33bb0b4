// Time steps from t0 to t_end for method-of-lines stepping: with a steady field, equal steps that land
// exactly on t_end (the CFL step taken once); otherwise the CFL step of the current time, the last one
// clipped to t_end. FvSolver, StrongSolver and SphSolver step with it; cfl_step gives the CFL step.
#pragma once

#include <algorithm>
#include <cmath>

namespace masslab::core {

class StepPlan {
 public:
  // planned_dt > 0: equal steps of at most planned_dt; planned_dt = 0: next() takes each step's size.
  StepPlan(double t0, double t_end, double planned_dt) : t0_(t0), t_(t0), t_end_(t_end) {
    if (planned_dt > 0) {
      count_ = std::max(1L, static_cast<long>(std::ceil((t_end - t0) / planned_dt * (1 - 1e-12))));
      dt_ = (t_end - t0) / count_;
    }
    finished_ = !(t_end > t0);
  }
  bool done() const { return finished_; }
  bool planned() const { return count_ > 0; }  // equal steps: next() ignores its argument
  double time() const { return t_; }
  // The size of the step that starts at time(), given the CFL step there (unused for planned steps); time()
  // moves to the step's end.
  double next(double cfl_dt) {
    double dt;
    if (count_ > 0) {
      dt = dt_;
      ++taken_;
      finished_ = taken_ == count_;
      t_ = finished_ ? t_end_ : t0_ + static_cast<double>(taken_) * dt_;
    } else {
      dt = cfl_dt;
      finished_ = t_ + dt >= t_end_ - 1e-12 * std::max(1.0, std::abs(t_end_));
      if (finished_) dt = t_end_ - t_;
      t_ = finished_ ? t_end_ : t_ + dt;
    }
    return dt;
  }

 private:
  double t0_, t_, t_end_, dt_ = 0;
  long count_ = 0, taken_ = 0;
  bool finished_ = false;
};

// The CFL step at time t toward t_end: cfl / rate(t), rate = sum over axes of max |u . n| / dx. A
// time-dependent field may speed up within the step, so the largest rate at the start, middle and end of the
// provisional step is taken, twice: a field passing through zero (reversing flows) cannot hand out a huge
// step.
template <class Rate>
double cfl_step(Rate&& rate_at, double t, double t_end, double cfl, bool steady) {
  double dt = t_end - t;
  double rate = rate_at(t);
  for (int pass = 0; pass < 2 && !steady; ++pass) {
    const double trial = rate > 0 ? std::min(cfl / rate, t_end - t) : t_end - t;
    rate = std::max({rate, rate_at(t + 0.5 * trial), rate_at(t + trial)});
  }
  if (rate > 0) dt = std::min(dt, cfl / rate);
  return dt;
}

}  // namespace masslab::core
