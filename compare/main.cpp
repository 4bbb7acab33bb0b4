// masslab: the command line (DESIGN.md section 5). main() alone turns exceptions into messages and exit
// codes: 0 success, 1 numerical failure, 2 bad input.
#include <fmt/format.h>
#include <gsl/gsl_errno.h>
#include <omp.h>
#include <signal.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <optional>

#include "compare/bench.hpp"
#include "compare/bench_halo_model.hpp"
#include "compare/bench_loaded.hpp"
#include "compare/bench_scaling.hpp"
#include "compare/bench_triad.hpp"
#include "compare/gnuplot.hpp"
#include "compare/json_writer.hpp"
#include "compare/kernels_report.hpp"
#include "compare/measure.hpp"
#include "compare/openmp_start.hpp"
#include "compare/output.hpp"
#include "compare/run_checkpoint.hpp"
#include "compare/solver_registry.hpp"
#include "compare/sph_bench.hpp"
#include "compare/stability.hpp"
#include "compare/work_precision.hpp"
#include "core/case.hpp"
#include "core/errors.hpp"
#include "core/parallel_for.hpp"

#ifndef MASSLAB_CASES_DIR
#define MASSLAB_CASES_DIR "cases"
#endif

namespace ml = masslab;

namespace {

// The signal that asked the run to stop (SIGINT, SIGTERM), 0 while none did. A signal handler can reach
// nothing else, hence the one file-level variable of the program.
volatile std::sig_atomic_t stop_signal = 0;

extern "C" void request_stop(int signal) {
  stop_signal = signal;
}

// SIGINT and SIGTERM stop a run at the next step boundary (the outputs are still written, marked
// interrupted); a second one ends the program at once.
void install_stop_handlers() {
  struct sigaction action {};
  action.sa_handler = request_stop;
  action.sa_flags = SA_RESETHAND;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
  // Open MPI's mpirun answers Ctrl-C by killing the ranks, but forwards SIGUSR1 and SIGUSR2 to every rank: under
  // mpirun, `kill -USR1 <mpirun's pid>` stops a distributed run with its outputs.
  sigaction(SIGUSR1, &action, nullptr);
  sigaction(SIGUSR2, &action, nullptr);
}

bool stop_requested() {
  return stop_signal != 0;
}

// The exit status of a stopped run: 128 + the signal (130 for SIGINT, 143 for SIGTERM). A rank of a distributed
// run may stop because another was signalled: SIGINT's status then.
int stopped_status() {
  return 128 + (stop_signal != 0 ? static_cast<int>(stop_signal) : SIGINT);
}

struct Common {
  std::string case_file;
  std::vector<std::string> sets;
  bool allow_unstable = false;
  bool progress = false;
  std::string solver = "fv";
  std::vector<std::string> solvers;               // compare, converge: several solvers
  double max_steps = ml::core::kDefaultMaxSteps;  // --max-steps: more estimated time steps are refused
  // The ranks of this run: MPI's world under mpirun, one process otherwise (core/communicator.hpp).
  std::shared_ptr<const ml::core::Communicator> world;
  bool distributed() const { return world && world->size() > 1; }
};

// Limits of the command-line numbers: more threads than this made libgomp crash (100000: SIGSEGV); more
// repeats than this is no benchmark.
constexpr int kMaxThreads = 1024;
constexpr int kMaxRepeats = 1000;
constexpr int kMaxCount = 1 << 24;  // cells or particles per axis, as the case files' counts
// --max-steps at most: the solvers count steps in a long (9.2e18), and no run takes 1e15 steps.
constexpr double kMaxMaxSteps = 1e15;
// The smallest memory per cell of any solver's estimate (fv/fv_settings.cpp, fv/strong_settings.cpp,
// sph/sph_settings.cpp): a --levels entry whose grid needs more than the machine has is refused up front.
constexpr double kMinBytesPerCell = 96;

// Control characters as C escapes: every message is one line, whatever a path or a --set held.
std::string one_line(const std::string& s) {
  std::string out;
  for (unsigned char ch : s) {
    if (ch == '\n')
      out += "\\n";
    else if (ch == '\r')
      out += "\\r";
    else if (ch == '\t')
      out += "\\t";
    else if (ch < 0x20 || ch == 0x7f)
      out += fmt::format("\\x{:02x}", ch);
    else
      out.push_back(static_cast<char>(ch));
  }
  return out;
}

// Why the outputs cannot go to `dir`, or empty. An existing `dir` must be a folder; a missing one must lie
// below an existing folder with no regular file on the way; in that folder a probe folder is made and removed
// at once (access() says yes to root on /proc, where nothing can be made). Nothing else is created: a refused
// run leaves no folder behind.
std::optional<std::string> unwritable(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  if (dir.empty()) return std::string("names no folder");
  std::error_code ec;
  fs::path target = fs::absolute(dir, ec);
  if (ec) return "cannot be resolved: " + ec.message();
  if (!target.has_filename() && target.has_relative_path()) target = target.parent_path();  // "a/b/": "a/b"
  fs::file_status st = fs::status(target, ec);
  if (fs::exists(st) && !fs::is_directory(st)) return std::string("exists and is not a folder");
  fs::path existing = target;
  while (!fs::exists(st) && existing.has_relative_path()) {
    existing = existing.parent_path();
    st = fs::status(existing, ec);
  }
  if (!fs::is_directory(st))
    return fmt::format("lies below {}, which is {}", existing.string(),
                       fs::exists(st) ? "not a folder" : "not reachable");
  std::string probe = (existing / ".masslab-write-probe-XXXXXX").string();
  if (::mkdtemp(probe.data()) == nullptr)
    return fmt::format("cannot be written: no folder can be made in {} ({})", existing.string(),
                       std::strerror(errno));
  ::rmdir(probe.c_str());
  return std::nullopt;
}

// Refuses an output folder that cannot be written before anything runs: naming --out when it came from the
// command line, output.dir (file, line, value) otherwise.
template <int D>
void check_output_dir(const std::filesystem::path& dir, const std::string& out, const ml::core::Case<D>& c) {
  const auto why = unwritable(dir);
  if (!why) return;
  if (!out.empty())
    throw ml::core::InputError("command line", "--out", one_line(out), "the output folder " + *why);
  std::string shown = dir.lexically_normal().string();
  while (shown.size() > 1 && shown.back() == '/') shown.pop_back();
  c.source.fail("output.dir", "the output folder " + one_line(shown) + " " + *why);
}

// Cells per axis of converge and bench --levels: each in 1..2^24, and a grid of that many per axis must fit
// in memory (checked before the first level runs).
void check_levels(const std::vector<int>& levels, int dim) {
  for (int n : levels) {
    if (n < 1 || n > kMaxCount)
      throw ml::core::InputError("command line", "--levels", std::to_string(n),
                                 "each level (cells per axis) must be in 1..16777216");
    if (const auto why =
            ml::core::memory_shortfall(std::pow(static_cast<double>(n), dim), kMinBytesPerCell, "cell"))
      throw ml::core::InputError("command line", "--levels", std::to_string(n),
                                 fmt::format("{}^{} cells: {}", n, dim, *why));
  }
}

// A progress line on stderr, at most twice a second; in place on a terminal, one line each otherwise.
class ProgressLine {
 public:
  explicit ProgressLine(bool enabled) : enabled_(enabled), tty_(::isatty(2)) {}
  ~ProgressLine() {
    if (shown_ && tty_) std::fputs("\n", stderr);
  }
  ml::compare::ProgressFn callback() {
    if (!enabled_) return {};
    return [this](const std::string& label, double t, double t_end, long steps) {
      const auto now = std::chrono::steady_clock::now();
      if (shown_ && now - last_ < std::chrono::milliseconds(500)) return;
      last_ = now;
      shown_ = true;
      std::fprintf(stderr, "%s[%s] t = %.4g / %.4g (%3.0f%%), %ld steps%s", tty_ ? "\r" : "", label.c_str(),
                   t, t_end, 100.0 * t / t_end, steps, tty_ ? "   " : "\n");
      std::fflush(stderr);
    };
  }

