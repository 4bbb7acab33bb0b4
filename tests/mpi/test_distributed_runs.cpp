// masslab under mpirun (DESIGN.md section 11, MPI): the path a user takes, `mpirun -np N masslab run CASE`,
// against the one-process run of the same case. On 1, 2, 3 and 4 ranks gaussian_3d and deformation_3d must
// give the same summary numbers, mass history and fields to the last bit (the fields read back from the .pvti
// by VTK's own reader, tests/stress/read_vtk.py); on 4 ranks every scheme keeps the mass within 100 * steps *
// eps and gives the serial mass bits; what cannot be distributed refuses in one line with exit 2.
#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "fv/scheme.hpp"
#include "tests/case_path.hpp"

namespace {

namespace fs = std::filesystem;

struct Result {
  int code = -1;
  std::string out, err;
};

Result shell(const std::string& cmd, const fs::path& err_file) {
  FILE* p = ::popen(fmt::format("{} 2>'{}'", cmd, err_file.string()).c_str(), "r");
  REQUIRE(p);
  std::string out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int status = ::pclose(p);
  std::ifstream in(err_file);
  std::stringstream err;
  err << in.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out, err.str()};
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("masslab_mpi_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// masslab ARGS on `ranks` ranks (0: without mpirun), output to dir.
Result run_masslab(int ranks, const std::string& args, const fs::path& dir) {
  const std::string exe = fmt::format("'{}'", MASSLAB_EXECUTABLE);
  const std::string launch = ranks == 0
                                 ? exe
                                 : fmt::format(
                                       "env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 "
                                       "OMPI_MCA_rmaps_base_oversubscribe=1 OMP_NUM_THREADS=1 '{}' -np {} {}",
                                       MASSLAB_MPIEXEC, ranks, exe);
  return shell(fmt::format("{} {} --out '{}'", launch, args, dir.string()),
               dir.parent_path() / fmt::format("{}.err", dir.filename().string()));
}

std::string read(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  REQUIRE(in);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// summary.json without what differs by nature between runs: times, rates and the rank count, and the keys in
// `also`. The file is one line: those fields are cut out of it (dropping the lines that hold them, as this
// did before, left nothing to compare).
std::string summary_numbers(const fs::path& dir, const std::string& also = "") {
  const std::string json = read(dir / "summary.json");
  const std::regex timing("\"(wall_s|history_s|ranks|[a-z_]*per_s[a-z_]*" + also + ")\": [^,}]*(, )?");
  const std::string kept = std::regex_replace(json, timing, "");
  REQUIRE(kept.find("\"L1\"") != std::string::npos);  // the norms are still there to compare
  return kept;
}

double summary_number(const fs::path& dir, const std::string& key) {
  std::smatch m;
  const std::string s = read(dir / "summary.json");
  REQUIRE(std::regex_search(s, m, std::regex(fmt::format("\"{}\": ([-+0-9.eE]+)", key))));
  return std::stod(m[1]);
}

// What VTK's XML reader makes of a .vti or .pvti, one item a line, values with their bits.
std::string vtk_read(const fs::path& file) {
  const auto r = shell(
      fmt::format("/usr/bin/python3 '{}/tests/stress/read_vtk.py' '{}'", MASSLAB_SOURCE_DIR, file.string()),
      fmt::format("{}.read_err", file.string()));
  INFO(r.err);
  REQUIRE(r.code == 0);
  return r.out;
}

// masslab ARGS on `ranks` ranks (0: one process) into dir, which must succeed.
void run_ok(int ranks, const std::string& args, const fs::path& dir) {
  const auto r = run_masslab(ranks, args, dir);
  INFO(r.err);
  REQUIRE(r.code == 0);
}

// A distributed run's outputs against the one-process run's: the summary numbers, the mass history and the
// field `field` (.pvti against .vti, as VTK reads them) to the bit.
void check_same_outputs(const fs::path& dir, const fs::path& serial, const std::string& field) {
  CHECK(summary_numbers(dir) == summary_numbers(serial));
  CHECK(read(dir / "mass.csv") == read(serial / "mass.csv"));
  CHECK(vtk_read(dir / fmt::format("{}.pvti", field)) == vtk_read(serial / fmt::format("{}.vti", field)));
}

}  // namespace

TEST_CASE(
    "gaussian_3d and deformation_3d on 1, 2, 3, 4 (and 8) ranks give the one-process answer to the last bit",
    "[mpi][verification]") {
  for (const std::string& name : {std::string("gaussian_3d"), std::string("deformation_3d")}) {
    // deformation_3d at 32^3 (its case says 48^3) to keep the test short; the path is the same.
    const std::string args =
        fmt::format("run '{}' --set output.pictures=false{}", masslab::tests::case_path(name),
                    name == "deformation_3d" ? " --set fv.cells=[32,32,32]" : "");
    const fs::path base = fresh_dir(name);
    const auto serial = run_masslab(0, args, base / "serial");
    INFO(serial.err);
    REQUIRE(serial.code == 0);
    const std::string field = name == "gaussian_3d" ? "fv_t1.000000" : "fv_t3.000000";
    const std::string serial_field = vtk_read(base / "serial" / fmt::format("{}.vti", field));
    // 8 ranks split every axis of gaussian_3d (2 x 2 x 2 blocks of 16^3).
    for (int ranks : name == "gaussian_3d" ? std::vector<int>{1, 2, 3, 4, 8} : std::vector<int>{1, 2, 3, 4}) {
      CAPTURE(name, ranks);
      const fs::path dir = base / fmt::format("ranks{}", ranks);
      const auto r = run_masslab(ranks, args, dir);
      INFO(r.err);
      REQUIRE(r.code == 0);
      CHECK(summary_numbers(dir) == summary_numbers(base / "serial"));
      CHECK(read(dir / "mass.csv") == read(base / "serial" / "mass.csv"));
      CHECK(read(dir / "slice_fv_rho.csv") == read(base / "serial" / "slice_fv_rho.csv"));
      if (ranks == 1) {
        CHECK(read(dir / fmt::format("{}.vti", field)) ==
              read(base / "serial" / fmt::format("{}.vti", field)));
      } else {
        for (int p = 0; p < ranks; ++p) CHECK(fs::exists(dir / fmt::format("{}_p{}.vti", field, p)));
        CHECK(vtk_read(dir / fmt::format("{}.pvti", field)) == serial_field);
        CHECK(r.out.find(fmt::format("{} ranks", ranks)) != std::string::npos);
      }
    }
    fs::remove_all(base);
  }
}

TEST_CASE(
    "expansion_3d (inflow and outflow sides) on 2, 3 and 4 ranks gives the one-process fields to the last "
    "bit",
    "[mpi][verification]") {
  // Its inflow ghosts are exact cell averages of each side's ghost slab (one-dimensional rows of its
  // separable solution), positions from the global cell index: each rank's slab part holds the one-process
  // values. The mass history's outflow column and the summary's outflow are left out: the per-rank sums
  // differ from one process's in the last digit (as before the slabs; the mass column and the fields agree).
  const std::string args = fmt::format("run '{}' --set output.pictures=false --set fv.cells=[24,24,24]",
                                       masslab::tests::case_path("expansion_3d"));
  auto masses = [](const fs::path& dir) {
    std::istringstream in(read(dir / "mass.csv"));
    std::string line, out;
    while (std::getline(in, line)) {
      std::size_t cut = 0;
      for (int comma = 0; comma < 3 && cut != std::string::npos; ++comma) cut = line.find(',', cut + 1);
      out += line.substr(0, cut) + "\n";  // t, solver, mass
    }
    return out;
  };
  const fs::path base = fresh_dir("expansion");
  run_ok(0, args, base / "serial");
  const std::string field = "fv_t0.500000";
  for (int ranks : {2, 3, 4}) {
    CAPTURE(ranks);
    const fs::path dir = base / fmt::format("ranks{}", ranks);
    run_ok(ranks, args, dir);
    CHECK(summary_numbers(dir, "|outflow") == summary_numbers(base / "serial", "|outflow"));
    CHECK(masses(dir) == masses(base / "serial"));
    CHECK(read(dir / "slice_fv_rho.csv") == read(base / "serial" / "slice_fv_rho.csv"));
    CHECK(vtk_read(dir / fmt::format("{}.pvti", field)) ==
          vtk_read(base / "serial" / fmt::format("{}.vti", field)));
  }
  fs::remove_all(base);
}

TEST_CASE("Every scheme keeps the mass on 4 ranks within 100 steps eps, with the one-process bits",
          "[mpi][verification]") {
  const fs::path base = fresh_dir("schemes");
  for (const auto& scheme : masslab::fv::scheme_names()) {
    CAPTURE(scheme);
    // gaussian_3d at 24^3 (periodic): a quarter period is enough for the limiters to act on the bell's top.
    const std::string args = fmt::format(
        "run '{}' --set output.pictures=false --set fv.cells=[24,24,24] --set t_end=0.25 "
        "--set output.snapshots=[0.25] --set fv.scheme={}",
        masslab::tests::case_path("gaussian_3d"), scheme);
    const fs::path serial_dir = base / fmt::format("{}_serial", scheme),
                   dir = base / fmt::format("{}_4", scheme);
    const auto serial = run_masslab(0, args, serial_dir);
    const auto r = run_masslab(4, args, dir);
    INFO(serial.err << r.err);
    REQUIRE(serial.code == 0);
    REQUIRE(r.code == 0);
    const double steps = summary_number(dir, "steps");
    const double drift = summary_number(dir, "max_abs_mass_drift");
    CHECK(steps > 10);
    CHECK(drift <= 100 * steps * DBL_EPSILON);
    CHECK(read(dir / "mass.csv") == read(serial_dir / "mass.csv"));
  }
  fs::remove_all(base);
}

TEST_CASE("Sparse sweeps and two OpenMP threads in each rank keep the one-process bits",
          "[mpi][verification]") {
  // blob_sparse_3d at 64^3: most rows exactly zero, the bell crossing the blocks' faces (u = (1, 0.5, 0.25)),
  // on 3 ranks of 2 threads each; and an open box (outflow on every side) on 4 ranks, whose outflow total
  // agrees to round-off.
  const fs::path base = fresh_dir("sparse");
  const std::string sparse = fmt::format(
      "run '{}' --set output.pictures=false --set fv.cells=[64,64,64] --set t_end=0.2 --set "
      "output.snapshots=[0.2]",
      masslab::tests::case_path("blob_sparse_3d"));
  run_ok(0, sparse, base / "serial");
  const fs::path dir = base / "ranks3";
  const auto r =
      shell(fmt::format("env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 "
                        "OMPI_MCA_rmaps_base_oversubscribe=1 OMP_NUM_THREADS=2 '{}' -np 3 '{}' {} --out '{}'",
                        MASSLAB_MPIEXEC, MASSLAB_EXECUTABLE, sparse, dir.string()),
            base / "ranks3.err");
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK(r.out.find("3 ranks x 2 threads") != std::string::npos);
  check_same_outputs(dir, base / "serial", "fv_t0.200000");

  const std::string open = fmt::format(
      "run '{}' --set output.pictures=false --set fv.cells=[24,24,24] --set domain.boundary=\"outflow\" "
      "--set t_end=0.5 --set output.snapshots=[0.5]",
      masslab::tests::case_path("gaussian_3d"));
  run_ok(0, open, base / "open_serial");
  run_ok(4, open, base / "open4");
  CHECK(read(base / "open4" / "slice_fv_rho.csv") == read(base / "open_serial" / "slice_fv_rho.csv"));
  const double outflow = summary_number(base / "open_serial", "outflow");
  CHECK(outflow > 1e-6);  // the bell has started to leave
  CHECK(std::abs(summary_number(base / "open4", "outflow") - outflow) <= 1e-14 * outflow);
  CHECK(std::abs(summary_number(base / "open4", "mass_balance")) <= 1e-13);
  fs::remove_all(base);
}

TEST_CASE("converge under mpirun gives the one-process table", "[mpi][verification]") {
  const fs::path base = fresh_dir("converge");
  const std::string args =
      fmt::format("converge '{}' --levels 16,20,24 --format csv", masslab::tests::case_path("gaussian_3d"));
  run_ok(0, args, base / "serial");
  run_ok(2, args, base / "ranks2");
  // Every column but the wall time.
  auto columns = [](const std::string& csv) {
    return std::regex_replace(csv, std::regex(",[^,\n]*\n"), "\n");
  };
  CHECK(columns(read(base / "ranks2" / "convergence.csv")) ==
        columns(read(base / "serial" / "convergence.csv")));
  fs::remove_all(base);
}

TEST_CASE("ARKODE on a distributed state takes the one-process steps and gives its bits",
          "[mpi][verification]") {
  // The error norm is an exact sum reduced over the ranks (core/arkode_integrator.cpp): the same steps on any
  // rank count. Bogacki-Shampine, the FV default; a tolerance loose enough for a short test.
  const fs::path base = fresh_dir("arkode");
  const std::string args = fmt::format(
      "run '{}' --set output.pictures=false --set fv.cells=[24,24,24] --set fv.integrator=arkode --set "
      "fv.rtol=1e-4",
      masslab::tests::case_path("gaussian_3d"));
  run_ok(0, args, base / "serial");
  for (int ranks : {2, 3}) {
    CAPTURE(ranks);
    const fs::path dir = base / fmt::format("ranks{}", ranks);
    run_ok(ranks, args, dir);
    check_same_outputs(dir, base / "serial", "fv_t1.000000");
  }
  CHECK(summary_number(base / "serial", "steps") > 5);
  fs::remove_all(base);
}

TEST_CASE("A distributed run restarts from its per-rank checkpoints and gives the uninterrupted bits",
          "[mpi][stress]") {
  // 240 steps, a checkpoint every 100: each rank's file holds step 200. The restart on 2 ranks must give the
  // outputs of the run that wrote it; on 3 ranks it is refused in one line.
  const fs::path base = fresh_dir("restart");
  const std::string gauss = masslab::tests::case_path("gaussian_3d");
  run_ok(2, fmt::format("run '{}' --set output.pictures=false --checkpoint-every 100", gauss), base / "full");
  CHECK(fs::exists(base / "full" / "checkpoint.fv.bin"));
  CHECK(fs::exists(base / "full" / "checkpoint.fv.bin.rank1"));
  run_ok(2,
         fmt::format("run '{}' --set output.pictures=false --restart '{}'", gauss,
                     (base / "full" / "checkpoint.fv.bin").string()),
         base / "restarted");
  CHECK(summary_numbers(base / "restarted") == summary_numbers(base / "full"));
  CHECK(read(base / "restarted" / "mass.csv") == read(base / "full" / "mass.csv"));
  CHECK(vtk_read(base / "restarted" / "fv_t1.000000.pvti") == vtk_read(base / "full" / "fv_t1.000000.pvti"));
  const auto other = run_masslab(3,
                                 fmt::format("run '{}' --set output.pictures=false --restart '{}'", gauss,
                                             (base / "full" / "checkpoint.fv.bin").string()),
                                 base / "three");
  CHECK(other.code == 2);
  CHECK(other.err.find("--restart") != std::string::npos);
  // Rank 1 reads its own file: a truncated one is refused, on rank 0's line.
  fs::create_directories(base / "bad");
  fs::copy_file(base / "full" / "checkpoint.fv.bin", base / "bad" / "checkpoint.fv.bin");
  fs::copy_file(base / "full" / "checkpoint.fv.bin.rank1", base / "bad" / "checkpoint.fv.bin.rank1");
  fs::resize_file(base / "bad" / "checkpoint.fv.bin.rank1",
                  fs::file_size(base / "bad" / "checkpoint.fv.bin.rank1") / 2);
  const auto bad = run_masslab(2,
                               fmt::format("run '{}' --set output.pictures=false --restart '{}'", gauss,
                                           (base / "bad" / "checkpoint.fv.bin").string()),
                               base / "bad_out");
  CHECK(bad.code == 2);
  CHECK(bad.err.find("another rank") != std::string::npos);
  fs::remove_all(base);
}

TEST_CASE("What cannot run on several ranks says so in one line and exits 2", "[mpi][stress]") {
  const fs::path base = fresh_dir("refused");
  const std::string gauss = masslab::tests::case_path("gaussian_3d");
  for (const std::string format :
       {"run '{}' --solver sph", "run '{}' --solver strong", "compare '{}'", "stability '{}'"}) {
    const std::string args = fmt::format(fmt::runtime(format), gauss);
    CAPTURE(args);
    const auto r = run_masslab(2, args, base / "out");
    CHECK(r.code == 2);
    // One line from masslab (rank 0's; the others print nothing), then mpirun's own note of the exit code.
    CHECK(r.err.find("masslab: error: ") == 0);
    std::size_t lines = 0;
    for (std::size_t at = r.err.find("masslab:"); at != std::string::npos;
         at = r.err.find("masslab:", at + 1))
      ++lines;
    CHECK(lines == 1);
  }
  // Too many ranks for the cells: the case key and value are named.
  const auto r = run_masslab(4, fmt::format("run '{}' --set fv.cells=[8,8,8]", gauss), base / "out");
  CHECK(r.code == 2);
  CHECK(r.err.find("fv.cells") != std::string::npos);
  fs::remove_all(base);
}

TEST_CASE("bench --throughput under mpirun reports per-rank figures and the measured halo", "[mpi][stress]") {
  const fs::path base = fresh_dir("bench");
  const auto r =
      run_masslab(2,
                  fmt::format("bench '{}' --throughput --set fv.cells=[32,32,32] --steps 2 --repeats 1",
                              masslab::tests::case_path("gaussian_3d")),
                  base / "out");
  INFO(r.err);
  REQUIRE(r.code == 0);
  CHECK(r.out.find("2 ranks x 1 thread") != std::string::npos);
  CHECK(r.out.find("halo model") != std::string::npos);
  CHECK(summary_number(base / "out", "ranks") == 2);
  CHECK(summary_number(base / "out", "cells") == 32 * 32 * 32);
  // Two ranks on x: both x faces, 3 layers of 32 x 32 cells, 8 bytes each, per stage.
  CHECK(summary_number(base / "out", "halo_bytes_per_stage_busiest_rank") == 2 * 3 * 32 * 32 * 8);
  fs::remove_all(base);
}

TEST_CASE("SIGINT to the ranks stops every rank at the same step and keeps the outputs", "[mpi][stress]") {
  // Each rank may see the signal at another step; they agree on one (measure: the stop request is reduced
  // after each step) and write the state reached, rank 0 its files before any rank exits. Sent at the first
  // progress line (1000 of the 10800 steps: the ranks are stepping, and a signal a second late still finds them
  // stepping; with 1080 steps it once came after the last on a loaded machine). gaussian_3d, whose exact
  // solution at the time reached is closed form (deformation_3d's would trace a characteristic per quadrature
  // point). (Ctrl-C on mpirun itself: Open MPI passes it on to the ranks, measured by hand.)
  const fs::path base = fresh_dir("sigint");
  const fs::path out = base / "out";
  {
    std::ofstream script(base / "run.sh");
    script << fmt::format(
        "export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 "
        "OMPI_MCA_rmaps_base_oversubscribe=1 "
        "OMP_NUM_THREADS=1\n"
        "'{0}' -np 2 '{1}' run '{2}' --set fv.cells=[48,48,48] --set t_end=30 --set output.snapshots=[30.0] "
        "--set output.pictures=false --progress --out '{3}' "
        "</dev/null >'{4}/stdout.txt' 2>'{4}/stderr.txt' &\n"
        "pid=$!\ni=0\nwhile [ ! -s '{4}/stderr.txt' ] && [ $i -lt 600 ]; do sleep 0.1; i=$((i+1)); done\n"
        "pkill -INT -f '^{1} run .*{3}'\nwait $pid\n",
        MASSLAB_MPIEXEC, MASSLAB_EXECUTABLE, masslab::tests::case_path("gaussian_3d"), out.string(),
        base.string());
  }
  (void)shell(fmt::format("sh '{}'", (base / "run.sh").string()), base / "sh.err");
  INFO(read(base / "stderr.txt"));
  const std::string summary = read(out / "summary.json");
  CHECK(summary.find("\"interrupted\": true") != std::string::npos);
  CHECK(read(base / "stderr.txt").find("masslab: interrupted") != std::string::npos);
  fs::remove_all(base);
}
