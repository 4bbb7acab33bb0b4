// Checkpoint files of `masslab run` (--checkpoint-every, --restart): the header (core/checkpoint.hpp) that names
// the solver, grid, settings and case, then the solver's save_state and the driver's own state - the mass
// history, the snapshots taken so far, the next history time and the wall time - so that the restarted run's
// summary, mass.csv and fields are those of the uninterrupted run bit for bit. Written atomically (temporary
// name, rename); a file that is short, corrupt or of another case is refused naming the file and what differs.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "compare/measure.hpp"
#include "core/checkpoint.hpp"
#include "core/solver.hpp"

namespace masslab::compare {

// What measure() adds to the solver's state.
struct DriverState {
  double mass0 = 0;         // compared on restart: the fresh solver must start where the checkpointed one did
  double next_history = 0;  // the next mass-history time
  double wall_s = 0;        // solver wall time so far
  std::vector<MassSample> mass_series;
  std::vector<Snapshot> snapshots;
};

// The header of a run of `solver` (just built, not yet stepped) as entry `name` on the case `case_name` whose
// file holds `case_text`, with the --set `overrides`.
template <int D>
core::CheckpointHeader checkpoint_header(const std::string& name, const core::Solver<D>& solver,
                                         const std::string& case_name, const std::string& case_text,
                                         const std::string& overrides);

template <int D>
void write_checkpoint(const std::filesystem::path& file, const core::CheckpointHeader& header,
                      const core::Solver<D>& solver, const DriverState& state);

// Before any set-up: a checkpoint that cannot be read, or is of another solver, dimension or case, is refused at
// once (InputError as read_checkpoint's); the grid and settings are compared once the solver is built.
void check_checkpoint_case(const std::filesystem::path& file, const std::string& solver, int dim,
                           const std::string& case_name, const std::string& case_text,
                           const std::string& overrides);

// Loads the solver's state and returns the driver's; InputError (command line, --restart, the file) for a file
// that cannot be read, is truncated or corrupt, or whose header differs from `expected`.
template <int D>
DriverState read_checkpoint(const std::filesystem::path& file, const core::CheckpointHeader& expected,
                            core::Solver<D>& solver);

}  // namespace masslab::compare