 private:
  bool enabled_, tty_, shown_ = false;
  std::chrono::steady_clock::time_point last_;
};

ml::core::AnyCase load(const Common& o) {
  auto any = ml::core::load_case(o.case_file, o.sets, o.max_steps);
  std::visit([](const auto& c) { ml::compare::validate_solver_tables(c); }, any);
  return any;
}

int cmd_cases(const std::string& dir) {
  std::vector<std::filesystem::path> files;
  if (!std::filesystem::is_directory(dir)) throw ml::core::InputError(dir, "", "", "no such case directory");
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".toml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    const auto [name, description] = ml::core::case_summary(f.string());
    fmt::print("{:<24} {}\n", name, description);
  }
  return 0;
}

// The solvers named by --solvers (default: every registered one), checked against the registry.
std::vector<const ml::compare::SolverEntry*> chosen_solvers(const Common& o, bool all_by_default) {
  std::vector<const ml::compare::SolverEntry*> out;
  if (o.solvers.empty() && all_by_default)
    for (const auto& e : ml::compare::solver_registry()) out.push_back(&e);
  else if (o.solvers.empty())
    out.push_back(&ml::compare::solver_entry(o.solver));
  for (const auto& n : o.solvers) out.push_back(&ml::compare::solver_entry(n, "command line", "--solvers"));
  return out;
}

std::filesystem::path output_dir(const std::string& out, const std::string& case_dir,
                                 const std::string& sub = "") {
  return out.empty() ? std::filesystem::path(case_dir) / sub : std::filesystem::path(out);
}

// A warning on stderr when a solver ran above a stability bound.
void warn_cfl_regime(const ml::compare::SolverReport& r) {
  if (r.cfl_regime == "unstable" || r.cfl_regime == "above TVD bound")
    fmt::print(stderr, "masslab: warning: {} ran {} (CFL used {:.4g})\n", r.solver,
               r.cfl_regime == "unstable" ? "above its linear stability limit"
                                          : "above the TVD bound of its limiter",
               r.extra("cfl_used").value_or(0.0));
}

// The lines `run` prints for one solver.
void print_report(const ml::compare::SolverReport& r) {
  warn_cfl_regime(r);
  fmt::print("{}: {} on grid {} ({} {})\n", r.solver, r.settings, fmt::join(r.grid_cells, "x"), r.samples,
             r.native_kind == "cell averages" ? "cells" : "samples");
  if (r.native_norms && !r.exact_skipped)
    fmt::print("  native ({} against exact point values): L1 {:.4e}  L2 {:.4e}  Linf {:.4e}\n", r.native_kind,
               r.native_norms->L1, r.native_norms->L2, r.native_norms->Linf);
  const auto& n = r.reference_norms ? *r.reference_norms : r.norms;
  if (r.exact_skipped)
    fmt::print(
        "  errors not measured: stopped at t = {:g}, where the exact solution has no closed form (a "
        "characteristic traced per quadrature node would take minutes)\n",
        r.t_reached);
  else
    fmt::print("  {}: L1 {:.4e}  L2 {:.4e}  Linf {:.4e}  (relative L1 {:.3e})\n",
               r.reference_norms ? "on the reference grid" : "cell averages", n.L1, n.L2, n.Linf, n.rel_L1);
  fmt::print("  mass drift {:.3e}  min {:.6g}  max {:.6g}\n", r.mass_drift, r.min, r.max);
  if (r.open_domain)
    fmt::print("  open boundary: outflow {:.6g}, mass balance (M + outflow - M0) / M0 {:.3e}\n", r.outflow,
               r.mass_balance);
  const auto per_step = ml::compare::particle_steps_per_s(r);
  fmt::print("  {} steps in {:.3f} s: {:.3e} {}/s{}{}\n", r.steps, r.wall_s, r.throughput, r.work_unit,
             per_step ? fmt::format(" ({:.3e} particle-steps/s)", *per_step) : "",
             r.ranks > 1 ? fmt::format(" ({} ranks, {:.3e} per rank)", r.ranks, r.throughput / r.ranks) : "");
  // Where the history costs more than a tenth of the steps (SPH on an open box integrates every particle's
  // kernel over the box for each row), the time it took besides them.
  if (r.history_s > 0.1 * r.wall_s && r.history_s >= 0.01)
    fmt::print("  mass history: {} rows in {:.3f} s more (the steps' time above leaves them out)\n",
               r.mass_series.size(), r.history_s);
}

