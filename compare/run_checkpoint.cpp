// Checkpoint files of `masslab run`: header, solver state, driver state, checksum.
#include "compare/run_checkpoint.hpp"

#include <fmt/format.h>

#include <fstream>
#include <iterator>
#include <sstream>

#include "compare/output.hpp"
#include "core/errors.hpp"

namespace masslab::compare {

namespace {

void put_snapshot(std::ostream& out, const Snapshot& s) {
  core::put_f64(out, s.t);
  for (const auto* v : {&s.x, &s.rho, &s.rho_exact, &s.grid_rho, &s.grid_exact, &s.ref_rho}) core::put_f64s(out, *v);
}

Snapshot get_snapshot(std::istream& in) {
  Snapshot s;
  s.t = core::get_f64(in);
  for (auto* v : {&s.x, &s.rho, &s.rho_exact, &s.grid_rho, &s.grid_exact, &s.ref_rho}) *v = core::get_f64s(in);
  return s;
}

void put_driver(std::ostream& out, const DriverState& d) {
  core::put_tag(out, "driver");
  core::put_f64(out, d.mass0);
  core::put_f64(out, d.next_history);
  core::put_f64(out, d.wall_s);
  core::put_u64(out, d.mass_series.size());
  for (const auto& m : d.mass_series)
    for (double v : {m.t, m.mass, m.drift, m.outflow, m.balance}) core::put_f64(out, v);
  core::put_u64(out, d.snapshots.size());
  for (const auto& s : d.snapshots) put_snapshot(out, s);
  core::put_tag(out, "end");
}

DriverState get_driver(std::istream& in) {
  core::expect_tag(in, "driver");
  DriverState d;
  d.mass0 = core::get_f64(in);
  d.next_history = core::get_f64(in);
  d.wall_s = core::get_f64(in);
  const std::uint64_t rows = core::get_u64(in);
  if (rows > (std::uint64_t{1} << 32)) throw core::CheckpointError("corrupt (a mass history of absurd length)");
  for (std::uint64_t k = 0; k < rows; ++k) {
    MassSample m{};
    m.t = core::get_f64(in);
    m.mass = core::get_f64(in);
    m.drift = core::get_f64(in);
    m.outflow = core::get_f64(in);
    m.balance = core::get_f64(in);
    d.mass_series.push_back(m);
  }
  const std::uint64_t snaps = core::get_u64(in);
  if (snaps > (std::uint64_t{1} << 20)) throw core::CheckpointError("corrupt (an absurd snapshot count)");
  for (std::uint64_t k = 0; k < snaps; ++k) d.snapshots.push_back(get_snapshot(in));
  core::expect_tag(in, "end");
  return d;
}

}  // namespace

template <int D>
core::CheckpointHeader checkpoint_header(const std::string& name, const core::Solver<D>& solver,
                                         const std::string& case_name, const std::string& case_text,
                                         const std::string& overrides) {
  core::CheckpointHeader h;
  h.solver = name;
  h.dim = D;
  for (int a = 0; a < D; ++a) h.grid_cells.push_back(solver.grid().cells(a));
  h.samples = static_cast<long>(solver.samples().values.size());
  h.settings = solver.settings();
  h.case_name = case_name;
  h.overrides = overrides;
  h.case_fingerprint = core::fnv1a64(case_text);
  return h;
}

template <int D>
void write_checkpoint(const std::filesystem::path& file, const core::CheckpointHeader& header,
                      const core::Solver<D>& solver, const DriverState& state) {
  std::ostringstream payload(std::ios::binary);
  solver.save_state(payload);
  put_driver(payload, state);
  write_file_atomic(file, core::checkpoint_bytes(header, std::move(payload).str()));
}

namespace {

[[noreturn]] void refuse(const std::filesystem::path& file, const std::string& why) {
  throw core::InputError("command line", "--restart", file.string(), why);
}

core::CheckpointContents read_contents(const std::filesystem::path& file) {
  std::ifstream f(file, std::ios::binary);
  if (!f) refuse(file, "the checkpoint cannot be opened");
  const std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (f.bad()) refuse(file, "the checkpoint cannot be read");
  try {
    return core::parse_checkpoint(bytes);
  } catch (const core::CheckpointError& e) {
    refuse(file, fmt::format("bad checkpoint: {}", e.what()));
  }
}

void check_header(const std::filesystem::path& file, const core::CheckpointHeader& found,
                  const core::CheckpointHeader& expected) {
  if (const auto diff = core::header_difference(found, expected))
    refuse(file, fmt::format("the checkpoint belongs to another run: {}", *diff));
}

}  // namespace

void check_checkpoint_case(const std::filesystem::path& file, const std::string& solver, int dim,
                           const std::string& case_name, const std::string& case_text,
                           const std::string& overrides) {
  const core::CheckpointHeader found = read_contents(file).header;
  core::CheckpointHeader expected = found;  // grid, samples and settings: compared after set-up
  expected.solver = solver;
  expected.dim = dim;
  expected.case_name = case_name;
  expected.overrides = overrides;
  expected.case_fingerprint = core::fnv1a64(case_text);
  check_header(file, found, expected);
}

template <int D>
DriverState read_checkpoint(const std::filesystem::path& file, const core::CheckpointHeader& expected,
                            core::Solver<D>& solver) {
  const core::CheckpointContents c = read_contents(file);
  check_header(file, c.header, expected);
  try {
    std::istringstream in(c.payload, std::ios::binary);
    solver.load_state(in);
    DriverState d = get_driver(in);
    if (in.peek() != std::char_traits<char>::eof()) throw core::CheckpointError("corrupt (bytes after the end)");
    return d;
  } catch (const core::CheckpointError& e) {
    refuse(file, fmt::format("bad checkpoint: {}", e.what()));
  }
}

#define MASSLAB_INSTANTIATE(D)                                                                                   \
  template core::CheckpointHeader checkpoint_header<D>(const std::string&, const core::Solver<D>&,               \
                                                       const std::string&, const std::string&,                  \
                                                       const std::string&);                  \
  template void write_checkpoint<D>(const std::filesystem::path&, const core::CheckpointHeader&,                 \
                                    const core::Solver<D>&, const DriverState&);                                 \
  template DriverState read_checkpoint<D>(const std::filesystem::path&, const core::CheckpointHeader&,           \
                                          core::Solver<D>&);
MASSLAB_INSTANTIATE(1)
MASSLAB_INSTANTIATE(2)
MASSLAB_INSTANTIATE(3)
#undef MASSLAB_INSTANTIATE

}  // namespace masslab::compare
