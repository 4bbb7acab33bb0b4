// The StepPlan of the advance_to call in progress, kept by the solver so that a checkpoint taken between two of
// its equal steps resumes the very same steps: StepPlan(t0, t_end, dt) with `taken` steps replayed gives the
// same times bit for bit (a new plan from the restart time would divide the rest of the interval afresh).
#pragma once

#include <istream>
#include <ostream>

#include "core/checkpoint.hpp"
#include "core/step_plan.hpp"

namespace masslab::core {

class SegmentPlan {
 public:
  // The plan from t to t_end. A plan loaded from a checkpoint that ends at t_end and has equal steps goes on where
  // it stopped; otherwise a new one starts at t with planned_dt() (0: each step chooses its own size).
  template <class PlannedDt>
  StepPlan begin(double t, double t_end, PlannedDt&& planned_dt) {
    const bool resume = loaded_ && t_end_ == t_end && dt_ > 0;
    loaded_ = false;
    if (!resume) {
      t0_ = t;
      t_end_ = t_end;
      dt_ = planned_dt();
      taken_ = 0;
    }
    StepPlan plan(t0_, t_end_, dt_);
    for (long k = 0; k < taken_; ++k) plan.next(0.0);
    if (resume && plan.time() != t)
      throw CheckpointError("corrupt (the step plan does not reach the checkpoint's time)");
    return plan;
  }
  void step_taken() { ++taken_; }

  void save(std::ostream& out) const {
    put_tag(out, "step plan");
    put_f64(out, t0_);
    put_f64(out, t_end_);
    put_f64(out, dt_);
    put_i64(out, taken_);
  }
  void load(std::istream& in) {
    expect_tag(in, "step plan");
    t0_ = get_f64(in);
    t_end_ = get_f64(in);
    dt_ = get_f64(in);
    taken_ = get_i64(in);
    if (taken_ < 0) throw CheckpointError("corrupt (a negative step count in the step plan)");
    loaded_ = true;
  }

 private:
  double t0_ = 0, t_end_ = 0, dt_ = 0;
  long taken_ = 0;
  bool loaded_ = false;
};

}  // namespace masslab::core
