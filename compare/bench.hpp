// Benchmarks (DESIGN.md section 5): throughput of the FV operator in cell-stage updates per second (the
// work-precision sweeps are in work_precision.hpp). Figures, not tests.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "compare/bench_triad.hpp"
#include "compare/measure.hpp"
#include "core/butcher_tableau.hpp"
#include "core/case.hpp"
#include "fv/fv_solver.hpp"

namespace masslab::compare {

struct FvThroughput {
  std::string scheme, integrator, grid;
  int threads = 1;
  long steps = 0;
  int repeats = 1;
  double cells = 0, wall_s = 0, cell_stage_updates_per_s = 0;  // wall_s: the fastest repeat
  double bytes_per_cell_stage = 0;                             // estimated memory traffic (see bench.cpp)
  // Divisions the face kernels take per cell-stage: the scheme's divisions a face times the faces computed.
  int divisions_per_face = 0;
  double divisions_per_cell_stage = 0;
  std::array<long, 3> face_rows{}, skipped_rows{}, faces{};
  int active_axes = 0;
  // Stages of the timed repeats swept by a team of threads and by one thread (fv/fork_choice.hpp: small grids
  // fork only where timed trials find it faster).
  long forked_stages = 0, serial_stages = 0;
  // A distributed run: ranks, and what one halo exchange (one stage) sends from the busiest rank, measured on
  // the decomposition used.
  int ranks = 1;
  int halo_messages = 0;
  double halo_bytes = 0;
};

// Runs `steps` time steps of the case's FV settings (after one warm-up step) and times them, `repeats` times;
// the fastest repeat counts (the least disturbed by other processes). Throws std::invalid_argument for steps
// or repeats below 1. comm (more than one rank): every rank runs its block, the wall time is the slowest
// rank's, the cells and counters are totals.
template <int D>
FvThroughput fv_throughput(const core::Case<D>& c, long steps, int repeats = 3,
                           std::shared_ptr<const core::Communicator> comm = nullptr);

// summary.json of `bench --throughput`: the kernel's numbers and, when given, the triad measured in the same
// run with the kernel's estimated traffic as a fraction of it, and the divider's rate with the kernel's
// divisions a second as a fraction of it (where the scheme divides).
std::string throughput_json(const std::string& case_name, const FvThroughput& t,
                            const std::optional<TriadBandwidth>& triad = std::nullopt,
                            const std::optional<DivisionRate>& divider = std::nullopt);

}  // namespace masslab::compare
