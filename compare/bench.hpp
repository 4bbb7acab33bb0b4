// Benchmarks (DESIGN.md section 5): throughput of the FV operator in cell-stage updates per second, and
// work-precision sweeps (error against wall time over schemes and resolutions). Figures, not tests.
#pragma once

#include <string>
#include <vector>

#include "compare/measure.hpp"
#include "core/butcher_tableau.hpp"
#include "fv/fv_solver.hpp"
#include "core/case.hpp"

namespace masslab::compare {

struct FvThroughput {
  std::string scheme, integrator, grid;
  int threads = 1;
  long steps = 0;
  int repeats = 1;
  double cells = 0, wall_s = 0, cell_stage_updates_per_s = 0;  // wall_s: the fastest repeat
  double bytes_per_cell_stage = 0;  // estimated memory traffic (see bench.cpp)
  std::array<long, 3> face_rows{}, skipped_rows{};
  int active_axes = 0;
};

// Runs `steps` time steps of the case's FV settings (after one warm-up step) and times them, `repeats` times;
// the fastest repeat counts (the least disturbed by other processes).
template <int D>
FvThroughput fv_throughput(const core::Case<D>& c, long steps, int repeats = 3);

struct WorkPrecisionPoint {
  std::string scheme;
  int N = 0;
  double rel_L1 = 0, wall_s = 0;
  long steps = 0;
};

// Every scheme at every resolution: relative L1 at t_end against wall time of the run.
template <int D>
std::vector<WorkPrecisionPoint> work_precision(const core::Case<D>& c, const std::vector<std::string>& schemes,
                                               const std::vector<int>& levels, std::optional<double> dt_power,
                                               double budget_s);

std::string throughput_json(const std::string& case_name, const FvThroughput& t);

}  // namespace masslab::compare
