// Checkpoint and restart (issue 9, item 7): a run stopped after some steps and continued from its checkpoint ends
// bit for bit where the uninterrupted run ends - fields, mass history, norms, steps - for the weak form in 1D and
// 3D, the strong form and SPH, native and ARKODE integrators; through the real executable with SIGINT; and a
// truncated, corrupt or foreign checkpoint, or a SIGINT during set-up, exits as documented.
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "compare/measure.hpp"
#include "compare/solver_registry.hpp"
#include "tests/case_path.hpp"
#include "tests/masslab_command.hpp"

#ifndef MASSLAB_EXECUTABLE
#error "MASSLAB_EXECUTABLE must be defined by the build"
#endif

namespace {

namespace fs = std::filesystem;
using masslab::compare::SolverReport;

fs::path scratch() {
  const auto dir = fs::temp_directory_path() / ("masslab_restart_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

bool same_norms(const masslab::compare::ErrorNorms& a, const masslab::compare::ErrorNorms& b) {
  return same_bits(a.L1, b.L1) && same_bits(a.L2, b.L2) && same_bits(a.Linf, b.Linf) &&
         same_bits(a.rel_L1, b.rel_L1) && same_bits(a.rel_L2, b.rel_L2) && same_bits(a.rel_Linf, b.rel_Linf);
}

// Every measured number of `b` has the bits of `a`'s (wall times and rates aside).
void check_bit_identical(const SolverReport& a, const SolverReport& b) {
  CHECK(!b.interrupted);
  CHECK(a.steps == b.steps);
  CHECK(a.stage_evaluations == b.stage_evaluations);
  CHECK(a.samples == b.samples);
  CHECK(same_bits(a.t_reached, b.t_reached));
  CHECK(same_norms(a.norms, b.norms));
  REQUIRE(a.native_norms.has_value() == b.native_norms.has_value());
  if (a.native_norms) CHECK(same_norms(*a.native_norms, *b.native_norms));
  for (auto [x, y] : {std::pair{a.mass0, b.mass0}, {a.mass, b.mass}, {a.mass_drift, b.mass_drift},
                      {a.max_abs_mass_drift, b.max_abs_mass_drift}, {a.outflow, b.outflow},
                      {a.mass_balance, b.mass_balance}, {a.min, b.min}, {a.max, b.max}})
    CHECK(same_bits(x, y));
  REQUIRE(a.mass_series.size() == b.mass_series.size());
  for (std::size_t k = 0; k < a.mass_series.size(); ++k) {
    const auto &p = a.mass_series[k], &q = b.mass_series[k];
    INFO("mass history row " << k);
    CHECK((same_bits(p.t, q.t) && same_bits(p.mass, q.mass) && same_bits(p.drift, q.drift) &&
           same_bits(p.outflow, q.outflow) && same_bits(p.balance, q.balance)));
  }
  REQUIRE(a.snapshots.size() == b.snapshots.size());
  for (std::size_t k = 0; k < a.snapshots.size(); ++k) {
    const auto &p = a.snapshots[k], &q = b.snapshots[k];
    INFO("snapshot " << k << " at t = " << p.t);
    CHECK(same_bits(p.t, q.t));
    CHECK(same_bits(p.grid_rho, q.grid_rho));
    CHECK(same_bits(p.grid_exact, q.grid_exact));
    CHECK(same_bits(p.x, q.x));
    CHECK(same_bits(p.rho, q.rho));
    CHECK(same_bits(p.rho_exact, q.rho_exact));
  }
  REQUIRE(a.extras.size() == b.extras.size());
  for (std::size_t k = 0; k < a.extras.size(); ++k)
    if (a.extras[k].key.find("_per_s") == std::string::npos) {
      INFO(a.extras[k].key);
      CHECK(same_bits(a.extras[k].value, b.extras[k].value));
    }
}

// The uninterrupted run against one stopped after `stop_after` steps (with a checkpoint every `every` steps and
// one at the stop) and continued from its checkpoint; stop_after = 0: not stopped, continued from the last
// checkpoint every `every` steps left.
template <int D>
void check_restart(const std::string& solver, const std::string& case_name, const std::vector<std::string>& sets,
                   long every, long stop_after) {
  const auto c = masslab::tests::load<D>(case_name, sets);
  const auto& entry = masslab::compare::solver_entry(solver);
  masslab::compare::MeasureOptions<D> o;
  o.keep_snapshots = true;
  o.history = 200;
  o.checkpoint.case_text = case_name;
  const SolverReport whole = masslab::compare::measure(entry, c, o);

  const fs::path file = scratch() / ("checkpoint_" + solver + "_" + case_name + ".bin");
  fs::remove(file);
  auto stopped = o;
  stopped.checkpoint.every = every;
  stopped.checkpoint.file = file;
  long polls = 0;
  // One poll per step (ARKODE: per snapshot interval).
  if (stop_after > 0) stopped.stop_requested = [&] { return ++polls > stop_after; };
  const SolverReport first = masslab::compare::measure(entry, c, stopped);
  REQUIRE(first.interrupted == (stop_after > 0));
  REQUIRE(first.steps >= every);
  REQUIRE(fs::exists(file));

  auto resumed = o;
  resumed.checkpoint.restart = file;
  resumed.checkpoint.every = every;
  resumed.checkpoint.file = scratch() / ("again_" + solver + "_" + case_name + ".bin");
  const SolverReport second = masslab::compare::measure(entry, c, resumed);
  check_bit_identical(whole, second);
}

}  // namespace

TEST_CASE("A stopped FV 1D run restarted from its checkpoint ends bit for bit as the uninterrupted one",
          "[stress][restart]") {
  SECTION("square wave, plm-mc ssprk3") { check_restart<1>("fv", "square_1d", {}, 64, 217); }
  SECTION("checkpoint on the last step") { check_restart<1>("fv", "square_1d", {}, 100, 0); }
  SECTION("rk4 and donor euler") {
    check_restart<1>("fv", "square_1d", {"fv.integrator=\"rk4\"", "fv.cfl=0.8"}, 30, 77);
    check_restart<1>("fv", "square_1d", {"fv.integrator=\"euler\"", "fv.scheme=\"donor\"", "fv.cfl=0.5"}, 30, 77);
  }
  SECTION("open domain with outflow") { check_restart<1>("fv", "expansion_1d", {}, 33, 100); }
  SECTION("compressible sine") { check_restart<1>("fv", "compressible_sine_1d", {}, 50, 301); }
  SECTION("ARKODE, adaptive") {
    check_restart<1>("fv", "square_1d", {"fv.integrator=\"arkode\"", "output.snapshots=[0.0,0.5,1.0,1.5,2.0]"}, 1,
                     2);
  }
}

TEST_CASE("A stopped FV 3D run restarted from its checkpoint ends bit for bit as the uninterrupted one",
          "[stress][restart]") {
  check_restart<3>("fv", "gaussian_3d", {"fv.cells=[12,12,12]"}, 16, 41);
}

TEST_CASE("A stopped strong-form run restarted from its checkpoint ends bit for bit as the uninterrupted one",
          "[stress][restart]") {
  SECTION("1D") { check_restart<1>("strong", "square_1d", {}, 100, 333); }
  SECTION("3D") { check_restart<3>("strong", "gaussian_3d", {"strong.cells=[12,12,12]"}, 10, 45); }
  SECTION("time-dependent swirl, one CFL step at a time") {
    check_restart<2>("strong", "swirl_2d", {"strong.cells=[24,24]"}, 10, 57);
  }
  SECTION("ARKODE, adaptive") {
    check_restart<1>("strong", "square_1d",
                     {"strong.integrator=\"arkode\"", "output.snapshots=[0.0,0.5,1.0,1.5,2.0]"}, 1, 2);
  }
}

TEST_CASE("A stopped SPH run restarted from its checkpoint ends bit for bit as the uninterrupted one",
          "[stress][restart]") {
  SECTION("summation density") { check_restart<1>("sph", "square_1d", {"sph.particles=[100]"}, 40, 123); }
  SECTION("checkpoint on the last step (written after that step's densities)") {
    check_restart<1>("sph", "square_1d", {"sph.particles=[100]", "output.snapshots=[0.0,1.0,2.0]"}, 125, 0);
  }
  SECTION("continuity density, variable h") {
    check_restart<1>("sph", "square_1d",
                     {"sph.particles=[100]", "sph.density=\"continuity\"", "sph.variable_h=true"}, 40, 123);
  }
  SECTION("open box, variable-h summation: history rows carry h from the last density evaluation") {
    check_restart<1>("sph", "expansion_1d", {"sph.particles=[100]"}, 10, 23);
  }
  SECTION("3D") {
    check_restart<3>("sph", "gaussian_3d", {"sph.particles=[10,10,10]", "sph.grid=[10,10,10]"}, 5, 17);
  }
  SECTION("ARKODE, adaptive") {
    check_restart<1>("sph", "square_1d",
                     {"sph.particles=[100]", "sph.integrator=\"arkode\"", "output.snapshots=[0.0,0.5,1.0,1.5,2.0]"},
                     1, 2);
  }
}

namespace {

struct Exit {
  int code = -1;
  std::string err;
};

// `masslab args...` without a shell, stderr to a file; `before_wait` runs with the child's pid.
template <class F>
Exit run_masslab(const std::vector<std::string>& args, F&& before_wait) {
  const fs::path err = scratch() / "stderr.txt";
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(null, 1);
    ::dup2(e, 2);
    std::vector<char*> argv{const_cast<char*>(MASSLAB_EXECUTABLE)};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(MASSLAB_EXECUTABLE, argv.data());
    ::_exit(127);
  }
  before_wait(pid);
  int status = 0;
  ::waitpid(pid, &status, 0);
  std::ifstream in(err);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, ss.str()};
}

Exit run_masslab(const std::vector<std::string>& args) {
  return run_masslab(args, [](pid_t) {});
}

std::string read(const std::filesystem::path& p) {
  return masslab::tests::file_text(p);
}

// The numbers and flags of summary.json by key, as written (shortest round-trip: equal text, equal bits); wall
// times and rates left out.
std::map<std::string, std::string> summary_numbers(const fs::path& file) {
  const std::string json = read(file);
  std::map<std::string, std::string> out;
  const std::regex field("\"([a-zA-Z0-9_]+)\": (-?[0-9][0-9.eE+-]*|true|false)");
  for (auto it = std::sregex_iterator(json.begin(), json.end(), field); it != std::sregex_iterator(); ++it) {
    const std::string key = (*it)[1];
    if (key == "wall_s" || key == "history_s" || key.find("_per_s") != std::string::npos) continue;  // times
    out[key] = (*it)[2];
  }
  return out;
}

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

}  // namespace

