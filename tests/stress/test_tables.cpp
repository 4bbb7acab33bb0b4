// Tables for papers and scripts through the real command line (issue 8, point 4): converge --format tex
// compiles with pdflatex, and bench --levels writes the work-precision study (points, Pareto front, time to
// eps) as Markdown, CSV, JSON and a PNG, with --budget-s stopping only the sweep that exceeded it.
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "compare/gnuplot.hpp"
#include "tests/case_path.hpp"
#include "tests/masslab_command.hpp"

namespace {

std::filesystem::path scratch(const std::string& name) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("masslab_tables_" + std::to_string(::getpid())) / name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

int shell(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string read(const std::filesystem::path& p) {
  return masslab::tests::file_text(p);
}

}  // namespace

TEST_CASE("converge --format tex compiles with pdflatex, dt ~ dx^P in the caption included",
          "[stress][tables]") {
  // pdflatex comes with `bash .ci/setup test` (texlive-latex-base).
  REQUIRE(shell("command -v pdflatex > /dev/null") == 0);
  const auto dir = scratch("tex");
  REQUIRE(shell(std::string(MASSLAB_EXECUTABLE) + " converge " + masslab::tests::case_path("sine_1d") +
                " --levels 20,40 --dt-power 1.6667 --format tex --out " + dir.string() + " > " +
                (dir / "table.tex").string() + " 2>/dev/null") == 0);
  const std::string table = read(dir / "table.tex");
  CHECK_THAT(table, Catch::Contains("textasciicircum"));
  std::ofstream(dir / "doc.tex")
      << "\\documentclass{article}\n\\begin{document}\n\\input{table.tex}\n\\end{document}\n";
  CHECK(shell("cd " + dir.string() +
              " && pdflatex -interaction=nonstopmode -halt-on-error doc.tex > log.txt 2>&1") == 0);
  CHECK(std::filesystem::exists(dir / "doc.pdf"));
}

TEST_CASE("bench --levels writes the work-precision study and its Pareto front", "[stress][tables][bench]") {
  const auto dir = scratch("bench");
  REQUIRE(shell(std::string(MASSLAB_EXECUTABLE) + " bench " + masslab::tests::case_path("sine_1d") +
                " --solvers fv,strong --schemes donor,weno5z,upwind1,central4 --levels 20,40,80 --repeats 2 "
                "--out " +
                dir.string() + " > " + (dir / "stdout.txt").string() + " 2>&1") == 0);
  const std::string md = read(dir / "work_precision.md");
  CHECK_THAT(md, Catch::Contains("Pareto front") && Catch::Contains("Time to reach rel L1 <= eps"));
  for (const char* m : {"fv donor", "fv weno5z", "strong advective upwind1", "strong advective central4"})
    CHECK_THAT(md, Catch::Contains(m));
  // CSV: 4 methods x 3 levels; no point on the front is beaten in both time and error by another point.
  std::ifstream csv(dir / "work_precision.csv");
  std::string line;
  std::getline(csv, line);
  struct P {
    double err, wall;
    bool front;
  };
  std::vector<P> pts;
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::string cell;
    std::stringstream ls(line.substr(line.rfind('"') + 2));  // after the quoted method
    while (std::getline(ls, cell, ',')) f.push_back(cell);
    REQUIRE(f.size() == 7);  // solver, N, steps, L1, rel_L1, wall_s, pareto
    pts.push_back({std::stod(f[4]), std::stod(f[5]), f[6] == "1"});
  }
  CHECK(pts.size() == 12);
  int front = 0;
  for (const auto& p : pts) {
    front += p.front;
    for (const auto& q : pts)
      if (p.front) CHECK_FALSE((q.wall < p.wall && q.err < p.err));
  }
  CHECK(front >= 1);
  CHECK_THAT(read(dir / "work_precision.json"), Catch::Contains("\"time_to_eps\""));
  if (masslab::compare::gnuplot_available()) CHECK(std::filesystem::exists(dir / "work_precision.svg"));

  // A budget of a nanosecond stops every sweep after its first level, and only that sweep.
  const auto tight = scratch("budget");
  REQUIRE(
      shell(std::string(MASSLAB_EXECUTABLE) + " bench " + masslab::tests::case_path("sine_1d") +
            " --solvers fv,strong --schemes donor,upwind1 --levels 20,40 --repeats 1 --budget-s 1e-9 --out " +
            tight.string() + " > /dev/null 2>&1") == 0);
  const std::string t = read(tight / "work_precision.md");
  CHECK_THAT(t, Catch::Contains("fv donor, ssprk3 after N = 20") &&
                    Catch::Contains("strong advective upwind1, ssprk3 after N = 20"));
}
