// fv_throughput and work_precision.
#include "compare/bench.hpp"

#include <omp.h>

#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "compare/json_writer.hpp"

namespace masslab::compare {

template <int D>
FvThroughput fv_throughput(const core::Case<D>& c, long steps) {
  fv::FvSolver<D> solver(c);
  const double dt = solver.cfl_time_step();
  const double dt_step = std::isfinite(dt) ? dt : c.t_end / (steps + 1);
  solver.advance_to(dt_step);  // warm-up: first touch of every array, face velocities
  const long evals0 = solver.stage_evaluations();
  const auto counters0 = solver.counters();
  const auto start = std::chrono::steady_clock::now();
  solver.advance_to(dt_step * (steps + 1));
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  FvThroughput t;
  t.scheme = c.fv.scheme;
  t.integrator = c.fv.integrator;
  for (int a = 0; a < D; ++a) t.grid += fmt::format("{}{}", a ? "x" : "", solver.grid().cells(a));
  t.threads = omp_get_max_threads();
  t.steps = solver.steps() - 1;
  t.cells = static_cast<double>(solver.grid().interior_size());
  t.wall_s = wall;
  const long evals = solver.stage_evaluations() - evals0;
  t.cell_stage_updates_per_s = t.cells * evals / wall;
  for (int a = 0; a < D; ++a) {
    t.face_rows[a] = solver.counters().face_rows[a] - counters0.face_rows[a];
    t.skipped_rows[a] = solver.counters().skipped_rows[a] - counters0.skipped_rows[a];
    if (t.face_rows[a] > 0) ++t.active_axes;
  }
  // Traffic per cell and stage, in doubles: copy into the ghosted array (read + write), the first swept axis
  // (read q, write dq/dt), each further axis (read q, read and write dq/dt), and the Runge-Kutta combination,
  // on average (s + 3) / 2 arrays per stage for an s-stage Butcher tableau (stage input and final update).
  const int stages = static_cast<int>(evals / std::max(1L, t.steps));
  const double rk = stages > 0 ? (stages + 3) / 2.0 : 2.0;
  t.bytes_per_cell_stage = 8.0 * (2 + (t.active_axes > 0 ? 2 + 3 * (t.active_axes - 1) : 0) + rk);
  return t;
}

template <int D>
std::vector<WorkPrecisionPoint> work_precision(const core::Case<D>& c, const std::vector<std::string>& schemes,
                                               const std::vector<int>& levels, std::optional<double> dt_power,
                                               double budget_s) {
  std::vector<WorkPrecisionPoint> out;
  for (const auto& s : schemes) {
    core::Case<D> base = c;
    base.fv.scheme = s;
    const auto table = converge_fv(base, levels, dt_power);
    for (const auto& l : table.levels) out.push_back({s, l.N, l.rel_L1, l.wall_s, l.steps});
    if (!table.levels.empty() && table.levels.back().wall_s > budget_s) break;
  }
  return out;
}

std::string throughput_json(const std::string& case_name, const FvThroughput& t) {
  JsonWriter w;
  w.begin_object().field("case", case_name).key("throughput").begin_object();
  w.field("solver", "fv").field("scheme", t.scheme).field("integrator", t.integrator).field("grid", t.grid);
  w.field("threads", t.threads).field("steps", t.steps).field("cells", t.cells).field("wall_s", t.wall_s);
  w.field("cell_stage_updates_per_s", t.cell_stage_updates_per_s);
  w.field("bytes_per_cell_stage_estimate", t.bytes_per_cell_stage);
  w.field("memory_traffic_GB_per_s_estimate", t.cell_stage_updates_per_s * t.bytes_per_cell_stage * 1e-9);
  w.key("face_rows").begin_array();
  for (long v : t.face_rows) w.value(v);
  w.end_array().key("skipped_rows").begin_array();
  for (long v : t.skipped_rows) w.value(v);
  w.end_array().end_object().end_object();
  return w.str() + "\n";
}

#define MASSLAB_INSTANTIATE(D)                                                                              \
  template FvThroughput fv_throughput<D>(const core::Case<D>&, long);                                       \
  template std::vector<WorkPrecisionPoint> work_precision<D>(const core::Case<D>&,                          \
                                                             const std::vector<std::string>&,               \
                                                             const std::vector<int>&, std::optional<double>, \
                                                             double);
MASSLAB_INSTANTIATE(1)
MASSLAB_INSTANTIATE(2)
MASSLAB_INSTANTIATE(3)
#undef MASSLAB_INSTANTIATE

}  // namespace masslab::compare
