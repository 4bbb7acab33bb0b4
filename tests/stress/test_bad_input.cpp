// Bad input through the real command line (issue 2, acceptance 7): each case exits 2 with exactly one line
// that names the file, the key and the value; a numerical failure exits 1; a failed run leaves no file
// behind.
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <catch2/catch.hpp>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "compare/gnuplot.hpp"
#include "tests/case_path.hpp"
#include "tests/masslab_command.hpp"

#ifndef MASSLAB_EXECUTABLE
#error "MASSLAB_EXECUTABLE must be defined by the build"
#endif

namespace {

struct Result {
  int code;
  std::string output;  // stderr only
};

std::filesystem::path scratch();

Result run(const std::string& args) {
  const auto r = masslab::tests::masslab_command(args, scratch());
  return {r.code, r.err};
}

int lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

std::filesystem::path scratch() {
  const auto dir = std::filesystem::temp_directory_path() / ("masslab_stress_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return dir;
}

// A copy of sine_1d.toml with `from` replaced by `to`.
std::string variant(const std::string& name, const std::string& from, const std::string& to) {
  std::ifstream in(masslab::tests::case_path("sine_1d"));
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const auto at = text.find(from);
  REQUIRE(at != std::string::npos);
  text.replace(at, from.size(), to);
  const auto path = scratch() / name;
  std::ofstream(path) << text;
  return path.string();
}

void expect_one_line_error(const Result& r, std::initializer_list<std::string> parts) {
  INFO(r.output);
  CHECK(r.code == 2);
  CHECK(lines(r.output) == 1);
  for (const auto& p : parts) CHECK_THAT(r.output, Catch::Contains(p));
}

}  // namespace

TEST_CASE("An unknown key exits 2 naming file, line, key and value", "[stress][input]") {
  const auto f = variant("unknown.toml", "[fv]", "[fv]\nschemee = \"ppm\"");
  expect_one_line_error(run("run " + f + " --out " + (scratch() / "o1").string()),
                        {"unknown.toml:20", "fv.schemee", "\"ppm\"", "unknown key"});
}

TEST_CASE("A wrong type exits 2 naming the key and value", "[stress][input]") {
  const auto path = masslab::tests::case_path("sine_1d");
  expect_one_line_error(run("run " + path + " --set fv.cfl=\\\"fast\\\""), {"fv.cfl", "fast", "expected a number"});
}

TEST_CASE("CFL <= 0 exits 2", "[stress][input]") {
  const auto f = variant("cfl_negative.toml", "cfl = 0.4", "cfl = -0.5");
  expect_one_line_error(run("run " + masslab::tests::case_path("sine_1d") + " --set fv.cfl=0"),
                        {"sine_1d.toml", "fv.cfl = 0", "must be > 0"});
  expect_one_line_error(run("run " + f), {"cfl_negative.toml:23", "fv.cfl = -0.5", "must be > 0"});
}

TEST_CASE("CFL above the linear stability limit exits 2 unless --allow-unstable", "[stress][input]") {
  const auto path = masslab::tests::case_path("sine_1d");
  expect_one_line_error(run("run " + path + " --set fv.cfl=1.9 --out " + (scratch() / "o2").string()),
                        {"sine_1d.toml", "fv.cfl = 1.9", "stability limit", "weno5z", "ssprk3"});
  const auto ok = run("run " + path + " --set fv.cfl=1.45 --set t_end=0.05 --set output.snapshots=[0.0] --allow-unstable --out " +
                      (scratch() / "o3").string());
  CHECK(ok.code == 0);
}

TEST_CASE("Fewer cells than the stencil exits 2", "[stress][input]") {
  expect_one_line_error(run("run " + masslab::tests::case_path("sine_1d") + " --set fv.cells=[5]"),
                        {"fv.cells = [5]", "at least 7 cells"});
}

TEST_CASE("A malformed expression exits 2 naming the expression", "[stress][input]") {
  const auto f = variant("bad_expr.toml", "profile = \"sine\"\nparams = { amplitude = 1.0, wavenumber = 1.0 }",
                         "expr = \"1 + sin(2*_pi*x\"");
  expect_one_line_error(run("run " + f), {"bad_expr.toml:12", "initial.expr", "1 + sin(2*_pi*x", "malformed expression"});
}

TEST_CASE("A --solver that the command would not use exits 2 instead of running other solvers",
          "[stress][input]") {
  const std::string sine = masslab::tests::case_path("sine_1d");
  // compare ran all three solvers under --solver sph.
  expect_one_line_error(run("compare " + sine + " --solver sph"), {"--solver = sph", "--solvers"});
  expect_one_line_error(run("converge " + sine + " --solver sph --solvers fv --levels 16,32"),
                        {"--solver = sph", "not both"});
  expect_one_line_error(run("stability " + sine + " --solver sph"), {"--solver = sph", "finite-volume"});
}

TEST_CASE("A missing case file exits 2 naming it", "[stress][input]") {
  expect_one_line_error(run("run /nonexistent/nowhere.toml"), {"/nonexistent/nowhere.toml", "no such file"});
}

TEST_CASE("A run that blows up exits 1 naming step, time and cell, and leaves no output file", "[stress][nan]") {
  const auto out = scratch() / "blowup";
  std::filesystem::remove_all(out);
  const auto r = run("run " + masslab::tests::case_path("sine_1d") +
                     " --set fv.integrator=euler --set fv.cfl=3 --set fv.scheme=weno5z --set t_end=100 --set output.snapshots=[0.0]"
                     " --allow-unstable --out " +
                     out.string());
  INFO(r.output);
  CHECK(r.code == 1);
  CHECK(lines(r.output) == 1);
  CHECK_THAT(r.output, Catch::Contains("non-finite density") && Catch::Contains("step") && Catch::Contains("cell"));
  CHECK_FALSE(std::filesystem::exists(out / "summary.json"));
}

TEST_CASE("A quote in the output folder or the case name runs no command (gnuplot without a shell)",
          "[stress][input]") {
  // Before: the plot step ran `cd '<dir>' && gnuplot ...` through a shell, so this folder name created PWNED.
  const auto base = scratch() / "inject";
  std::filesystem::remove_all(base);
  std::filesystem::create_directories(base);
  const std::string hostile = "x'; touch PWNED; echo '";
  const auto out = base / hostile;
  // The test's own shell sees the name inside double quotes: it holds no ", $, ` or \.
  const auto r = run("run " + masslab::tests::case_path("sine_1d") + " --set fv.cells=[40] --out \"" + out.string() +
                     "\"");
  INFO(r.output);
  CHECK(r.code == 0);
  CHECK(std::filesystem::exists(out / "summary.json"));
  // A name that would close a gnuplot string and call system() there: refused as bad input (a case name holds
  // only letters, digits, '_', '-' and '.'; issue 9), so it reaches neither gnuplot nor the file system.
  const auto out2 = base / "named";
  const auto r2 = run("run " + masslab::tests::case_path("sine_1d") +
                      " --set fv.cells=[40] --set \"name=n'.system('touch PWNED2').'\" --out \"" + out2.string() + "\"");
  expect_one_line_error(r2, {"name = \"n'.system('touch PWNED2').'\"", "only letters, digits"});
  CHECK_FALSE(std::filesystem::exists(out2));
  for (const auto& dir : {base, out, out2, std::filesystem::current_path()}) {
    CHECK_FALSE(std::filesystem::exists(dir / "PWNED"));
    CHECK_FALSE(std::filesystem::exists(dir / "PWNED2"));
  }
  // A line break, which no gnuplot string can hold: the picture is drawn by a gnuplot started in the folder
  // rather than by one started ahead and told to change to it (compare/gnuplot.hpp).
  const auto out3 = base / "line\nbreak";
  const auto r3 = run("run " + masslab::tests::case_path("sine_1d") +
                      " --set fv.cells=[40] --set output.picture_format=png --out \"" + out3.string() + "\"");
  INFO(r3.output);
  CHECK(r3.code == 0);
  if (masslab::compare::gnuplot_available()) {
    CHECK(std::filesystem::exists(out / "profiles.svg"));
    CHECK(std::filesystem::exists(out / "mass_drift.svg"));
    CHECK(std::filesystem::exists(out3 / "profiles.png"));  // the PNG terminal, by a gnuplot started there
  }
}

TEST_CASE("masslab started in a folder holding a broken libgomp.so.1 runs: no library is looked for there",
          "[stress][input]") {
  // CMake's padded build RPATH once ended in an empty entry, which the dynamic loader reads as the current
  // directory: there this start failed with "libgomp.so.1: file too short".
  const auto dir = scratch() / "library_in_cwd";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "libgomp.so.1").put('\0');
  const std::string cmd = "cd '" + dir.string() + "' && '" + MASSLAB_EXECUTABLE + "' cases --dir '" +
                          MASSLAB_CASES_DIR + "' > stdout.txt 2>&1";
  const int status = std::system(cmd.c_str());
  std::ifstream log(dir / "stdout.txt");
  std::stringstream text;
  text << log.rdbuf();
  INFO(text.str());
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  CHECK_THAT(text.str(), Catch::Contains("gaussian_3d"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("A run above the TVD bound or the stability limit says so on stderr and in summary.json", "[stress][input]") {
  // PLM-MC + SSPRK3: linear limit 1.176 (Fromm), TVD bound 0.5. At CFL 0.95 the square wave undershoots.
  const auto read = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  const std::string base = "run " + masslab::tests::case_path("square_1d") + " --set t_end=0.2 --set output.snapshots=[0.0]";
  const auto tvd = scratch() / "tvd";
  const auto a = run(base + " --set fv.cfl=0.95 --out " + tvd.string());
  CHECK(a.code == 0);
  CHECK_THAT(a.output, Catch::Contains("warning") && Catch::Contains("TVD bound"));
  CHECK_THAT(read(tvd / "summary.json"), Catch::Contains("\"cfl_regime\": \"above TVD bound\""));
  const auto unstable = scratch() / "unstable";
  const auto b = run(base + " --set fv.cfl=1.5 --allow-unstable --out " + unstable.string());
  CHECK(b.code == 0);
  CHECK_THAT(b.output, Catch::Contains("linear stability limit"));
  CHECK_THAT(read(unstable / "summary.json"), Catch::Contains("\"cfl_regime\": \"unstable\""));
  CHECK_THAT(read(unstable / "report.md"), Catch::Contains("Warning"));
  const auto stable = scratch() / "stable";
  CHECK(run(base + " --set fv.cfl=0.4 --out " + stable.string()).output.empty());
  CHECK_THAT(read(stable / "summary.json"), Catch::Contains("\"cfl_regime\": \"stable\""));
}

namespace {

// Starts `masslab args...` (no shell), sends `signal` after `delay_ms`, returns the exit status (-1: not
// exited). stdout and stderr go to `log` where one is given; with `wait_for`, the delay starts once the log
// holds that text (a progress line: the run is stepping, however fast the build), polled for up to 120 s.
// after_signal_s: where given, the seconds from the signal to the exit.
int run_and_signal(const std::vector<std::string>& args, int signal, int delay_ms,
                   const std::filesystem::path& log = {}, const std::string& wait_for = {},
                   double* after_signal_s = nullptr) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int null =
        log.empty() ? ::open("/dev/null", O_WRONLY) : ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(null, 1);
    ::dup2(null, 2);
    std::vector<char*> argv{const_cast<char*>(MASSLAB_EXECUTABLE)};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(MASSLAB_EXECUTABLE, argv.data());
    ::_exit(127);
  }
  if (!wait_for.empty())
    for (int k = 0; k < 12000 && masslab::tests::file_text(log).find(wait_for) == std::string::npos; ++k)
      ::usleep(10000);
  ::usleep(static_cast<useconds_t>(delay_ms) * 1000);
  ::kill(pid, signal);
  const auto signalled = std::chrono::steady_clock::now();
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (after_signal_s)
    *after_signal_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - signalled).count();
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

TEST_CASE("Ctrl-C or SIGTERM stops a long run at a step boundary with a valid summary marked interrupted",
          "[stress][interrupt]") {
  // Issue 9: all outputs were written at the end, so an interrupt lost everything.
  for (const auto& [signal, status] : {std::pair{SIGINT, 130}, std::pair{SIGTERM, 143}}) {
    const auto out = scratch() / ("interrupt_" + std::to_string(signal));
    std::filesystem::remove_all(out);
    // 2 x 10^7 steps would take minutes; the signal comes after 1.5 s (set-up is milliseconds).
    CHECK(run_and_signal({"run", masslab::tests::case_path("square_1d"), "--set", "t_end=20000", "--set",
                          "output.snapshots=[0.0]", "--out", out.string()},
                         signal, 1500) == status);
    std::ifstream in(out / "summary.json");
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string json = ss.str();
    CHECK_THAT(json, Catch::Contains("\"interrupted\": true") && Catch::EndsWith("}\n"));
    CHECK_THAT(json, Catch::Contains("\"t_reached\": "));
    for (const auto& e : std::filesystem::directory_iterator(out))
      CHECK(e.path().filename().string().find(".tmp") == std::string::npos);
  }
}

TEST_CASE("Ctrl-C during compare marks the stopped solver's row and names it and its time",
          "[stress][interrupt]") {
  // The table's header gives t_end: the row of the solver that was stopped measured an earlier state, and
  // said nothing of it on the terminal (report.md and summary.json did).
  const auto out = scratch() / "interrupt_compare";
  const auto log = scratch() / "interrupt_compare.log";
  std::filesystem::remove_all(out);
  CHECK(run_and_signal({"compare", masslab::tests::case_path("square_1d"), "--solvers", "fv,strong", "--set",
                        "t_end=20000", "--set", "output.snapshots=[0.0]", "--set", "output.pictures=false",
                        "--progress", "--out", out.string()},
                       SIGINT, 200, log, "[fv] t = ") == 130);
  const std::string text = masslab::tests::file_text(log);
  INFO(text);
  CHECK_THAT(text, Catch::Contains("interrupted: fv stopped at t = ") && Catch::Contains("of t_end = 20000"));
  CHECK_THAT(text, Catch::Matches("[\\s\\S]*\\nfv .*\\(stopped at t = [0-9.e+-]+\\)\\n[\\s\\S]*"));
  CHECK_THAT(text, !Catch::Contains("\nstrong "));  // not run after the stop
}

TEST_CASE("Ctrl-C during converge or a bench sweep ends it with the levels measured and exit 130",
          "[stress][interrupt]") {
  // Both caught the signal (the handler was installed) and ran on: a first Ctrl-C did nothing.
  const std::vector<std::string> sets{"--set", "t_end=20000",          "--set", "output.snapshots=[0.0]",
                                      "--set", "output.pictures=false"};
  {
    const auto out = scratch() / "interrupt_converge";
    const auto log = scratch() / "interrupt_converge.log";
    std::filesystem::remove_all(out);
    std::vector<std::string> args{
        "converge", masslab::tests::case_path("square_1d"), "--levels", "100,200", "--out", out.string()};
    args.insert(args.end(), sets.begin(), sets.end());
    CHECK(run_and_signal(args, SIGINT, 1500, log) == 130);
    const std::string err = masslab::tests::file_text(log),
                      json = masslab::tests::file_text(out / "convergence.json");
    INFO(err << json);
    CHECK_THAT(err, Catch::Contains("masslab: interrupted during N = "));
    CHECK_THAT(json, Catch::Matches("[\\s\\S]*\"interrupted_at_N\": (100|200)[\\s\\S]*"));
    CHECK_THAT(masslab::tests::file_text(out / "convergence.md"), Catch::Contains("Interrupted during N = "));
  }
  {
    const auto out = scratch() / "interrupt_bench";
    const auto log = scratch() / "interrupt_bench.log";
    std::filesystem::remove_all(out);
    std::vector<std::string> args{"bench",     masslab::tests::case_path("square_1d"),
                                  "--levels",  "100,200",
                                  "--schemes", "donor",
                                  "--repeats", "1",
                                  "--out",     out.string()};
    args.insert(args.end(), sets.begin(), sets.end());
    CHECK(run_and_signal(args, SIGINT, 1500, log) == 130);
    const std::string err = masslab::tests::file_text(log),
                      json = masslab::tests::file_text(out / "work_precision.json");
    INFO(err << json);
    CHECK_THAT(err, Catch::Contains("masslab: interrupted during fv"));
    CHECK_THAT(json,
               Catch::Matches("[\\s\\S]*\"interrupted_at\": \"fv( donor, ssprk3)? N = (100|200)\"[\\s\\S]*"));
  }
}

TEST_CASE("Ctrl-C between periods of a reversing field exits at once, its errors not measured",
          "[stress][interrupt]") {
  // deformation_3d has no closed form between its periods: measuring the state reached traced a
  // characteristic from every quadrature node (about 3e6 at 48^3), minutes after the Ctrl-C.
  const auto out = scratch() / "interrupt_traced";
  const auto log = scratch() / "interrupt_traced.log";
  std::filesystem::remove_all(out);
  double seconds = -1;
  CHECK(run_and_signal({"run", masslab::tests::case_path("deformation_3d"), "--set", "fv.cells=[32,32,32]",
                        "--set", "t_end=300", "--set", "output.snapshots=[0.0]", "--set",
                        "output.pictures=false", "--progress", "--out", out.string()},
                       SIGINT, 0, log, "[fv] t = ", &seconds) == 130);
  const std::string text = masslab::tests::file_text(log),
                    json = masslab::tests::file_text(out / "summary.json");
  INFO(text << json);
  CHECK(seconds >= 0);
  CHECK(seconds < 20);  // the outputs of the state reached: well under a second here
  CHECK_THAT(text, Catch::Contains("errors not measured: stopped at t = "));
  CHECK_THAT(json, Catch::Contains("\"exact_skipped\": true") && Catch::Contains("\"L1\": null"));
  CHECK_THAT(masslab::tests::file_text(out / "report.md"), Catch::Contains("its errors are not measured"));
}
