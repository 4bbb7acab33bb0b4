// fv_throughput and work_precision.
#include "compare/bench.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "compare/json_writer.hpp"
#include "fv/scheme.hpp"

namespace masslab::compare {

template <int D>
FvThroughput fv_throughput(const core::Case<D>& c, long steps, int repeats,
                           std::shared_ptr<const core::Communicator> comm) {
  // steps * repeats in double: a long product could overflow, and a zero count would divide by zero below.
  if (steps < 1 || repeats < 1) throw std::invalid_argument("fv_throughput: steps and repeats must be >= 1");
  fv::FvRunOptions options;
  if (comm && comm->size() > 1)
    options.communicator = comm;
  else
    comm = nullptr;
  fv::FvSolver<D> solver(c, options);
  const double dt = *solver.cfl_time_step();
  const double dt_step =
      std::isfinite(dt) ? dt : c.t_end / (static_cast<double>(steps) * static_cast<double>(repeats) + 1.0);
  solver.advance_to(dt_step);  // warm-up: first touch of every array, face velocities
  const long evals0 = solver.stage_evaluations();
  const auto counters0 = solver.counters();
  FvThroughput t;
  t.wall_s = std::numeric_limits<double>::infinity();
  for (int k = 0; k < repeats; ++k) {
    if (comm) (void)comm->max(0.0);  // the ranks start together
    const auto start = std::chrono::steady_clock::now();
    solver.advance_to(dt_step * (1.0 + static_cast<double>(k + 1) * static_cast<double>(steps)));
    double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (comm) wall = comm->max(wall);  // a step lasts as long as its slowest rank
    t.wall_s = std::min(t.wall_s, wall);
  }
  t.scheme = solver.fv_settings().scheme;
  t.integrator = solver.fv_settings().integrator;
  for (int a = 0; a < D; ++a) t.grid += fmt::format("{}{}", a ? "x" : "", solver.grid().global_cells()[a]);
  t.threads = omp_get_max_threads();
  t.steps = steps;
  t.repeats = repeats;
  t.cells = static_cast<double>(comm ? comm->sum(static_cast<long>(solver.grid().interior_size()))
                                     : static_cast<long>(solver.grid().interior_size()));
  if (comm) t.ranks = comm->size();
  const long evals = (solver.stage_evaluations() - evals0) / repeats;
  t.cell_stage_updates_per_s = t.cells * evals / t.wall_s;
  for (int a = 0; a < D; ++a) {
    t.face_rows[a] = (solver.counters().face_rows[a] - counters0.face_rows[a]) / repeats;
    t.skipped_rows[a] = (solver.counters().skipped_rows[a] - counters0.skipped_rows[a]) / repeats;
    t.faces[a] = (solver.counters().faces[a] - counters0.faces[a]) / repeats;
    if (comm)
      t.face_rows[a] = comm->sum(t.face_rows[a]), t.skipped_rows[a] = comm->sum(t.skipped_rows[a]),
      t.faces[a] = comm->sum(t.faces[a]);
    if (t.face_rows[a] > 0) ++t.active_axes;
  }
  t.forked_stages = solver.counters().forked_stages - counters0.forked_stages;
  t.serial_stages = solver.counters().serial_stages - counters0.serial_stages;
  if (comm) t.forked_stages = comm->sum(t.forked_stages), t.serial_stages = comm->sum(t.serial_stages);
  t.divisions_per_face = fv::scheme_info(t.scheme).divisions_per_face;
  double faces = 0;
  for (int a = 0; a < D; ++a) faces += static_cast<double>(t.faces[a]);
  if (evals > 0)
    t.divisions_per_cell_stage = t.divisions_per_face * faces / (t.cells * static_cast<double>(evals));
  if (const auto* halo = solver.halo()) {
    t.halo_messages = static_cast<int>(comm->max(halo->messages()));
    t.halo_bytes = comm->max(static_cast<double>(halo->bytes()));
  }
  // Traffic per cell and stage, in doubles, of the fused sweep (FusedRungeKutta): the stage input is read
  // once (neighbour rows and planes come from cache) and the stage output written once; a two-register form
  // reads y where it is weighted; a Butcher form reads y and the stored k_j it needs, and writes k_i where a
  // later stage needs it. Averaged over the stages; write-allocate reads are not counted.
  const auto& tableau =
      core::butcher_tableau(solver.fv_settings().integrator == "arkode" ? solver.fv_settings().arkode_table
                                                                        : solver.fv_settings().integrator);
  const int s = tableau.stages();
  double doubles = 0;
  for (int i = 0; i < s && !tableau.shu_osher_alpha.empty(); ++i)
    doubles += 2 + (tableau.shu_osher_alpha[i] != 0.0);  // input, output, and y where it is weighted
  doubles += 2;  // the update of the step reads and writes its carried rounding (core::add_compensated)
  for (int i = 0; i < s && tableau.shu_osher_alpha.empty(); ++i) {
    const bool last = i + 1 == s;
    doubles += 2;             // stage input, stage output (y itself in the last stage)
    if (i > 0) doubles += 1;  // y, the base of the combination (the input itself in the first stage)
    for (int j = 0; j < i; ++j)
      if ((last ? tableau.b[j] : tableau.a(i + 1, j)) != 0.0) doubles += 1;  // stored k_j read
    bool keep = !last && tableau.b[i] != 0.0;
    for (int l = i + 2; l < s; ++l) keep = keep || tableau.a(l, i) != 0.0;
    if (keep) doubles += 1;  // k_i written
  }
  t.bytes_per_cell_stage = 8.0 * doubles / s;
  return t;
}

std::string throughput_json(const std::string& case_name, const FvThroughput& t,
                            const std::optional<TriadBandwidth>& triad,
                            const std::optional<DivisionRate>& divider) {
  JsonWriter w;
  w.begin_object().field("case", case_name).key("throughput").begin_object();
  w.field("solver", "fv").field("scheme", t.scheme).field("integrator", t.integrator).field("grid", t.grid);
  w.field("threads", t.threads)
      .field("steps", t.steps)
      .field("repeats", t.repeats)
      .field("cells", t.cells)
      .field("wall_s", t.wall_s);
  w.field("cell_stage_updates_per_s", t.cell_stage_updates_per_s);
  w.field("forked_stages", t.forked_stages).field("serial_stages", t.serial_stages);
  if (t.ranks > 1) {
    w.field("ranks", t.ranks)
        .field("cell_stage_updates_per_s_per_rank", t.cell_stage_updates_per_s / t.ranks);
    w.field("halo_messages_per_stage_busiest_rank", t.halo_messages);
    w.field("halo_bytes_per_stage_busiest_rank", t.halo_bytes);
  }
  w.field("bytes_per_cell_stage_estimate", t.bytes_per_cell_stage);
  const double gb_s = t.cell_stage_updates_per_s * t.bytes_per_cell_stage * 1e-9;
  w.field("memory_traffic_GB_per_s_estimate", gb_s);
  if (triad) {
    w.field("triad_GB_per_s", triad->GB_per_s).field("fraction_of_triad", gb_s / triad->GB_per_s);
    w.field("triad_array_MiB", triad->array_MiB).field("triad_threads", triad->threads);
    w.field("triad_repeats", triad->repeats);
  }
  w.field("divisions_per_cell_stage", t.divisions_per_cell_stage);
  if (divider && t.divisions_per_cell_stage > 0) {
    const double rate = t.cell_stage_updates_per_s * t.divisions_per_cell_stage;
    w.field("division_rate_per_s", divider->per_s).field("fraction_of_division_rate", rate / divider->per_s);
    w.field("division_roof_cell_stage_updates_per_s", divider->per_s / t.divisions_per_cell_stage);
    w.field("division_rate_threads", divider->threads).field("division_rate_repeats", divider->repeats);
  }
  w.key("face_rows").begin_array();
  for (long v : t.face_rows) w.value(v);
  w.end_array().key("skipped_rows").begin_array();
  for (long v : t.skipped_rows) w.value(v);
  w.end_array().key("faces_computed").begin_array();
  for (long v : t.faces) w.value(v);
  w.end_array().end_object().end_object();
  return w.str() + "\n";
}

#define MASSLAB_INSTANTIATE(D)                                            \
  template FvThroughput fv_throughput<D>(const core::Case<D>&, long, int, \
                                         std::shared_ptr<const core::Communicator>);
MASSLAB_INSTANTIATE(1)
MASSLAB_INSTANTIATE(2)
MASSLAB_INSTANTIATE(3)
#undef MASSLAB_INSTANTIATE

}  // namespace masslab::compare