// run --checkpoint-every K, --restart FILE.
struct RestartOptions {
  std::optional<long> checkpoint_every;
  std::string restart;
};

// The case file's bytes, which a checkpoint names by their hash.
std::string case_file_bytes(const Common& o) {
  std::ifstream f(o.case_file, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

// The gnuplot processes for a run's two pictures (mass drift; profiles or slices), started before the run so
// that their start-up overlaps it (compare/gnuplot.hpp); none where pictures are off or on ranks other than 0.
template <int D>
std::unique_ptr<ml::compare::GnuplotPool> picture_processes(const ml::core::Case<D>& c, int rank) {
  if (!c.output.pictures || rank != 0) return nullptr;
  return std::make_unique<ml::compare::GnuplotPool>(2, c.output.picture_format);
}

int cmd_run(const Common& o, const std::string& out, const RestartOptions& ro) {
  if (ro.checkpoint_every && *ro.checkpoint_every < 1)
    throw ml::core::InputError("command line", "--checkpoint-every", std::to_string(*ro.checkpoint_every),
                               "must be >= 1 (steps between checkpoints)");
  const auto any = load(o);
  ProgressLine progress(o.progress || ::isatty(2));
  return std::visit(
      [&](const auto& c) {
        constexpr int D = std::decay_t<decltype(c)>::kDim;
        ml::compare::MeasureOptions<D> mo;
        mo.keep_snapshots = true;
        mo.history = 200;
        mo.solver.allow_unstable = o.allow_unstable;
        mo.solver.communicator = o.world;
        mo.progress = progress.callback();
        mo.stop_requested = stop_requested;
        mo.stop_during_setup = true;
        const auto dir = output_dir(out, c.output.dir);
        check_output_dir(dir, out, c);
        // One checkpoint per rank, all of the same step: rank 0's FILE, the others' FILE.rankR.
        auto rank_file = [&](std::filesystem::path f) {
          if (o.world->rank() > 0) f += fmt::format(".rank{}", o.world->rank());
          return f;
        };
        mo.checkpoint.every = ro.checkpoint_every.value_or(0);
        mo.checkpoint.file = rank_file(dir / fmt::format("checkpoint.{}.bin", o.solver));
        if (!ro.restart.empty()) mo.checkpoint.restart = rank_file(ro.restart);
        if (ro.checkpoint_every || !ro.restart.empty()) {
          mo.checkpoint.case_text = case_file_bytes(o);
          mo.checkpoint.overrides = fmt::format("{}{}", fmt::join(o.sets, " "),
                                                o.distributed() ? fmt::format(" (on {} ranks)", o.world->size()) : "");
        }
        if (!ro.restart.empty()) {
          // Every rank checks its own file; they agree before any of them goes on (rank 0 prints).
          std::optional<ml::core::InputError> refused;
          try {
            ml::compare::check_checkpoint_case(mo.checkpoint.restart, o.solver, D, c.name, mo.checkpoint.case_text,
                                               mo.checkpoint.overrides);
          } catch (const ml::core::InputError& e) {
            refused = e;
          }
          if (o.world->any(refused.has_value())) {
            if (refused) throw *refused;
            throw ml::core::InputError("command line", "--restart", ro.restart,
                                       "the checkpoint of another rank (FILE.rankR) is missing or was refused");
          }
        }
        const auto gnuplots = picture_processes(c, o.world->rank());
        // One report, moved into the vector the outputs take: a braced list would copy it (its elements are
        // const), fields and all (0.4 s at 256^3).
        std::vector<ml::compare::SolverReport> reports;
        reports.push_back(ml::compare::measure(ml::compare::solver_entry(o.solver), c, mo));
        const auto& report = reports.front();
        if (report.mass_series.empty()) {  // stopped during set-up: nothing was measured
          if (o.world->rank() == 0)
            ml::compare::write_file_atomic(dir / "summary.json", ml::compare::summary_json(c.name, reports));
          fmt::print(stderr, "masslab: interrupted during set-up: nothing measured, {} says so\n",
                     (dir / "summary.json").string());
          return stopped_status();
        }
        const auto files =
            ml::compare::write_run_outputs<D>(c, reports, dir, nullptr, o.world.get(), gnuplots.get());
        // Every rank waits for rank 0's files: mpirun ends the whole job when one rank exits nonzero (a stopped run),
        // which must not cut rank 0 off in the middle of its writing.
        (void)o.world->max(0.0);
        fmt::print("{}: t = {:g}{}, {}{} threads\n", c.name, report.t_reached,
                   report.interrupted ? fmt::format(" of {:g} (interrupted)", c.t_end) : std::string(),
                   report.ranks > 1 ? fmt::format("{} ranks x ", report.ranks) : std::string(),
                   omp_get_max_threads());
        print_report(report);
        fmt::print("  wrote {} files to {}\n", files.size(), dir.string());
        if (report.interrupted) {
          fmt::print(stderr, "masslab: interrupted at t = {:g}: outputs hold the state reached\n",
                     report.t_reached);
          return stopped_status();
        }
        return 0;
      },
      any);
}

int cmd_compare(const Common& o, const std::string& out) {
  if (o.distributed())
    throw ml::core::DistributedUnsupported(
        "compare runs on one rank for now (the strong form and SPH are single-rank): run it without mpirun, or "
        "`mpirun -np N masslab run` for the finite volumes alone");
  const auto any = load(o);
  ProgressLine progress(o.progress || ::isatty(2));
  return std::visit(
      [&](const auto& c) {
        constexpr int D = std::decay_t<decltype(c)>::kDim;
        const auto dir = output_dir(out, c.output.dir);
        check_output_dir(dir, out, c);
        const auto gnuplots = picture_processes(c, 0);
        const auto reference = ml::compare::make_reference_grid(c, c.default_cells);
        std::vector<ml::compare::SolverReport> reports;
        for (const auto* e : chosen_solvers(o, true)) {
          ml::compare::MeasureOptions<D> mo;
          mo.keep_snapshots = true;
          mo.history = 200;
          mo.solver.allow_unstable = o.allow_unstable;
          mo.reference = &reference;
          mo.progress = progress.callback();
          mo.stop_requested = stop_requested;
          mo.stop_during_setup = true;
          reports.push_back(ml::compare::measure(*e, c, mo));
          if (reports.back().interrupted) break;  // the solvers after it are not run
        }
        const auto files = ml::compare::write_run_outputs(c, reports, dir, &reference, nullptr, gnuplots.get());
        if (reports.back().mass_series.empty()) {  // stopped during a set-up: the others are written
          fmt::print(stderr, "masslab: interrupted during the set-up of {}: {} holds what was measured\n",
                     reports.back().solver, dir.string());
          return stopped_status();
        }
        fmt::print("{}: t = {:g}; every method measured on the reference grid {}\n", c.name, c.t_end,
                   fmt::join(c.default_cells, "x"));
        fmt::print("{:<8} {:>11} {:>11} {:>11} {:>11} {:>11} {:>8} {:>9}  {}\n", "solver", "L1", "Linf", "rel L1",
                   "mass drift", "max |drift|", "steps", "wall s", "settings");
        for (const auto& r : reports) warn_cfl_regime(r);
        for (const auto& r : reports)
          fmt::print("{:<8} {:>11.3e} {:>11.3e} {:>11.3e} {:>11.2e} {:>11.2e} {:>8} {:>9.3g}  {}\n", r.solver,
                     r.reference_norms->L1, r.reference_norms->Linf, r.reference_norms->rel_L1, r.mass_drift,
                     r.max_abs_mass_drift, r.steps, r.wall_s,
                     r.settings + (r.interrupted ? fmt::format(" (stopped at t = {:g})", r.t_reached) : ""));
        fmt::print("wrote {} files to {} (open report.md)\n", files.size(), dir.string());
        if (reports.back().interrupted) {
          fmt::print(stderr,
                     "masslab: interrupted: {} stopped at t = {:g} of t_end = {:g} (its row measures that "
                     "state; the solvers after it were not run); outputs hold what was measured\n",
                     reports.back().solver, reports.back().t_reached, c.t_end);
          return stopped_status();
        }
        return 0;
      },
      any);
}

// A log-log picture of error against N for every table, with the fitted slopes in the legend.
void write_convergence_plot(const std::string& case_name,
                            const std::vector<ml::compare::ConvergenceTable>& tables,
                            const std::filesystem::path& dir, ml::core::PictureFormat format) {
  // "strong advective upwind3, ssprk3": the table's settings up to the CFL number.
  auto method_of = [](const ml::compare::ConvergenceTable& t) {
    const auto cut = t.settings.find(", CFL");
    return cut == std::string::npos ? t.solver : t.settings.substr(0, cut);
  };
  double n_lo = 1e300, n_hi = 0;
  std::string tics;  // the levels, "32,64,128,"
  std::string curves;
  for (const auto& t : tables) {
    std::string csv = "N,L1\n";
    for (const auto& l : t.levels) csv += fmt::format("{},{:.6e}\n", l.N, l.L1);
    const std::string name = fmt::format("convergence_{}.csv", t.solver);
    ml::compare::write_file_atomic(dir / name, csv);
    const std::string slope = t.fitted_L1 ? fmt::format("{:.2f}", *t.fitted_L1) : std::string("-");
    curves +=
        fmt::format("{}{} using 1:2 with linespoints lw 2 pt 7 title {}", curves.empty() ? "" : ", ",
                    ml::compare::gnuplot_quote(name),
                    ml::compare::gnuplot_quote(fmt::format("{} (fitted L1 order {})", method_of(t), slope)));
    for (const auto& l : t.levels) {
      n_lo = std::min(n_lo, double(l.N)), n_hi = std::max(n_hi, double(l.N));
      if (tics.find(fmt::format("{},", l.N)) == std::string::npos) tics += fmt::format("{},", l.N);
    }
  }
  const std::string script = fmt::format(
      "{}set output {}\nset datafile separator ','\n"
      "set xrange [{}:{}]\nset xtics ({})\n"
      "set logscale xy\nset format y '%.0e'\nset key below left vertical\nset grid\nset xlabel 'N (cells or "
      "particles per "
      "axis)'\nset ylabel 'L1 error'\nset title {}\nplot {}\n",
      ml::compare::picture_terminal(format, 1000, 750),
      ml::compare::gnuplot_quote(ml::compare::gnuplot_temporary("convergence", format)), n_lo / 1.25, n_hi * 1.25,
      tics.empty() ? std::string("1") : tics.substr(0, tics.size() - 1),
      ml::compare::gnuplot_quote(case_name + ": L1 error against resolution"), curves);
  ml::compare::plot_picture(dir, "convergence", script, format);
}

int cmd_converge(const Common& o, const std::vector<int>& levels, std::optional<double> dt_power,
                 const std::string& format, const std::string& out) {
  const auto any = load(o);
  ProgressLine progress(o.progress || ::isatty(2));
  return std::visit(
      [&](const auto& c) {
        check_levels(levels, std::decay_t<decltype(c)>::kDim);
        const auto dir = output_dir(out, c.output.dir, "converge");
        check_output_dir(dir, out, c);
        std::vector<ml::compare::ConvergenceTable> tables;
        for (const auto* e : chosen_solvers(o, false)) {
          tables.push_back(ml::compare::converge(*e, c, levels, dt_power, progress.callback(),
                                                 ml::compare::TableNorms::kNative, o.world, stop_requested));
          if (tables.back().interrupted_at) break;  // the solvers after it are not run
        }
        fmt::print("{}", ml::compare::format_tables(tables, format));
        const auto& last = tables.back();
        if (last.interrupted_at)
          fmt::print(
              stderr,
              "masslab: interrupted during N = {} of {}: the tables hold the levels measured before it\n",
              *last.interrupted_at, last.solver);
        const int status = last.interrupted_at ? stopped_status() : 0;
        if (o.world->rank() != 0) return status;  // a distributed study: the tables are rank 0's to write
        for (const std::string f : {"md", "csv", "json", "tex"})
          ml::compare::write_file_atomic(dir / ("convergence." + f), ml::compare::format_tables(tables, f));
        write_convergence_plot(c.name, tables, dir, c.output.picture_format);
        return status;
      },
      any);
}

struct BenchOptions {
  bool throughput = false;
  bool loaded = false;   // --throughput --loaded: 1 against N threads next to a busy loop
  bool scaling = false;  // --scaling: time per step against cells or particles
  int rounds = 5;
  std::optional<int> threads;  // --threads: the N of --loaded (default 2)
  long steps = 20;
  int repeats = 3;
  std::vector<std::string> schemes, integrators;
  std::vector<int> levels;
  std::optional<double> dt_power;
  double budget_s = 60;
  std::string out;
};

int cmd_bench(const Common& o, const BenchOptions& b) {
  const auto any = load(o);
  return std::visit(
      [&](const auto& c) {
        const std::filesystem::path dir =
            b.out.empty() ? std::filesystem::path(c.output.dir) / "bench" : std::filesystem::path(b.out);
        check_output_dir(dir, b.out, c);
        check_levels(b.levels, std::decay_t<decltype(c)>::kDim);
        if (o.distributed() && (!b.throughput || b.loaded || o.solver != "fv"))
          throw ml::core::DistributedUnsupported(
              "under mpirun, bench measures `--throughput` of the finite volumes only (per rank and in total, with "
              "the halo model); the other modes run on one rank");
        if (b.loaded) {
          if (!b.throughput) throw ml::core::InputError("command line", "--loaded", "", "needs --throughput");
          const ml::compare::LoadedOptions lo{b.threads.value_or(2), b.rounds, b.budget_s, stop_requested};
          const auto study = ml::compare::loaded_study(
              [&](int n) { return ml::compare::throughput_wall(c, o.solver, n, b.steps, b.repeats); }, lo);
          const std::string what = ml::compare::throughput_what(o.solver);
          fmt::print("{}", ml::compare::loaded_text(c.name + ": " + what, study));
          ml::compare::write_file_atomic(dir / "summary.json", ml::compare::loaded_json(c.name, what, study));
          return study.interrupted ? stopped_status() : 0;
        }
        if (b.scaling) {
          ml::compare::ScalingOptions so{b.levels, b.steps, b.repeats, b.budget_s, stop_requested, {}};
          if (o.progress || ::isatty(2))
            so.progress = [](const std::string& line) { fmt::print(stderr, "{}\n", line); };
          const auto study = ml::compare::scaling_study<std::decay_t<decltype(c)>::kDim>(
              ml::compare::solver_entry(o.solver), o.case_file, o.sets, o.max_steps, so);
          fmt::print("{}", ml::compare::scaling_text(study));
          ml::compare::write_scaling_outputs(study, dir);
          fmt::print("wrote scaling.json, .csv to {}\n", dir.string());
          return study.interrupted ? stopped_status() : 0;
        }
        if (b.throughput && o.solver == "sph") {
          const auto t = ml::compare::sph_throughput(c, omp_get_max_threads());
          fmt::print(
              "{}: sph summation density, {} kernel, h/dx {:g}, {} particles, {} thread{}: {:.3e} pair "
              "interactions/s (neighbour search included)\n",
              c.name, t.kernel, t.h_over_dx, t.particles, t.threads, t.threads == 1 ? "" : "s",
              t.pair_interactions_per_s);
          fmt::print(
              "  {} pairs per evaluation; cell-list build {:.3g} s ({:.3g} ns per particle), density sweep "
              "{:.3g} s; Verlet list build {:.3g} ns per particle ({:.1f} entries per particle)\n",
              t.pairs, t.cell_build_s, 1e9 * t.cell_build_s_per_particle, t.density_s,
              1e9 * t.verlet_build_s_per_particle, t.verlet_pairs_per_particle);
          ml::compare::JsonWriter w;
          w.begin_object().field("case", c.name).key("throughput").begin_object();
          w.field("solver", "sph").field("kernel", t.kernel).field("h_over_dx", t.h_over_dx);
          w.field("particles", t.particles).field("threads", t.threads).field("pairs", t.pairs);
          w.field("cell_build_s", t.cell_build_s).field("density_s", t.density_s);
          w.field("pair_interactions_per_s", t.pair_interactions_per_s);
          w.field("cell_build_s_per_particle", t.cell_build_s_per_particle);
          w.field("verlet_build_s_per_particle", t.verlet_build_s_per_particle);
          w.end_object().end_object();
          ml::compare::write_file_atomic(dir / "summary.json", w.str() + "\n");
          return 0;
        }
        if (o.solver == "sph")
          throw ml::core::InputError("command line", "--solver", "sph", "bench for sph needs --throughput");
        if (b.throughput) {
          const auto t = ml::compare::fv_throughput(c, b.steps, b.repeats, o.world);
          auto triad = ml::compare::triad_bandwidth(t.threads);
          if (o.distributed()) {  // every rank's triad at the same time: their sum is what the ranks share
            ml::core::ExactSum bandwidth;
            bandwidth.add(triad.GB_per_s);
            triad.GB_per_s = o.world->exact_sum(bandwidth);
          }
          fmt::print(
              "{}: fv {} {}, grid {}, {}{} thread{}: {:.3e} cell-stage updates/s ({} steps in {:.3f} s, "
              "fastest of {})\n",
              c.name, t.scheme, t.integrator, t.grid, t.ranks > 1 ? fmt::format("{} ranks x ", t.ranks) : "",
              t.threads, t.threads == 1 ? "" : "s", t.cell_stage_updates_per_s, t.steps, t.wall_s, t.repeats);
          if (t.ranks > 1)
            fmt::print("  per rank {:.3e} cell-stage updates/s; halo exchange {} messages, {:.3f} MB a stage from the "
                       "busiest rank\n",
                       t.cell_stage_updates_per_s / t.ranks, t.halo_messages, t.halo_bytes * 1e-6);
          const double gb_s = t.cell_stage_updates_per_s * t.bytes_per_cell_stage * 1e-9;
          fmt::print(
              "  memory traffic estimate {:.0f} bytes per cell-stage, {:.1f} GB/s: {:.2f} of the triad's {:.1f} GB/s "
              "(a = b + s c, 3 x {:.0f} MiB, {} thread{}, best of {})\n",
              t.bytes_per_cell_stage, gb_s, gb_s / triad.GB_per_s, triad.GB_per_s, triad.array_MiB, triad.threads,
              triad.threads == 1 ? "" : "s", triad.repeats);
          std::optional<ml::compare::DivisionRate> divider;
          if (t.divisions_per_cell_stage > 0) {
            // The roof of a kernel its divisions bind (WENO5), measured now, like the triad.
            divider = ml::compare::division_rate(t.threads);
            if (o.distributed()) {  // every rank's divider at the same time: their sum is what the ranks have
              ml::core::ExactSum total;
              total.add(divider->per_s);
              divider->per_s = o.world->exact_sum(total);
            }
            const double rate = t.cell_stage_updates_per_s * t.divisions_per_cell_stage;
            fmt::print(
                "  divisions {:.1f} per cell-stage ({} a face), {:.2e} a second: {:.2f} of the divider's {:.2e} "
                "(a = a / b in L1, {} thread{}, best of {}), a roof of {:.3e} cell-stage updates/s\n",
                t.divisions_per_cell_stage, t.divisions_per_face, rate, rate / divider->per_s, divider->per_s,
                divider->threads, divider->threads == 1 ? "" : "s", divider->repeats,
                divider->per_s / t.divisions_per_cell_stage);
          }
          if (t.threads > 1 && t.serial_stages > 0)
            fmt::print(
                "  {} of {} stages on one thread: timed trials found it faster than {} threads at this "
                "size\n",
                t.serial_stages, t.serial_stages + t.forked_stages, t.threads);
          for (std::size_t a = 0; a < t.face_rows.size(); ++a)
            if (t.face_rows[a] || t.skipped_rows[a])
              fmt::print("  axis {}: {} face rows computed ({} faces), {} skipped as exactly zero\n", "xyz"[a],
                         t.face_rows[a], t.faces[a], t.skipped_rows[a]);
          if (o.world->rank() == 0)
            ml::compare::write_file_atomic(dir / "summary.json", ml::compare::throughput_json(c.name, t, triad, divider));
          if constexpr (std::decay_t<decltype(c)>::kDim == 3) {
            // Weak and strong scaling of the halo exchange, from this run's rate per rank.
            ml::compare::HaloModelOptions hm;
            hm.stages = ml::core::butcher_tableau(t.integrator).stages();
            hm.rate_per_rank = t.cell_stage_updates_per_s / t.ranks;
            for (int a = 0; a < 3; ++a) hm.periodic[a] = c.box.periodic(a);
            std::vector<ml::compare::HaloModelRow> rows;
            const std::array<int, 3> cells{c.default_cells[0], c.default_cells[1], c.default_cells[2]};
            for (int p : {1, 2, 4, 8, 16, 64}) rows.push_back(ml::compare::halo_model(cells, p, hm));
            fmt::print("{}", ml::compare::halo_model_text(rows, hm, fmt::format("halo model, grid {} (strong scaling):",
                                                                                t.grid)));
            rows.clear();
            for (int k : {1, 2, 4, 8})  // k^3 ranks of 128^3 cells each
              rows.push_back(ml::compare::halo_model({128 * k, 128 * k, 128 * k}, k * k * k, hm));
            fmt::print("{}", ml::compare::halo_model_text(
                                 rows, hm, "halo model, 128^3 a rank (weak scaling, to 1024^3 on 512 ranks):"));
          }
          return 0;
        }
        if (b.levels.empty())
          throw ml::core::InputError("command line", "--levels", "", "a work-precision sweep needs --levels");
        using CaseT = std::decay_t<decltype(c)>;
        ml::compare::WorkPrecisionOptions wo;
        wo.solvers = chosen_solvers(o, false);
        wo.schemes = b.schemes;
        wo.integrators = b.integrators;
        wo.levels = b.levels;
        wo.dt_power = b.dt_power;
        wo.budget_s = b.budget_s;
        wo.repeats = b.repeats;
        wo.stop_requested = stop_requested;
        if (o.progress || ::isatty(2))
          wo.progress = [](const std::string& line) { fmt::print(stderr, "{}\n", line); };
        const auto study = ml::compare::work_precision<CaseT::kDim>(
            [&](const std::vector<std::string>& extra) {
              std::vector<std::string> sets = o.sets;
              sets.insert(sets.end(), extra.begin(), extra.end());
              return std::get<CaseT>(ml::core::load_case(o.case_file, sets, o.max_steps));
            },
            wo);
        const std::string md = ml::compare::work_precision_markdown(study);
        fmt::print("{}", md);
        ml::compare::write_file_atomic(dir / "work_precision.md", md);
        ml::compare::write_file_atomic(dir / "work_precision.csv", ml::compare::work_precision_csv(study));
        ml::compare::write_file_atomic(dir / "work_precision.json", ml::compare::work_precision_json(study));
        const auto format = c.output.picture_format;
        const auto picture = ml::compare::plot_picture(dir, "work_precision",
                                                       ml::compare::work_precision_gnuplot(study, format), format);
        fmt::print("\nwrote work_precision.md, .csv, .json{} to {}\n",
                   picture.empty() ? "" : ", " + ml::compare::picture_extension(format), dir.string());
        if (!study.interrupted_at.empty()) {
          fmt::print(stderr, "masslab: interrupted during {}: the files hold the points measured before it\n",
                     study.interrupted_at);
          return stopped_status();
        }
        return 0;
      },
      any);
}

// `masslab stability`: theory and measurement of the CFL limits, the table on stdout, stability.md, .json and
// .png in --out (default: the case's output.dir/stability).
int cmd_stability(const Common& o, const ml::compare::StabilityOptions& so, const std::string& out) {
  const auto any = load(o);
  return std::visit(
      [&](const auto& c) {
        const auto dir = output_dir(out, c.output.dir, "stability");
        check_output_dir(dir, out, c);
        const auto study = ml::compare::stability_study(c.name, so);
        const std::string md = ml::compare::stability_markdown(study);
        fmt::print("{}", md);
        std::filesystem::create_directories(dir);
        ml::compare::write_file_atomic(dir / "stability.md", md);
        ml::compare::write_file_atomic(dir / "stability.json", ml::compare::stability_json(study));
        const auto png = ml::compare::plot_picture(dir, "stability", ml::compare::stability_gnuplot(study, dir),
                                                   ml::core::PictureFormat::kPng);
        fmt::print("\nwrote stability.md, .json{} to {}\n", png.empty() ? "" : ", .png", dir.string());
        return 0;
      },
      any);
}

// --cfl a:b:step as three numbers.
void parse_cfl_range(const std::string& text, ml::compare::StabilityOptions& so) {
  double a = 0, b = 0, step = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%lf:%lf:%lf%c", &a, &b, &step, &tail) != 3)
    throw ml::core::InputError("command line", "--cfl", one_line(text), "must be a:b:step, e.g. 0.05:2:0.05");
  so.cfl_lo = a, so.cfl_hi = b, so.cfl_step = step;
}

// The numbers of the command line that CLI11 parses but does not range-check, each named with its value.
void check_command_line(const Common& o, const BenchOptions& b, const std::optional<int>& threads,
                        double figure_h) {
  auto fail = [](const std::string& key, const std::string& value, const std::string& why) {
    throw ml::core::InputError("command line", key, value, why);
  };
  if (!(o.max_steps >= 1 && o.max_steps <= kMaxMaxSteps))
    fail("--max-steps", fmt::format("{}", o.max_steps),
         "must be in 1..1e15 (a step counter of more steps would come near overflowing)");
  if (threads && (*threads < 1 || *threads > kMaxThreads))
    fail("--threads", std::to_string(*threads), fmt::format("must be in 1..{}", kMaxThreads));
  if (b.steps < 1 || static_cast<double>(b.steps) > o.max_steps)
    fail("--steps", std::to_string(b.steps),
         fmt::format("must be in 1..{:g} (--max-steps raises the limit)", o.max_steps));
  if (b.repeats < 1 || b.repeats > kMaxRepeats)
    fail("--repeats", std::to_string(b.repeats), fmt::format("must be in 1..{}", kMaxRepeats));
  if (b.rounds < 1 || b.rounds > kMaxRepeats)
    fail("--rounds", std::to_string(b.rounds), fmt::format("must be in 1..{}", kMaxRepeats));
  if (static_cast<double>(b.steps) * b.repeats > o.max_steps)
    fail("--steps", std::to_string(b.steps),
         fmt::format("times --repeats {} is more than {:g} steps (--max-steps raises the limit)", b.repeats,
                     o.max_steps));
  if (!(std::isfinite(b.budget_s) && b.budget_s > 0))
    fail("--budget-s", fmt::format("{}", b.budget_s), "must be > 0");
  if (b.dt_power && !(std::isfinite(*b.dt_power) && *b.dt_power > 0))
    fail("--dt-power", fmt::format("{}", *b.dt_power), "must be > 0");
  if (!(std::isfinite(figure_h) && figure_h > 0)) fail("--h", fmt::format("{}", figure_h), "must be > 0");
}

}  // namespace

int main(int argc, char** argv) {
  ml::compare::adopt_default_wait_policy(argv);  // before anything else: may execute the program again
  gsl_set_error_handler_off();  // once, before any thread: GSL statuses are returned (core/quadrature.hpp)
  // Under mpirun every rank runs this program; rank 0 alone prints (the others' output would repeat it).
  const auto world = ml::core::world_communicator(&argc, &argv);
  if (world->rank() != 0) {
    std::freopen("/dev/null", "w", stdout);
    std::freopen("/dev/null", "w", stderr);
  }
  CLI::App app{
      "masslab: conservation of mass three ways (weak-form FV, strong form, SPH) on verification cases"};
  app.require_subcommand(1);
  Common common;
  common.world = world;
  // one_solver false: --solver is not an option of the command (hidden from its help; given, it is refused).
  auto add_common = [&](CLI::App* sub, bool one_solver = true) {
    sub->add_option("case", common.case_file, "case file (TOML)")->required();
    sub->add_option("--set", common.sets, "override a case key, e.g. --set fv.scheme=ppm (repeatable)");
    auto* solver = sub->add_option("--solver", common.solver,
                                   "solver: " + ml::compare::solver_names() + " (default fv)");
    if (!one_solver) solver->group("");
    sub->add_flag("--allow-unstable", common.allow_unstable,
                  "run above the linear stability limit of the CFL number");
    sub->add_flag("--progress", common.progress, "progress lines on stderr even when it is not a terminal");
    sub->add_option("--max-steps", common.max_steps,
                    "refuse a run estimated to take more time steps than this (default 1e8)");
  };

  std::string cases_dir = MASSLAB_CASES_DIR;
  auto* cases = app.add_subcommand("cases", "list the case catalogue with one-line descriptions");
  cases->add_option("--dir", cases_dir, "case directory");

  std::string out;
  auto* run = app.add_subcommand("run", "run a case, write summary.json, mass.csv, fields and report.md");
  add_common(run);
  run->add_option("--out", out, "output directory (default: the case's output.dir)");
  RestartOptions restart_options;
  run->add_option("--checkpoint-every", restart_options.checkpoint_every,
                  "write restartable state every K steps (and on Ctrl-C) to OUT/checkpoint.SOLVER.bin");
  run->add_option("--restart", restart_options.restart,
                  "continue from a checkpoint of the same case, solver and settings");

  std::vector<int> levels;
  std::optional<double> dt_power;
  std::string format = "md";
  auto* compare =
      app.add_subcommand("compare", "run several solvers on one case side by side: one report, one table");
  add_common(compare, false);
  compare->add_option("--solvers", common.solvers, "comma-separated (default: all)")->delimiter(',');
  compare->add_option("--out", out, "output directory (default: the case's output.dir)");

  auto* converge = app.add_subcommand("converge", "convergence table over resolutions, with observed orders");
  add_common(converge);
  converge->add_option("--solvers", common.solvers, "several solvers, comma-separated: one table each")
      ->delimiter(',');
  converge->add_option("--out", out, "where the tables and the picture go (default: the case's output.dir/converge)");
  converge->add_option("--levels", levels, "cells per axis at each level, e.g. 40,80,160")
      ->delimiter(',')
      ->required();
  converge->add_option("--dt-power", dt_power,
                       "dt = dt_coarsest (dx/dx_coarsest)^P; without it every level runs at the CFL number");
  converge->add_option("--format", format, "md, csv, tex or json")
      ->check(CLI::IsMember({"md", "csv", "tex", "json"}));

  BenchOptions bench_options;
  std::optional<int> threads;
  auto* bench =
      app.add_subcommand("bench", "benchmarks: --throughput, or error against run time over schemes");
  add_common(bench);
  bench->add_flag("--throughput", bench_options.throughput,
                  "cell-stage updates per second of the case's settings");
  bench->add_flag("--loaded", bench_options.loaded,
                  "with --throughput: 1 against N threads (default 2) while a busy loop holds one of two CPUs");
  bench->add_option("--rounds", bench_options.rounds, "interleaved rounds of --loaded (1..1000, default 5)");
  bench->add_flag("--scaling", bench_options.scaling,
                  "wall time per step against cells or particles over --levels, fitted exponent");
  bench->add_option("--steps", bench_options.steps, "time steps to time (throughput, scaling)");
  bench->add_option("--repeats", bench_options.repeats,
                    "timed repeats; the fastest counts (throughput, 1..1000)");
  bench->add_option("--threads", threads, "OpenMP threads, 1..1024 (default: OMP_NUM_THREADS or all cores)");
  bench
      ->add_option(
          "--schemes", bench_options.schemes,
          "schemes of the work-precision sweep; each solver takes the names it knows (fv schemes, strong "
          "differences, SPH kernels), the case's own otherwise")
      ->delimiter(',');
  bench
      ->add_option("--integrators", bench_options.integrators,
                   "integrators of the sweep (default: the case's)")
      ->delimiter(',');
  bench->add_option("--solvers", common.solvers, "solvers of the sweep (default: --solver)")->delimiter(',');
  bench->add_option("--levels", bench_options.levels, "cells per axis of the work-precision sweep")
      ->delimiter(',');
  bench->add_option("--dt-power", bench_options.dt_power, "as for converge");
  bench->add_option("--budget-s", bench_options.budget_s,
                    "stop a method's sweep once a level takes longer (s)");
  bench->add_option("--out", bench_options.out, "output directory (default: the case's output.dir/bench)");

  ml::compare::StabilityOptions stability_options;
  std::string stability_cfl;
  auto* stability = app.add_subcommand(
      "stability", "CFL limits: von Neumann theory, TVD bounds, and both measured on a periodic grid");
  add_common(stability, false);
  stability->add_option("--cfl", stability_cfl, "scanned CFL numbers a:b:step (default 0.05:3:0.05)");
  stability->add_option("--steps", stability_options.steps, "time steps per CFL number (default 200)");
  stability->add_option("--cells", stability_options.cells, "cells of the periodic grid (default 64)");
  stability->add_option("--schemes", stability_options.schemes, "FV schemes (default: all)")->delimiter(',');
  stability
      ->add_option("--integrators", stability_options.integrators,
                   "integrators (default: euler, ssprk2, ssprk3, rk4)")
      ->delimiter(',');
  stability->add_option("--out", out, "output directory (default: the case's output.dir/stability)");

  int kernel_dim = 0;
  std::string kernels_out = "results/kernels";
  auto* kernels =
      app.add_subcommand("kernels", "kernel properties (integral, moments, support, symmetry) and Figure 2");
  kernels->add_option("--dim", kernel_dim, "1, 2 or 3 (default: all)")->check(CLI::Range(1, 3));
  kernels->add_option("--out", kernels_out, "where the figures' CSV and PNG go");
  std::string figure_kernel = "cubic";
  double figure_h = ml::compare::kChunksDefaultH;
  kernels->add_option("--kernel", figure_kernel, "kernel of Figure 2 (default cubic)");
  kernels->add_option("--h", figure_h, "smoothing length of Figure 2 (default 0.07)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "masslab: error: command line: " << one_line(e.what()) << "\n";
    return 2;
  }

  try {
    check_command_line(common, bench_options, threads, figure_h);
    // --solver names the one solver of run, converge and bench; a command that would not use it says so
    // rather than run something else (compare ran all three under --solver sph).
    for (CLI::App* sub : {compare, converge, bench, stability})
      if (sub->parsed() && sub->count("--solver") > 0) {
        if (sub == compare)
          throw ml::core::InputError("command line", "--solver", common.solver,
                                     "compare runs several solvers side by side: name them with --solvers "
                                     "(comma-separated; default all)");
        if (sub == stability && common.solver != "fv")
          throw ml::core::InputError("command line", "--solver", common.solver,
                                     "stability studies the finite-volume schemes only");
        if (!common.solvers.empty())
          throw ml::core::InputError("command line", "--solver", common.solver,
                                     "give --solver or --solvers, not both");
      }
    if (threads) omp_set_num_threads(*threads);
    install_stop_handlers();
    if (world->size() > 1 && (*stability || *kernels))
      throw ml::core::DistributedUnsupported(fmt::format(
          "{} runs on one rank (under mpirun: run, converge and bench --throughput of the finite volumes)",
          *stability ? "stability" : "kernels"));
    if (*cases) return cmd_cases(cases_dir);
    bench_options.threads = threads;
    if (*bench) return cmd_bench(common, bench_options);
    if (*kernels) {
      if (const auto why = unwritable(kernels_out))
        throw ml::core::InputError("command line", "--out", one_line(kernels_out),
                                   "the output folder " + *why);
      return ml::compare::run_kernels_command(kernel_dim, kernels_out, figure_kernel, figure_h);
    }
    if (*run) return cmd_run(common, out, restart_options);
    if (*stability) {
      if (!stability_cfl.empty()) parse_cfl_range(stability_cfl, stability_options);
      return cmd_stability(common, stability_options, out);
    }
    if (*compare) return cmd_compare(common, out);
    if (*converge) {
      check_levels(levels, 1);
      if (dt_power && !(*dt_power > 0))
        throw ml::core::InputError("command line", "--dt-power", fmt::format("{}", *dt_power), "must be > 0");
      return cmd_converge(common, levels, dt_power, format, out);
    }
  } catch (const ml::core::InputError& e) {
    std::cerr << "masslab: error: " << one_line(e.what()) << "\n";
    return 2;
  } catch (const ml::core::DistributedUnsupported& e) {
    std::cerr << "masslab: error: " << one_line(e.what()) << "\n";
    return 2;
  } catch (const ml::core::NumericalError& e) {
    std::cerr << "masslab: numerical failure: " << one_line(e.what()) << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "masslab: failure: " << one_line(e.what()) << "\n";
    return 1;
  }
  return 0;
}
