// What a grid solver (finite volumes, strong form) writes at a checkpoint: its unknowns, the rounding its
// compensated update carries into the next step (empty for ARKODE), time, step and stage-evaluation counts,
// the largest CFL number it ran at, and where it is in its run of equal steps
// (core/checkpoint.hpp has the byte format: raw doubles, so a restart is bit-identical).
#pragma once

#include <istream>
#include <ostream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "core/checkpoint.hpp"
#include "core/segment_plan.hpp"

namespace masslab::core {

struct GridSolverState {
  std::vector<double> y;
  std::vector<double> carry;  // empty, or one entry per unknown
  double t = 0.0;
  long steps = 0, evaluations = 0;
  double cfl_used = 0.0;

  void save(std::ostream& out, const std::string& tag, const SegmentPlan& segment) const {
    put_tag(out, tag);
    put_f64s(out, y);
    put_f64s(out, carry);
    put_f64(out, t);
    put_i64(out, steps);
    put_i64(out, evaluations);
    put_f64(out, cfl_used);
    segment.save(out);
  }

  // Reads what save wrote (`count` unknowns, named `what` in errors) and the segment plan into `segment`.
  static GridSolverState load(std::istream& in, const std::string& tag, std::size_t count, const std::string& what,
                              SegmentPlan& segment) {
    expect_tag(in, tag);
    GridSolverState s;
    s.y = get_f64s(in, count, what);
    s.carry = get_f64s(in);
    if (!s.carry.empty() && s.carry.size() != count)
      throw CheckpointError(fmt::format("{} values of carried rounding for {} {}", s.carry.size(), count, what));
    s.t = get_f64(in);
    s.steps = get_i64(in);
    s.evaluations = get_i64(in);
    s.cfl_used = get_f64(in);
    segment.load(in);
    return s;
  }
};

}  // namespace masslab::core