TEST_CASE("Ctrl-C with --checkpoint-every, then --restart, gives the uninterrupted summary and mass.csv",
          "[stress][restart]") {
  const std::string case_file = masslab::tests::case_path("square_1d");
  // About 250000 steps of 200 cells: a second or so, so the signal comes well inside the run.
  const std::vector<std::string> sets{"--set", "t_end=1000", "--set", "output.snapshots=[0.0,1000.0]"};
  auto args = [&](std::vector<std::string> extra) {
    std::vector<std::string> a{"run", case_file};
    a.insert(a.end(), sets.begin(), sets.end());
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  };
  const fs::path whole = scratch() / "cli_whole", cut = scratch() / "cli_cut", resumed = scratch() / "cli_resumed";
  for (const auto& d : {whole, cut, resumed}) fs::remove_all(d);
  REQUIRE(run_masslab(args({"--out", whole.string()})).code == 0);

  const fs::path checkpoint = cut / "checkpoint.fv.bin";
  const Exit stopped = run_masslab(args({"--out", cut.string(), "--checkpoint-every", "5000"}), [&](pid_t pid) {
    // SIGINT once the first checkpoint exists: the run is then surely stepping.
    for (int k = 0; k < 2000 && !fs::exists(checkpoint); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ::kill(pid, SIGINT);
  });
  INFO(stopped.err);
  REQUIRE(stopped.code == 130);
  REQUIRE(summary_numbers(cut / "summary.json").at("interrupted") == "true");
  for (const auto& e : fs::directory_iterator(cut)) CHECK(e.path().filename().string().find(".tmp") == std::string::npos);

  const Exit again = run_masslab(args({"--out", resumed.string(), "--restart", checkpoint.string()}));
  INFO(again.err);
  REQUIRE(again.code == 0);
  const auto a = summary_numbers(whole / "summary.json"), b = summary_numbers(resumed / "summary.json");
  CHECK(a.at("steps") == b.at("steps"));
  CHECK(a.at("interrupted") == "false");
  CHECK(a == b);
  CHECK(read(whole / "mass.csv") == read(resumed / "mass.csv"));
  CHECK(read(whole / "fv_t1000.000000.csv") == read(resumed / "fv_t1000.000000.csv"));

  SECTION("A truncated, corrupt or foreign checkpoint exits 2 with one line naming the file and the fault") {
    const std::string bytes = read(checkpoint);
    const fs::path truncated = scratch() / "truncated.bin", corrupt = scratch() / "corrupt.bin";
    std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
    std::string flipped = bytes;
    flipped[flipped.size() / 2] ^= 0x10;
    std::ofstream(corrupt, std::ios::binary) << flipped;
    const fs::path out = scratch() / "cli_refused";
    fs::remove_all(out);
    const std::vector<std::pair<std::vector<std::string>, std::string>> refused{
        {args({"--out", out.string(), "--restart", truncated.string()}), "truncated"},
        {args({"--out", out.string(), "--restart", corrupt.string()}), "checksum"},
        {args({"--out", out.string(), "--restart", case_file}), "not a masslab checkpoint"},
        {args({"--out", out.string(), "--restart", checkpoint.string(), "--set", "fv.cfl=0.3"}), "--set overrides"},
        {args({"--out", out.string(), "--restart", checkpoint.string(), "--solver", "sph"}), "solver: fv in the checkpoint"},
        {{"run", masslab::tests::case_path("sine_1d"), "--out", out.string(), "--restart", checkpoint.string()},
         "case name"},
    };
    for (const auto& [command, fault] : refused) {
      const Exit r = run_masslab(command);
      INFO(r.err);
      CHECK(r.code == 2);
      CHECK(lines(r.err) == 1);
      CHECK_THAT(r.err, Catch::Contains("--restart") && Catch::Contains(fault));
    }
    CHECK(!fs::exists(out));  // refused before anything was written
  }
}

namespace {

// True once process `pid` runs the masslab executable and catches `signal` (its SigCgt mask in /proc), polled
// every millisecond for up to `timeout`; false if it never does or the process is gone. The executable first:
// the forked child catches what this test program catches (Catch2 handles SIGINT) until it executes masslab.
bool masslab_catches(pid_t pid, int signal, std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  const fs::path proc = fs::path("/proc") / std::to_string(pid);
  const fs::path masslab = fs::canonical(MASSLAB_EXECUTABLE);
  while (std::chrono::steady_clock::now() < until) {
    std::error_code ec;
    if (fs::read_symlink(proc / "exe", ec) == masslab) {
      std::ifstream in(proc / "status");
      if (!in) return false;
      for (std::string line; std::getline(in, line);)
        if (line.rfind("SigCgt:", 0) == 0 && (std::stoull(line.substr(7), nullptr, 16) >> (signal - 1) & 1u))
          return true;
    } else if (!fs::exists(proc)) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return false;
}

// Starts masslab with `args` into `out`, waits until it catches SIGINT (its handler is installed after the
// command line is read: 100 ms from the fork were too short for the sanitizer build, whose start-up outlasted
// them, and SIGINT's default action killed the program), then sends SIGINT 100 ms later, during the set-up of deformation_3d on a 64^3 grid (the
// sphere's cell averages by 6^3-point rules and adaptive cells on its surface, about a second here;
// gaussian_3d's separable averages take under 0.1 s), and checks the exit 130 within 20 s and a summary.json,
// the only file, marked interrupted and not measured.
Exit stop_during_setup(std::vector<std::string> args, const fs::path& out) {
  fs::remove_all(out);
  args.insert(args.end(), {"--set", "fv.cells=[64,64,64]", "--set", "t_end=3.0", "--set",
                           "output.snapshots=[0.0,3.0]", "--out", out.string()});
  const auto start = std::chrono::steady_clock::now();
  bool caught = false;
  const Exit r = run_masslab(args, [&caught](pid_t pid) {
    caught = masslab_catches(pid, SIGINT, std::chrono::milliseconds(10000));
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    ::kill(pid, SIGINT);
  });
  CHECK(caught);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  INFO(r.err);
  CHECK(r.code == 130);
  CHECK(seconds < 20);
  const auto s = summary_numbers(out / "summary.json");
  CHECK(s.at("interrupted") == "true");
  CHECK(s.at("measured") == "false");
  for (const auto& e : fs::directory_iterator(out)) CHECK(e.path().filename() == "summary.json");
  return r;
}

}  // namespace

TEST_CASE("Ctrl-C during set-up exits 130 right after it with a summary marked interrupted and nothing measured",
          "[stress][restart][interrupt]") {
  const fs::path out = scratch() / "setup_stop";
  stop_during_setup({"run", masslab::tests::case_path("deformation_3d")}, out);
  CHECK(summary_numbers(out / "summary.json").at("steps") == "0");
}

TEST_CASE("Ctrl-C during the set-up of compare exits 130 with a summary naming the solver that measured nothing",
          "[stress][restart][interrupt]") {
  const Exit r = stop_during_setup({"compare", masslab::tests::case_path("deformation_3d")},
                                   scratch() / "compare_setup_stop");
  CHECK_THAT(r.err, Catch::Contains("interrupted during the set-up of fv"));
}
